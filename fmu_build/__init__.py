"""The FMI 2.0 co-simulation FMU of the granular-rheology law, built with pythonfmu.

``build_fmu(params=None, out_dir=".")`` builds ``GranularRheology.fmu`` (the slave is
:mod:`fmu_build.slave`, the build, its model-description fixes and the Linux guard library
``pythonfmu_guard.c`` :mod:`fmu_build.build`, the FMU's ``documentation/``
:mod:`fmu_build.documentation`); ``validate(path)`` lists the problems FMPy and this package's own
checks find in it (:mod:`fmu_build.validation`).
"""

from __future__ import annotations

from pathlib import Path

from constitutive.params import LawParameters


def build_fmu(
    params: str | Path | LawParameters | None = None, out_dir: str | Path = ".", guard: bool | None = None
) -> Path:
    """Build ``GranularRheology.fmu`` in ``out_dir`` (defaults from ``params``); return its path."""
    from fmu_build.build import build_fmu as _build

    return _build(params, out_dir, guard=guard)


def validate(path: str | Path) -> list[str]:
    """Problems found in the FMU at ``path``: FMPy's validation and this FMU's own checks."""
    from fmu_build.validation import validate as _validate

    return _validate(path)


__all__ = ["build_fmu", "validate"]
