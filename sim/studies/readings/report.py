"""The readings study as text: every reading ranked by its distance to the paper."""
from __future__ import annotations

from armctl.base.words import plural
from sim.controllers import title as controller_title
from sim.core.scenarios import CASE_NAMES as CASE_ORDER
from sim.studies.common.tables import NOISE_RTOL, column_nums, grid, num
from sim.studies.paper.report import DISTANCE_HEADER, DISTANCE_NOTE, distance_cells

__all__ = ["format_search", "format_search_spans", "format_search_energy", "format_search_floor",
           "write_figures"]


def _reading_row(rank: int, r: dict) -> list[str]:
    return [str(rank), r["gravity"], r["variant"], f"{r['horizon']:g}", *distance_cells(r["distance"])]


def format_search(data: dict) -> str:
    """What ``sim.readings`` prints: the closest readings per controller (beside the paper
    as printed at the shortest horizon), the claims' verdicts under every reading, and the
    gravity floor per convention."""
    config = data["config"]
    horizons = config["horizons"]
    lines = [f"Reading search on {config['model']}: {len(data['readings'])} (controller, reading) "
             f"pairs from {plural(config['runs_simulated'], 'run')} of {max(horizons):g} s, dt = "
             f"{config['dt']:g} s, horizons {', '.join(f'{h:g}' for h in horizons)} s",
             f"Distance: {DISTANCE_NOTE}"]
    header = ["rank", "gravity", "reading", "T (s)", *DISTANCE_HEADER]
    for ctl, top in data["closest"].items():
        base = next((r for r in data["readings"] if r["controller"] == ctl and r["variant"] == "paper"
                     and r["gravity"] == "as-printed" and r["horizon"] == min(horizons)), None)
        rows = [_reading_row(k + 1, r) for k, r in enumerate(top)]
        if base is not None:
            rows.append(["ref", *_reading_row(0, base)[1:]])
        lines.append(f"\nThe {len(top)} closest readings - {controller_title(ctl)} (ref: as printed, "
                     f"{min(horizons):g} s)\n" + grid(header, rows))
    claims = data["claims"]
    rows = [[cid, *[str(counts[v]) for v in counts]] for cid, counts in claims["verdicts"].items()]
    verdicts = list(next(iter(claims["verdicts"].values())))
    lines.append(f"\nClaims under every reading ({claims['readings']} readings: gravity x every "
                 "subset of the readings x horizon)\n" + grid(["claim", *verdicts], rows))
    gravities = list(next(iter(claims["by_gravity"].values())))
    rows = [[cid, *[f"{per[g]['reproduced']}/{per[g]['partly reproduced']}" for g in gravities]]
            for cid, per in claims["by_gravity"].items()]
    lines.append("reproduced/partly reproduced per gravity convention\n" + grid(["claim", *gravities], rows))
    for cid, examples in claims["examples"].items():
        for verdict, labels in examples.items():
            lines.append(f"  {cid} {verdict}, e.g. under " + ", ".join(labels))
    lines.append("\n" + format_search_spans(data))
    lines.append("\n" + format_search_energy(data))
    lines.append("\n" + format_search_floor(data))
    return "\n".join(lines)


def format_search_spans(data: dict) -> str:
    """The paper's values that no searched reading gives: outside the range of ours over
    every reading and horizon (``undefined``: readings where ours does not exist)."""
    rows, total, outside = [], 0, 0
    for ctl, spans in data["spans"].items():
        for row in spans:
            total += 1
            if row["outside"]:
                outside += 1
                rows.append([controller_title(ctl), row["key"], num(row["paper"]),
                             f"{num(row['min'])} .. {num(row['max'])}", str(row["undefined"])])
    return (f"The paper's values outside the range of every reading: {outside} of {total} "
            "(step values of Case I, MSE and ECI per case and link)\n"
            + grid(["controller", "value", "paper", "ours: min .. max", "undefined"], rows))


def format_search_energy(data: dict) -> str:
    """Total ECI per controller and gravity convention: ours over every reading and horizon
    (min .. max) per case, beside the paper's Appendix IV."""
    paper = data.get("paper_eci_total", {})
    rows = []
    for ctl, per_gravity in data["eci_ranges"].items():
        cases = sorted({c for spans in per_gravity.values() for c in spans}, key=CASE_ORDER.index)
        for gravity, spans in per_gravity.items():
            rows.append([controller_title(ctl), gravity,
                         *[f"{num(spans[c][0])} .. {num(spans[c][1])}" if c in spans else "-" for c in cases]])
        if ctl in paper:
            rows.append([controller_title(ctl), "paper", *[num(paper[ctl].get(c)) for c in cases]])
    return ("Total ECI (N^2 m^2 s), ours over every reading and horizon of a convention, and "
            "the paper's\n" + grid(["controller", "gravity", *[f"case {c}" for c in CASE_ORDER]], rows))


def format_search_floor(data: dict) -> str:
    """The gravity floor ``int G(q_r)^2 dt`` summed over the joints, per convention and case,
    at the shortest and the longest horizon, and its growth per second between them."""
    horizons = data["config"]["horizons"]
    first, last = f"{min(horizons):g}", f"{max(horizons):g}"
    keys, values = [], []
    for gravity, per_case in data["gravity_reference_eci"].items():
        for case, by_t in per_case.items():
            a, b = sum(by_t[first]), sum(by_t[last])
            slope = (b - a) / (max(horizons) - min(horizons)) if max(horizons) > min(horizons) else None
            keys.append([gravity, case])
            values.append([a, b, slope])
    columns = [column_nums(col) for col in zip(*values)]
    rows = [[*key, *cells] for key, cells in zip(keys, zip(*columns))]
    return (f"Gravity floor int G(q_r(t))^2 dt, summed over the joints (N^2 m^2 s; grid "
            f"{data['config']['gravity_floor_dt']:g} s; 0: below {NOISE_RTOL:g} of the column's "
            "largest, rounding noise)\n"
            + grid(["gravity", "case", f"T = {first} s", f"T = {last} s", "per s"], rows))


def write_figures(out, data: dict) -> list[str]:
    """The distance figure of the search's ``data``; its file name."""
    from sim.studies.readings.figures import write_search_figure

    return [write_search_figure(out, data)]
