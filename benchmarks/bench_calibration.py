"""Time of the default forward calibration (one eps, 6 phi, 30 Pe each), serial vs both cores.

Run: python benchmarks/bench_calibration.py   (the bar of issue 4: <= 30 s on 2 cores)
"""

from __future__ import annotations

import time

from constitutive.calibration.forward import ForwardSettings, forward_calibration


def main() -> None:
    settings = ForwardSettings()
    forward_calibration(ForwardSettings(phis=(0.5,), n_pe=6), executor="serial", quiet=True)  # JIT
    t = time.perf_counter()
    forward_calibration(settings, executor="serial", quiet=True)
    serial = time.perf_counter() - t
    t = time.perf_counter()
    fc = forward_calibration(settings, executor="process", quiet=True)
    pool = time.perf_counter() - t
    n = len(fc.states) * settings.n_pe
    print(f"forward calibration, {len(fc.states)} phi x {settings.n_pe} Pe = {n} flow-curve points")
    print(f"serial: {serial:.2f} s   process pool (both cores): {pool:.2f} s   speed-up {serial / pool:.2f}")


if __name__ == "__main__":
    main()
