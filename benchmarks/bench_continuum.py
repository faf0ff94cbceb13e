"""Benchmark of the 1D flow solvers (a script, not a test).

Targets (issue 6): steady inclined plane with 200 P2 elements <= 0.5 s; window scan of 41 slopes
<= 60 s on 2 cores. Also prints how the cost of the steady solve grows with the element count.

    python benchmarks/bench_continuum.py [--skip-window]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from constitutive.params import GLASS_BEADS
from continuum import solve_incline_steady, window_scan


def best_of(f, repeat: int = 5) -> float:
    """The shortest wall time of ``repeat`` calls [s]."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-window", action="store_true")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()

    solve_incline_steady(GLASS_BEADS, 25.0, 0.01, 20, 2)  # warm-up (imports, caches)
    t200 = best_of(lambda: solve_incline_steady(GLASS_BEADS, 25.0, 0.01, 200, 2))
    print(f"steady incline, 200 P2 elements: {t200:.3f} s (target <= 0.5 s)")

    print("cost vs elements (P2, steady incline, glass beads, 25 deg):")
    ns = [50, 100, 200, 400, 800, 1600]
    ts = [best_of(lambda n=n: solve_incline_steady(GLASS_BEADS, 25.0, 0.01, n, 2), 3) for n in ns]
    for n, t in zip(ns, ts, strict=True):
        its = solve_incline_steady(GLASS_BEADS, 25.0, 0.01, n, 2).newton_iterations
        print(f"  {n:5d} elements: {t:.4f} s, {its} Newton iterations")
    slope = np.polyfit(np.log(ns[2:]), np.log(ts[2:]), 1)[0]
    print(f"  cost ~ N^{slope:.2f} for N >= 200 (fixed per-iteration overhead dominates below)")

    if not args.skip_window:
        slopes = np.linspace(GLASS_BEADS.delta_S_deg - 5.0, GLASS_BEADS.delta_D_deg + 5.0, 41)
        t = time.perf_counter()
        res = window_scan(GLASS_BEADS, slopes, workers=args.workers)
        tw = time.perf_counter() - t
        print(f"window scan, 41 slopes + bisection to 0.01 deg, {args.workers} workers: {tw:.1f} s "
              f"(target <= 60 s), {len(res.runs)} transients")
        print(f"  delta_S measured {res.delta_S:.4f} deg, atan(mu1) = {res.predicted_S:.4f} deg")
        print(f"  delta_D measured {res.delta_D:.4f} deg, atan(mu2) = {res.predicted_D:.4f} deg")
        assert math.isfinite(res.delta_S) and math.isfinite(res.delta_D)


if __name__ == "__main__":
    main()
