"""The vertical column against its closed form (plug and logarithmic shear zones)."""

from __future__ import annotations

import numpy as np
import pytest

from constitutive.params import BOYER_SUSPENSION, GLASS_BEADS
from continuum import solve_column_steady, wall_pressure_for_ratio
from continuum.closed_forms import column_profile, plug_half_width

W = 0.01


def _error(params, ratio, n=400, delta=None):
    # the column's regularization error is O(delta/x0) (the plug creeps at x ~ delta)
    delta = 3e-7 * params.x0 if delta is None else delta
    pw = wall_pressure_for_ratio(params, W, ratio)
    s = solve_column_steady(params, W, pw, n, 2, regularization=delta)
    ue = column_profile(params, W, pw, s.y_nodes)
    return s, pw, float(np.max(np.abs(s.u_nodes - ue)) / ue.max())


def test_column_matches_its_closed_form():
    # Derivation in continuum.closed_forms.column_profile: tau = -rho_b g y by symmetry,
    # mu = rho_b g |y|/P_w, plug where mu < mu1, x = x0 (mu - mu1)/(mu2 - mu) inverted from eqmui,
    # integrated from the wall: u = x0/(a t_s)[a(|y| - W) + (mu2 - mu1) ln((mu2 - a|y|)/(mu2 - a W))].
    s, pw, err = _error(GLASS_BEADS, 0.5)
    assert err < 5e-5
    assert abs(s.plug_half_width - plug_half_width(GLASS_BEADS, pw)) < 0.01 * W
    # reported beside the measured one: mu1 P_w/(rho_b g) (issue 12)
    assert s.plug_half_width_predicted == pytest.approx(GLASS_BEADS.mu1 * W / 0.5, rel=1e-12)


def test_suspension_column_matches_its_closed_form():
    _, _, err = _error(BOYER_SUSPENSION, 0.5)
    assert err < 5e-5


def test_column_converges_as_the_regularization_goes_to_zero():
    errs = [_error(GLASS_BEADS, 0.5, 400, d)[2] for d in (1e-4, 1e-5)]
    assert errs[1] < 0.2 * errs[0]


def test_wall_stress_balances_the_weight():
    # steady: both walls together carry the buoyant weight rho_b g 2W per unit wall area
    s, _, _ = _error(GLASS_BEADS, 0.55, 200, 1e-6)
    assert abs(s.wall_reaction / s.weight - 1.0) < 1e-9
    assert abs(2.0 * s.wall_stress / s.weight - 1.0) < 1e-4


def test_no_plug_and_no_yield_for_a_law_without_yield_stress():
    p = GLASS_BEADS.replace(Gamma=20.0, M=1.0)
    pw = wall_pressure_for_ratio(p, W, 0.3)
    s = solve_column_steady(p, W, pw, 100, 2)
    assert s.centre_velocity > 0.0
    assert s.plug_half_width == 0.0
    off_centre = (abs(s.y) > 0.2 * W) & (abs(s.y) < 0.3 * W)
    assert abs(s.shear_rate[off_centre]).min() > 0.0


@pytest.mark.parametrize("kwargs, name", [
    ({"half_width": 0.0}, "half_width"), ({"half_width": -1.0}, "half_width"),
    ({"wall_pressure": 0.0}, "wall_pressure"), ({"wall_pressure": 1.0}, "driving ratio"),
])
def test_bad_column_input_is_a_clear_error(kwargs, name):
    args = {"params": GLASS_BEADS, "half_width": W, "wall_pressure": 300.0, **kwargs}
    with pytest.raises(ValueError, match=name):
        solve_column_steady(**args)
