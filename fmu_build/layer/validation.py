"""Checks of a built ``GranularLayer.fmu``: FMPy's validation plus what the layer FMU promises."""

from __future__ import annotations

import zipfile
from pathlib import Path

from fmu_build.layer import slave
from fmu_build.layer.build import MODULE_PREFIX, PACKAGE_PREFIX


def validate(path: str | Path) -> list[str]:
    """Problems found in the FMU at ``path`` (an empty list when there are none)."""
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    fmu = Path(path)
    if not fmu.is_file():
        return [f"no FMU file at {str(fmu)!r}"]
    problems = list(validate_fmu(str(fmu)))
    if problems:
        return problems
    md = read_model_description(str(fmu))
    cs = md.coSimulation
    if md.fmiVersion != "2.0" or cs is None:
        return ["not an FMI 2.0 co-simulation FMU"]
    if not (cs.canGetAndSetFMUstate and cs.canSerializeFMUstate):
        problems.append("the FMU does not declare canGetAndSetFMUstate and canSerializeFMUstate")
    declared = {v.name: v for v in md.modelVariables}
    for var in slave.VARIABLES:
        got = declared.get(var.name)
        if got is None:
            problems.append(f"variable {var.name} is missing")
            continue
        if (got.causality, got.variability) != (var.causality, var.variability):
            problems.append(f"variable {var.name}: causality/variability {got.causality}/{got.variability}, "
                            f"expected {var.causality}/{var.variability}")
        if var.kind == "Real" and got.unit != var.unit:
            problems.append(f"variable {var.name}: unit {got.unit!r}, expected {var.unit!r}")
        if not got.description:
            problems.append(f"variable {var.name} has no description")
    with zipfile.ZipFile(fmu) as zf:
        names = set(zf.namelist())
        entry = zf.read("resources/slavemodule.txt").decode() if "resources/slavemodule.txt" in names else ""
    package = "resources/" + entry.replace(MODULE_PREFIX, PACKAGE_PREFIX)
    required = [f"{package}/{p}/__init__.py" for p in slave.PACKAGES]
    required += [f"{package}/{name}" for name in ("__init__.py", "slave.py", "engine.py")]
    required += [f"resources/{n}" for n in (slave.PARAMETER_FILE, slave.SETTINGS_FILE, "slavemodule.txt")]
    required += [f"resources/{entry}.py", "documentation/index.html", "licenses/LICENSE.txt"]
    problems += [f"{name} is missing from the FMU" for name in required if name not in names]
    return problems
