"""Parallel sweeps with any :class:`concurrent.futures.Executor`, and a terminal progress bar.

A sweep (over packing fractions, restitutions, Peclet numbers, or the trials of an inverse
calibration) maps a picklable module-level function over items. It runs on:

- ``executor=None``: a local process pool with one worker per core (the default);
- ``executor="serial"``: in this process (for debugging and small jobs);
- any ``concurrent.futures.Executor``: e.g. a Dask ``distributed.Client(...).get_executor()``
  for a cluster.

Results come back in the order of the items whatever the order of completion.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from typing import Any, TextIO, TypeVar

T = TypeVar("T")
R = TypeVar("R")


class Progress:
    """A one-line progress bar on a terminal; silent when the stream is not a TTY (or quiet)."""

    def __init__(self, total: int, label: str = "", stream: TextIO | None = None, quiet: bool | None = None):
        self.total = max(int(total), 1)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.enabled = (not quiet) if quiet is not None else tty
        self.done = 0
        self._t0 = time.perf_counter()
        self._last = -1.0

    def update(self, n: int = 1) -> None:
        """Advance by ``n`` items and redraw."""
        self.done += n
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.done < self.total and now - self._last < 0.1:
            return  # redraw at most ten times a second
        self._last = now
        frac = self.done / self.total
        width = 30
        bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
        elapsed = now - self._t0
        self.stream.write(f"\r{self.label} [{bar}] {self.done}/{self.total} {elapsed:5.1f}s")
        if self.done >= self.total:
            self.stream.write("\n")
        self.stream.flush()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.enabled and self.done < self.total:
            self.stream.write("\n")
            self.stream.flush()


def default_workers() -> int:
    """One worker per available core."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - not on Linux
        return max(os.cpu_count() or 1, 1)


def sweep_map(
    func: Callable[[T], R],
    items: Iterable[T],
    executor: Executor | str | None = None,
    label: str = "",
    quiet: bool | None = None,
) -> list[R]:
    """``[func(x) for x in items]`` on ``executor`` (see the module docstring), in item order."""
    seq: Sequence[T] = list(items)
    progress = Progress(len(seq), label, quiet=quiet)
    if executor == "serial" or len(seq) <= 1:
        out: list[R] = []
        with progress:
            for x in seq:
                out.append(func(x))
                progress.update()
        return out
    if isinstance(executor, str):
        raise ValueError(f"executor must be an Executor, None or 'serial', got {executor!r}")
    own = executor is None
    ex: Executor = ProcessPoolExecutor(max_workers=min(default_workers(), len(seq))) if own else executor
    try:
        futures: dict[Any, int] = {ex.submit(func, x): k for k, x in enumerate(seq)}
        results: list[Any] = [None] * len(seq)
        with progress:
            for fut in as_completed(futures):
                results[futures[fut]] = fut.result()
                progress.update()
        return results
    finally:
        if own:
            ex.shutdown(wait=True, cancel_futures=True)
