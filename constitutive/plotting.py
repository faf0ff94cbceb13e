"""The one place where the toolkit's figures meet matplotlib: a headless backend, and saving.

Figures are written as files (PNG by default) and closed, so that long sweeps and servers do not
accumulate open figures. matplotlib is imported only when a figure is drawn.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

DPI = 110  #: resolution of every figure the toolkit writes


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig: Any, path: str | Path) -> Path:
    """Lay out, write and close ``fig``; return the path written."""
    out = Path(path)
    fig.tight_layout()
    fig.savefig(out, dpi=DPI)
    pyplot().close(fig)
    return out
