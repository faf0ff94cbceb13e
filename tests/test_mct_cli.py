"""``granular-rheology mct``: a thin layer that writes what the library computes."""

from __future__ import annotations

import csv
import json

import pytest

from constitutive import mct
from granular_rheology.cli import main


def test_state_writes_csv_json_and_plot(tmp_path, capsys):
    out, png = tmp_path / "phi.csv", tmp_path / "phi.png"
    rc = main(
        [
            "mct",
            "state",
            "--phi",
            "0.5",
            "--pe",
            "1e-4",
            "--out",
            str(out),
            "--json",
            "--plot",
            str(png),
        ]
    )
    assert rc == 0
    info = json.loads(capsys.readouterr().out)  # --json prints on stdout
    sigma, pressure = mct.ITTModel().stress_pressure(0.5, 0.85, 1e-4)
    assert info["sigma"] == pytest.approx(sigma) and info["mu"] == pytest.approx(sigma / pressure)
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["t", "phi"] and float(rows[1][1]) == 1.0
    assert png.stat().st_size > 1000


def test_flow_curve_csv_matches_library(tmp_path):
    out = tmp_path / "fc.csv"
    assert (
        main(
            [
                "mct",
                "flow-curve",
                "--phi",
                "0.55",
                "--n",
                "3",
                "--pe-min",
                "1e-6",
                "--pe-max",
                "1e-4",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    rows = list(csv.DictReader(out.open()))
    fc = mct.flow_curve(0.55, 0.85, [1e-6, 1e-5, 1e-4], t_max=1e12)
    assert [float(r["mu"]) for r in rows] == pytest.approx(list(fc.mu))


def test_bad_input_gives_exit_status_3_and_names_it(capsys):
    assert main(["mct", "state", "--phi", "0.9"]) == 3
    assert "phi" in capsys.readouterr().err
