"""Closed forms of the schematic F12 model (Goetze, Z. Phys. B 56, 139 (1984); Goetze 2009 book).

Glass-transition line, long-time limit (non-ergodicity parameter) and the critical exponents
of the beta- and alpha-scaling laws. Used to place the granular mapping relative to the line and
by the tests as the reference the numerical solutions are held against.
"""

from __future__ import annotations

import math

from scipy.optimize import brentq
from scipy.special import gammaln

from constitutive import _checks as chk


def glass_line(lam: float) -> tuple[float, float]:
    """Critical couplings ``(v1, v2) = ((2 lam - 1)/lam^2, 1/lam^2)`` for ``1/2 <= lam < 1``."""
    if not 0.5 <= lam < 1.0:
        raise ValueError(f"exponent parameter lam must lie in [0.5, 1), got {lam!r}")
    return (2.0 * lam - 1.0) / lam**2, 1.0 / lam**2


def critical_v1(v2: float) -> float:
    """The critical ``v1`` on the glass line at given ``v2`` (``1 <= v2 <= 4``): ``2 sqrt(v2) - v2``."""
    x = float(chk.finite("v2", v2))
    if not 1.0 <= x <= 4.0:
        raise ValueError(f"v2 must lie in [1, 4] for the F12 glass line, got {v2!r}")
    return 2.0 * math.sqrt(x) - x


def nonergodicity_parameter(v1: float, v2: float) -> float:
    """Largest root ``f`` in [0, 1) of ``f/(1 - f) = v1 f + v2 f^2``; 0 for a liquid.

    Nonzero roots solve ``v2 f^2 + (v1 - v2) f + 1 - v1 = 0``.
    """
    a = float(chk.nonnegative("v1", v1))
    b = float(chk.nonnegative("v2", v2))
    if b == 0.0:
        return 1.0 - 1.0 / a if a > 1.0 else 0.0
    disc = (a - b) ** 2 - 4.0 * b * (1.0 - a)
    if disc < -1e-12 * (a * a + b * b + 1.0):  # complex roots: liquid
        return 0.0
    f = ((b - a) + math.sqrt(max(disc, 0.0))) / (2.0 * b)  # on the line the root is double
    return f if 0.0 < f < 1.0 else 0.0


def _exponent_equation(x: float, lam: float, sign: float) -> float:
    # Gamma(1 - a)^2/Gamma(1 - 2a) (sign=-1) or Gamma(1 + b)^2/Gamma(1 + 2b) (sign=+1) minus lam
    return math.exp(2.0 * gammaln(1.0 + sign * x) - gammaln(1.0 + 2.0 * sign * x)) - lam


def mct_exponents(lam: float) -> tuple[float, float, float]:
    """Critical exponent ``a``, von Schweidler exponent ``b`` and ``gamma = 1/(2a) + 1/(2b)``.

    ``Gamma(1-a)^2/Gamma(1-2a) = lam = Gamma(1+b)^2/Gamma(1+2b)``, ``0 < a < 0.3953``,
    ``0 < b <= 1`` (Goetze 1984). ``lam`` must lie in ``[0.5, 1)``.
    """
    if not 0.5 <= lam < 1.0:
        raise ValueError(f"exponent parameter lam must lie in [0.5, 1), got {lam!r}")
    a = brentq(_exponent_equation, 1e-12, 0.5 - 1e-12, args=(lam, -1.0), xtol=1e-14)
    b = brentq(_exponent_equation, 1e-12, 1.0, args=(lam, 1.0), xtol=1e-14)
    return a, b, 0.5 / a + 0.5 / b
