"""Granular mapping and ITT rheology: the paper's Figs. 1-4 qualitatively (issue 3; docs/equations.md)."""

from __future__ import annotations

import math
import pickle
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from constitutive.mct import (
    ITTModel,
    bagnold_state,
    dissipation_rate,
    driven_peclet,
    enskog_pressure,
    flow_curve,
    glass_transition_packing_fraction,
    granular_parameters,
    structural_relaxation_rate,
    vertex_prefactor,
)
from constitutive.mct.itt import _stress_pressure_task
from constitutive.numbers import chi_pade45

EPS = 0.85  # the paper's restitution coefficient (Figs. 2, 3)
PHI_G = glass_transition_packing_fraction(EPS)


@pytest.mark.parametrize(("eps", "phi_g"), [(1.0, 0.516), (0.9, 0.522), (0.5, 0.548), (1e-12, 0.586)])
def test_phi_g_reproduces_kranz_sperl_zippelius_2010(eps, phi_g):
    # Kranz, Sperl & Zippelius, PRL 104, 225701 (2010), values of docs/equations.md
    assert glass_transition_packing_fraction(eps) == pytest.approx(phi_g, abs=1e-9)


def test_phi_g_rises_monotonically_as_grains_get_more_inelastic():
    e = np.linspace(0.01, 1.0, 50)
    g = [glass_transition_packing_fraction(x) for x in e]
    assert np.all(np.diff(g) < 0)


def test_vertex_prefactor_eqA():
    assert vertex_prefactor(1.0) == 1.0  # elastic limit (paper after eqA)
    assert vertex_prefactor(0.5, structure_factor=3.0) == pytest.approx(1 / (1 + 3.0 / 3.0))


def test_mapping_puts_phi_g_on_the_glass_line_and_follows_the_v2_2_convention():
    at = granular_parameters(PHI_G, EPS)
    assert at.v1 == pytest.approx(2 * (math.sqrt(2) - 1)) and at.v2 == 2.0
    assert at.plateau == pytest.approx(1 - 1 / math.sqrt(2), abs=1e-6)
    s = granular_parameters(0.55, EPS, scale=0.7)
    sigma = 0.7 * (0.55 - PHI_G) / PHI_G
    assert s.v1 == pytest.approx(2 * (math.sqrt(2) - 1) + sigma / (math.sqrt(2) - 1))


def test_damping_is_collisional_plus_stokes():
    # appendix D: nu = (1 + eps)/3 omega_c; a solvent adds its Stokes damping
    assert granular_parameters(0.5, EPS).nu == pytest.approx((1 + EPS) / 3)
    assert granular_parameters(0.5, EPS, solvent_damping=2.0).nu == pytest.approx((1 + EPS) / 3 + 2.0)


def test_enskog_pressure_and_dissipation_rate():
    assert enskog_pressure(0.5, EPS) == pytest.approx(1 + 2 * (1 + EPS) * 0.5 * chi_pade45(0.5))
    assert dissipation_rate(EPS) == pytest.approx((1 - EPS**2) / 3)


def test_mu_vanishes_as_pe_goes_to_zero_below_phi_g():
    # paper Fig. 2: below phi_g the Pe -> 0 limit of mu is 0 (Newtonian, sigma ~ Pe)
    fc = flow_curve(0.45, EPS, [1e-8, 1e-7, 1e-6])
    assert fc.mu[0] < 1e-4
    assert fc.sigma[1] / fc.sigma[0] == pytest.approx(10.0, rel=1e-3)


def test_mu_tends_to_a_finite_plateau_of_about_0_4_above_phi_g():
    # paper Fig. 2: above phi_g mu -> a finite value (about 0.4) as Pe -> 0 (yield stress)
    fc = flow_curve(0.58, EPS, [1e-8, 1e-7, 1e-6])
    assert fc.mu[0] == pytest.approx(fc.mu[1], rel=1e-2)
    assert 0.3 < fc.mu[0] < 0.5


def test_low_pe_friction_increases_with_packing_fraction():
    mus = [flow_curve(p, EPS, [1e-7]).mu[0] for p in (0.45, 0.50, 0.54, 0.58)]
    assert np.all(np.diff(mus) > 0)


