"""The README's Python examples are executable documentation: they run as written."""

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```python\n(.*?)\n```", (ROOT / "README.md").read_text(), flags=re.S)


def test_readme_has_python_examples():
    assert len(BLOCKS) >= 4


def test_readme_examples_run_in_order(tmp_path, monkeypatch):
    from fmu_build import build_fmu

    monkeypatch.chdir(tmp_path)
    build_fmu(None, tmp_path)  # the FMU examples use ./GranularRheology.fmu
    (tmp_path / "data.csv").write_text(
        "I,mu\n" + "\n".join(f"{i},{0.38 + 0.26 * i / (i + 0.28)}" for i in (1e-3, 1e-2, 0.1, 0.3, 1, 3))
    )
    namespace: dict = {}
    for k, block in enumerate(BLOCKS):
        if "libcosimpy" in block:
            pytest.importorskip("libcosimpy")
        exec(compile(block, f"README.md python block {k + 1}", "exec"), namespace)  # noqa: S102
    assert (tmp_path / "fit" / "calibrated_parameters.json").is_file()
    assert os.path.isfile("my_law.json")
