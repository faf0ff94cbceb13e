"""Meshes of the 1D flows: an interval, uniform or graded toward one end.

The steady inclined-plane velocity behaves as ``(h - z)^(3/2)`` near the free surface (its shear
rate as ``sqrt(h - z)``), which costs a uniform mesh its order of convergence. A power-law
grading ``z_i = h (1 - (1 - i/N)^beta)`` packs the nodes toward the surface; for a solution
``u ~ r^alpha`` at distance ``r`` from the surface, Lagrange interpolation of degree ``k`` keeps
its order ``k + 1`` in the maximum norm when ``beta >= (k + 1)/alpha`` (the first element, of
size ``~ N^-beta``, then contributes ``N^(-alpha beta) <= N^-(k+1)``; e.g. Schwab, *p- and hp-FEM*,
1998, section 3.3). With ``alpha = 3/2``: ``beta >= 4/3`` for P1, ``beta >= 2`` for P2. At the
borderline a logarithm remains (P1 at ``beta = 4/3`` shows order 1.8 at 80 elements), so the
default is ``beta = 2`` for both degrees.
"""

from __future__ import annotations

import math

import numpy as np
from skfem import MeshLine

from constitutive import _checks as chk


def recommended_grading(order: int, alpha: float = 1.5) -> float:
    """A grading exponent that keeps degree ``order`` optimal for ``u ~ r^alpha``.

    ``max(2, (order + 1)/alpha)``: at least the borderline value, and 2 for the incline.
    """
    if order not in (1, 2):
        raise ValueError(f"order must be 1 or 2, got {order!r}")
    chk.positive_float("alpha", alpha)
    return max(2.0, (order + 1) / alpha)


def interval(
    start: float, end: float, n_elements: int, grading: float = 1.0, toward: str = "end"
) -> MeshLine:
    """A :class:`skfem.MeshLine` on ``[start, end]`` [m] with ``n_elements`` elements.

    ``grading = 1`` is uniform; ``grading = beta > 1`` refines toward ``toward`` (``"end"``,
    ``"start"`` or ``"both"``) with the power law of the module docstring.
    """
    float(chk.finite("start", start))
    float(chk.finite("end", end))
    if not end > start:
        raise ValueError(f"end must exceed start, got start={start!r}, end={end!r}")
    if isinstance(n_elements, bool) or not isinstance(n_elements, (int, np.integer)) or n_elements < 1:
        raise ValueError(f"n_elements must be a positive integer, got {n_elements!r}")
    if not (math.isfinite(grading) and grading >= 1.0):
        raise ValueError(f"grading must be a finite number >= 1, got {grading!r}")
    s = np.linspace(0.0, 1.0, int(n_elements) + 1)
    if toward == "end":
        r = 1.0 - (1.0 - s) ** grading
    elif toward == "start":
        r = s**grading
    elif toward == "both":
        c = 2.0 * s - 1.0
        r = 0.5 * (1.0 + np.sign(c) * (1.0 - (1.0 - np.abs(c)) ** grading))
    else:
        raise ValueError(f"toward must be 'start', 'end' or 'both', got {toward!r}")
    r[0], r[-1] = 0.0, 1.0
    return MeshLine(start + (end - start) * r)
