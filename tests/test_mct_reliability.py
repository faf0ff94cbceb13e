"""Issue 14 item 3: no t_max-dependent Gamma, no NaN stress at a huge Peclet number."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from constitutive.mct import (
    F12Kernel,
    ITTModel,
    MemoryEquation,
    TimeDoublingSolver,
    flow_curve,
    glass_transition_packing_fraction,
    solve,
    solve_correlator,
    structural_relaxation_rate,
)
from granular_rheology.cli import main


def test_structural_relaxation_rate_does_not_depend_on_t_max_once_decayed():
    # issue 14: 7.39e-3 at the default t_max but 3.2e-5 at t_max = 1e20 (a round-off tail of
    # Phi ~ 2e-16 integrated over 1e20); the solver now stops where Phi has decayed
    rates = [structural_relaxation_rate(0.5, 0.85, t_max=t) for t in (1e8, 1e12, 1e20, 1e100)]
    assert rates[0] == pytest.approx(7.3965e-3, rel=1e-4)
    assert max(rates) - min(rates) <= 1e-12 * rates[0]


def test_grid_stops_where_the_correlator_has_decayed_to_round_off():
    # memoryless oscillator (nu = 2, Omega^2 = 1.5): int Phi dt = nu/Omega^2 exactly
    full = solve_correlator(0.0, 0.0, dynamics="newtonian", nu=2.0, omega2=1.5, t_max=1e30)
    assert full.t[-1] < 1e4  # stopped long before t_max
    assert np.all(np.abs(full.phi[-256:]) <= 1e-14)
    assert full.integrate() == pytest.approx(2.0 / 1.5, rel=1e-5)  # the scheme's accuracy at N=512


def test_decay_floor_zero_keeps_the_whole_grid_and_the_stop_loses_nothing():
    eq = MemoryEquation(1.0, 2.0, 1.5, F12Kernel(0.0, 0.0, prefactor=1.5))
    stopped = solve(eq, TimeDoublingSolver(t_max=1e6))
    whole = solve(eq, TimeDoublingSolver(t_max=1e6, decay_floor=0.0))
    assert whole.t[-1] >= 1e6 > stopped.t[-1]
    np.testing.assert_array_equal(whole.phi[: len(stopped.phi)], stopped.phi)
    assert abs(whole.integrate() - stopped.integrate()) < 1e-12


@pytest.mark.parametrize("bad", [{"decay_floor": -1e-14}, {"decay_floor": 1.0}, {"decay_floor": math.nan}])
def test_bad_decay_floor_is_refused(bad):
    with pytest.raises(ValueError, match="decay_floor"):
        TimeDoublingSolver(**bad)


def test_huge_peclet_number_is_refused_naming_pe_not_nan():
    # issue 14: --pe 1e300 gave NaN pressure and mu with exit 0
    with pytest.raises(ValueError, match=r"Pe=1e\+300"):
        ITTModel().stress_pressure(0.5, 0.85, 1e300)
    with pytest.raises(ValueError, match="Pe="):
        flow_curve(0.5, 0.85, [1e-3, 1e300])


def test_largest_resolved_peclet_number_gives_finite_stresses():
    sigma, pressure = ITTModel().stress_pressure(0.5, 0.85, 1e9)  # Pe * t0 = 1
    assert math.isfinite(sigma) and math.isfinite(pressure) and 0 < sigma < pressure


def test_cli_refuses_a_huge_peclet_number_with_a_one_line_message(tmp_path, capsys):
    rc = main(["mct", "state", "--phi", "0.5", "--pe", "1e300", "--out", str(tmp_path / "p.csv"), "--json"])
    captured = capsys.readouterr()
    assert rc != 0 and "Pe=1e+300" in captured.err and len(captured.err.strip().splitlines()) == 1
    assert "NaN" not in captured.out


def test_cli_integral_phi_does_not_depend_on_t_max(tmp_path, capsys):
    out = []
    for t_max in ("1e12", "1e20"):
        assert main(["mct", "state", "--phi", "0.5", "--t-max", t_max, "--out", str(tmp_path / "p.csv"),
                     "--json"]) == 0
        out.append(json.loads(capsys.readouterr().out)["integral_phi"])
    assert out[0] == pytest.approx(out[1], rel=1e-12)
    assert out[0] == pytest.approx(1.0 / 7.3965e-3, rel=1e-4)


def test_not_decayed_error_names_the_cause():
    # just below phi_g the alpha time exceeds a short t_max: raising t_max is then the cure
    phi = glass_transition_packing_fraction(0.85) - 1e-4
    with pytest.raises(RuntimeError, match="alpha-relaxation time exceeds t_max"):
        structural_relaxation_rate(phi, 0.85, t_max=1e4)
