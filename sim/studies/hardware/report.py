"""Text tables of the hardware study, computed from its results dict (never from runs).

:func:`format_hardware` prints, in order: the gravity-holding torque, one block per sweep
(MSE, ECI and chattering of every law at every point), the whole profiles beside the ideal
loop, the claims side by side, the rankings, what changes from the ideal loop, the
boundary-layer sweeps, notes and divergences.
"""
from __future__ import annotations

from armctl.base.words import plural
from sim.controllers import title as controller_title
from sim.studies.common.boundary_layer import format_sweep
from sim.studies.common.tables import grid, num

__all__ = ["format_hardware", "law_title", "laws", "sweeps_in_order", "VERDICT_MARK", "MEASURES",
           "verdicts"]

#: How each verdict is printed.
VERDICT_MARK = {"reproduced": "yes", "not reproduced": "no", "not evaluable": "n/e"}
#: The summed measures shown for every law: key, title.
MEASURES = (("mse_sum", "MSE, cases and links summed (rad^2)"),
            ("eci_sum", "ECI, cases summed (N^2 m^2 s)"),
            ("tv_rate", "TV(u) per second, joints summed, cases averaged (N m/s)"),
            ("reversal_rate", "reversals of u per second, joints summed, cases averaged (1/s)"))


def law_title(controller: str, reading: str) -> str:
    """``"ISMC"`` under the paper's reading, ``"ISMC [boundary-layer]"`` under another."""
    title = controller_title(controller)
    return title if reading == "paper" else f"{title} [{reading}]"


def laws(results: dict) -> list[tuple[str, str]]:
    """``(reading, controller)`` of every distinct law, in the study's order: a reading that
    leaves a controller as the paper's reading has it is not repeated."""
    config = results["config"]
    return [(reading, ctl) for reading in config["readings"] for ctl in config["controllers"]
            if ctl in results["readings"][reading]["controllers"]]


def sweeps_in_order(results: dict) -> list[tuple[str, dict]]:
    """``(factor, sweep)`` in the study's order (JSON files keep keys sorted)."""
    return [(factor, results["sweeps"][factor]) for factor in results["config"]["factors"]]


def _cell(row: dict, key: str) -> str:
    return "diverged" if row["diverged"] else num(row[key], 4)


def _matrix(results: dict, points: list[dict], title: str) -> str:
    """One table per measure: a row per law, a column per point."""
    blocks = []
    for key, label in MEASURES:
        rows = [[law_title(ctl, reading)] + [_cell(p["summary"][reading][ctl], key) for p in points]
                for reading, ctl in laws(results)]
        blocks.append(f"{label}\n" + grid(["law", *[p["label"] for p in points]], rows))
    return title + "\n" + "\n\n".join(blocks)


def verdicts(point: dict, reading: str) -> dict:
    """``{claim id: verdict}`` of one condition under one reading."""
    return {c["id"]: c["verdict"] for c in point["claims"][reading]}


def _claims_side_by_side(results: dict) -> str:
    conditions = results["conditions"]
    claims = conditions[0]["claims"]["paper"]
    columns = [(reading, p) for reading in results["config"]["readings"] for p in conditions]
    header = ["claim", "paper's tables"] + [p["label"] if reading == "paper"
                                            else f"{p['label']} [{reading}]"
                                            for reading, p in columns]
    table = {(reading, p["label"]): verdicts(p, reading) for reading, p in columns}
    rows = [[c["id"], _mark(c["paper_verdict"])]
            + [_mark(table[(reading, p["label"])].get(c["id"])) for reading, p in columns]
            for c in claims]
    legend = "\n".join(f"  {c['id']}: {c['claim']}" for c in claims)
    return ("The paper's claims by its own criteria (yes = reproduced, no = not reproduced, "
            "n/e = not evaluable: a run it needs diverged, a time or a steady state it needs "
            "is not reached within the horizon, or the energies it compares come with tracking "
            "too different to compare)\n"
            + grid(header, rows) + "\n" + legend)


