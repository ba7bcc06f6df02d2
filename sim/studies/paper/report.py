"""Tables in the paper's layout, computed from a results dict (never from runs).

:func:`table2`, :func:`appendix_iii`, :func:`appendix_iv` and :func:`gravity_floor` give
:class:`Section` s of :class:`Table` s whose cells hold our value beside the paper's; the
``format_*`` functions print them as text, :mod:`sim.studies.paper.report_page` as HTML.
"""
from __future__ import annotations

import textwrap

from armctl.base.words import listing, plural
from sim.controllers import title as controller_title
from sim.studies.common.tables import (
    NOISE_RTOL,
    Cell,
    Section,
    Table,
    column_nums,
    grid,
    num,
)

__all__ = ["table2", "appendix_iii", "appendix_iv", "gravity_floor", "format_table2",
           "format_appendix_iii", "format_appendix_iv", "format_claims", "format_closest",
           "format_errors", "format_gravity_floor", "format_study", "distance_cells",
           "DISTANCE_HEADER", "DISTANCE_NOTE", "UNSETTLED"]
STEP_COLUMNS = [("rise_time", "t_r (s)"), ("settling_time", "t_s (s)"), ("overshoot", "os (%)"),
                ("undershoot", "us (%)"), ("steady_state_error", "e_ss (rad)")]


def _pair(ours, paper, show_paper: bool = True) -> Cell:
    return Cell(num(ours), num(paper) if show_paper else None)


def _paper(results: dict) -> dict:
    """The paper's tables, or empty ones when the model is not the paper's 2-link arm."""
    return results["paper"] or {"step": {"I": {}}, "mse": {}, "eci": {}, "eci_total": {}}


def _suffix(results: dict) -> str:
    return "ours (paper)" if results["paper"] else "ours (the paper's arm has 2 links: no paper values)"


def _runs(results: dict, reading: str) -> dict:
    return {(r["case"], r["controller"]): r for r in results["runs"] if r["variant"] == reading}


def _ctl_order(results: dict) -> list[str]:
    return list(results["config"]["controllers"])


def _n_links(results: dict) -> int:
    return len(next((r["mse"] for r in results["runs"] if r["mse"]), [0, 0]))


#: Marks an e_ss of a link that has not settled within the horizon.
UNSETTLED = "*"


def _step_cells(ours: dict, ref: dict, show: bool) -> list[Cell]:
    """One row of Table 2; an e_ss of a link that has not settled is marked :data:`UNSETTLED`."""
    cells = []
    for key, _ in STEP_COLUMNS:
        cell = _pair(ours.get(key), ref.get(key), show)
        if key == "steady_state_error" and ours and ours.get("settling_time") is None:
            cell = Cell(cell.ours + UNSETTLED, cell.paper)
        cells.append(cell)
    return cells


def table2(results: dict, reading: str) -> Section:
    """Table 2 (a) link 1, (b) link 2, ... of Case I: ours (paper); "-" where the paper has
    none; an e_ss of a link that has not settled within the horizon is marked."""
    runs, paper = _runs(results, reading), _paper(results)["step"]["I"]
    show = bool(results["paper"])
    tables, unsettled = [], False
    for i in range(_n_links(results)):
        label, link = "abcdefgh"[i], f"link{i + 1}"
        rows = []
        for ctl in _ctl_order(results):
            r = runs.get(("I", ctl))
            if r is None:
                continue
            ours = (r["step"] or {}).get(link) or {}
            cells = ["diverged"] * len(STEP_COLUMNS) if r["error"] else \
                _step_cells(ours, paper.get(link, {}).get(ctl, {}), show)
            unsettled |= any(UNSETTLED in str(c) for c in cells)
            rows.append([controller_title(ctl), *cells])
        if rows:
            tables.append(Table(f"Table 2({label}): Case I, {link.replace('link', 'Link ')} "
                                f"- {_suffix(results)}", ["Controller", *[h for _, h in STEP_COLUMNS]],
                                rows))
    if unsettled:
        last = tables[-1]
        tables[-1] = Table(last.title, last.header, last.rows,
                           f"{UNSETTLED} not settled within {results['config']['duration']:g} s: "
                           "e_ss is the mean error of the last 0.5 s, a transient value, not a "
                           "steady state")
    return Section(None, tables)


def format_table2(results: dict, reading: str) -> str:
    section = table2(results, reading)
    if section.tables:
        return section.text()
    source = results["config"].get("scenario_file")
    return (f"Table 2 (the step responses of Case I): no Case I among the cases of {source}"
            if source else "Table 2: Case I not run")


#: More joints than this, without the paper's values beside ours: joints as rows, laws as
#: columns, so that a table fits 100 columns for any arm
JOINT_COLUMNS = 2


