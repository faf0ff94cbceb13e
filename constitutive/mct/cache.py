"""Optional on-disk cache of solved correlators, keyed by a hash of every input.

Enabled by a ``cache_dir`` argument or the environment variable ``GRANULAR_RHEOLOGY_CACHE``.
Each entry is one ``.npz`` file holding ``t`` and ``phi``; the key is the SHA-256 of the
equation coefficients, the canonical kernel form, the solver parameters and a format version,
so any change of input gives a new entry. Writes go through a temporary file and a rename, so
parallel workers never read half-written entries.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

ENV_VAR = "GRANULAR_RHEOLOGY_CACHE"
_FORMAT = "mct-correlator-v1"


def cache_directory(cache_dir: str | os.PathLike[str] | None) -> Path | None:
    """The directory to use: the argument, else ``$GRANULAR_RHEOLOGY_CACHE``, else None (off)."""
    d = cache_dir if cache_dir is not None else os.environ.get(ENV_VAR)
    return Path(d) if d else None


def cache_key(payload: dict[str, object]) -> str:
    """SHA-256 of the JSON of ``payload`` (floats written with ``repr`` precision)."""
    text = json.dumps({"format": _FORMAT, **payload}, sort_keys=True, default=repr)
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
