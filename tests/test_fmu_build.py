"""The built FMU: accepted by FMPy's validation, units declared, complete model description, CLI."""

from __future__ import annotations

import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest
from fmpy import read_model_description
from fmpy.util import fmu_info
from fmpy.validation import validate_fmu

from constitutive.params import BOYER_SUSPENSION, GLASS_BEADS
from fmu_build import build_fmu, validate
from fmu_build.build import UNITS, slave_module_name
from fmu_build.slave import INPUTS, OUTPUTS, PARAMETERS, VARIABLES
from granular_rheology.cli import main

#: Values whose 16-digit rendering (pythonfmu's) would not read back as the same double.
ODD = GLASS_BEADS.replace(mu1=0.1 + 0.2, mu2=0.7000000000000001, I0=1 / 3, name="odd")


@pytest.fixture(scope="module")
def fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_fmu(out_dir=tmp_path_factory.mktemp("fmu"))


def _xml(fmu: Path) -> ET.Element:
    with zipfile.ZipFile(fmu) as zf:
        return ET.fromstring(zf.read("modelDescription.xml"))


def test_fmpy_validation_reports_nothing(fmu: Path) -> None:
    assert validate_fmu(str(fmu)) == []


def test_own_validation_reports_nothing(fmu: Path) -> None:
    assert validate(fmu) == []


def test_own_validation_finds_a_missing_unit(fmu: Path, tmp_path: Path) -> None:
    broken = tmp_path / "GranularRheology.fmu"
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'unit="Pa" ', b"", 1)
            dst.writestr(item, data)
    problems = validate(broken)
    assert any("pressure" in p and "unit" in p for p in problems)


def test_fmu_info_lists_the_units_of_inputs_and_outputs(fmu: Path) -> None:
    info = fmu_info(str(fmu))
    rows = {line.split()[0]: line for line in info.splitlines() if line.strip()}
    for var in VARIABLES:
        if var.causality in ("input", "output") and var.unit is not None:
            row = next(r for name, r in rows.items() if var.name.endswith(name.lstrip(".")))
            assert f" {var.unit} " in row, var.name


def test_every_real_variable_has_a_defined_si_unit(fmu: Path) -> None:
    md = read_model_description(str(fmu))
    defined = {u.name: u.baseUnit for u in md.unitDefinitions}
    assert set(defined) == set(UNITS)
    assert (defined["Pa"].kg, defined["Pa"].m, defined["Pa"].s) == (1, -1, -2)
    assert (defined["Pa.s"].kg, defined["Pa.s"].m, defined["Pa.s"].s) == (1, -1, -1)
    assert defined["deg"].rad == 1 and defined["deg"].factor == pytest.approx(0.017453292519943295)
    for v in md.modelVariables:
        if v.type == "Real":
            assert v.unit in defined, v.name


def test_causality_variability_and_initial_are_explicit(fmu: Path) -> None:
    nodes = {n.get("name"): n for n in _xml(fmu).iter("ScalarVariable")}
    assert list(nodes) == [v.name for v in VARIABLES]
    for var in VARIABLES:
        node = nodes[var.name]
        assert (node.get("causality"), node.get("variability"), node.get("initial")) == (
            var.causality, var.variability, var.initial
        ), var.name
    assert nodes["regime"].get("variability") == "discrete"
    assert all(nodes[n].get("variability") == "fixed" for n in PARAMETERS)


def test_outputs_and_calculated_parameters_are_initial_unknowns(fmu: Path) -> None:
    md = read_model_description(str(fmu))
    initial = {u.variable.name for u in md.initialUnknowns}
    assert initial == set(OUTPUTS) | {"delta_S", "delta_D"}
    outputs = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    assert outputs == {name: set(INPUTS) for name in OUTPUTS}


def test_start_values_are_the_parameter_set_exactly(tmp_path: Path) -> None:
    fmu = build_fmu(ODD, tmp_path)
    md = read_model_description(str(fmu))
    starts = {v.name: v.start for v in md.modelVariables}
    for name in PARAMETERS:
        want = getattr(ODD, name)
        assert (starts[name] == want) if name == "law" else (float(starts[name]) == want), name
    for v in md.modelVariables:
        if v.initial == "calculated":
            assert v.start is None, v.name


def test_the_law_package_is_shipped_without_caches(fmu: Path) -> None:
    with zipfile.ZipFile(fmu) as zf:
        names = zf.namelist()
    assert "resources/constitutive/model.py" in names
    assert "resources/parameters.json" in names
    assert not [n for n in names if "__pycache__" in n or "/mct/" in n]


def test_module_name_is_unique_per_parameter_set_and_reproducible() -> None:
    assert slave_module_name(GLASS_BEADS) == slave_module_name(GLASS_BEADS)
    assert slave_module_name(GLASS_BEADS) != slave_module_name(BOYER_SUSPENSION)


def test_the_build_leaves_sys_path_and_sys_modules_clean(tmp_path: Path) -> None:
    path_before = list(sys.path)
    build_fmu(None, tmp_path)
    assert sys.path == path_before
    assert not [m for m in sys.modules if m.startswith(slave_module_name(GLASS_BEADS))]


def test_cli_builds_and_validates_with_a_parameter_file(tmp_path: Path, capsys) -> None:
    params = BOYER_SUSPENSION.save(tmp_path / "boyer.json")
    assert main(["fmu", "build", "--params", str(params), "--out", str(tmp_path / "out")]) == 0
    fmu = Path(capsys.readouterr().out.strip())
    assert fmu == tmp_path / "out" / "GranularRheology.fmu"
    starts = {v.name: v.start for v in read_model_description(str(fmu)).modelVariables}
    assert starts["law"] == "suspension" and float(starts["mu2"]) == BOYER_SUSPENSION.mu2
    assert float(starts["fluid_viscosity"]) == BOYER_SUSPENSION.fluid_viscosity


def test_cli_reports_an_unreadable_parameter_file(tmp_path: Path, capsys) -> None:
    assert main(["fmu", "build", "--params", str(tmp_path / "missing.json"), "--out", str(tmp_path)]) == 4
    assert "missing.json" in capsys.readouterr().err


def test_model_description_carries_the_distribution_version(tmp_path) -> None:
    from fmpy import read_model_description

    import constitutive
    from fmu_build import build_fmu

    md = read_model_description(str(build_fmu(None, tmp_path)))
    assert md.version == constitutive.__version__