def test_two_step_decay_near_phi_g():
    # paper Figs. 1, 3: near phi_g Phi decays first to a plateau, then structurally, much later
    near = ITTModel().correlator(PHI_G - 0.001, EPS, 0.0)
    dilute = ITTModel().correlator(0.45, EPS, 0.0)
    # first step: from 1 to below 0.5 within t ~ 10 collisions; then a plateau near
    # f_c = 1 - 1/sqrt(2) = 0.29 over two decades; the final decay only after t = 1e4
    assert near.at(10.0) < 0.5
    window = near.at(np.logspace(2, 4, 21))
    assert np.all((window > 0.25) & (window < 0.40))
    assert near.tau_alpha > 1e4 and near.tau_alpha > 1e3 * dilute.tau_alpha
    assert dilute.tau_alpha < 1e2


def test_inertial_number_is_proportional_to_pe():
    # paper Fig. 4: I ~ Pe (P stays close to P0 on the flow curve below the Bagnold point)
    pe = np.logspace(-6, -2.5, 5)
    for phi in (0.45, 0.58):
        fc = flow_curve(phi, EPS, pe)
        ratio = fc.I / fc.Pe
        assert np.ptp(ratio) / ratio.mean() < 0.02


def test_bagnold_state_satisfies_the_power_balance():
    pe, sigma, pressure, mu, inertial = bagnold_state(0.52, EPS)
    assert sigma * pe == pytest.approx(dissipation_rate(EPS), rel=1e-6)
    assert mu == pytest.approx(sigma / pressure)
    assert inertial > 0


def test_pe_saturates_at_the_bagnold_value_as_extra_driving_vanishes():
    # eqPowBal: sigma Pe + P_D = Gamma_d; P_D -> 0 (Bagnold) caps Pe
    pe_b = bagnold_state(0.56, EPS)[0]
    pes = [driven_peclet(0.56, EPS, d) for d in (0.05, 1e-2, 1e-3, 1e-5)]
    assert np.all(np.diff(pes) > 0)
    assert pes[-1] == pytest.approx(pe_b, rel=1e-3)


def test_bagnold_pe_varies_little_across_the_dense_branch():
    pes = [bagnold_state(p, EPS)[0] for p in (0.50, 0.58)]
    assert 0.3 < pes[1] / pes[0] < 1.0


def test_structural_relaxation_rate_is_zero_above_phi_g_and_vanishes_at_it():
    assert structural_relaxation_rate(0.56, EPS) == 0.0
    g = [structural_relaxation_rate(p, EPS) for p in (0.45, 0.50, 0.52)]
    assert g[0] > g[1] > g[2] > 0


def test_flow_curve_in_an_executor_matches_serial():
    pe = [1e-6, 1e-4]
    serial = flow_curve(0.5, EPS, pe)
    with ThreadPoolExecutor(max_workers=2) as ex:
        parallel = flow_curve(0.5, EPS, pe, executor=ex)
    np.testing.assert_array_equal(serial.mu, parallel.mu)
    pickle.dumps((_stress_pressure_task, (ITTModel(), 0.5, EPS, 1e-4)))  # process pools


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: granular_parameters(0.7, EPS), "phi"),
        (lambda: granular_parameters(-0.1, EPS), "phi"),
        (lambda: granular_parameters(0.5, 1.2), "eps"),
        (lambda: granular_parameters(0.5, 0.0), "eps"),
        (lambda: granular_parameters(0.5, EPS, scale=0.0), "scale"),
        (lambda: granular_parameters(0.5, EPS, solvent_damping=-1.0), "solvent_damping"),
        (lambda: granular_parameters(0.5, EPS, v2=0.5), "v2"),
        (lambda: flow_curve(0.5, EPS, [0.0]), "Pe"),
        (lambda: flow_curve(0.5, EPS, [1e-3], v_sigma=-1.0), "v_sigma"),
        (lambda: flow_curve(0.5, EPS, [1e-3], bogus=1.0), "bogus"),
        (lambda: bagnold_state(0.5, 1.0), "eps"),
        (lambda: driven_peclet(0.5, EPS, 1.0), "driving"),
    ],
)
def test_bad_granular_input_raises_value_error_naming_it(call, name):
    with pytest.raises(ValueError, match=name):
        call()
