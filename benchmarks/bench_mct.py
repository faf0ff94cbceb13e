"""Timing of the schematic MCT solver (issue 3, "Speed"). A plain script, not a test.

    /tmp/venv/bin/python benchmarks/bench_mct.py

Reports: numba compile (or cache-load) time of the core, one correlator to t = 1e10 with
N = 512 after compilation, a 40-point flow curve, and the ratio against the same scheme run as
plain Python/numpy (the ``py_func`` of the compiled core) on a shorter grid.
"""

from __future__ import annotations

import time

import numpy as np

from constitutive.mct import F12Kernel, ITTModel, TimeDoublingSolver, flow_curve
from constitutive.mct.time_doubling import solve_canonical


def best_of(fn, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    form = F12Kernel(0.8, 2.0).form()
    solver = TimeDoublingSolver(n_block=512, t_max=1e10)
    t0 = time.perf_counter()
    solve_canonical(0.0, 1.0, 1.0, form, TimeDoublingSolver(n_block=16, t_max=1e-6))
    print(f"compile/cache-load of the core: {time.perf_counter() - t0:.3f} s")

    one = best_of(lambda: solve_canonical(1.0, 0.6, 1.0, form, solver))
    n_pts = len(solve_canonical(1.0, 0.6, 1.0, form, solver)[0])
    print(f"one correlator, N=512, t_max=1e10 ({n_pts} points): {1e3 * one:.1f} ms")

    pe = np.logspace(-8, -2, 40)
    model = ITTModel(t_max=1e10)
    fc = best_of(lambda: flow_curve(0.55, 0.85, pe, **model.__dict__), repeat=3)
    print(f"40-point flow curve (phi=0.55, eps=0.85, t_max=1e10): {fc:.3f} s")

    short = TimeDoublingSolver(n_block=128, t_max=1e2)
    fast = best_of(lambda: solve_canonical(1.0, 0.6, 1.0, form, short))
    slow = best_of(lambda: solve_canonical(1.0, 0.6, 1.0, form, short, compiled=False), 1)
    print(
        f"N=128, t_max=1e2: numba {1e3 * fast:.2f} ms, plain Python/numpy {1e3 * slow:.0f} ms, "
        f"ratio {slow / fast:.0f}x"
    )


if __name__ == "__main__":
    main()
