"""The robustness study as text and figures."""
from __future__ import annotations

from pathlib import Path

from sim.studies.common.tables import grid, num

__all__ = ["format_table", "write_figures"]


def format_table(rows: list[dict]) -> str:
    """Median [5 %, 95 %] per controller and case."""
    keys = [k for k in rows[0] if isinstance(rows[0][k], dict)] if rows else []
    body = []
    for r in rows:
        cells = [f"{num(r[k]['median'], 3)} [{num(r[k]['p5'], 3)}, {num(r[k]['p95'], 3)}]"
                 if k in r else "-" for k in keys]
        body.append([r["case"], r["controller"], f"{r['diverged']}/{r['samples']}", *cells])
    units = {"eci_total": "ECI (N^2m^2s)", "max_error": "max |e| after T/2 (rad)",
             "tv_rate": "TV(u)/s (N m/s)", "sign_change_rate": "sign chg/s",
             "reversal_rate": "reversals/s"}
    header = ["Case", "Controller", "diverged", *[units.get(k, k.replace("mse_", "MSE ") + " (rad^2)")
                                                  for k in keys]]
    return "Robustness: median [5 %, 95 %] over the samples\n" + grid(header, body)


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
