"""The one place where the toolkit's figures meet matplotlib: a headless backend, and saving.

Figures are written as files (PNG by default) and closed, so that long sweeps and servers do not
accumulate open figures. matplotlib is imported only when a figure is drawn. A figure is written
atomically: into a temporary file beside the target, then renamed over it, so that a reader (or
a second run writing the same file) never sees a partly written image.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from constitutive.atomic import atomic_write

DPI = 110  #: resolution of every figure the toolkit writes


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig: Any, path: str | Path) -> Path:
    """Lay out, write (atomically, module docstring) and close ``fig``; return the path written.

    The format follows the file name's suffix (``.png``, ``.pdf``, ``.svg``, ...).
    """
    out = Path(path)
    fmt = out.suffix.lstrip(".").lower() or "png"
    try:
        fig.tight_layout()
        atomic_write(out, lambda fh: fig.savefig(fh, dpi=DPI, format=fmt), binary=True)
    finally:
        pyplot().close(fig)
    return out
