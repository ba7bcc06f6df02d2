"""Tables in the paper's layout, computed from a results dict (never from runs).

:func:`table2`, :func:`appendix_iii`, :func:`appendix_iv` and :func:`gravity_floor` give
:class:`Section` s of :class:`Table` s whose cells hold our value beside the paper's; the
``format_*`` functions print them as text, :mod:`sim.study.report_page` as HTML.
"""
from __future__ import annotations

from dataclasses import dataclass

from sim.controllers import registry

__all__ = ["grid", "num", "controller_title", "Cell", "Table", "Section", "table2", "appendix_iii",
           "appendix_iv", "gravity_floor", "format_table2", "format_appendix_iii",
           "format_appendix_iv", "format_claims", "format_closest", "format_errors",
           "format_gravity_floor", "format_study"]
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

    def text(self) -> str:
        return f"{self.title}\n" + grid(self.header, [[str(c) for c in row] for row in self.rows])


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


def table2(results: dict, variant: str) -> Section:
    """Table 2 (a) link 1, (b) link 2, ... of Case I: ours (paper); "-" where the paper has none."""
    runs, paper = _runs(results, variant), _paper(results)["step"]["I"]
    show = bool(results["paper"])
    tables = []
    for i in range(_n_links(results)):
        label, link = "abcdefgh"[i], f"link{i + 1}"
        rows = []
        for ctl in _ctl_order(results):
            r = runs.get(("I", ctl))
            if r is None:
                continue
            ours = (r["step"] or {}).get(link) or {}
            ref = paper.get(link, {}).get(ctl, {})
            cells = ["diverged"] * len(STEP_COLUMNS) if r["error"] else \
                [_pair(ours.get(k), ref.get(k), show) for k, _ in STEP_COLUMNS]
            rows.append([controller_title(ctl), *cells])
        if rows:
            tables.append(Table(f"Table 2({label}): Case I, {link.replace('link', 'Link ')} "
                                f"- {_suffix(results)}", ["Controller", *[h for _, h in STEP_COLUMNS]],
                                rows))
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


def _short(numbers: dict) -> str:
    parts = []
    for k, v in numbers.items():
        if isinstance(v, float):
            parts.append(f"{k}: {num(v, 3)}")
        elif isinstance(v, dict):
            parts.append(f"{k}: " + ", ".join(f"{kk} {num(vv, 3) if isinstance(vv, float) else vv}"
                                              for kk, vv in v.items()))
        else:
            parts.append(f"{k}: {v}")
    return "; ".join(parts)


def format_claims(claims: list[dict]) -> str:
    """One block per claim: verdict on our runs, verdict on the paper's own tables, numbers."""
    lines = [f"Claims of the paper - variant {claims[0]['variant']}" if claims else "No claims"]
    for c in claims:
        lines.append(f"\n[{c['verdict'].upper()}] {c['claim']}")
        lines.append(f"    criterion: {c['criterion']}")
        lines.append(f"    ours:  {_short(c['numbers'])}")
        lines.append(f"    paper ({c['paper_verdict']} by the same criterion): "
                     f"{_short(c['paper_numbers'])}")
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
            med = d["median_log10"]
            mark = "<- closest" if d is best else ""
            rows.append([controller_title(ctl), variant, str(d["compared"]),
                         *[num(med[k], 3) for k in ("step", "mse", "eci", "all")],
                         "-" if d["factor"] is None else f"x{d['factor']:.3g}", mark])
    header = ["Controller", "Variant", "values", "step", "MSE", "ECI", "all", "typical factor", ""]
    return ("Distance to the paper's tables: median |log10(ours/paper)| (0 = equal, 1 = a "
            "factor of 10); readings without effect on a controller are omitted\n"
            + grid(header, rows))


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
