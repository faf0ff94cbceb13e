"""Two- and three-time-scale toy models: ITT integrals (appendix A), limits, Maxwell reading."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.special import erfcx

from constitutive import toy

GC = 0.3  # gamma_c
GB = math.sqrt(math.pi / 2) * GC


def _k_numeric(wi: float, power: int) -> float:
    # K_p = int_0^inf s^p exp(-2 s/Wi - 2 s^2/gamma_c^2) ds, with s = gdot t (appendix A)
    f = lambda s: s**power * math.exp(-2 * s / wi - 2 * s * s / GC**2)  # noqa: E731
    return quad(f, 0, np.inf, epsabs=0, epsrel=1e-12, limit=200)[0]


@pytest.mark.parametrize("wi", [1e-3, 0.05, 0.3, 1.0, 10.0, 1e3])
def test_exact_K0_and_K1_are_the_appendix_integrals(wi):
    assert toy.K0(wi, GC, "exact") == pytest.approx(_k_numeric(wi, 0), rel=1e-9)
    assert toy.K1(wi, GC, "exact") == pytest.approx(_k_numeric(wi, 1), rel=1e-7)


def test_pade_step_within_its_bound_of_erfcx():
    # 1/(1 + sqrt(pi) x) vs erfcx(x): same x -> 0 and x -> inf behaviour, max relative error ~ 15.6 %
    x = np.logspace(-6, 6, 400001)
    rel = np.abs(1 / (1 + math.sqrt(math.pi) * x) - erfcx(x)) / erfcx(x)
    assert rel.max() < toy.PADE_ERFCX_MAX_RELATIVE_ERROR
    assert rel.max() > toy.PADE_ERFCX_MAX_RELATIVE_ERROR - 0.002  # the bound is tight
    assert rel[0] < 1e-5 and rel[-1] < 1e-5
    wi = np.logspace(-4, 4, 200)
    k_rel = np.abs(np.asarray(toy.K0(wi, GC, "pade")) / toy.K0(wi, GC, "exact") - 1)
    assert k_rel.max() < toy.PADE_ERFCX_MAX_RELATIVE_ERROR


def test_improved_K1_is_minus_half_the_derivative_of_K0():
    # K1 = -(gdot/2) dK0/dGamma = -(1/2) dK0/du, u = 1/Wi (appendix A), for both K0 forms
    u = np.logspace(-2, 2, 30)
    h = 1e-6 * u
    for k0form, k1form in (("pade", "improved"), ("exact", "exact")):
        d = (np.asarray(toy.K0(1 / (u + h), GC, k0form)) - toy.K0(1 / (u - h), GC, k0form)) / (2 * h)
        np.testing.assert_allclose(toy.K1(1 / u, GC, k1form), -0.5 * d, rtol=1e-6)


def test_improved_K1_has_the_exact_large_u_decay_and_pade_does_not():
    # exact and improved K1 -> 1/(4 u^2); eqK1 decays only as 1/u (appendix A)
    u = 1e5
    assert toy.K1(1 / u, GC, "exact") * 4 * u * u == pytest.approx(1.0, rel=1e-4)
    assert toy.K1(1 / u, GC, "improved") * 4 * u * u == pytest.approx(1.0, rel=1e-4)
    assert toy.K1(1 / u, GC, "pade") * 4 * u * u > 100


def test_eqmu_is_the_ratio_of_eqSig_and_eqP():
    wi = np.logspace(-5, 5, 100)
    sy, p0, p1 = 4.0, 9.0, 3.0
    m1, m2 = toy.eqmu_coefficients(sy, p0, p1, GC)
    np.testing.assert_allclose(toy.mu_two_scale(wi, sy, p0, p1, GC), m1 / (1 + m2 / wi), rtol=1e-13)
    # mu -> 0 in the Gamma-dominated regime, -> M1 in the yielding regime
    assert toy.mu_two_scale(1e-12, sy, p0, p1, GC) < 1e-10
    assert toy.mu_two_scale(np.inf, sy, p0, p1, GC) == pytest.approx(sy / (p0 + p1))


@pytest.mark.parametrize("form", ["pade", "exact"])
def test_newtonian_viscosity_at_small_wi(form):
    # eqNew: sigma -> sigma_y Wi/gbar_c = eta gdot with eta = sigma_y/(gbar_c Gamma)
    sy, Gamma = 2.5, 40.0
    gdot = 1e-5 * Gamma
    sigma = toy.stress_two_scale(gdot / Gamma, sy, GC, form)
    eta = toy.newtonian_viscosity(sy, GC, Gamma)
    assert eta == pytest.approx(sy / (GB * Gamma), rel=1e-15)
    assert sigma / gdot == pytest.approx(eta, rel=1e-4)
    assert toy.newtonian_stress(gdot, sy, GC, Gamma) == pytest.approx(eta * gdot)


def test_yielding_limit():
    # eqYield: Gamma -> 0 gives sigma = sigma_y at every shear rate
    assert toy.stress_two_scale(np.inf, 3.0, GC) == 3.0
    assert toy.yield_stress(3.0) == 3.0


def test_fuchs_cates_nonlinear_maxwell_correspondence():
    # eqInt: sigma_y/(1 + gbar_c Gamma/gdot) = gdot G_inf tau/(1 + gdot tau/c), tau = 1/Gamma,
    # c = gbar_c, sigma_y = G_inf gbar_c (eqSy), eta_inf = 0 (Fuchs & Cates 2002; appendix B)
    Gamma, G_inf = 0.7, 5.0
    sy = toy.yield_stress_from_modulus(G_inf, GC)
    gdot = np.logspace(-6, 4, 80)
    ours = toy.stress_two_scale(gdot / Gamma, sy, GC)
    theirs = toy.stress_nonlinear_maxwell(gdot, G_inf, 1 / Gamma, GB)
    np.testing.assert_allclose(ours, theirs, rtol=1e-13)
    # the solvent term eta_inf gdot is the short-time (Newtonian) contribution sigma^(1)
    with_solvent = toy.stress_nonlinear_maxwell(gdot, G_inf, 1 / Gamma, GB, eta_inf=0.2)
    np.testing.assert_allclose(with_solvent - theirs, 0.2 * gdot, rtol=1e-10)


def test_maxwell_stress_from_single_exponential_modulus():
    # A Maxwell material G(t) = G_inf exp(-t/tau_M), 1/tau_M = Gamma + gdot/c, gives
    # sigma = gdot int G dt = G_inf c/(1 + c Gamma/gdot): eqSig with c in place of gbar_c.
    G_inf, Gamma, gdot, c = 2.0, 0.3, 1.7, GB
    tau_m = 1 / (Gamma + gdot / c)
    num = gdot * quad(lambda t: G_inf * math.exp(-t / tau_m), 0, np.inf)[0]
    assert num == pytest.approx(toy.stress_two_scale(gdot / Gamma, G_inf * c, GC), rel=1e-10)


def test_bagnold_scaling_from_the_power_balance():
    # eqBag: sigma gdot = n Gamma_d omega_c T, omega_c = a sqrt(T), sigma = sigma_hat T -> B gdot^2
    s_hat, eps, na = 1.3, 0.85, 0.8
    B = toy.bagnold_coefficient(s_hat, eps, n_omega=na)
    gd = toy.dissipation_rate(eps)
    assert gd == pytest.approx((1 - eps**2) / 3)
    for gdot in (0.1, 1.0, 30.0):
        T = brentq(lambda T, g=gdot: s_hat * T * g - na * gd * T**1.5, 1e-12, 1e12, xtol=1e-300, rtol=1e-14)
        assert s_hat * T == pytest.approx(toy.bagnold_stress(gdot, B), rel=1e-10)
    with pytest.raises(ValueError, match="Bagnold"):
        toy.bagnold_coefficient(s_hat, 1.0)


def test_three_scale_limits_give_mu1_and_mu2():
    # quasi-static (Pe -> 0, Wi -> inf): mu1 = Ginf gbar_c/(P0 + P1);
    # dilute liquid (Pe, Wi -> inf): mu2 = G0 gbar_c/(P0 + P2) (paper, after eqS3)
    G0, Ginf, P0, P1, P2 = 9.0, 4.0, 10.0, 2.0, 5.0
    sy = toy.yield_stress_from_modulus(Ginf, GC)
    mu1, mu2 = toy.three_scale_frictions(G0, Ginf, P0, P1, P2, GC)
    qs = toy.stress_three_scale(0.0, np.inf, sy, G0 / Ginf, GC) / toy.pressure_three_scale(
        0.0, np.inf, P0, P1, P2, GC
    )
    dl = toy.stress_three_scale(np.inf, np.inf, sy, G0 / Ginf, GC) / toy.pressure_three_scale(
        np.inf, np.inf, P0, P1, P2, GC
    )
    assert qs == pytest.approx(mu1, rel=1e-14)
    assert dl == pytest.approx(mu2, rel=1e-14)
    assert mu1 <= mu2


def test_shear_modulus_two_step_decay():
    # eqG at gdot = 0: G(0) = G0, plateau G_inf for 1/Gamma1 << t << 1/Gamma2
    G = toy.shear_modulus(np.array([0.0, 1e3]), 9.0, 4.0, 1.0, 1e-8, 0.0, GC)
    assert G[0] == pytest.approx(9.0) and G[1] == pytest.approx(4.0, rel=1e-4)
    with pytest.raises(ValueError, match="G0"):
        toy.shear_modulus(0.0, 1.0, 4.0, 1.0, 1.0, 0.0, GC)


def test_bad_form_is_rejected():
    with pytest.raises(ValueError, match="form"):
        toy.K0(1.0, GC, "taylor")


@pytest.mark.parametrize("eps", [0.0, -0.2, 1.5, float("nan")])
def test_restitution_outside_zero_one_is_rejected(eps):
    with pytest.raises(ValueError, match="eps"):
        toy.dissipation_rate(eps)


def test_exact_K1_keeps_its_1_over_4u2_asymptote_at_tiny_Wi():
    # the direct 1 - sqrt(pi) x erfcx(x) cancels at large x; the series must carry it on
    for wi in (1e-4, 1e-8, 1e-12):
        u = 1 / wi
        assert toy.K1(wi, GC, "exact") * 4 * u * u == pytest.approx(1.0, rel=1e-6)
    # and the two branches join smoothly at the switch
    x = np.array([29.999, 30.001])
    np.testing.assert_allclose(np.diff(toy._one_minus_sqrtpi_x_erfcx(x)), -0.002 / 30**3, rtol=0.05)


def test_one_dissipation_rate_for_the_toy_and_the_mct_power_balance():
    # Gamma_d = (1 - eps^2)/3 (after eqPowBal) is defined once; the MCT power balance uses it
    from constitutive import mct
    from constitutive.mct import itt

    assert mct.dissipation_rate is toy.dissipation_rate
    assert itt.power_balance_residual(0.0, 1.0, 0.6) == -toy.dissipation_rate(0.6)
    assert type(toy.dissipation_rate(0.6)) is float
