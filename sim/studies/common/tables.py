"""Text tables: numbers to text, aligned grids, titled tables and sections of them.

:class:`Table` and :class:`Section` hold what the studies print (``text()``) and what the
report page renders as HTML (:mod:`sim.studies.paper.report_page`).
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["num", "column_nums", "NOISE_RTOL", "grid", "Cell", "Table", "Section"]

#: A value below this fraction of its column's largest magnitude is rounding noise, shown as 0
NOISE_RTOL = 1e-9


def num(value, digits: int = 4) -> str:
    if value is None:
        return "-"
    if value != 0 and (abs(value) < 1e-3 or abs(value) >= 1e5):
        return f"{value:.3g}"
    return f"{value:.{digits}g}"


def column_nums(values, digits: int = 4, rtol: float = NOISE_RTOL, scale: float | None = None
                ) -> list[str]:
    """A column's values as :func:`num` text; one whose magnitude is at most ``rtol`` times
    ``scale`` is rounding noise and shown as ``0`` (``|v| <= rtol scale``). ``scale`` is by
    default the column's largest magnitude; a table of one unit passes its own.

    >>> column_nums([3.25e-09, 94.75, 94.75]), column_nums([2e-3, 5e-3]), column_nums([None, 0.0])
    (['0', '94.75', '94.75'], ['0.002', '0.005'], ['-', '0'])
    """
    if scale is None:
        scale = max((abs(v) for v in values if v is not None), default=0.0)
    return [num(0.0 if v is not None and abs(v) <= rtol * scale else v, digits) for v in values]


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
