"""The ``granular-rheology`` command: a thin dispatcher over the library.

Each subcommand lives in its own module of :mod:`granular_rheology.commands` and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a callable taking the parsed
arguments and returning an exit status. Nothing happens here that a script could not do with the
Python API.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

from granular_rheology import __version__, commands


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand found in :mod:`granular_rheology.commands`."""
    parser = argparse.ArgumentParser(
        prog="granular-rheology",
        description="Three-time-scale granular rheology: laws, MCT solver, FMU, flows.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the process exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ValueError as exc:
        print(f"granular-rheology {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
