"""Tables in the paper's layout, computed from a results dict (never from runs).

:func:`table2`, :func:`appendix_iii`, :func:`appendix_iv` and :func:`gravity_floor` give
:class:`Section` s of :class:`Table` s whose cells hold our value beside the paper's; the
``format_*`` functions print them as text, :mod:`sim.study.report_page` as HTML.
"""
from __future__ import annotations

import textwrap
from dataclasses import dataclass

from sim.controllers import registry
from sim.core.scenarios import CASE_NAMES as CASE_ORDER

__all__ = ["grid", "num", "controller_title", "Cell", "Table", "Section", "table2", "appendix_iii",
           "appendix_iv", "gravity_floor", "format_table2", "format_appendix_iii",
           "format_appendix_iv", "format_claims", "format_closest", "format_errors",
           "format_gravity_floor", "format_study", "distance_cells", "DISTANCE_HEADER",
           "DISTANCE_NOTE", "format_search", "format_search_floor", "format_search_spans",
           "format_search_energy", "UNSETTLED"]
STEP_COLUMNS = [("rise_time", "t_r (s)"), ("settling_time", "t_s (s)"), ("overshoot", "os (%)"),
                ("undershoot", "us (%)"), ("steady_state_error", "e_ss (rad)")]


def controller_title(controller: str) -> str:
    """The registered title of ``controller`` ("ISMC"), or its name if it is not registered."""
    spec = registry().get(controller)
    return spec.title if spec else controller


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


def _pair(ours, paper, show_paper: bool = True) -> Cell:
    return Cell(num(ours), num(paper) if show_paper else None)


def _paper(results: dict) -> dict:
    """The paper's tables, or empty ones when the model is not the paper's 2-link arm."""
    return results["paper"] or {"step": {"I": {}}, "mse": {}, "eci": {}, "eci_total": {}}


def _suffix(results: dict) -> str:
    return "ours (paper)" if results["paper"] else "ours (the paper's arm has 2 links: no paper values)"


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


def _runs(results: dict, variant: str) -> dict:
    return {(r["case"], r["controller"]): r for r in results["runs"] if r["variant"] == variant}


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


def table2(results: dict, variant: str) -> Section:
    """Table 2 (a) link 1, (b) link 2, ... of Case I: ours (paper); "-" where the paper has
    none; an e_ss of a link that has not settled within the horizon is marked."""
    runs, paper = _runs(results, variant), _paper(results)["step"]["I"]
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


def format_table2(results: dict, variant: str) -> str:
    section = table2(results, variant)
    return section.text() if section.tables else "Table 2: Case I not run"


def _per_case(results: dict, variant: str, key: str, title: str, total: bool) -> Section:
    runs, paper = _runs(results, variant), _paper(results)[key]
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


def appendix_iii(results: dict, variant: str) -> Section:
    return _per_case(results, variant, "mse", "Appendix III: MSE, eq. (33)", total=False)


def appendix_iv(results: dict, variant: str) -> Section:
    return _per_case(results, variant, "eci", "Appendix IV: ECI = int u^2 dt (N^2 m^2 s)",
                     total=True)


def format_appendix_iii(results: dict, variant: str) -> str:
    return appendix_iii(results, variant).text()


