"""The solved correlator and what is read from it: plateau, alpha time, integrals, moments."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

#: Level at which the alpha-relaxation time is read: ``Phi(tau_alpha) = TAU_LEVEL``.
TAU_LEVEL = 0.1

#: A correlator whose last value exceeds this is taken as arrested (non-ergodic).
ARREST_LEVEL = 1e-6


def _trapezoid(y: NDArray[np.float64], t: NDArray[np.float64]) -> float:
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


@dataclass(frozen=True)
class CorrelatorSolution:
    """``Phi(t)`` on the whole solved grid (``t`` strictly increasing, reduced units of the equation).

    ``plateau``: the non-ergodicity parameter estimate ``Phi(t_max)`` when the correlator has not
    decayed (``Phi(t_max) > ARREST_LEVEL``), else 0.0 (a liquid, or a sheared state).
    ``tau_alpha``: the time after which ``|Phi|`` stays below ``tau_level`` (default 0.1,
    linear interpolation between grid points); ``inf`` if it never does within ``t_max``.
    """

    t: NDArray[np.float64]
    phi: NDArray[np.float64]
    tau_level: float = TAU_LEVEL
    plateau: float = field(init=False)
    tau_alpha: float = field(init=False)

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        p = np.asarray(self.phi, dtype=float)
        t.setflags(write=False)
        p.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "phi", p)
        last = float(p[-1])
        object.__setattr__(self, "plateau", last if last > ARREST_LEVEL else 0.0)
        object.__setattr__(self, "tau_alpha", self._crossing_time(self.tau_level))

    def _crossing_time(self, level: float) -> float:
        above = np.nonzero(np.abs(self.phi) >= level)[0]
        j = int(above[-1])
        if j == len(self.phi) - 1:
            return float("inf")
        p0, p1 = abs(self.phi[j]), abs(self.phi[j + 1])
        t0, t1 = self.t[j], self.t[j + 1]
        return float(t0 + (p0 - level) / (p0 - p1) * (t1 - t0)) if p0 != p1 else float(t1)

    def crossing_time(self, level: float) -> float:
        """Time after which ``|Phi|`` stays below ``level`` (``inf`` if not within the grid)."""
        if not 0.0 < level < 1.0:
            raise ValueError(f"level must lie in (0, 1), got {level!r}")
        return self._crossing_time(level)

    def integrate(self, f: Callable[[NDArray, NDArray], NDArray] | None = None) -> float:
        """``int_0^t_max f(t, Phi(t)) dt`` by the trapezoid rule on the solved grid.

        ``f=None`` integrates ``Phi`` itself. The grid is fine at every scale (``n_block/2``
        points per doubling), so the trapezoid error is of the order of the scheme's own.
        """
        y = self.phi if f is None else np.asarray(f(self.t, self.phi), dtype=float)
        return _trapezoid(y, self.t)

    def moment(self, n: int) -> float:
        """``int_0^t_max t^n Phi(t) dt`` (``n = 0``: the mean relaxation time)."""
        if n < 0:
            raise ValueError(f"moment order n must be >= 0, got {n!r}")
        return _trapezoid(self.t**n * self.phi, self.t)

    def at(self, t: float | NDArray[np.float64]) -> float | NDArray[np.float64]:
        """``Phi`` interpolated (linear in log t) at ``t`` within the grid."""
        tt = np.asarray(t, dtype=float)
        lt = np.log(np.maximum(self.t, 1e-300))
        out = np.interp(np.log(tt), lt, self.phi)
        return float(out) if out.ndim == 0 else out
