"""Subcommands of ``granular-rheology``: one module each, each with ``register(subparsers)``."""
