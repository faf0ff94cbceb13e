"""Benchmark of the 1D flow solvers (a script, not a test).

Targets: one Newton iteration of the default layer (12 P2 elements, 3 s of flow at 25 deg, h = 1
cm, dt = 10 ms) in <= 0.2 ms, measured side by side with the same transient assembled by
scikit-fem's ``asm`` at every iterate and solved by ``spsolve`` (the previous path; issue 11);
steady inclined plane with 200 P2 elements <= 0.5 s; window scan of 41 slopes <= 8 s on 2 cores.

    python benchmarks/bench_continuum.py [--skip-window] [--workers 2]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import scipy.sparse as sp

from constitutive.params import GLASS_BEADS
from continuum import Discretization, Stepper, TimeStepping, forms, solve_incline_steady, window_scan
from continuum import incline as inc
from continuum.problem import FlowProblem


class AsmProblem(FlowProblem):
    """The same problem assembled by scikit-fem's ``asm`` at every iterate (the reference path)."""

    def internal_force(self, u: np.ndarray) -> np.ndarray:
        g = self.basis.interpolate(u).grad[0]
        return forms.internal_stress.assemble(self.basis, tau=self.stress.stress(g, self.quadrature_pressure))

    def tangent(self, u: np.ndarray) -> sp.csr_matrix:
        g = self.basis.interpolate(u).grad[0]
        dtau = self.stress.tangent(g, self.quadrature_pressure)
        return forms.stress_tangent.assemble(self.basis, dtau=dtau).tocsr()

    def jacobian(self, u: np.ndarray, mass_coefficient: float = 0.0) -> sp.csr_matrix:
        return self.tangent(u) + self.mass * mass_coefficient  # Newton falls back to spsolve


def best_of(f, repeat: int = 5) -> float:
    """The shortest wall time of ``repeat`` calls [s]."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def newton_iteration_cost(repeat: int = 3) -> None:
    """Per-iteration cost of the layer's transient, fast path against the asm path, one run."""
    h = 0.01
    fast = inc.incline_problem(GLASS_BEADS, 25.0, h, Discretization(12, 2))
    fields = {f: getattr(fast, f) for f in ("basis", "stress", "inertial_density", "body_force",
                                            "pressure", "fixed", "probe", "length")}
    slow = AsmProblem(**fields)
    stepping = TimeStepping(0.01)
    result = {}
    for name, problem in (("asm + spsolve", slow), ("precomputed + banded", fast)):
        stepper = Stepper(problem, stepping, velocity_scale=inc.velocity_scale(h))
        start = stepper.start(np.zeros(problem.basis.N))
        out = {}

        def run(stepper=stepper, start=start, out=out):
            out["state"], out["report"] = stepper.advance(start, 3.0)

        t = best_of(run, repeat)
        its = out["report"].newton_iterations
        result[name] = (t, its, out["state"].u)
        print(f"  {name:22s}: 3 s of flow in {t:.3f} s, {its} Newton iterations, "
              f"{1e3 * t / its:.3f} ms per iteration")
    (t0, i0, u0), (t1, i1, u1) = result.values()
    print(f"  speed-up per iteration: {(t0 / i0) / (t1 / i1):.1f}x (target: <= 0.2 ms per iteration); "
          f"same trajectory: max |du| = {np.max(np.abs(u0 - u1)):.1e} m/s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-window", action="store_true")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()

    print("layer transient, 12 P2 elements, 25 deg, h = 1 cm, dt = 10 ms:")
    newton_iteration_cost()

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
    print(f"  cost ~ N^{slope:.2f} for N >= 200")

    if not args.skip_window:
        slopes = np.linspace(GLASS_BEADS.delta_S_deg - 5.0, GLASS_BEADS.delta_D_deg + 5.0, 41)
        t = time.perf_counter()
        res = window_scan(GLASS_BEADS, slopes, executor="process", workers=args.workers)
        tw = time.perf_counter() - t
        print(f"window scan, 41 slopes + bisection to 0.01 deg, {args.workers} workers: {tw:.1f} s "
              f"(target <= 8 s), {len(res.runs)} transients")
        print(f"  delta_S measured {res.delta_S:.4f} deg, atan(mu1) = {res.predicted_S:.4f} deg")
        print(f"  delta_D measured {res.delta_D:.4f} deg, atan(mu2) = {res.predicted_D:.4f} deg")
        assert math.isfinite(res.delta_S) and math.isfinite(res.delta_D)


if __name__ == "__main__":
    main()
