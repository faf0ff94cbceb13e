"""The two- and three-time-scale toy models: ITT integrals, stress, pressure, Maxwell reading.

Paper sections II.B-II.C and III.B, appendices A and B. Stresses carry the units of their
prefactors (``sigma_y``, ``P0``, ... in Pa when given in Pa). The Weissenberg number ``Wi`` and the
Peclet number ``Pe`` are >= 0 and may be ``inf``.

Three forms of the ITT integrals are offered (``form=``):

- ``"pade"``: the paper's lowest-order Pade step ``erfcx(x) ~ 1/(1 + sqrt(pi) x)`` (eqK0, eqK1);
- ``"exact"``: the exact integrals of the toy model with a Gaussian advection factor (appendix A);
- ``"improved"``: for K1 only, ``K1 = -(1/2) dK0/du`` applied to the Pade K0 (appendix A), which has
  the exact ``1/(4 u^2)`` decay at large ``u = 1/Wi``; for K0 it is the Pade form.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.special import erfcx

from constitutive import _checks as chk

Float = float | np.ndarray
FORMS = ("pade", "exact", "improved")

#: Largest relative error of the Pade step ``1/(1 + sqrt(pi) x)`` against ``erfcx(x)`` over
#: ``x >= 0`` (reached at ``x ~ 1.0``; the error vanishes at both ends). Measured on a fine grid,
#: see tests/test_toy.py.
PADE_ERFCX_MAX_RELATIVE_ERROR = 0.157


def _form(form: str) -> str:
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    return form


def gbar_c(gamma_c: ArrayLike) -> Float:
    """Rescaled critical strain ``gbar_c = sqrt(pi/2) * gamma_c`` (eqK0)."""
    g = chk.positive("gamma_c", gamma_c)
    return chk.scalar_or_array(math.sqrt(math.pi / 2.0) * g)


def _inverse_wi(Wi: ArrayLike, name: str = "Wi") -> np.ndarray:
    w = chk.nonnegative(name, Wi)
    with np.errstate(divide="ignore"):
        return 1.0 / w  # u = Gamma/gdot: 0 for Wi = inf, inf for Wi = 0


def _pade_factor(u: np.ndarray, gb: float | np.ndarray) -> np.ndarray:
    """``1/(1 + gbar_c u)``, 0 at u = inf."""
    return 1.0 / (1.0 + gb * u)


def _erfcx_factor(u: np.ndarray, gamma_c: float | np.ndarray) -> np.ndarray:
    """``erfcx(u gamma_c / sqrt 2)``: 1 at u = 0, 0 at u = inf."""
    with np.errstate(invalid="ignore"):
        return np.where(np.isinf(u), 0.0, erfcx(u * gamma_c / math.sqrt(2.0)))


def K0(Wi: ArrayLike, gamma_c: float, form: str = "pade") -> Float:
    """First ITT integral ``K0 = gdot int exp(-2 Gamma t - 2 (gdot t)^2/gamma_c^2) dt`` (eqK0).

    Exact: ``(gbar_c/2) erfcx(gamma_c/(Wi sqrt 2))``; Pade: ``(gbar_c/2)/(1 + gbar_c/Wi)``.
    """
    _form(form)
    gc = chk.positive("gamma_c", gamma_c)
    gb = math.sqrt(math.pi / 2.0) * gc
    u = _inverse_wi(Wi)
    if form == "exact":
        return chk.scalar_or_array(0.5 * gb * _erfcx_factor(u, gc))
    return chk.scalar_or_array(0.5 * gb * _pade_factor(u, gb))


def K1(Wi: ArrayLike, gamma_c: float, form: str = "pade") -> Float:
    """Second ITT integral ``K1 = gdot int (gdot t) exp(-2 Gamma t - 2 (gdot t)^2/gamma_c^2) dt``.

    - ``"pade"`` (eqK1): ``(gbar_c^2/4)/(1 + gbar_c/Wi)``;
    - ``"exact"`` (eqK11): ``(gamma_c^2/4)(1 - gbar_c u erfcx(u gamma_c/sqrt 2))``, ``u = 1/Wi``;
    - ``"improved"`` (appendix A): ``(gbar_c^2/4)/(1 + gbar_c u)^2 = -(1/2) dK0_pade/du``.

    Note (paper, appendix A): the Pade and improved forms tend to ``gbar_c^2/4`` at Wi -> inf,
    the exact form to ``gamma_c^2/4``; the paper's prefactor is kept. At u -> inf the exact and
    improved forms share the asymptote ``1/(4 u^2)``, the Pade form decays only as ``1/u``.
    """
    _form(form)
    gc = chk.positive("gamma_c", gamma_c)
    gb = math.sqrt(math.pi / 2.0) * gc
    u = _inverse_wi(Wi)
    if form == "exact":
        x = u * gc / math.sqrt(2.0)
        return chk.scalar_or_array(0.25 * gc * gc * _one_minus_sqrtpi_x_erfcx(x))
    if form == "improved":
        return chk.scalar_or_array(0.25 * gb * gb * _pade_factor(u, gb) ** 2)
    return chk.scalar_or_array(0.25 * gb * gb * _pade_factor(u, gb))


#: Above this argument ``1 - sqrt(pi) x erfcx(x)`` is summed from its asymptotic series (the
#: direct difference cancels: at x = 30 it keeps about 12 digits, at x = 1e4 none).
_SERIES_X = 30.0


def _one_minus_sqrtpi_x_erfcx(x: np.ndarray) -> np.ndarray:
    """``1 - sqrt(pi) x erfcx(x)`` for ``x >= 0`` (0 at x = inf), without cancellation.

    For large x: ``1/(2x^2) - 3/(4x^4) + 15/(8x^6) - 105/(16x^8) + 945/(32x^10)`` (from the
    asymptotic expansion of erfcx; truncation error below 1e-13 relative for x > 30).
    """
    x = np.asarray(x, dtype=float)
    out = np.empty_like(x)
    big = x > _SERIES_X
    small = ~big
    with np.errstate(invalid="ignore"):
        out[small] = 1.0 - math.sqrt(math.pi) * x[small] * erfcx(x[small])
        y = 1.0 / (x[big] * x[big])
        out[big] = y * (0.5 + y * (-0.75 + y * (1.875 + y * (-6.5625 + y * 29.53125))))
    return out


def _k0_shape(Wi: ArrayLike, gamma_c: float, form: str) -> np.ndarray:
    """K0 normalised to 1 at Wi = inf."""
    return np.asarray(K0(Wi, gamma_c, form)) / (0.5 * math.sqrt(math.pi / 2.0) * gamma_c)


def _k1_shape(Wi: ArrayLike, gamma_c: float, form: str) -> np.ndarray:
    """K1 normalised to 1 at Wi = inf."""
    inf = K1(np.inf, gamma_c, form)
    return np.asarray(K1(Wi, gamma_c, form)) / inf


# ---------------------------------------------------------------------------------------------
# Two time scales
# ---------------------------------------------------------------------------------------------


def stress_two_scale(Wi: ArrayLike, sigma_y: float, gamma_c: float, form: str = "pade") -> Float:
    """Shear stress of the two-time-scale model, eqSig: ``sigma = sigma_y/(1 + gbar_c/Wi)``.

    ``form="exact"`` uses the exact K0 shape ``sigma_y erfcx(gamma_c/(Wi sqrt 2))``.
    """
    sy = chk.nonnegative("sigma_y", sigma_y)
    return chk.scalar_or_array(sy * _k0_shape(Wi, gamma_c, _form(form)))


def pressure_two_scale(
    Wi: ArrayLike, P0: float, P1: float, gamma_c: float, form: str = "pade"
) -> Float:
    """Pressure of the two-time-scale model, eqP: ``P = P0 + P1/(1 + gbar_c/Wi)`` (K1 shape)."""
    p0 = chk.nonnegative("P0", P0)
    p1 = chk.nonnegative("P1", P1)
    return chk.scalar_or_array(p0 + p1 * _k1_shape(Wi, gamma_c, _form(form)))


def mu_two_scale(
    Wi: ArrayLike, sigma_y: float, P0: float, P1: float, gamma_c: float, form: str = "pade"
) -> Float:
    """Effective friction ``mu = sigma/P`` of the two-time-scale model.

    With the Pade form this is exactly eqmu, ``mu = M1/(1 + M2/Wi)`` with ``M1 = sigma_y/(P0 + P1)``
    and ``M2 = gbar_c P0/(P0 + P1)`` (see :func:`eqmu_coefficients`).
    """
    s = np.asarray(stress_two_scale(Wi, sigma_y, gamma_c, form))
    p = np.asarray(pressure_two_scale(Wi, P0, P1, gamma_c, form))
    if np.any(p <= 0.0):
        raise ValueError(f"pressure P0 + P1 must be positive, got P0={P0!r}, P1={P1!r}")
    return chk.scalar_or_array(s / p)


def eqmu_coefficients(sigma_y: float, P0: float, P1: float, gamma_c: float) -> tuple[float, float]:
    """``(M1, M2)`` of eqmu: ``M1 = sigma_y/(P0 + P1)``, ``M2 = gbar_c P0/(P0 + P1)``."""
    sy = float(chk.nonnegative("sigma_y", sigma_y))
    p0 = float(chk.nonnegative("P0", P0))
    p1 = float(chk.nonnegative("P1", P1))
    if p0 + p1 <= 0.0:
        raise ValueError(f"P0 + P1 must be positive, got P0={P0!r}, P1={P1!r}")
    return sy / (p0 + p1), float(gbar_c(gamma_c)) * p0 / (p0 + p1)


# ---------------------------------------------------------------------------------------------
# Limits of the two-time-scale model (eqNew, eqYield, eqBag)
# ---------------------------------------------------------------------------------------------


def newtonian_viscosity(sigma_y: float, gamma_c: float, Gamma: float) -> float:
    """Viscosity of the Newtonian regime Wi << 1, eqNew: ``eta = sigma_y/(gbar_c Gamma)``."""
    sy = float(chk.nonnegative("sigma_y", sigma_y))
    G = float(chk.positive("Gamma", Gamma))
    return sy / (float(gbar_c(gamma_c)) * G)


def newtonian_stress(shear_rate: ArrayLike, sigma_y: float, gamma_c: float, Gamma: float) -> Float:
    """Stress of the Newtonian regime, eqNew: ``sigma = eta gdot``."""
    g = chk.nonnegative("shear_rate", shear_rate)
    return chk.scalar_or_array(newtonian_viscosity(sigma_y, gamma_c, Gamma) * g)


def yield_stress(sigma_y: float) -> float:
    """Stress of the yielding regime (Gamma -> 0, Wi >> 1), eqYield: ``sigma = sigma_y``."""
    return float(chk.nonnegative("sigma_y", sigma_y))


def dissipation_rate(eps: ArrayLike) -> Float:
    """Dimensionless dissipation rate ``Gamma_d = (1 - eps^2)/3`` (after eqPowBal; Kranz et al. 2020).

    The one definition: the MCT power balance (:mod:`constitutive.mct.itt`) uses it too.
    """
    e = chk.restitution("eps", eps)
    return chk.scalar_or_array((1.0 - e * e) / 3.0)


def bagnold_coefficient(sigma_hat_y: float, eps: float, n_omega: float = 1.0) -> float:
    """Bagnold coefficient ``B`` of ``sigma = B gdot^2``, eqBag.

    With ``sigma = sigma_hat_y T`` (yielding, eqYield) and ``omega_c = a sqrt(T)``, the balance
    ``sigma gdot = n Gamma_d omega_c T`` gives ``B = sigma_hat_y^3/(n a Gamma_d)^2``; the paper
    absorbs ``n a`` (``n_omega``, default 1) and writes ``B = sigma_hat_y^3/Gamma_d^2``.
    ``B`` is singular in the elastic limit eps -> 1, where no Bagnold regime exists.
    """
    s = float(chk.positive("sigma_hat_y", sigma_hat_y))
    na = float(chk.positive("n_omega", n_omega))
    gd = float(dissipation_rate(eps))
    if gd == 0.0:
        raise ValueError("eps = 1 (elastic grains) has no Bagnold regime: Gamma_d = 0")
    return s**3 / (na * gd) ** 2


def bagnold_stress(shear_rate: ArrayLike, B: float) -> Float:
    """Bagnold scaling ``sigma = B gdot^2`` (eqBag)."""
    g = chk.nonnegative("shear_rate", shear_rate)
    b = chk.nonnegative("B", B)
    return chk.scalar_or_array(b * g * g)


# ---------------------------------------------------------------------------------------------
# Three time scales (eqS3, the pressure after it, eqG)
# ---------------------------------------------------------------------------------------------


def stress_three_scale(
    Pe: ArrayLike,
    Wi: ArrayLike,
    sigma_y: float,
    G0_over_Ginf: float,
    gamma_c: float,
    form: str = "pade",
) -> Float:
    """Shear stress of the three-time-scale model, eqS3.

    ``sigma = sigma_y (G0/Ginf - 1)/(1 + gbar_c/Pe) + sigma_y/(1 + gbar_c/Wi)``, with
    ``sigma_y = Ginf gbar_c`` (eqSy) and ``G0 >= Ginf``.
    """
    sy = chk.nonnegative("sigma_y", sigma_y)
    r = chk.finite("G0_over_Ginf", G0_over_Ginf)
    if np.any(r < 1.0):
        raise ValueError(f"G0_over_Ginf must be >= 1 (G0 >= Ginf), got {G0_over_Ginf!r}")
    f = _form(form)
    return chk.scalar_or_array(
        sy * (r - 1.0) * _k0_shape(Pe, gamma_c, f) + sy * _k0_shape(Wi, gamma_c, f)
    )


def pressure_three_scale(
    Pe: ArrayLike, Wi: ArrayLike, P0: float, P1: float, P2: float, gamma_c: float,
    form: str = "pade",
) -> Float:
    """Pressure of the three-time-scale model (paper, after eqS3), with quasi-static ``P0 + P1``
    and dilute ``P0 + P2``.

    ``P = P0 + P1/(1 + gbar_c/Wi) + (P2 - P1)/(1 + gbar_c/Pe)``.

    The paper prints the two shear terms with Pe and Wi the other way round; that version gives
    the quasi-static pressure ``P0 + P2 - P1``, which contradicts the paper's own
    ``mu1 = Ginf gbar_c/(P0 + P1)`` and its statement that ``P0 + P1`` is the quasi-static pressure.
    The form here is the one consistent with those limits (see :func:`three_scale_frictions`).
    """
    p0 = chk.nonnegative("P0", P0)
    p1 = chk.nonnegative("P1", P1)
    p2 = chk.nonnegative("P2", P2)
    f = _form(form)
    return chk.scalar_or_array(
        p0 + p1 * _k1_shape(Wi, gamma_c, f) + (p2 - p1) * _k1_shape(Pe, gamma_c, f)
    )


def three_scale_frictions(
    G0: float, Ginf: float, P0: float, P1: float, P2: float, gamma_c: float
) -> tuple[float, float]:
    """``(mu1, mu2)`` of the three-time-scale model (paper, after eqS3).

    ``mu1 = Ginf gbar_c/(P0 + P1)`` (plateau modulus, quasi-static), ``mu2 = G0 gbar_c/(P0 + P2)``
    (initial modulus, dilute liquid).
    """
    g0 = float(chk.positive("G0", G0))
    gi = float(chk.positive("Ginf", Ginf))
    if g0 < gi:
        raise ValueError(f"G0 must be >= Ginf, got G0={G0!r}, Ginf={Ginf!r}")
    gb = float(gbar_c(gamma_c))
    p0, p1, p2 = (float(chk.nonnegative(n, v)) for n, v in (("P0", P0), ("P1", P1), ("P2", P2)))
    return gi * gb / (p0 + p1), g0 * gb / (p0 + p2)


def shear_modulus(
    t: ArrayLike, G0: float, Ginf: float, Gamma1: float, Gamma2: float, shear_rate: float,
    gamma_c: float,
) -> Float:
    """Time-dependent shear modulus of the three-time-scale Maxwell reading, eqG.

    ``G(t) = [(G0 - Ginf) exp(-2 Gamma1 t) + Ginf exp(-2 Gamma2 t)] exp(-(gdot t)^2/gamma_c^2)``.
    """
    tt = chk.nonnegative("t", t)
    g0 = chk.positive("G0", G0)
    gi = chk.nonnegative("Ginf", Ginf)
    if np.any(g0 < gi):
        raise ValueError(f"G0 must be >= Ginf, got G0={G0!r}, Ginf={Ginf!r}")
    g1 = chk.nonnegative("Gamma1", Gamma1)
    g2 = chk.nonnegative("Gamma2", Gamma2)
    gd = chk.nonnegative("shear_rate", shear_rate)
    gc = chk.positive("gamma_c", gamma_c)
    relax = (g0 - gi) * np.exp(-2.0 * g1 * tt) + gi * np.exp(-2.0 * g2 * tt)
    return chk.scalar_or_array(relax * np.exp(-((gd * tt / gc) ** 2)))


def yield_stress_from_modulus(G_inf: float, gamma_c: float) -> float:
    """eqSy: ``sigma_y = G_inf gbar_c``."""
    return float(chk.nonnegative("G_inf", G_inf)) * float(gbar_c(gamma_c))


def stress_nonlinear_maxwell(
    shear_rate: ArrayLike, G_inf: float, tau: float, c: float, eta_inf: float = 0.0
) -> Float:
    """Fuchs & Cates' non-linear Maxwell model (PRL 89, 248304, 2002; eqNLMM, appendix B).

    ``sigma = gdot (eta_inf + G_inf tau/(1 + gdot tau/c))``. With ``eta_inf = 0``,
    ``tau = 1/Gamma``, ``c = gbar_c`` and ``G_inf = sigma_y/gbar_c`` it is eqSig (eqInt).
    """
    g = chk.nonnegative("shear_rate", shear_rate)
    gi = chk.nonnegative("G_inf", G_inf)
    ta = chk.nonnegative("tau", tau)
    cc = chk.positive("c", c)
    ei = chk.nonnegative("eta_inf", eta_inf)
    if np.isinf(ta):  # glass: the yield stress G_inf c
        return chk.scalar_or_array(g * ei + np.where(g > 0.0, gi * cc, 0.0))
    return chk.scalar_or_array(g * (ei + gi * ta / (1.0 + g * ta / cc)))
