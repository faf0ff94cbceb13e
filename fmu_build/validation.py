"""Checks of a built FMU: FMPy's validation plus what this FMU promises on top of it.

:func:`validate` returns a list of problems (empty when the FMU is good): FMPy's schema and
model-structure validation, then the declarations importers rely on (a unit on every Real
variable, explicit variability, the state capabilities, the law package in the resources).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

from fmu_build import slave
from fmu_build.build import SLAVE_FILE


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
    for required in (f"resources/{slave.LAW_PACKAGE}/model.py", f"resources/{slave.PARAMETER_FILE}",
                     f"resources/{SLAVE_FILE}",
                     "resources/slavemodule.txt"):
        if required not in names:
            problems.append(f"{required} is missing from the FMU")
    return problems
