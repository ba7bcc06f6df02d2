"""The robustness study as text and figures."""
from __future__ import annotations

from pathlib import Path

from sim.studies.common.tables import grid, num

__all__ = ["format_table", "write_figures", "WIDTH"]


#: The widest a printed table may be (characters): a terminal's or a log's 100 columns
WIDTH = 100
_UNITS = {"eci_total": "ECI (N^2m^2s)", "max_error": "max |e| after T/2 (rad)",
          "tv_rate": "TV(u)/s (N m/s)", "sign_change_rate": "sign chg/s",
          "reversal_rate": "reversals/s"}


def _heading(key: str) -> str:
    """``mse_link2`` -> ``MSE joint 2 (rad^2)``; the others from :data:`_UNITS`."""
    if key.startswith("mse_link"):
        return f"MSE joint {key[len('mse_link'):]} (rad^2)"
    return _UNITS.get(key, key)


def _chunks(widths: list[int], room: int) -> list[list[int]]:
    """Column indices in groups whose widths (2 spaces apart) fit ``room``, one at least."""
    groups, current, used = [], [], 0
    for i, w in enumerate(widths):
        if current and used + 2 + w > room:
            groups.append(current)
            current, used = [], 0
        current.append(i)
        used += w + 2
    return groups + [current] if current else groups


def format_table(rows: list[dict], width: int = WIDTH) -> str:
    """Median [5 %, 95 %] per controller and case, one column per quantity; the columns
    wrap onto as many tables as they need to fit ``width`` characters, each repeating the
    case, the controller and the diverged count."""
    keys = [k for k in rows[0] if isinstance(rows[0][k], dict)] if rows else []
    lead = [[r["case"], r["controller"], f"{r['diverged']}/{r['samples']}"] for r in rows]
    cells = [[f"{num(r[k]['median'], 3)} [{num(r[k]['p5'], 3)}, {num(r[k]['p95'], 3)}]"
              if k in r else "-" for k in keys] for r in rows]
    head, headings = ["Case", "Controller", "diverged"], [_heading(k) for k in keys]
    lead_width = sum(max(len(x) for x in col) + 2 for col in zip(head, *lead))
    widths = [max(len(x) for x in col) for col in zip(headings, *cells)]
    tables = [grid(head + [headings[i] for i in group],
                   [row + [c[i] for i in group] for row, c in zip(lead, cells)])
              for group in _chunks(widths, width - lead_width)] if keys else [grid(head, lead)]
    return "Robustness: median [5 %, 95 %] over the samples\n" + "\n\n".join(tables)


def write_figures(out: Path, result) -> list[str]:
    """The box plots and, if the sweep ran, the boundary-layer figure; their file names."""
    from sim.studies.common.figures import write_phi_figure
    from sim.studies.robustness.figures import write_robustness_figure
    from sim.studies.robustness.run import quantity

    data = result.as_json()
    records = result.records
    names = [write_robustness_figure(
        out, data, lambda ctl, case, key: quantity(records.field(ctl, case), key))]
    if result.phi_sweep is not None:
        names.append(write_phi_figure(out, result.phi_sweep))
    return names