def _mark(verdict) -> str:
    return VERDICT_MARK.get(verdict, str(verdict))


def _order(names: list[str]) -> str:
    return " < ".join(controller_title(c) for c in names) or "-"


def _rankings(results: dict) -> str:
    rows = []
    for p in results["conditions"]:
        for reading in results["config"]["readings"]:
            rank = p["ranking"][reading]
            rows.append([p["label"] if reading == "paper" else f"{p['label']} [{reading}]",
                         _order(rank["mse_sum"]), _order(rank["eci_sum"]), _order(rank["tv_rate"]),
                         ", ".join(controller_title(c) for c in rank["diverged"]) or "-"])
    return ("Rankings, best first (summed over the cases)\n"
            + grid(["condition", "MSE", "ECI", "TV(u)/s", "diverged"], rows))


def _changes(results: dict) -> str:
    """Every condition whose verdicts or rankings differ from the ideal loop's."""
    ideal = results["conditions"][0]
    points = [("profile", p) for p in results["conditions"][1:]]
    points += [(factor, p) for factor, sweep in sweeps_in_order(results) for p in sweep["points"]]
    lines = []
    for factor, p in points:
        for reading in results["config"]["readings"]:
            base, now = verdicts(ideal, reading), verdicts(p, reading)
            flips = [f"{k} {_mark(base.get(k))} -> {_mark(v)}" for k, v in now.items()
                     if v != base.get(k)]
            ranks = [f"{key.split('_')[0].upper()} {_order(p['ranking'][reading][key])}"
                     for key in ("mse_sum", "eci_sum")
                     if p["ranking"][reading][key] != ideal["ranking"][reading][key]]
            if flips or ranks:
                where = f"{factor} {p['label']}" + ("" if reading == "paper" else f" [{reading}]")
                lines.append(f"  {where}: " + "; ".join(flips + [f"ranking {r}" for r in ranks]))
    return ("What differs from the ideal loop (claim verdicts, MSE and ECI rankings)\n"
            + ("\n".join(lines) if lines else "  nothing: every verdict and ranking is the ideal one's"))


def format_hardware(results: dict) -> str:
    """Everything ``python -m sim.hardware`` prints for ``results`` (its JSON)."""
    config = results["config"]
    tau = results["holding_torque"]
    torque = "; ".join(f"Case {c}: " + ", ".join(num(v, 4) for v in tau["per_case"][c])
                       for c in config["cases"])
    sections = [f"armctl hardware study: {config['model']}, dt = {config['dt']:g} s, "
                f"{config['duration']:g} s, cases {', '.join(config['cases'])}, "
                f"{plural(config['runs'], 'run')} ({config['lanes']} lanes)",
                f"Gravity-holding torque max |G(q_r(t))| per joint (N m): {torque}; "
                f"over the cases: {', '.join(num(v, 4) for v in tau['max'])}"]
    for _, sweep in sweeps_in_order(results):
        sections.append(_matrix(results, sweep["points"], f"== {sweep['title']} ({sweep['unit']}): "
                                                          f"{sweep['companion']}"))
    sections.append(_matrix(results, results["conditions"], "== whole profiles beside the ideal loop"))
    sections += [_claims_side_by_side(results), _rankings(results), _changes(results)]
    for where in [c["label"] for c in results["conditions"]]:
        sweep = results.get("phi_sweep", {}).get(where)
        if sweep is None:
            continue
        sections.append(format_sweep(sweep, "in the ideal loop" if where == "ideal"
                                     else f"under the {where} profile"))
    if results["notes"]:
        sections.append("Notes:\n" + "\n".join(f"  {n}" for n in results["notes"]))
    if results["errors"]:
        sections.append("Diverged runs:\n" + "\n".join(f"  {e}" for e in results["errors"]))
    return "\n\n".join(sections)