def _per_case_by_joint(results: dict, reading: str, key: str, title: str, total: bool) -> Section:
    """:func:`_per_case` with a row per joint (and a total row) and a column per law."""
    runs, n = _runs(results, reading), _n_links(results)
    unit = "N^2 m^2 s" if key == "eci" else "rad^2"
    tables = []
    for case in results["config"]["cases"]:
        laws = [ctl for ctl in _ctl_order(results) if (case, ctl) in runs]
        if not laws:
            continue
        column = {ctl: (["diverged"] * (n + total) if runs[(case, ctl)]["error"] else
                        [num(v) for v in runs[(case, ctl)][key]]
                        + ([num(runs[(case, ctl)]["eci_total"])] if total else []))
                  for ctl in laws}
        rows = [[f"joint {i + 1}", *[column[ctl][i] for ctl in laws]] for i in range(n)]
        if total:
            rows.append(["total", *[column[ctl][n] for ctl in laws]])
        tables.append(Table(f"Case {case} ({key.upper()}, {unit}):",
                            ["", *[controller_title(ctl) for ctl in laws]], rows))
    return Section(f"{title} - {_suffix(results)}", tables)


def _per_case(results: dict, reading: str, key: str, title: str, total: bool) -> Section:
    if _n_links(results) > JOINT_COLUMNS and not results["paper"]:
        return _per_case_by_joint(results, reading, key, title, total)
    runs, paper = _runs(results, reading), _paper(results)[key]
    show = bool(results["paper"])
    tables = []
    for case in results["config"]["cases"]:
        rows = []
        for ctl in _ctl_order(results):
            r = runs.get((case, ctl))
            if r is None:
                continue
            n = _n_links(results)
            ref = list(paper.get(case, {}).get(ctl, [])) + [None] * n
            if r["error"]:
                rows.append([controller_title(ctl)] + ["diverged"] * (n + 1 if total else n))
                continue
            cells = [_pair(r[key][i], ref[i], show) for i in range(n)]
            if total:
                cells.append(_pair(r["eci_total"],
                                   _paper(results)["eci_total"].get(case, {}).get(ctl), show))
            rows.append([controller_title(ctl), *cells])
        n = _n_links(results)
        header = ["Controller", *[f"Link {i + 1}" for i in range(n)], "Total"] if total else \
            ["Controller", *[f"MSE{i + 1} (rad^2)" for i in range(n)]]
        tables.append(Table(f"Case {case}:", header, rows))
    return Section(f"{title} - {_suffix(results)}", tables)


def appendix_iii(results: dict, reading: str) -> Section:
    return _per_case(results, reading, "mse", "Appendix III: MSE, eq. (33)", total=False)


def appendix_iv(results: dict, reading: str) -> Section:
    return _per_case(results, reading, "eci", "Appendix IV: ECI = int u^2 dt (N^2 m^2 s)",
                     total=True)


def format_appendix_iii(results: dict, reading: str) -> str:
    return appendix_iii(results, reading).text()


def format_appendix_iv(results: dict, reading: str) -> str:
    return appendix_iv(results, reading).text()


def _item_cell(item: dict) -> str:
    """``value status (margin)``, e.g. ``85.9 holds (+0.909)`` or ``>= 42.3 undetermined``."""
    value = "-" if item["value"] is None else f"{item['bound']} {num(item['value'], 3)}".strip()
    margin = "" if item["margin"] is None or item["status"] == "undetermined" else \
        f" ({item['margin']:+.3g})"
    return f"{value} {item['status']}{margin}" + (" [*]" if item["note"] else "")


def _wrapped(label: str, text: str) -> list[str]:
    return textwrap.wrap(text, 100, initial_indent=f"  {label:<10} ", subsequent_indent=" " * 13)


def format_claims(claims: list[dict]) -> str:
    """One block per claim: claim, scope, criterion, then each item on our runs and on the
    paper's own tables, with notes; the verdict heads the block."""
    if not claims:
        return "No claims"
    horizon = claims[0].get("horizon")
    lines = [f"Claims of the paper (second edition) - reading {claims[0]['variant']}"
             + (f", {horizon:g} s" if horizon else ""),
             "Each item holds, fails or is undetermined; a margin is > 0 on the side where it "
             "holds; [*] has a note.\nVerdict: reproduced (all hold), partly reproduced (some "
             "hold, some fail), not reproduced (some fail, none holds), not evaluable (none "
             "fails, some undetermined)."]
    for c in claims:
        lines.append(f"\n[{c['verdict'].upper()}] {c['id']} - the paper's own tables: "
                     f"{c['paper_verdict']}")
        lines += _wrapped("claim:", c["claim"]) + _wrapped("scope:", c["scope"])
        lines += _wrapped("criterion:", c["criterion"])
        for who, key in (("ours", "reason"), ("paper", "paper_reason")):
            if c.get(key):
                lines += _wrapped("why:", f"({who}) {c[key]}")
        paper = {i["label"]: i for i in c["paper_items"]}
        rows = [[i["label"], _item_cell(i), _item_cell(paper[i["label"]]) if i["label"] in paper else "-"]
                for i in c["items"]]
        lines += ["    " + row for row in grid(["item", "ours", "paper's tables"], rows).splitlines()]
        for who, items in (("ours", c["items"]), ("paper", c["paper_items"])):
            notes: dict[str, list[str]] = {}
            for i in items:
                if i["note"]:
                    notes.setdefault(i["note"], []).append(i["label"])
            for note, labels in notes.items():
                lines += _wrapped("", f"[*] {who}, {', '.join(labels)}: {note}")
        for who, context in (("ours", c.get("context")), ("paper", c.get("paper_context"))):
            if context:
                lines += _wrapped("", f"outside the scope ({who}): "
                                  + "; ".join(f"{k} {v}" for k, v in context.items()))
    return "\n".join(lines)


