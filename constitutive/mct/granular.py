"""Granular mapping: packing fraction ``phi`` and restitution ``eps`` -> schematic parameters.

Reduced units: time by the Enskog collision frequency ``omega_c`` (see
:func:`constitutive.numbers.collision_frequency`), so ``nu`` is in units of ``omega_c`` and
``omega2`` of ``omega_c^2``.

- Glass transition ``phi_g(eps)``: monotone (PCHIP) interpolation of the values of Kranz, Sperl &
  Zippelius, PRL 104, 225701 (2010), (docs/equations.md, 'Granular mapping'): 0.516 (eps = 1), 0.522 (0.9),
  0.548 (0.5), 0.586 (eps -> 0).
- Separation parameter ``sigma = scale * (phi - phi_g)/phi_g`` (``scale`` is the documented
  phi-mapping parameter, default 1: sigma equals the relative distance to the transition).
- Effective couplings on the F12 model with fixed ``v2`` (default 2, the common convention,
  docs/equations.md): ``v1 = v1c(v2) + sigma * lam/(1 - lam)`` with ``lam = 1/sqrt(v2)`` and
  ``v1c = 2 sqrt(v2) - v2``; for ``v2 = 2`` this is ``v1 = 2(sqrt 2 - 1) + sigma/(sqrt 2 - 1)``.
  The effective couplings are those of the kernel ``Omega^2 * A(eps) * (v1 Phi + v2 Phi^2)``
  *with* ``A`` absorbed: the transition of the full theory, where Kranz et al. found ``phi_g``,
  already contains the effect of ``A(eps)``, so placing the effective couplings by ``phi_g(eps)``
  counts it once. The bare vertex ``v/A`` is reported for reference.
- ``A(eps) = 1/(1 + (1 - eps)/(1 + eps) * S)`` (eqA) with ``S`` the static structure factor at
  the main peak (``structure_factor``, default 3.0, the order of the hard-sphere ``S(q*)`` near
  the transition).
- ``nu = (1 + eps)/3`` (appendix D, without the ``j0''`` q-structure) plus an optional Stokes
  damping of a viscous solvent (:func:`stokes_damping`): the suspension case.
- ``omega2 = omega2_scale * ((1 + eps)/2 + (1 - eps)/2 * S)`` (appendix D, ``q^2 C_q^2`` with
  ``q^2 T/S`` set to ``omega2_scale``, default 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from scipy.interpolate import PchipInterpolator

from constitutive import _checks as chk
from constitutive.mct import f12
from constitutive.numbers import contact_value

#: (eps, phi_g) of Kranz, Sperl & Zippelius, PRL 104, 225701 (2010), (docs/equations.md, 'Granular mapping').
KSZ2010_GLASS_TRANSITION: tuple[tuple[float, float], ...] = (
    (0.0, 0.586),
    (0.5, 0.548),
    (0.9, 0.522),
    (1.0, 0.516),
)

_PHI_G = PchipInterpolator([e for e, _ in KSZ2010_GLASS_TRANSITION], [p for _, p in KSZ2010_GLASS_TRANSITION])

#: Default of ``structure_factor`` (S at the main peak of the hard-sphere S(q) near phi_g).
DEFAULT_STRUCTURE_FACTOR = 3.0


def glass_transition_packing_fraction(eps: float) -> float:
    """``phi_g(eps)``: PCHIP interpolation of Kranz, Sperl & Zippelius, PRL 104, 225701 (2010)."""
    e = float(chk.restitution("eps", eps))
    return float(_PHI_G(e))


def vertex_prefactor(eps: float, structure_factor: float = DEFAULT_STRUCTURE_FACTOR) -> float:
    """``A(eps) = 1/(1 + (1 - eps)/(1 + eps) * S)`` (eqA; Kranz et al. 2013)."""
    e = float(chk.restitution("eps", eps))
    s = float(chk.positive("structure_factor", structure_factor))
    return 1.0 / (1.0 + (1.0 - e) / (1.0 + e) * s)


def collisional_damping(eps: float) -> float:
    """``nu = (1 + eps)/3`` in units of ``omega_c`` (appendix D, schematic)."""
    e = float(chk.restitution("eps", eps))
    return (1.0 + e) / 3.0


def stokes_damping(eta_f: float, d: float, mass: float, omega_c: float) -> float:
    """Stokes damping ``3 pi eta_f d / (m omega_c)`` in units of ``omega_c`` (SI inputs).

    ``eta_f`` [Pa s] the solvent viscosity, ``d`` [m] the grain diameter, ``mass`` [kg], and
    ``omega_c`` [1/s] the collision frequency. Pass the result as ``solvent_damping``.
    """
    eta = float(chk.nonnegative("eta_f", eta_f))
    dd = float(chk.positive("d", d))
    m = float(chk.positive("mass", mass))
    w = float(chk.positive("omega_c", omega_c))
    return 3.0 * math.pi * eta * dd / (m * w)


def solvent_damping_from_peclet(Pe0: float, Pe: float, phi: float, chi: str = "pade45") -> float:
    """Stokes damping ``nu_S`` [omega_c] of a solvent of bare Peclet number ``Pe0`` (section IV).

    ``Pe0 = gdot d^2/D`` with the Stokes-Einstein ``D = T/(3 pi eta_f d)`` and ``Pe = gdot/omega_c``:
    with ``nu_S = 3 pi eta_f d/(m omega_c)`` and the Enskog ``m omega_c^2 d^2/T = 576 phi^2
    chi^2/pi`` (:func:`constitutive.numbers.collision_frequency`),
    ``Pe0 = Pe nu_S 576 phi^2 chi^2/pi``, so ``nu_S = pi Pe0/(576 phi^2 chi^2 Pe)``.
    """
    p0 = float(chk.nonnegative("Pe0", Pe0))
    chk.finite("Pe0", p0)
    pe = float(chk.positive("Pe", Pe))
    ph = float(chk.packing_fraction("phi", phi))
    c = float(contact_value(ph, chi))
    return math.pi * p0 / (576.0 * ph * ph * c * c * pe)


@dataclass(frozen=True)
class GranularMapping:
    """Schematic parameters of a granular state (see the module docstring for every formula).

    Inputs: ``phi`` in (0, 0.64), ``eps`` in (0, 1], ``scale > 0``, ``v2`` in (1, 4],
    ``solvent_damping >= 0`` (units of ``omega_c``), ``structure_factor > 0``,
    ``omega2_scale > 0``. Derived (read-only): ``phi_g``, ``separation``, ``v1, v2_eff``
    (effective couplings for :func:`constitutive.mct.solve_correlator`), ``A``, ``nu``,
    ``omega2``, ``bare_v1, bare_v2``.
    """

    phi: float
    eps: float
    scale: float = 1.0
    v2: float = 2.0
    solvent_damping: float = 0.0
    structure_factor: float = DEFAULT_STRUCTURE_FACTOR
    omega2_scale: float = 1.0
    phi_g: float = field(init=False)
    separation: float = field(init=False)
    v1: float = field(init=False)
    A: float = field(init=False)
    nu: float = field(init=False)
    omega2: float = field(init=False)

    def __post_init__(self) -> None:
        phi = float(chk.packing_fraction("phi", self.phi))
        eps = float(chk.restitution("eps", self.eps))
        scale = float(chk.positive("scale", self.scale))
        v2 = float(chk.finite("v2", self.v2))
        if not 1.0 < v2 <= 4.0:
            raise ValueError(f"v2 must lie in (1, 4] (F12 glass line, lam in [0.5, 1)), got {v2!r}")
        lam = 1.0 / math.sqrt(v2)
        v1c = f12.critical_v1(v2)
        chk.nonnegative("solvent_damping", self.solvent_damping)
        chk.finite("solvent_damping", self.solvent_damping)
        chk.positive("omega2_scale", self.omega2_scale)
        phi_g = glass_transition_packing_fraction(eps)
        sep = scale * (phi - phi_g) / phi_g
        v1 = v1c + sep * lam / (1.0 - lam)
        if v1 < 0.0:
            raise ValueError(
                f"phi={phi!r} lies too far below phi_g={phi_g:.4f} for scale={scale!r}: "
                f"the mapped coupling v1={v1:.4g} would be negative"
            )
        s = float(self.structure_factor)
        a = vertex_prefactor(eps, s)
        set_ = object.__setattr__
        set_(self, "phi_g", phi_g)
        set_(self, "separation", sep)
        set_(self, "v1", v1)
        set_(self, "A", a)
        set_(self, "nu", collisional_damping(eps) + float(self.solvent_damping))
        set_(self, "omega2", float(self.omega2_scale) * (0.5 * (1 + eps) + 0.5 * (1 - eps) * s))

    @property
    def v2_eff(self) -> float:
        """Effective ``v2`` (equal to the input ``v2``)."""
        return float(self.v2)

    @property
    def bare_v1(self) -> float:
        """Bare vertex ``v1/A``."""
        return self.v1 / self.A

    @property
    def bare_v2(self) -> float:
        """Bare vertex ``v2/A``."""
        return self.v2 / self.A

    @property
    def is_glass(self) -> bool:
        """Non-ergodic (quiescent correlator arrests): ``phi >= phi_g``."""
        return self.separation >= 0.0

    @property
    def plateau(self) -> float:
        """Quiescent non-ergodicity parameter of the effective F12 couplings (0 in the liquid)."""
        return f12.nonergodicity_parameter(self.v1, self.v2)

    def correlator_kwargs(self) -> dict[str, float | str]:
        """Keyword arguments of :func:`constitutive.mct.solve_correlator` for this state."""
        return {
            "dynamics": "newtonian",
            "nu": self.nu,
            "omega2": self.omega2,
        }


def granular_parameters(
    phi: float,
    eps: float,
    *,
    scale: float = 1.0,
    v2: float = 2.0,
    solvent_damping: float = 0.0,
    structure_factor: float = DEFAULT_STRUCTURE_FACTOR,
    omega2_scale: float = 1.0,
) -> GranularMapping:
    """The :class:`GranularMapping` of ``(phi, eps)``: ``v1, v2, nu, omega2, A`` and more."""
    return GranularMapping(
        phi,
        eps,
        scale=scale,
        v2=v2,
        solvent_damping=solvent_damping,
        structure_factor=structure_factor,
        omega2_scale=omega2_scale,
    )
