"""Input checks of the flow solvers: each raises ``ValueError`` naming the parameter and value."""

from __future__ import annotations

import math


def finite(name: str, value: float) -> float:
    """A finite real number."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return x


def positive(name: str, value: float) -> float:
    """A finite number > 0."""
    x = finite(name, value)
    if x <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return x


def slope(name: str, value: float) -> float:
    """A slope angle in degrees, strictly inside (0, 90)."""
    x = finite(name, value)
    if not 0.0 < x < 90.0:
        raise ValueError(f"{name} must lie in (0, 90) degrees, got {value!r}")
    return x


def order(value: int) -> int:
    """The polynomial degree of the Lagrange element: 1 or 2."""
    if value not in (1, 2) or isinstance(value, bool):
        raise ValueError(f"order must be 1 or 2, got {value!r}")
    return int(value)


def scheme(value: str) -> str:
    """A time-stepping scheme name."""
    if value not in ("bdf1", "bdf2"):
        raise ValueError(f"scheme must be 'bdf1' or 'bdf2', got {value!r}")
    return value
