"""The demo's report: a Markdown file with PNG figures and a table of every number and its origin."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from granular_rheology.outputs import atomic_write_text

ORIGINS = ("input", "fitted", "predicted", "measured")


@dataclass(frozen=True)
class Number:
    """One reported number: what it is, its value, unit, origin and where it comes from."""

    name: str
    value: float | str
    unit: str
    origin: str  #: one of ORIGINS
    source: str

    def __post_init__(self) -> None:
        if self.origin not in ORIGINS:
            raise ValueError(f"origin must be one of {ORIGINS}, got {self.origin!r}")


@dataclass
class Report:
    """Sections of text and figures, and the numbers table, written by :meth:`write`."""

    title: str
    sections: list[tuple[str, str, list[tuple[str, str]]]] = field(default_factory=list)
    numbers: list[Number] = field(default_factory=list)

    def section(self, heading: str, text: str, figures: list[tuple[str, str]] | None = None) -> None:
        """Add a section: heading, Markdown text, and (file name, caption) of its figures."""
        self.sections.append((heading, text, figures or []))

    def number(self, name: str, value: float | str, unit: str, origin: str, source: str) -> None:
        """Add a row to the numbers table."""
        self.numbers.append(Number(name, value, unit, origin, source))

    @property
    def figures(self) -> list[str]:
        """File names of every figure in the report."""
        return [f for _, _, figs in self.sections for f, _ in figs]

    def markdown(self) -> str:
        """The report's Markdown text."""
        out = [f"# {self.title}", ""]
        for heading, text, figs in self.sections:
            out += [f"## {heading}", "", text.strip(), ""]
            for name, caption in figs:
                out += [f"![{caption}]({name})", "", f"*{caption}*", ""]
        out += ["## Numbers", "", "| quantity | value | unit | origin | from |",
                "| --- | --- | --- | --- | --- |"]
        for n in self.numbers:
            out.append(f"| {n.name} | {_fmt(n.value)} | {n.unit} | {n.origin} | {n.source} |")
        out.append("")
        return "\n".join(out)

    def write(self, directory: str | Path) -> Path:
        """Write ``report.md`` into ``directory`` atomically (the figures must already be there)."""
        d = Path(directory)
        missing = [f for f in self.figures if not (d / f).is_file()]
        if missing:
            raise ValueError(f"report figures missing in {d}: {missing}")
        return atomic_write_text(d / "report.md", self.markdown())


def _fmt(v: float | str) -> str:
    if isinstance(v, str):
        return v
    if v == 0.0 or not math.isfinite(v):
        return str(v)
    return f"{v:.6g}" if 1e-3 <= abs(v) < 1e5 else f"{v:.4e}"