def format_appendix_iv(results: dict, variant: str) -> str:
    return appendix_iv(results, variant).text()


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
    lines = [f"Claims of the paper (second edition) - variant {claims[0]['variant']}"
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


def gravity_floor(results: dict, variant: str) -> Section | None:
    """The energy gravity alone demands along each reference, beside the paper's ECI."""
    floor = results.get("gravity_reference_eci", {}).get(variant)
    if not floor:
        return None
    with_paper = bool(results["paper"])
    rows = []
    for case, values in floor.items():
        row = [case, *[num(v) for v in values]]
        if with_paper:
            paper = results["paper"]["eci"][case]
            low = [controller_title(c) for c, eci in paper.items() if any(p < v for p, v in zip(eci, values))]
            row.append(", ".join(low) or "none")
        rows.append(row)
    header = ["Case", *[f"Link {i + 1}" for i in range(len(next(iter(floor.values()))))]]
    if with_paper:
        header.append("paper ECI below it on some link")
    return Section(None, [Table("int G(q_r(t))^2 dt: energy of the torque that holds the reference "
                                "against gravity (N^2 m^2 s)", header, rows)])


def format_gravity_floor(results: dict, variant: str) -> str:
    section = gravity_floor(results, variant)
    return "" if section is None else section.text()


DISTANCE_HEADER = ["values", "step", "MSE", "ECI", "all", "typical factor", "worst family"]
DISTANCE_NOTE = ("median |log10(ours/paper)| (0 = equal, 1 = a factor of 10), each value first "
                 "raised to its resolution floor (times dt, os/us 0.1 %, e_ss 1e-4 rad, MSE "
                 "1e-8 rad^2, ECI 0.01); values: compared (+ undefined times scored as the "
                 "horizon, a lower bound); worst family: the largest of the step, MSE and ECI "
                 "medians")


def distance_cells(d: dict) -> list[str]:
    """The :data:`DISTANCE_HEADER` cells of one :func:`~sim.study.paper.distance_to_paper`."""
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
        for variant, d in shown.items():
            mark = "<- closest" if d is best else ""
            rows.append([controller_title(ctl), variant, *distance_cells(d), mark])
    header = ["Controller", "Variant", *DISTANCE_HEADER, ""]
    return (f"Distance to the paper's tables: {DISTANCE_NOTE}; readings without effect on a "
            "controller are omitted\n" + grid(header, rows))


def format_errors(results: dict) -> str:
    errors = [r["error"] for r in results["runs"] if r["error"]]
    return "Diverged runs:\n" + "\n".join(f"  {e}" for e in errors) if errors else ""


def format_study(results: dict, variants: list[str], seconds: float) -> str:
    """Everything ``sim.compare`` prints for ``results``: the paper's tables for the first
    reading, the claims per reading, distances for several readings, divergences."""
    primary = variants[0]
    config = results["config"]
    sections = [f"armctl: {len(results['runs'])} runs on {config['model']}, dt = {config['dt']:g} s, "
                f"{config['duration']:g} s, {config['backend']}, simulated in {seconds:.2f} s",
                format_table2(results, primary), format_appendix_iii(results, primary),
                format_appendix_iv(results, primary), format_gravity_floor(results, primary)]
    for v in variants:
        sections.append(format_claims([c for c in results["claims"] if c["variant"] == v]))
    if len(variants) > 1 and results["closest_reading"]:
        sections.append(format_closest(results["closest_reading"]))
    sections.append(format_errors(results))
    return "\n\n".join(s for s in sections if s)


def _reading_row(rank: int, r: dict) -> list[str]:
    return [str(rank), r["gravity"], r["variant"], f"{r['horizon']:g}", *distance_cells(r["distance"])]


def format_search(data: dict) -> str:
    """What ``sim.readings`` prints: the closest readings per controller (beside the paper
    as printed at the shortest horizon), the claims' verdicts under every reading, and the
    gravity floor per convention."""
    config = data["config"]
    horizons = config["horizons"]
    lines = [f"Reading search on {config['model']}: {len(data['readings'])} (controller, reading) "
             f"pairs from {config['runs_simulated']} runs of {max(horizons):g} s, dt = "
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
                 "subset of the variants x horizon)\n" + grid(["claim", *verdicts], rows))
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
    rows = []
    for gravity, per_case in data["gravity_reference_eci"].items():
        for case, by_t in per_case.items():
            a, b = sum(by_t[first]), sum(by_t[last])
            slope = (b - a) / (max(horizons) - min(horizons)) if max(horizons) > min(horizons) else None
            rows.append([gravity, case, num(a), num(b), num(slope)])
    return (f"Gravity floor int G(q_r(t))^2 dt, summed over the joints (N^2 m^2 s; grid "
            f"{data['config']['gravity_floor_dt']:g} s)\n"
            + grid(["gravity", "case", f"T = {first} s", f"T = {last} s", "per s"], rows))
