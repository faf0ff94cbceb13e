"""Checks of a built FMU: FMPy's validation plus what this FMU promises on top of it.

:func:`validate` returns a list of problems (empty when the FMU is good): FMPy's schema and
model-structure validation, then the declarations importers rely on (a unit on every Real
variable, explicit variability, the state capabilities, the private law package in the
resources, the documentation and the licenses).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

from fmu_build import slave
from fmu_build.build import LAW_MODULES, MODULE_PREFIX, PACKAGE_PREFIX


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
    if md.fmiVersion != "2.0" or md.coSimulation is None:
        problems.append("not an FMI 2.0 co-simulation FMU")
    else:
        if not (md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate):
            problems.append("the FMU does not declare canGetAndSetFMUstate and canSerializeFMUstate")
    declared = {v.name: v for v in md.modelVariables}
    for var in slave.VARIABLES:
        got = declared.get(var.name)
        if got is None:
            problems.append(f"variable {var.name} is missing")
            continue
        if (got.causality, got.variability) != (var.causality, var.variability):
            problems.append(
                f"variable {var.name}: causality/variability {got.causality}/{got.variability}, "
                f"expected {var.causality}/{var.variability}"
            )
        if var.kind == "Real" and got.unit != var.unit:
            problems.append(f"variable {var.name}: unit {got.unit!r}, expected {var.unit!r}")
        if not got.description:
            problems.append(f"variable {var.name} has no description")
    with zipfile.ZipFile(fmu) as zf:
        names = set(zf.namelist())
        entry = zf.read("resources/slavemodule.txt").decode() if "resources/slavemodule.txt" in names else ""
    package = entry.replace(MODULE_PREFIX, PACKAGE_PREFIX, 1)
    required = ["resources/slavemodule.txt", f"resources/{entry}.py", f"resources/{slave.PARAMETER_FILE}",
                f"resources/{package}/slave.py", "documentation/index.html",
                "documentation/externalDependencies.html", "licenses/LICENSE.txt",
                "licenses/pythonfmu-LICENSE.txt"]
    required += [f"resources/{package}/{name}" for name in LAW_MODULES]
    for name in required:
        if name not in names:
            problems.append(f"{name} is missing from the FMU")
    return problems
