"""Optional on-disk cache of solved correlators, keyed by a hash of every input.

Enabled by a ``cache_dir`` argument or the environment variable ``GRANULAR_RHEOLOGY_CACHE``.
Each entry is one ``.npz`` file holding ``t`` and ``phi``; the key is the SHA-256 of the
equation coefficients, the canonical kernel form, the solver parameters, a format version, the
package version and a hash of the solver's source files (:data:`SOLVER_SOURCES`), so any change
of input *or of the numerics* gives a new entry and a user never reads results of older code.
Writes go through a temporary file and a rename, so parallel workers never read half-written
entries.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

ENV_VAR = "GRANULAR_RHEOLOGY_CACHE"
_FORMAT = "mct-correlator-v1"

#: Modules of :mod:`constitutive.mct` whose source decides the numbers of a cached correlator.
SOLVER_SOURCES = ("time_doubling.py", "kernels.py", "equation.py", "correlator.py", "cache.py")


def package_version() -> str:
    """The installed distribution's version (``constitutive.__version__``)."""
    from constitutive import __version__

    return __version__


@functools.lru_cache(maxsize=1)
def solver_source_hash() -> str:
    """SHA-256 of the solver's source files (:data:`SOLVER_SOURCES`), read once per process."""
    h = hashlib.sha256()
    here = Path(__file__).resolve().parent
    for name in SOLVER_SOURCES:
        h.update(name.encode())
        h.update((here / name).read_bytes())
    return h.hexdigest()


def cache_directory(cache_dir: str | os.PathLike[str] | None) -> Path | None:
    """The directory to use: the argument, else ``$GRANULAR_RHEOLOGY_CACHE``, else None (off)."""
    d = cache_dir if cache_dir is not None else os.environ.get(ENV_VAR)
    return Path(d) if d else None


def cache_key(payload: dict[str, object]) -> str:
    """SHA-256 of the JSON of ``payload`` (floats written with ``repr`` precision), the format,
    the package version and the solver's source hash."""
    stamp = {"format": _FORMAT, "version": package_version(), "source": solver_source_hash()}
    text = json.dumps({**stamp, "payload": payload}, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def load(directory: Path, key: str) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """The cached ``(t, phi)`` or None."""
    path = directory / f"{key}.npz"
    if not path.exists():
        return None
    try:
        with np.load(path) as data:
            return np.array(data["t"]), np.array(data["phi"])
    except (OSError, KeyError, ValueError):
        return None


def store(directory: Path, key: str, t: NDArray[np.float64], phi: NDArray[np.float64]) -> None:
    """Write an entry atomically."""
    directory.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=directory, suffix=".npz.tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, t=t, phi=phi)
        os.replace(tmp, directory / f"{key}.npz")
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
