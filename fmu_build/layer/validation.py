"""Checks of a built ``GranularLayer.fmu``: FMPy's validation plus what the layer FMU promises.

The checks of :func:`fmu_build.validation.validate_pythonfmu` with the layer's variables and files.
"""

from __future__ import annotations

from pathlib import Path

from fmu_build.layer import slave
from fmu_build.layer.build import MODULE_PREFIX, PACKAGE_PREFIX
from fmu_build.validation import validate_pythonfmu


def validate(path: str | Path) -> list[str]:
    """Problems found in the FMU at ``path`` (an empty list when there are none)."""
    return validate_pythonfmu(
        path, slave.VARIABLES, MODULE_PREFIX, PACKAGE_PREFIX,
        package_files=["__init__.py", "slave.py", "engine.py", *(f"{p}/__init__.py" for p in slave.PACKAGES)],
        resource_files=[slave.PARAMETER_FILE, slave.SETTINGS_FILE], other_files=["documentation/index.html"],
    )