def gravity_floor(results: dict, reading: str) -> Section | None:
    """The energy gravity alone demands along each reference, beside the paper's ECI."""
    floor = results.get("gravity_reference_eci", {}).get(reading)
    if not floor:
        return None
    with_paper = bool(results["paper"])
    cases = list(floor)
    scale = max(abs(v) for values in floor.values() for v in values)  # one unit for the table
    columns = [column_nums([floor[c][j] for c in cases], scale=scale)
               for j in range(len(floor[cases[0]]))]
    rows = []
    for k, (case, values) in enumerate(floor.items()):
        row = [case, *[col[k] for col in columns]]
        if with_paper:
            paper = results["paper"]["eci"][case]
            low = [controller_title(c) for c, eci in paper.items() if any(p < v for p, v in zip(eci, values))]
            row.append(", ".join(low) or "none")
        rows.append(row)
    header = ["Case", *[f"Joint {i + 1}" for i in range(len(next(iter(floor.values()))))]]
    if with_paper:
        header.append("paper ECI below it on some link")
    return Section(None, [Table("int G(q_r(t))^2 dt: energy of the torque that holds the reference "
                                "against gravity (N^2 m^2 s)", header, rows,
                                f"0: below {NOISE_RTOL:g} of the table's largest (rounding noise)")])


def format_gravity_floor(results: dict, reading: str) -> str:
    section = gravity_floor(results, reading)
    return "" if section is None else section.text()


DISTANCE_HEADER = ["values", "step", "MSE", "ECI", "all", "typical factor", "worst family"]
DISTANCE_NOTE = ("median |log10(ours/paper)| (0 = equal, 1 = a factor of 10), each value first "
                 "raised to its resolution floor (times dt, os/us 0.1 %, e_ss 1e-4 rad, MSE "
                 "1e-8 rad^2, ECI 0.01); values: compared (+ undefined times scored as the "
                 "horizon, a lower bound); worst family: the largest of the step, MSE and ECI "
                 "medians")


def distance_cells(d: dict) -> list[str]:
    """The :data:`DISTANCE_HEADER` cells of one :func:`~sim.studies.paper.published.distance_to_paper`."""
    med = d["median_log10"]
    censored = d.get("censored", 0)
    return [f"{d['compared']}" + (f" ({censored} at T)" if censored else ""),
            *[num(med[k], 3) for k in ("step", "mse", "eci", "all")],
            "-" if d["factor"] is None else f"x{d['factor']:.3g}",
            num(d.get("worst_family"), 3)]


def format_closest(closest: dict) -> str:
    """Median |log10(ours/paper)| per reading and controller; the closest reading marked.

    A reading whose numbers for a controller equal those of ``paper`` (it does not
    touch that controller) is left out of that controller's rows.
    """
    rows = []
    for ctl, per_variant in closest.items():
        base = per_variant.get("paper")
        shown = {k: v for k, v in per_variant.items() if k == "paper" or v != base}
        best = min((v for v in shown.values() if v["median_log10"]["all"] is not None),
                   key=lambda v: v["median_log10"]["all"], default=None)
        for reading, d in shown.items():
            mark = "<- closest" if d is best else ""
            rows.append([controller_title(ctl), reading, *distance_cells(d), mark])
    header = ["Controller", "Reading", *DISTANCE_HEADER, ""]
    return (f"Distance to the paper's tables: {DISTANCE_NOTE}; readings without effect on a "
            "controller are omitted\n" + grid(header, rows))


def format_errors(results: dict) -> str:
    errors = [r["error"] for r in results["runs"] if r["error"]]
    return "Diverged runs:\n" + "\n".join(f"  {e}" for e in errors) if errors else ""


def format_study(results: dict, readings: list[str], seconds: float) -> str:
    """Everything ``sim.compare`` prints for ``results``: the paper's tables for the first
    reading, the claims per reading, distances for several readings, divergences."""
    primary = readings[0]
    config = results["config"]
    backend = config["backend"]
    backend = listing(backend, "and") if isinstance(backend, list) else backend
    sections = [f"armctl: {plural(len(results['runs']), 'run')} on {config['model']}, dt = "
                f"{config['dt']:g} s, {config['duration']:g} s, {backend}, simulated in {seconds:.2f} s",
                format_table2(results, primary), format_appendix_iii(results, primary),
                format_appendix_iv(results, primary), format_gravity_floor(results, primary)]
    if "claims_not_evaluated" in results:
        sections.append(f"Claims of the paper: not judged: {results['claims_not_evaluated']}")
    else:
        for v in readings:
            sections.append(format_claims([c for c in results["claims"] if c["variant"] == v]))
    if len(readings) > 1 and results["closest_reading"]:
        sections.append(format_closest(results["closest_reading"]))
    sections.append(format_errors(results))
    return "\n\n".join(s for s in sections if s)


