"""Input validation shared by every public function: one place for the error messages.

Every check raises a ``ValueError`` that names the parameter and shows the offending value,
so that a user can find the bad input without reading the code.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _first_bad(x: NDArray[np.float64], ok: NDArray[np.bool_]) -> float:
    return float(np.broadcast_to(x, ok.shape)[~ok].flat[0]) if ok.ndim else float(x)


def as_array(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """Convert to a float array; a non-numeric value raises ``ValueError`` naming ``name``."""
    if value is None:
        raise ValueError(f"{name} must be numeric, got None")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {value!r}") from exc


def nonnegative(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """``value >= 0`` everywhere (``inf`` allowed, NaN rejected)."""
    x = as_array(name, value)
    ok = x >= 0.0
    if not ok.all():
        raise ValueError(f"{name} must be >= 0 (and not NaN), got {_first_bad(x, ok)!r}")
    return x


def nonnegative_finite(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """``0 <= value < inf`` everywhere (a physical input: a shear rate, a pressure, ...)."""
    x = as_array(name, value)
    ok = (x >= 0.0) & np.isfinite(x)
    if not ok.all():
        raise ValueError(f"{name} must be finite and >= 0, got {_first_bad(x, ok)!r}")
    return x


def positive(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """``0 < value < inf`` everywhere."""
    x = as_array(name, value)
    ok = (x > 0.0) & np.isfinite(x)
    if not ok.all():
        raise ValueError(f"{name} must be positive and finite, got {_first_bad(x, ok)!r}")
    return x


def finite(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """Finite everywhere (no NaN, no inf)."""
    x = as_array(name, value)
    ok = np.isfinite(x)
    if not ok.all():
        raise ValueError(f"{name} must be finite, got {_first_bad(x, ok)!r}")
    return x


def in_open_interval(name: str, value: ArrayLike, lo: float, hi: float) -> NDArray[np.float64]:
    """``lo < value < hi`` everywhere."""
    x = as_array(name, value)
    ok = (x > lo) & (x < hi)
    if not ok.all():
        raise ValueError(f"{name} must lie in ({lo}, {hi}), got {_first_bad(x, ok)!r}")
    return x


def restitution(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """A coefficient of restitution: ``0 < eps <= 1``."""
    x = as_array(name, value)
    ok = (x > 0.0) & (x <= 1.0)
    if not ok.all():
        raise ValueError(f"{name} must lie in (0, 1], got {_first_bad(x, ok)!r}")
    return x


def packing_fraction(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """A packing fraction of the dense liquid: ``0 < phi < 0.64`` (random close packing)."""
    return in_open_interval(name, value, 0.0, PHI_RCP)


#: Random close packing of monodisperse spheres, the upper bound of the liquid branch.
PHI_RCP = 0.64


def scalar_or_array(x: NDArray[np.float64]) -> float | NDArray[np.float64]:
    """Return a Python float for 0-d results, the array otherwise."""
    return float(x) if x.ndim == 0 else x


def nonnegative_float(name: str, value: float) -> float:
    """Scalar ``value >= 0`` (inf allowed, NaN rejected), without numpy: for per-step paths."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            value = float(value)  # numpy scalars
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be numeric, got {value!r}") from None
    if not value >= 0.0:
        raise ValueError(f"{name} must be >= 0 (and not NaN), got {float(value)!r}")
    return float(value)


def nonnegative_finite_float(name: str, value: float) -> float:
    """Scalar ``0 <= value < inf``, without numpy."""
    v = nonnegative_float(name, value)
    if v == float("inf"):
        raise ValueError(f"{name} must be finite and >= 0, got {v!r}")
    return v


def positive_float(name: str, value: float) -> float:
    """Scalar ``0 < value < inf``, without numpy."""
    v = nonnegative_float(name, value)
    if v == 0.0 or v == float("inf"):
        raise ValueError(f"{name} must be positive and finite, got {v!r}")
    return v
