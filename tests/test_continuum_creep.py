"""Creep of a law without yield stress below delta_S: the exact limit Gamma -> 0 of eqmu3.

As Gamma -> 0 at a fixed slope below delta_S, eqmu3 with tau/P = tan(zeta) gives
Wi = M tan/(mu1 - tan) and the uniform shear rate Gamma M tan/(mu1 - tan)
(continuum.closed_forms.creep_shear_rate, derived in its docstring); the short-time term is a
correction O(Gamma t_s).
"""

from __future__ import annotations

import math

import pytest

from constitutive import model
from constitutive.params import GLASS_BEADS
from continuum import solve_incline_steady
from continuum.closed_forms import creep_profile, creep_shear_rate

H = 0.01


@pytest.mark.parametrize("slope", [4.0, 15.0])
def test_the_steady_solver_tends_to_the_exact_creep_limit_linearly_in_gamma(slope):
    errors = []
    for gamma in (2.0, 0.2, 0.02):
        p = GLASS_BEADS.replace(Gamma=gamma, M=1.0)
        s = solve_incline_steady(p, slope, H, 40, 2)
        mean_exact = float(creep_profile(p, slope, H, [H])[0]) / 2.0  # linear profile
        errors.append(abs(s.mean_velocity / mean_exact - 1.0))
    assert errors[0] > errors[1] > errors[2]
    assert errors[1] < 0.2 * errors[0] and errors[2] < 0.2 * errors[1]  # O(Gamma)
    assert errors[2] < 3e-3


def test_the_limit_is_a_root_of_the_law_and_exceeds_the_small_slope_form():
    # Wi of the limit puts eqmu3 (at x = 0) exactly on tan(zeta); the small-slope linearization
    # Gamma M tan/mu1 is low by (mu1 - tan)/mu1: 3.35x at 15 deg for the glass beads (issue 12).
    p = GLASS_BEADS.replace(Gamma=0.02, M=1.0)
    tan = math.tan(math.radians(15.0))
    wi = creep_shear_rate(p, 15.0) / p.Gamma
    assert float(model.friction(p, 0.0, wi)) == pytest.approx(tan, rel=1e-14)
    linearized = p.Gamma * p.M * tan / p.mu1
    assert creep_shear_rate(p, 15.0) / linearized == pytest.approx(3.35, abs=0.01)
    s = solve_incline_steady(p, 15.0, H, 40, 2)
    assert s.mean_velocity / (linearized * H / 2.0) == pytest.approx(3.35, rel=0.01)


def test_creep_limit_bad_input():
    with pytest.raises(ValueError, match="Gamma"):
        creep_shear_rate(GLASS_BEADS, 10.0)  # a yield-stress law does not creep
    with pytest.raises(ValueError, match="delta_S"):
        creep_shear_rate(GLASS_BEADS.replace(Gamma=1.0, M=1.0), 25.0)
