"""Closed-form steady states of the 1D flows, the references of the tests.

All take SI units and a :class:`~constitutive.params.LawParameters`; they use the buoyant and
inertial densities of :mod:`continuum.incline` and standard gravity unless told otherwise.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from constitutive.params import LawParameters
from continuum import _checks as chk
from continuum.incline import GRAVITY, buoyant_density


def _require_plain(params: LawParameters, what: str) -> None:
    if params.Gamma > 0.0 and params.M > 0.0:
        raise ValueError(
            f"{what} holds for Gamma = 0 or M = 0 (a yield-stress law), got Gamma={params.Gamma!r}, "
            f"M={params.M!r}"
        )


def window_number(params: LawParameters, friction: float) -> float:
    """``x0 (mu - mu1)/(mu2 - mu)``: the steady I (or J) at friction ``mu`` of the plain law (eqmui).

    Raises ``ValueError`` outside ``[mu1, mu2)``.
    """
    if not params.mu1 <= friction < params.mu2:
        raise ValueError(
            f"friction must lie in [mu1, mu2) = [{params.mu1:.6g}, {params.mu2:.6g}), got {friction!r}"
        )
    return params.x0 * (friction - params.mu1) / (params.mu2 - friction)


def bagnold_profile(
    params: LawParameters, slope_deg: float, depth: float, z: ArrayLike, gravity: float = GRAVITY
) -> np.ndarray:
    """Steady velocity [m/s] of the inclined layer at heights ``z`` [m] (plain law, Gamma = 0).

    Dry grains (Bagnold profile; e.g. GDR MiDi, Eur. Phys. J. E 14, 341, 2004):
    ``u = (2/3) I_zeta sqrt(rho_b g cos(zeta)/rho_p)/d (h^(3/2) - (h - z)^(3/2))``, which is the
    formula of docs/equations.md with ``rho_b = rho_p phi`` for a dry layer. Suspension, with
    ``gdot = J P/eta_f`` (a semi-Poiseuille profile, Cassar et al. 2005 in the viscous regime):
    ``u = J_zeta rho_b g cos(zeta)/eta_f (h z - z^2/2)``. Here ``I_zeta`` (``J_zeta``) is
    :func:`window_number` at ``tan(zeta)``.
    """
    _require_plain(params, "the Bagnold profile")
    zeta = math.radians(chk.slope("slope_deg", slope_deg))
    h = chk.positive("depth", depth)
    chk.positive("grain_diameter", params.grain_diameter)
    zz = np.asarray(z, dtype=float)
    if np.any((zz < 0.0) | (zz > h)):
        raise ValueError(f"z must lie in [0, depth={h!r}]")
    x = window_number(params, math.tan(zeta))
    confinement = buoyant_density(params) * gravity * math.cos(zeta)
    if params.law == "dry":
        scale = x * math.sqrt(confinement / params.grain_density) / params.grain_diameter
        return (2.0 / 3.0) * scale * (h**1.5 - (h - zz) ** 1.5)
    eta = chk.positive("fluid_viscosity", params.fluid_viscosity)
    return x * confinement / eta * (h * zz - 0.5 * zz * zz)


def column_profile(
    params: LawParameters, half_width: float, wall_pressure: float, y: ArrayLike, gravity: float = GRAVITY
) -> np.ndarray:
    """Steady column velocity [m/s] at ``y`` [m] in [-W, W] (plain law, Gamma = 0).

    Derivation: steady, symmetric, ``tau = -rho_b g y`` and ``P = P_w``, so ``mu(y) = a |y|`` with
    ``a = rho_b g/P_w``. Where ``a |y| <= mu1`` the law cannot yield: a plug of half-width
    ``y_p = mu1/a``. Where it yields, ``x = x0 (a|y| - mu1)/(mu2 - a|y|)`` (eqmui inverted) and
    ``|gdot| = x/t_s`` with the constant ``t_s`` (``d sqrt(rho_p/P_w)``, or ``eta_f/P_w``).
    Integrating from the wall with ``s = a|y|``: ``int (s - mu1)/(mu2 - s) ds = -s - (mu2 - mu1)
    ln(mu2 - s)``, hence for ``y_p <= |y| <= W``

        u(y) = x0/(a t_s) [ a(|y| - W) + (mu2 - mu1) ln((mu2 - a|y|)/(mu2 - a W)) ]

    (logarithmic shear zones) and ``u = u(y_p)`` in the plug. Requires ``a W < mu2``.
    """
    _require_plain(params, "the column profile")
    W = chk.positive("half_width", half_width)
    pw = chk.positive("wall_pressure", wall_pressure)
    a = buoyant_density(params) * gravity / pw
    if a * W >= params.mu2:
        raise ValueError(f"driving ratio rho_b*g*W/P_w={a * W!r} must be below mu2={params.mu2!r}")
    yy = np.abs(np.asarray(y, dtype=float))
    if np.any(yy > W):
        raise ValueError(f"y must lie in [-half_width, half_width] = [-{W!r}, {W!r}]")
    ts = _short_time(params, pw)
    m1, m2 = params.mu1, params.mu2
    s = np.maximum(yy, min(m1 / a, W))
    return params.x0 / (a * ts) * (a * (s - W) + (m2 - m1) * np.log((m2 - a * s) / (m2 - a * W)))


def plug_half_width(params: LawParameters, wall_pressure: float, gravity: float = GRAVITY) -> float:
    """``mu1 P_w/(rho_b g)`` [m], the half-width of the central plug (may exceed W: no flow)."""
    return params.mu1 * chk.positive("wall_pressure", wall_pressure) / (buoyant_density(params) * gravity)


def _short_time(params: LawParameters, pressure: float) -> float:
    if params.law == "dry":
        return params.grain_diameter * math.sqrt(params.grain_density / pressure)
    return chk.positive("fluid_viscosity", params.fluid_viscosity) / pressure


def newtonian_creep_profile(
    params: LawParameters, slope_deg: float, depth: float, z: ArrayLike, gravity: float = GRAVITY
) -> np.ndarray:
    """Velocity [m/s] of the layer under the Newtonian limit of a law without yield stress.

    At ``Wi << M`` and ``x << x0`` eqmu3/eqReferee reduce to ``mu = gdot (mu1/(M Gamma) +
    (mu2 - mu1) t_s/x0)``, the Newtonian viscosity ``eta_0 = P (a + b')`` of
    :func:`constitutive.model.zero_rate_viscosity`. With ``tau = tan(zeta) P``:
    ``gdot = tan(zeta)/(a + (mu2 - mu1) t_s(P)/x0)``, ``a = mu1/(M Gamma)``. With ``s = h - z``:
    dry, ``t_s = c1/sqrt(s)``: ``int_0^s ds'/(a + b/sqrt(s')) = (2/a)[q^2/2 - c q + c^2 ln(1 + q/c)]``,
    ``q = sqrt(s)``, ``c = b/a``; suspension, ``t_s = c1/s``: ``(1/a)(s - c ln(1 + s/c))``.
    """
    if not (params.Gamma > 0.0 and params.M > 0.0):
        raise ValueError(
            f"the Newtonian creep limit needs Gamma > 0 and M > 0, got Gamma={params.Gamma!r}, M={params.M!r}"
        )
    zeta = math.radians(chk.slope("slope_deg", slope_deg))
    h = chk.positive("depth", depth)
    zz = np.asarray(z, dtype=float)
    confinement = buoyant_density(params) * gravity * math.cos(zeta)
    a = params.mu1 / (params.M * params.Gamma)
    dm = params.mu2 - params.mu1
    if a == 0.0:
        raise ValueError("the Newtonian creep limit needs mu1 > 0 (a structural viscosity)")
    if params.law == "dry":
        b = dm * params.grain_diameter * math.sqrt(params.grain_density / confinement) / params.x0
        c = b / a

        def F(s: np.ndarray) -> np.ndarray:
            q = np.sqrt(s)
            return (2.0 / a) * (0.5 * q * q - c * q + c * c * np.log1p(q / c))
    else:
        b = dm * chk.positive("fluid_viscosity", params.fluid_viscosity) / (confinement * params.x0)
        c = b / a

        def F(s: np.ndarray) -> np.ndarray:
            return (s - c * np.log1p(s / c)) / a

    return math.tan(zeta) * (F(np.asarray(h)) - F(h - zz))
