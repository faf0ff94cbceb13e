"""Evaluations per second of mu_I_Wi (eqmu3) on 1e6 points. Run: python benchmarks/bench_law.py

The bar (issue 2) is >= 5e7 evaluations per second on the project's 2-core machine. Also the cost
of one call of mu_point, the same formula for one state of floats (the FMU's per-step path).
"""

from __future__ import annotations

import time
import timeit

import numpy as np

from constitutive.laws import mu_I_Wi, mu_point
from constitutive.params import GLASS_BEADS as P


def main(n: int = 1_000_000, repeats: int = 20) -> float:
    rng = np.random.default_rng(0)
    I = 10.0 ** rng.uniform(-5, 1, n)
    Wi = 10.0 ** rng.uniform(-3, 6, n)
    mu_I_Wi(I, Wi, P.mu1, P.mu2, P.I0, 0.5)  # warm-up
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        mu_I_Wi(I, Wi, P.mu1, P.mu2, P.I0, 0.5)
        best = min(best, time.perf_counter() - t)
    rate = n / best
    print(f"mu_I_Wi: {n} points in {best * 1e3:.2f} ms (best of {repeats}): {rate:.3g} evaluations/s")
    calls = 100_000
    timer = timeit.Timer("f(0.01, 100.0, m1, m2, i0, 0.5)",
                         globals={"f": mu_point, "m1": P.mu1, "m2": P.mu2, "i0": P.I0})
    point = min(timer.repeat(repeat=repeats, number=calls)) / calls
    print(f"mu_point: {point * 1e9:.0f} ns per call of one state (best of {repeats} x {calls})")
    return rate


if __name__ == "__main__":
    main()
