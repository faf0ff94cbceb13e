"""Dimensionless numbers and the hard-sphere contact value (paper, sections II-III)."""

import math

import numpy as np
import pytest

from constitutive import numbers as nb


def test_inertial_number_is_ratio_of_free_fall_to_advection_time():
    gdot, P, d, rho = 12.0, 350.0, 0.5e-3, 2500.0
    t_ff = d * math.sqrt(rho / P)
    assert nb.inertial_number(gdot, P, d, rho) == pytest.approx(gdot * t_ff, rel=1e-15)


def test_viscous_number_definition():
    # J = eta_f gdot / P (Boyer, Guazzelli & Pouliquen 2011)
    assert nb.viscous_number(3.0, 60.0, 2.0) == pytest.approx(0.1, rel=1e-15)


def test_zero_shear_rate_and_zero_pressure_are_limits_not_errors():
    assert nb.inertial_number(0.0, 100.0, 1e-3, 2500.0) == 0.0
    assert nb.inertial_number(1.0, 0.0, 1e-3, 2500.0) == math.inf
    assert nb.viscous_number(0.0, 0.0, 1.0) == 0.0
    assert nb.viscous_number(1.0, 0.0, 1.0) == math.inf


def test_weissenberg_infinite_without_structural_relaxation():
    # Gamma = 0: glass, Wi = inf however slowly sheared (paper, after eqmu)
    wi = nb.weissenberg_number([0.0, 1e-9, 5.0], 0.0)
    assert np.all(np.isinf(wi))
    assert nb.weissenberg_number(5.0, 2.0) == pytest.approx(2.5)


@pytest.mark.parametrize(
    "func,args,name",
    [
        (nb.inertial_number, (-1.0, 100.0, 1e-3, 2500.0), "shear_rate"),
        (nb.inertial_number, (1.0, -5.0, 1e-3, 2500.0), "pressure"),
        (nb.inertial_number, (1.0, float("nan"), 1e-3, 2500.0), "pressure"),
        (nb.inertial_number, (float("nan"), 1.0, 1e-3, 2500.0), "shear_rate"),
        (nb.inertial_number, (1.0, 100.0, -1e-3, 2500.0), "d"),
        (nb.viscous_number, (1.0, 100.0, -1.0), "eta_f"),
        (nb.chi_carnahan_starling, (0.7,), "phi"),
        (nb.chi_pade45, (0.0,), "phi"),
    ],
)
def test_bad_input_names_the_parameter(func, args, name):
    with pytest.raises(ValueError, match=name):
        func(*args)


def test_carnahan_starling_contact_value_closed_form():
    # chi = (1 - phi/2)/(1 - phi)^3: chi(0.5) = 0.75/0.125 = 6 exactly
    assert nb.chi_carnahan_starling(0.5) == pytest.approx(6.0, rel=1e-14)
    assert nb.chi_carnahan_starling(1e-9) == pytest.approx(1.0, rel=1e-8)


def test_pade45_reproduces_the_virial_series():
    # Z = 1 + 4 phi + 10 phi^2 + 18.3648 phi^3 + ... (B2..B4 exact; Clisby & McCoy 2006 beyond)
    phi = 1e-3
    series = 1 + 4 * phi + 10 * phi**2 + 18.364768 * phi**3
    assert nb.compressibility_pade45(phi) == pytest.approx(series, rel=1e-10)


@pytest.mark.parametrize("phi", [0.1, 0.3, 0.45, 0.5, 0.55])
def test_pade45_close_to_carnahan_starling_in_the_liquid(phi):
    # Both are accurate hard-sphere equations of state of the stable fluid; they differ by < 0.5 %.
    assert nb.chi_pade45(phi) == pytest.approx(nb.chi_carnahan_starling(phi), rel=5e-3)


def test_collision_frequency_enskog_form():
    # omega_c = 24 phi chi sqrt(T/(pi m))/d
    phi, T, m, d = 0.5, 2e-9, 1e-6, 1e-3
    expected = 24 * phi * nb.chi_pade45(phi) * math.sqrt(T / (math.pi * m)) / d
    assert nb.collision_frequency(phi, T, m, d) == pytest.approx(expected, rel=1e-14)


def test_inertial_number_from_peclet_agrees_with_dimensional_definition():
    # Build a dimensional state and compare I = gdot d sqrt(rho_p/P) with the Pe route.
    phi, d, rho_p, T, Pr = 0.55, 1e-3, 2500.0, 3e-9, 12.0
    m = rho_p * math.pi * d**3 / 6
    n = phi / (math.pi * d**3 / 6)
    P = Pr * n * T
    omega = nb.collision_frequency(phi, T, m, d)
    gdot = 0.02 * omega
    direct = nb.inertial_number(gdot, P, d, rho_p)
    via_pe = nb.inertial_number_from_peclet(gdot / omega, phi, Pr)
    assert via_pe == pytest.approx(direct, rel=1e-12)
    assert nb.peclet_from_inertial_number(direct, phi, Pr) == pytest.approx(0.02, rel=1e-12)


def test_viscous_number_from_peclet_agrees_with_dimensional_definition():
    # J = eta_f gdot / P with nu_S = 3 pi eta_f d/(m omega_c) (Stokes drag in units of omega_c)
    phi, d, rho_p, T, Pr, eta_f = 0.55, 1e-3, 2500.0, 3e-9, 12.0, 1e-3
    m = rho_p * math.pi * d**3 / 6
    n = phi / (math.pi * d**3 / 6)
    omega = nb.collision_frequency(phi, T, m, d)
    nu_s = 3 * math.pi * eta_f * d / (m * omega)
    gdot = 0.02 * omega
    direct = nb.viscous_number(gdot, Pr * n * T, eta_f)
    assert nb.viscous_number_from_peclet(0.02, phi, Pr, nu_s) == pytest.approx(direct, rel=1e-12)
