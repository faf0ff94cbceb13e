"""Packaging as users expect (issue 13): typed packages, addresses, keywords, supported Pythons,
and every third-party import of the packages declared as a dependency."""

import ast
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("constitutive", "continuum", "fmu_build", "granular_rheology")
META = tomllib.loads((ROOT / "pyproject.toml").read_text())
PROJECT = META["project"]


def test_every_package_is_marked_typed_and_ships_the_marker():
    for pkg in PACKAGES:
        assert (ROOT / pkg / "py.typed").is_file(), pkg
    assert "py.typed" in META["tool"]["setuptools"]["package-data"]["*"]
    assert "Typing :: Typed" in PROJECT["classifiers"]


def test_metadata_has_addresses_keywords_and_python_versions():
    assert {"Homepage", "Repository", "Issues"} <= set(PROJECT["urls"])
    assert len(PROJECT["keywords"]) >= 5
    for version in ("3.11", "3.12", "3.13"):
        assert f"Programming Language :: Python :: {version}" in PROJECT["classifiers"]
    assert PROJECT["requires-python"] == ">=3.11"


def _imported_roots(pkg):
    roots = set()
    for path in (ROOT / pkg).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                roots |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                roots.add(node.module.split(".")[0])
    return roots


def test_every_third_party_import_is_a_declared_dependency():
    extras = [d for extra, deps in PROJECT["optional-dependencies"].items() if extra != "test" for d in deps]
    declared = {d.split(">")[0].split("=")[0].split("[")[0].strip().lower().replace("-", "_")
                for d in PROJECT["dependencies"] + extras}
    import_names = {"skfem": "scikit_fem"}
    used = set().union(*(_imported_roots(p) for p in PACKAGES))
    third_party = {m for m in used if m not in sys.stdlib_module_names and m not in PACKAGES}
    undeclared = {m for m in third_party if import_names.get(m, m).lower() not in declared}
    assert not undeclared, f"imported but not in pyproject.toml dependencies: {sorted(undeclared)}"
