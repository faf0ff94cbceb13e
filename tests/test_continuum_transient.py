"""Transients of the inclined plane: start-up, time-step and regularization convergence, arrest,
acceleration above delta_D, and Newtonian creep of a law without yield stress."""

from __future__ import annotations

import math

import numpy as np
import pytest

from constitutive.params import GLASS_BEADS
from continuum import (
    GRAVITY,
    Discretization,
    TimeStepping,
    arrest_time,
    solve_incline_steady,
    solve_incline_transient,
    startup_time,
)
from continuum.closed_forms import creep_shear_rate
from continuum.window import WindowSettings, flowing_state, run_case

H = 0.01
T = math.sqrt(H / GRAVITY)


def _startup(dt, scheme, regularization=1e-6):
    steady = solve_incline_steady(GLASS_BEADS, 25.0, H, 24, 2, regularization=regularization)
    tr = solve_incline_transient(GLASS_BEADS, 25.0, H, 60 * T, TimeStepping(dt * T, scheme),
                                 Discretization(24, regularization=regularization))
    return startup_time(tr.series, steady.surface_velocity) / T


def test_startup_time_converges_as_the_time_step_goes_to_zero():
    # Report: t_90 in units of sqrt(h/g) for dt = 1, 1/2, 1/4 sqrt(h/g) (printed with -s).
    for scheme in ("bdf1", "bdf2"):
        t90 = [_startup(dt, scheme) for dt in (1.0, 0.5, 0.25)]
        print(f"\n{scheme}: t_90/sqrt(h/g) = {t90}")
        d1, d2 = abs(t90[0] - t90[1]), abs(t90[1] - t90[2])
        assert d2 < 0.7 * d1
        assert 30.0 < t90[-1] < 50.0


def test_startup_time_converges_as_the_regularization_goes_to_zero():
    t90 = [_startup(0.5, "bdf2", d) for d in (1e-3, 1e-4, 1e-5)]
    assert abs(t90[2] - t90[1]) < 0.3 * abs(t90[1] - t90[0])


def test_bdf2_is_second_order_and_bdf1_first_order_from_a_flowing_state():
    # Smooth data (a flowing Bagnold-type state at 25 deg): global error ~ dt^p at t = 5 sqrt(h/g).
    start = flowing_state(GLASS_BEADS, "incline", H)

    def surface(dt, scheme):
        tr = solve_incline_transient(GLASS_BEADS, 25.0, H, 5 * T, TimeStepping(dt * T, scheme),
                                     Discretization(16), start)
        return tr.final.surface_velocity

    ref = surface(0.005, "bdf2")
    for scheme, p in (("bdf1", 1.0), ("bdf2", 2.0)):
        e = [abs(surface(dt, scheme) - ref) for dt in (0.2, 0.1)]
        assert abs(math.log2(e[0] / e[1]) - p) < 0.35, (scheme, e)


def test_transient_reaches_the_steady_state_of_the_newton_solver():
    steady = solve_incline_steady(GLASS_BEADS, 25.0, H, 16, 2)
    tr = solve_incline_transient(GLASS_BEADS, 25.0, H, 400 * T, TimeStepping(0.5 * T, dt_max=20 * T),
                                 Discretization(16))
    assert abs(tr.final.surface_velocity / steady.surface_velocity - 1.0) < 1e-6
    # momentum balance of the transient state: reaction = weight - inertia, to Newton tolerance
    assert abs(tr.final.basal_reaction / tr.final.weight_component - 1.0) < 1e-6


def test_below_delta_s_a_flowing_layer_stops_in_finite_time():
    # Depth-averaged momentum: dU/dt = g sin - tau_b/(rho h), with mu1 P_b <= tau_b <= mu2 P_b while the
    # base shears, so U0/(g (mu2 cos - sin)) <= t_stop <= U0/(g (mu1 cos - sin)).
    zeta = math.radians(19.0)
    u0 = flowing_state(GLASS_BEADS, "incline", H)
    U0 = float(np.mean(u0(np.linspace(0.0, H, 20001))))
    lo = U0 / (GRAVITY * (GLASS_BEADS.mu2 * math.cos(zeta) - math.sin(zeta)))
    hi = U0 / (GRAVITY * (GLASS_BEADS.mu1 * math.cos(zeta) - math.sin(zeta)))
    times = [arrest_time(GLASS_BEADS, 19.0, H, regularization=d) for d in (1e-6, 1e-7, 1e-8)]
    assert all(lo < t < hi for t in times)
    assert abs(times[2] - times[1]) < 0.3 * abs(times[1] - times[0])


def test_arrest_time_of_a_law_without_yield_stress_is_an_error():
    with pytest.raises(ValueError, match="yield stress"):
        arrest_time(GLASS_BEADS.replace(Gamma=10.0, M=1.0), 15.0, H)


def test_above_delta_d_the_layer_accelerates_at_least_at_g_sin_minus_mu2_cos():
    # tau_b <= mu2 P_b always, so dU/dt >= g (sin - mu2 cos); the bound is reached as I -> inf.
    # The discrete mean acceleration sees the stress averaged over the first element: its deficit
    # below the bound is O(h_element) and must vanish under refinement.
    zeta = math.radians(36.0)
    bound = GRAVITY * (math.sin(zeta) - GLASS_BEADS.mu2 * math.cos(zeta))
    deficit = []
    for n in (48, 96):
        tr = solve_incline_transient(GLASS_BEADS, 36.0, H, 1e4 * T,
                                     TimeStepping(0.05 * T, "bdf1", dt_max=1e3 * T, growth=1.1),
                                     Discretization(n, grading=1.0))
        a = np.diff(tr.series.mean_velocity) / np.diff(tr.series.t)
        deficit.append(max(0.0, 1.0 - a.min() / bound))
        assert a[-1] < 1.05 * bound
    assert deficit[1] < 0.005
    assert deficit[1] < 0.6 * deficit[0] or deficit[1] == 0.0


def test_with_gamma_it_creeps_below_delta_s_at_the_rate_of_the_steady_solver():
    # The window's transient from rest settles on the steady creeping state (whose limit
    # Gamma -> 0 is tested in test_continuum_creep.py), and is classified as creeping.
    p = GLASS_BEADS.replace(Gamma=20.0, M=1.0, name="creeping")
    for slope in (1.0, 4.0):
        run = run_case(p, "incline", slope, "rest", WindowSettings())
        assert run.outcome == "creeping"
        steady = solve_incline_steady(p, slope, H, 12, 2)
        assert abs(run.mean_velocity / steady.mean_velocity - 1.0) < 1e-4
        # and it is slower than the Gamma -> 0 limit: the short-time term adds friction
        assert run.mean_velocity < 0.5 * creep_shear_rate(p, slope) * H


@pytest.mark.parametrize("kwargs, name", [
    ({"dt": 0.0}, "dt"), ({"dt": -1.0}, "dt"), ({"t_end": 0.0}, "t_end"),
    ({"scheme": "rk4"}, "scheme"), ({"initial": "moving"}, "initial"),
])
def test_bad_transient_input_is_a_clear_error(kwargs, name):
    args = {"t_end": T, "dt": 0.1 * T, "scheme": "bdf2", "initial": "rest", **kwargs}
    with pytest.raises(ValueError, match=name):
        stepping = TimeStepping(args["dt"], args["scheme"])
        solve_incline_transient(GLASS_BEADS, 25.0, H, args["t_end"], stepping, initial=args["initial"])
