"""Tables and report sections written by ``antenna-drake reproduce``.

A :class:`Table` is written both as CSV (for scripts) and Markdown (for the
report). Every table carries a provenance note: which numbers are given by
the paper, assumed by the project, fitted to paper data, or predicted.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from pathlib import Path

from antenna_drake.outputs.files import atomic_write_text
from antenna_drake.plots.common import save_png


def _fmt(v, digits: int = 5) -> str:
    if isinstance(v, str):
        return v
    if v is None:
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    try:
        x = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(x):
        return "n/a"
    return f"{x:.{digits}g}"


@dataclasses.dataclass
class Table:
    """A small table: column names, rows of values, a title and a provenance note."""

    name: str
    title: str
    columns: list[str]
    rows: list[list]
    note: str = ""
    digits: int = 5

    def to_csv(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns)
        for r in self.rows:
            w.writerow(["" if v is None else (repr(float(v)) if isinstance(v, float) else v) for v in r])
        return buf.getvalue()

    def to_markdown(self) -> str:
        lines = [f"**{self.title}**", "", "| " + " | ".join(self.columns) + " |",
                 "| " + " | ".join("---" for _ in self.columns) + " |"]
        for r in self.rows:
            lines.append("| " + " | ".join(_fmt(v, self.digits) for v in r) + " |")
        if self.note:
            lines += ["", self.note]
        return "\n".join(lines) + "\n"

    def write(self, folder: Path) -> list[Path]:
        folder = Path(folder)
        return [atomic_write_text(folder / f"{self.name}.csv", self.to_csv()),
                atomic_write_text(folder / f"{self.name}.md", self.to_markdown())]


def percent_difference(ours: float, paper: float) -> float:
    """100 (ours - paper) / paper; NaN where the paper has no value."""
    if paper is None or (isinstance(paper, float) and math.isnan(paper)) or paper == 0:
        return float("nan")
    return 100.0 * (float(ours) - float(paper)) / float(paper)


@dataclasses.dataclass
class Section:
    """One study's part of the report: text, tables and figures (matplotlib)."""

    title: str
    text: str = ""
    tables: list[Table] = dataclasses.field(default_factory=list)
    figures: dict = dataclasses.field(default_factory=dict)  # file stem -> matplotlib Figure
    summary: dict = dataclasses.field(default_factory=dict)  # JSON-ready key numbers

    def write(self, folder: Path, dpi: int = 110) -> list[Path]:
        """Write tables (CSV + Markdown) and figures (PNG, closed afterwards); return the paths written."""
        paths: list[Path] = []
        for t in self.tables:
            paths += t.write(folder)
        for stem, fig in self.figures.items():
            paths.append(save_png(fig, Path(folder) / f"{stem}.png", dpi=dpi))
        return paths

    def to_markdown(self) -> str:
        out = [f"## {self.title}", ""]
        if self.text:
            out += [self.text.strip(), ""]
        for t in self.tables:
            out += [t.to_markdown(), f"(`{t.name}.csv`, `{t.name}.md`)", ""]
        for stem in self.figures:
            out += [f"![{stem}]({stem}.png)", ""]
        return "\n".join(out)
