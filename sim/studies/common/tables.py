"""Text tables: numbers to text, aligned grids, titled tables and sections of them.

:class:`Table` and :class:`Section` hold what the studies print (``text()``) and what the
report page renders as HTML (:mod:`sim.studies.paper.report_page`).
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["num", "grid", "Cell", "Table", "Section"]


def num(value, digits: int = 4) -> str:
    if value is None:
        return "-"
    if value != 0 and (abs(value) < 1e-3 or abs(value) >= 1e5):
        return f"{value:.3g}"
    return f"{value:.{digits}g}"


@dataclass(frozen=True)
class Cell:
    """A table entry: our value and, where the paper is shown, the paper's (text)."""

    ours: str
    paper: str | None = None

    def __str__(self) -> str:
        return self.ours if self.paper is None else f"{self.ours} ({self.paper})"


def grid(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    line = lambda cells: "  ".join(c.ljust(w) for c, w in zip(cells, widths)).rstrip()
    return "\n".join([line(header), line(["-" * w for w in widths]), *map(line, rows)])


@dataclass(frozen=True)
class Table:
    """A titled table; each row's cells are text or :class:`Cell` s."""

    title: str
    header: list[str]
    rows: list[list]
    note: str | None = None

    def text(self) -> str:
        body = f"{self.title}\n" + grid(self.header, [[str(c) for c in row] for row in self.rows])
        return body if self.note is None else f"{body}\n{self.note}"


@dataclass(frozen=True)
class Section:
    """Tables under one heading (None: the tables' own titles suffice)."""

    heading: str | None
    tables: list[Table]

    def text(self) -> str:
        body = "\n\n".join(t.text() for t in self.tables)
        return body if self.heading is None else f"{self.heading}\n{body}"
