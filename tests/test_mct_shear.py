"""The sheared F12 model: Newtonian liquids, yielding glasses, shear thinning (issue 3; Fuchs &
Cates, PRL 89, 248304 (2002) and Faraday Discuss. 123, 267 (2003) for the F12(gdot) model)."""

from __future__ import annotations

import numpy as np
import pytest

from constitutive.mct import glass_line, solve_correlator

V1C, V2C = glass_line(1 / np.sqrt(2))  # v2 = 2 line
LIQUID = (V1C - 0.1, V2C)
GLASS = (V1C + 0.1, V2C)
ADVECTIONS = ("lorentzian", "gaussian")


def stress(v: tuple[float, float], rate: float, advection: str) -> float:
    """Schematic ITT stress sigma = rate * int Phi^2 dt (F12(gdot), Brownian, v_sigma = 1)."""
    t_max = max(1e6, 1e3 / rate)
    sol = solve_correlator(*v, shear_rate=rate, advection=advection, gamma_c=0.1, t_max=t_max)
    assert abs(sol.phi[-1]) < 1e-6  # sheared states always relax
    return rate * sol.integrate(lambda t, p: p * p)


@pytest.mark.parametrize("advection", ADVECTIONS)
def test_liquid_is_newtonian_at_small_shear_rate(advection):
    quiescent = solve_correlator(*LIQUID, t_max=1e6).integrate(lambda t, p: p * p)
    for rate in (1e-7, 1e-6):
        assert stress(LIQUID, rate, advection) / rate == pytest.approx(quiescent, rel=1e-3)


@pytest.mark.parametrize("advection", ADVECTIONS)
def test_glass_has_a_yield_stress(advection):
    s = [stress(GLASS, rate, advection) for rate in (1e-8, 1e-7, 1e-6)]
    assert s[0] > 0.01
    assert s[0] == pytest.approx(s[1], rel=0.02) and s[1] == pytest.approx(s[2], rel=0.05)


@pytest.mark.parametrize("advection", ADVECTIONS)
@pytest.mark.parametrize("state", [LIQUID, GLASS])
def test_every_state_shear_thins_at_large_shear_rate(advection, state):
    rates = np.logspace(-2, 1, 4)
    eta = np.array([stress(state, r, advection) / r for r in rates])
    assert np.all(np.diff(eta) < 0)
    assert eta[-1] < 0.5 * eta[0]


@pytest.mark.parametrize("advection", ADVECTIONS)
def test_sheared_glass_relaxes_on_the_strain_scale(advection):
    # the final decay of a sheared glass is set by advection: tau_alpha ~ gamma_c / rate
    taus = [solve_correlator(*GLASS, shear_rate=r, advection=advection).tau_alpha for r in (1e-6, 1e-5)]
    assert taus[0] / taus[1] == pytest.approx(10.0, rel=0.05)


def test_lorentzian_and_gaussian_give_the_same_order_of_yield_stress():
    # paper after eqVint: the precise cutoff form is not important
    lor, gau = (stress(GLASS, 1e-7, a) for a in ADVECTIONS)
    assert 0.3 < lor / gau < 3.0
