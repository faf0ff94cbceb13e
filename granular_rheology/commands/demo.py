"""``granular-rheology demo``: the main job on built-in defaults, with a report."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="calibrate, build the FMU, run the flows and write a report (built-in defaults)",
        description=(
            "Calibrate the law against the embedded MCT solver (glass beads, eps = 0.85), build "
            "and run the FMU, run the inclined plane and column window checks, and write "
            "DIR/report.md with PNG figures. DIR is replaced as a whole when the run completes "
            "(an interrupted run leaves the previous report untouched); it must be new, empty or "
            "a folder this command wrote."
        ),
    )
    p.add_argument("--out", default="granular-rheology-report", help="output directory")
    p.add_argument("--eps", type=float, default=0.85, help="restitution coefficient (0.85)")
    p.add_argument("--reduced", action="store_true", help="a smaller, faster job (for tests)")
    p.add_argument("--cache", default=None,
                   help="solver cache directory (default: ~/.cache/granular-rheology)")
    p.add_argument("--no-cache", action="store_true", help="do not cache the solver's results")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from granular_rheology.demo import DemoSettings, default_cache_dir, run_demo

    cache = None if args.no_cache else Path(args.cache) if args.cache else default_cache_dir()
    path = run_demo(
        DemoSettings(out=Path(args.out), eps=args.eps, reduced=args.reduced, cache_dir=cache,
                     quiet=True if getattr(args, "quiet", False) else None)
    )
    print(path)
    return 0
