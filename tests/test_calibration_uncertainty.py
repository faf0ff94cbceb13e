"""Standard errors and identifiability of a least-squares fit (the one covariance block)."""

import numpy as np
import pytest

from constitutive.calibration.uncertainty import least_squares_uncertainty


def _line(n=30, seed=1):
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 3.0, n)
    X = np.column_stack([np.ones(n), x])
    resid = 0.1 * rng.standard_normal(n)
    return X, resid


def test_linear_regression_gives_the_ordinary_least_squares_covariance():
    # closed form of a straight-line fit: cov = s^2 (X^T X)^-1, s^2 = SSR/(n - 2)
    X, r = _line()
    r = r - X @ np.linalg.lstsq(X, r, rcond=None)[0]  # residuals orthogonal to X, as at an optimum
    unc = least_squares_uncertainty(X, r)
    expected = np.sum(r**2) / (len(r) - 2) * np.linalg.inv(X.T @ X)
    np.testing.assert_allclose(unc.covariance, expected, rtol=1e-12)
    np.testing.assert_allclose(unc.stderr, np.sqrt(np.diag(expected)), rtol=1e-12)
    assert unc.identified.all() and unc.rank == 2


def test_errors_do_not_depend_on_the_units_of_a_parameter():
    X, r = _line()
    a = least_squares_uncertainty(X, r)
    b = least_squares_uncertainty(X * np.array([1.0, 1e-9]), r)  # second parameter in nano-units
    np.testing.assert_allclose(b.stderr, a.stderr * np.array([1.0, 1e9]), rtol=1e-9)


def test_a_vanishing_column_is_not_identified_and_the_rest_keep_their_errors():
    # M when every Wi is infinite: its column of the Jacobian is zero
    X, r = _line()
    J = np.column_stack([X, np.zeros(len(r))])
    unc = least_squares_uncertainty(J, r)
    assert unc.identified.tolist() == [True, True, False]
    assert np.isnan(unc.stderr[2]) and np.all(np.isnan(unc.covariance[2]))
    np.testing.assert_allclose(unc.stderr[:2], least_squares_uncertainty(X, r).stderr, rtol=1e-12)


def test_parameters_that_only_enter_together_are_not_identified():
    # y = (a + b) + c x: a and b are not determined one by one, c is
    X, r = _line()
    J = np.column_stack([X[:, 0], X[:, 0], X[:, 1]])
    unc = least_squares_uncertainty(J, r)
    assert unc.identified.tolist() == [False, False, True] and unc.rank == 2
    assert unc.stderr[2] == pytest.approx(least_squares_uncertainty(X, r).stderr[1], rel=1e-10)


def test_identical_rows_identify_nothing():
    J = np.tile([0.3, 0.7, -0.2], (12, 1))
    unc = least_squares_uncertainty(J, np.zeros(12))
    assert not unc.identified.any() and unc.rank == 1
    assert np.all(np.isnan(unc.stderr))


def test_non_finite_jacobian_is_an_error():
    with pytest.raises(ValueError, match="not finite"):
        least_squares_uncertainty(np.array([[1.0], [np.inf]]), np.zeros(2))
