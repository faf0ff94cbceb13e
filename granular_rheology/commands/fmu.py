"""``granular-rheology fmu build [--params FILE] [--out DIR]``: build and validate the FMU."""

from __future__ import annotations

import argparse
import sys


def _build(args: argparse.Namespace) -> int:
    """Build ``GranularRheology.fmu`` into ``args.out`` and validate it; 0 when it is valid."""
    from fmu_build import build_fmu, validate

    path = build_fmu(args.params, args.out)
    problems = validate(path)
    for problem in problems:
        print(f"{path}: {problem}", file=sys.stderr)
    if problems:
        return 1
    print(path)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``fmu`` subcommand (with its ``build`` action) to ``subparsers``."""
    parser = subparsers.add_parser(
        "fmu", help="FMI 2.0 co-simulation FMU of the law",
        description="Build the FMI 2.0 co-simulation FMU of the law (pythonfmu) and validate it.",
    )
    actions = parser.add_subparsers(dest="fmu_command", metavar="ACTION", required=True)
    build = actions.add_parser(
        "build", help="build GranularRheology.fmu and validate it",
        description="Build GranularRheology.fmu (defaults from the parameter file or the glass-bead "
        "preset), then validate it with FMPy and the FMU's own checks.",
    )
    build.add_argument("--params", metavar="FILE", default=None,
                       help="parameter file or preset name (default: glass-beads)")
    build.add_argument("--out", metavar="DIR", default=".", help="output folder (default: .)")
    build.set_defaults(func=_build)
