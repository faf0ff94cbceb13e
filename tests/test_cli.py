"""The command line is a thin layer: its numbers are the library's, its errors name the input."""

import json

import pytest

from constitutive import model
from constitutive.params import GLASS_BEADS
from granular_rheology.cli import main


def test_law_json_reproduces_the_library(capsys):
    assert main(["law", "--json", "--shear-rate", "2.5", "--pressure", "300"]) == 0
    row = json.loads(capsys.readouterr().out)["rows"][0]
    state = model.evaluate(GLASS_BEADS, 2.5, 300.0)
    assert row["mu"] == state.mu and row["shear_stress"] == state.shear_stress


def test_law_bad_input_is_a_clear_error(capsys):
    assert main(["law", "--pressure", "-5"]) == 2
    assert "pressure" in capsys.readouterr().err


def test_calibrate_csv_writes_the_parameter_file(tmp_path, capsys):
    data = tmp_path / "d.csv"
    rows = ["I,mu"] + [f"{i},{float(model.laws.mu_I(i, 0.38, 0.64, 0.28))}" for i in
                       (1e-4, 1e-3, 1e-2, 0.05, 0.1, 0.3, 1.0, 3.0)]
    data.write_text("\n".join(rows))
    assert main(["calibrate", str(data), "--out", str(tmp_path / "o"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["values"]["I0"] == pytest.approx(0.28, rel=1e-6)
    assert (tmp_path / "o" / "calibrated_parameters.json").is_file()


def test_calibrate_missing_file_is_a_clear_error(tmp_path, capsys):
    assert main(["calibrate", str(tmp_path / "nope.csv"), "--out", str(tmp_path / "o")]) == 2
    assert "nope.csv" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
