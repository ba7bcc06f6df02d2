"""Text tables in the paper's layout, computed from a results dict (never from runs)."""
from __future__ import annotations

__all__ = ["format_table2", "format_appendix_iii", "format_appendix_iv", "format_claims",
           "format_closest", "format_errors", "format_gravity_floor"]

TITLES = {"ismc": "ISMC", "oismc": "OISMC", "lqrt": "LQRT"}
STEP_COLUMNS = [("rise_time", "t_r (s)"), ("settling_time", "t_s (s)"), ("overshoot", "os (%)"),
                ("undershoot", "us (%)"), ("steady_state_error", "e_ss (rad)")]


def _num(value, digits: int = 4) -> str:
    if value is None:
        return "-"
    if value != 0 and (abs(value) < 1e-3 or abs(value) >= 1e5):
        return f"{value:.3g}"
    return f"{value:.{digits}g}"


def _pair(ours, paper) -> str:
    return f"{_num(ours)} ({_num(paper)})"


def _grid(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    line = lambda cells: "  ".join(c.ljust(w) for c, w in zip(cells, widths)).rstrip()
    return "\n".join([line(header), line(["-" * w for w in widths]), *map(line, rows)])


def _runs(results: dict, variant: str) -> dict:
    return {(r["case"], r["controller"]): r for r in results["runs"] if r["variant"] == variant}


def _ctl_order(results: dict) -> list[str]:
    return list(results["config"]["controllers"])


def format_table2(results: dict, variant: str) -> str:
    """Table 2 (a) link 1 and (b) link 2 of Case I: ours (paper)."""
    runs, paper = _runs(results, variant), results["paper"]["step"]["I"]
    blocks = []
    for label, link in (("a", "link1"), ("b", "link2")):
        rows = []
        for ctl in _ctl_order(results):
            r = runs.get(("I", ctl))
            if r is None:
                continue
            ours = (r["step"] or {}).get(link) or {}
            ref = paper.get(link, {}).get(ctl, {})
            cells = ["diverged"] * len(STEP_COLUMNS) if r["error"] else \
                [_pair(ours.get(k), ref.get(k)) for k, _ in STEP_COLUMNS]
            rows.append([TITLES.get(ctl, ctl), *cells])
        if rows:
            blocks.append(f"Table 2({label}): Case I, {link.replace('link', 'Link ')} "
                          f"- ours (paper)\n" + _grid(["Controller", *[h for _, h in STEP_COLUMNS]], rows))
    return "\n\n".join(blocks) if blocks else "Table 2: Case I not run"


def _per_case(results: dict, variant: str, key: str, title: str, total: bool) -> str:
    runs, paper = _runs(results, variant), results["paper"][key]
    blocks = []
    for case in results["config"]["cases"]:
        rows = []
        for ctl in _ctl_order(results):
            r = runs.get((case, ctl))
            if r is None:
                continue
            ref = paper[case].get(ctl, [None, None])
            if r["error"]:
                rows.append([TITLES.get(ctl, ctl)] + ["diverged"] * (3 if total else 2))
                continue
            cells = [_pair(r[key][i], ref[i]) for i in range(len(ref))]
            if total:
                cells.append(_pair(r["eci_total"], results["paper"]["eci_total"][case].get(ctl)))
            rows.append([TITLES.get(ctl, ctl), *cells])
        header = ["Controller", "Link 1", "Link 2", "Total"] if total else \
            ["Controller", "MSE1 (rad^2)", "MSE2 (rad^2)"]
        blocks.append(f"Case {case}:\n" + _grid(header, rows))
    return f"{title} - ours (paper)\n" + "\n\n".join(blocks)


def format_appendix_iii(results: dict, variant: str) -> str:
    return _per_case(results, variant, "mse", "Appendix III: MSE, eq. (33)", total=False)


def format_appendix_iv(results: dict, variant: str) -> str:
    return _per_case(results, variant, "eci", "Appendix IV: ECI = int u^2 dt (N^2 m^2 s)",
                     total=True)


def _short(numbers: dict) -> str:
    parts = []
    for k, v in numbers.items():
        if isinstance(v, float):
            parts.append(f"{k}: {_num(v, 3)}")
        elif isinstance(v, dict):
            parts.append(f"{k}: " + ", ".join(f"{kk} {_num(vv, 3) if isinstance(vv, float) else vv}"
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


def format_gravity_floor(results: dict, variant: str) -> str:
    """The energy gravity alone demands along each reference, beside the paper's ECI."""
    floor = results.get("gravity_reference_eci", {}).get(variant)
    if not floor:
        return ""
    rows = []
    for case, values in floor.items():
        paper = results["paper"]["eci"][case]
        cells = [f"{_num(v)}" for v in values]
        low = [TITLES[c] for c in ("ismc", "oismc", "lqrt")
               if any(p < v for p, v in zip(paper[c], values))]
        rows.append([case, *cells, ", ".join(low) or "none"])
    header = ["Case", *[f"Link {i + 1}" for i in range(len(next(iter(floor.values()))))],
              "paper ECI below it on some link"]
    return ("int G(q_r(t))^2 dt: energy of the torque that holds the reference against gravity "
            "(N^2 m^2 s)\n" + _grid(header, rows))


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
            rows.append([TITLES.get(ctl, ctl), variant, str(d["compared"]),
                         *[_num(med[k], 3) for k in ("step", "mse", "eci", "all")],
                         "-" if d["factor"] is None else f"x{d['factor']:.3g}", mark])
    header = ["Controller", "Variant", "values", "step", "MSE", "ECI", "all", "typical factor", ""]
    return ("Distance to the paper's tables: median |log10(ours/paper)| (0 = equal, 1 = a "
            "factor of 10); readings without effect on a controller are omitted\n"
            + _grid(header, rows))


def format_errors(results: dict) -> str:
    errors = [r["error"] for r in results["runs"] if r["error"]]
    return "Diverged runs:\n" + "\n".join(f"  {e}" for e in errors) if errors else ""
