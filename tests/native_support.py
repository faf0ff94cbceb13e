"""Helpers of the native-FMU tests: compile a C program against the FMU's sources, extract an FMU."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest


def c_compiler() -> str:
    """The system C compiler (the test is skipped without one)."""
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    pytest.skip("no system C compiler (cc, gcc or clang) on the PATH")
    raise AssertionError  # unreachable


def extract(fmu: Path, into: Path) -> Path:
    """Unzip ``fmu`` into the folder ``into`` (created) and return it."""
    into.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(into)
    return into


def compile_program(source: str, out: Path, *, sources: Path | None = None, extra: tuple[str, ...] = (),
                    libs: tuple[str, ...] = ("-lm",)) -> Path:
    """Compile the C program text ``source`` (with the FMU's ``sources`` folder on the include path
    and ``extra`` files) into the executable ``out``."""
    main = out.with_suffix(".c")
    main.write_text(source, encoding="utf-8")
    command = [c_compiler(), "-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Werror", str(main), *extra]
    if sources is not None:
        command.append(f"-I{sources}")
    done = subprocess.run([*command, "-o", str(out), *libs], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    return out
