"""The F12 model near its glass-transition line (Goetze, Z. Phys. B 56, 139 (1984); issue 3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import gamma as gamma_fn

from constitutive.mct import glass_line, mct_exponents, nonergodicity_parameter, solve_correlator

LAMBDAS = (0.6, 0.735, 0.85)


def largest_root(v1: float, v2: float) -> float:
    """Largest root in (0, 1) of f/(1-f) = v1 f + v2 f^2, i.e. of v2 f^2 + (v1-v2) f + 1 - v1."""
    r = np.roots([v2, v1 - v2, 1.0 - v1])
    r = r[np.abs(r.imag) < 1e-6].real  # on the line the root is double
    r = r[(r > 0) & (r < 1)]
    return float(r.max()) if r.size else 0.0


def exponents_from_gamma_functions(lam: float) -> tuple[float, float]:
    """a, b from Gamma(1-a)^2/Gamma(1-2a) = lam = Gamma(1+b)^2/Gamma(1+2b) (Goetze 1984)."""
    a = brentq(lambda x: gamma_fn(1 - x) ** 2 / gamma_fn(1 - 2 * x) - lam, 1e-9, 0.49)
    b = brentq(lambda x: gamma_fn(1 + x) ** 2 / gamma_fn(1 + 2 * x) - lam, 1e-9, 1.0)
    return a, b


@pytest.mark.parametrize("lam", LAMBDAS)
def test_critical_plateau_is_one_minus_lambda_on_the_glass_line(lam):
    v1, v2 = glass_line(lam)
    assert v2 == pytest.approx(1 / lam**2) and v1 == pytest.approx((2 * lam - 1) / lam**2)
    assert largest_root(v1, v2) == pytest.approx(1 - lam, abs=1e-6)
    # a double root: round-off in the discriminant gives sqrt(machine eps) ~ 1e-8
    assert nonergodicity_parameter(v1, v2) == pytest.approx(1 - lam, abs=1e-7)


@pytest.mark.parametrize("lam", LAMBDAS)
@pytest.mark.parametrize("dv1", [0.02, 0.2])
def test_long_time_plateau_above_the_line_is_the_largest_root(lam, dv1):
    v1, v2 = glass_line(lam)
    sol = solve_correlator(v1 + dv1, v2, t_max=1e12)
    assert sol.plateau == pytest.approx(largest_root(v1 + dv1, v2), abs=1e-6)


@pytest.mark.parametrize("lam", LAMBDAS)
def test_critical_decay_exponent_a_from_the_solution(lam):
    # on the line Phi(t) - f_c ~ (t0/t)^a
    v1, v2 = glass_line(lam)
    sol = solve_correlator(v1, v2, t_max=1e14)
    d = sol.phi - (1 - lam)
    i1, i2 = np.searchsorted(sol.t, [1e11, 1e14 - 1])
    a_measured = -math.log(d[i2] / d[i1]) / math.log(sol.t[i2] / sol.t[i1])
    a, _ = exponents_from_gamma_functions(lam)
    assert a_measured == pytest.approx(a, rel=0.02)


def alpha_time_exponent(lam: float, n_block: int = 512) -> float:
    # liquid side v1 = v1c (1 - e): tau_alpha ~ e^-gamma; tau read where Phi = f_c/2
    v1, v2 = glass_line(lam)
    es = np.array([1e-5, 1e-6])
    taus = [
        solve_correlator(v1 * (1 - e), v2, t_max=1e22, n_block=n_block).crossing_time(0.5 * (1 - lam))
        for e in es
    ]
    return -math.log(taus[1] / taus[0]) / math.log(es[1] / es[0])


def test_alpha_time_exponent_gamma_from_the_solution():
    lam = 0.735
    a, b = exponents_from_gamma_functions(lam)
    assert alpha_time_exponent(lam) == pytest.approx(1 / (2 * a) + 1 / (2 * b), rel=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("lam", [0.6, 0.85])
def test_alpha_time_exponent_gamma_at_more_lambdas(lam):
    a, b = exponents_from_gamma_functions(lam)
    assert alpha_time_exponent(lam) == pytest.approx(1 / (2 * a) + 1 / (2 * b), rel=0.02)


def test_exponents_match_literature_values_for_hard_spheres():
    # lam = 0.735: a = 0.312, b = 0.583, gamma = 2.46 (Franosch et al., PRE 55, 7153 (1997))
    a, b, g = mct_exponents(0.735)
    assert (a, b, g) == pytest.approx((0.312, 0.583, 2.46), rel=2e-3)
    a2, b2 = exponents_from_gamma_functions(0.735)
    assert (a, b) == pytest.approx((a2, b2), rel=1e-8)


def test_plateau_and_exponent_converge_as_block_size_doubles():
    lam = 0.735
    v1, v2 = glass_line(lam)
    f = [solve_correlator(v1 + 0.02, v2, n_block=n).plateau for n in (128, 256, 512)]
    assert abs(f[2] - f[1]) < abs(f[1] - f[0]) or abs(f[2] - f[1]) < 1e-10
    assert abs(f[2] - f[1]) < 1e-6
    g = [alpha_time_exponent(lam, n) for n in (256, 512)]
    assert g[1] == pytest.approx(g[0], rel=2e-3)


def test_liquid_below_the_line_decays_and_glass_above_does_not():
    v1, v2 = glass_line(0.735)
    assert solve_correlator(v1 - 0.01, v2).plateau == 0.0
    assert solve_correlator(v1 + 0.01, v2).plateau > 1 - 0.735 - 1e-9
