"""The shear stress that the flow solvers feed into the momentum balance: law plus regularization.

The law itself lives in :mod:`constitutive` (eqmu3 for dry grains, eqReferee for suspensions);
this module only turns it into the signed stress ``tau(gdot, P)`` and its derivative with respect
to the shear rate, which the Newton iteration needs.

Regularization of the yield stress. With ``Gamma = 0`` (or ``M = 0``) the law has a yield stress:
``tau = mu(x) P sign(gdot)`` is set-valued at ``gdot = 0``. We replace ``sign(gdot)`` by

    x / sqrt(x^2 + delta^2),        x = gdot * t_s(P)  (the signed inertial number I, or J)

so that the regularization acts on the *dimensionless* rate of the law rather than on the shear
rate. ``delta`` is a small inertial (viscous) number: below it the material is a very viscous
fluid of viscosity ``~ mu1 P t_s/delta``. This choice is scale-free in the pressure: in the steady
inclined-plane flow, where ``tau/P = tan(zeta)`` at every depth, the regularized solution is again
an exact Bagnold profile, with ``I`` solving ``mu(I) I/sqrt(I^2 + delta^2) = tan(zeta)``, i.e.
``I_zeta`` shifted by ``O(delta^2)`` uniformly in depth. A regularization in ``gdot`` would
instead corrupt the surface layer, where ``gdot -> 0`` while ``I`` stays finite. All answers
converge to the unregularized ones as ``delta -> 0``, shown in the tests.

A law without a yield stress (``Gamma > 0`` and ``M > 0``) has ``mu -> 0`` linearly at
``gdot -> 0`` (Newtonian creep): it is used as it is, without regularization.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from constitutive import _checks as chk
from constitutive import model
from constitutive.params import LawParameters

#: Default yield regularization: a dimensionless rate (I or J) of 1e-6.
DEFAULT_REGULARIZATION = 1e-6


@dataclass(frozen=True)
class FlowStress:
    """The law of ``params`` as a signed shear stress of the shear rate, with its tangent.

    ``regularization`` is ``delta`` of the module docstring (dimensionless; ignored by laws
    without a yield stress). ``fluid_viscosity`` [Pa s] defaults to the parameter set's.
    """

    params: LawParameters
    regularization: float = DEFAULT_REGULARIZATION
    fluid_viscosity: float | None = None

    def __post_init__(self) -> None:
        chk.positive_float("regularization", self.regularization)
        eta = self.viscosity
        if self.params.law == "suspension" and not eta > 0.0:
            raise ValueError(
                f"fluid_viscosity must be > 0 for a suspension law (it sets J), got {eta!r}"
            )

    @property
    def viscosity(self) -> float:
        """The interstitial-fluid viscosity used for J [Pa s]."""
        return self.params.fluid_viscosity if self.fluid_viscosity is None else self.fluid_viscosity

    @property
    def regularized(self) -> bool:
        """True when the law has a yield stress, which is then regularized."""
        return self.params.has_yield_stress

    def short_time(self, pressure: np.ndarray) -> np.ndarray:
        """``t_s`` [s] with ``x = gdot t_s`` (I for dry grains, J for suspensions)."""
        return np.asarray(model.short_time(self.params, pressure, self.viscosity), dtype=float)

    def numbers(self, shear_rate: np.ndarray, pressure: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(x, Wi)`` at ``|shear_rate|``: the law's I (or J) and the Weissenberg number."""
        g = np.abs(np.asarray(shear_rate, dtype=float))
        with np.errstate(invalid="ignore"):
            x = np.where(g == 0.0, 0.0, g * self.short_time(pressure))
        gamma = self.params.Gamma
        wi = np.full_like(g, np.inf) if gamma == 0.0 else g / gamma
        return x, wi

    def friction(self, shear_rate: np.ndarray, pressure: np.ndarray) -> np.ndarray:
        """The law's friction ``mu(x, Wi)`` at ``|shear_rate|`` (no regularization)."""
        x, wi = self.numbers(shear_rate, pressure)
        return np.asarray(model.friction(self.params, x, wi), dtype=float)

    def _friction_slope(self, shear_rate: np.ndarray, pressure: np.ndarray) -> np.ndarray:
        """``d mu/d|gdot|`` [s] of eqmu3/eqReferee, differentiated term by term.

        ``mu = mu1 Wi/(Wi + M) + (mu2 - mu1) x/(x + x0)`` with ``x = |gdot| t_s``,
        ``Wi = |gdot|/Gamma``: ``dmu/d|gdot| = mu1 M/(Gamma (Wi + M)^2) + (mu2 - mu1) x0 t_s/(x + x0)^2``.
        """
        p = self.params
        ts = self.short_time(pressure)
        x, wi = self.numbers(shear_rate, pressure)
        with np.errstate(invalid="ignore", over="ignore"):
            rate = np.where(np.isinf(ts), 0.0, (p.mu2 - p.mu1) * p.x0 * ts / (x + p.x0) ** 2)
        if p.Gamma > 0.0 and p.M > 0.0:
            rate = rate + p.mu1 * p.M / (p.Gamma * (wi + p.M) ** 2)
        return rate

    def stress(self, shear_rate: np.ndarray, pressure: np.ndarray) -> np.ndarray:
        """The signed shear stress ``tau`` [Pa] at ``shear_rate`` [1/s] and ``pressure`` [Pa]."""
        g = np.asarray(shear_rate, dtype=float)
        mu = self.friction(g, pressure)
        if self.regularized:
            xs = g * self.short_time(pressure)
            with np.errstate(invalid="ignore"):
                factor = np.where(np.isinf(xs), np.sign(xs), xs / np.hypot(xs, self.regularization))
            return mu * pressure * factor
        return mu * pressure * np.sign(g)

    def tangent(self, shear_rate: np.ndarray, pressure: np.ndarray) -> np.ndarray:
        """``d tau/d gdot`` [Pa s], the tangent viscosity of :meth:`stress` (>= 0)."""
        g = np.asarray(shear_rate, dtype=float)
        slope = self._friction_slope(g, pressure)
        if not self.regularized:
            return pressure * slope
        mu = self.friction(g, pressure)
        ts = self.short_time(pressure)
        xs = g * ts
        d = self.regularization
        with np.errstate(invalid="ignore", over="ignore"):
            root = np.hypot(xs, d)
            out = pressure * (slope * np.abs(xs) / root + mu * ts * d * d / root**3)
        return np.where(np.isfinite(out), out, 0.0)
