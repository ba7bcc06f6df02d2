"""Figures matching the paper's Figs. 5-9, drawn from a results directory (never simulating).

Matplotlib is imported when a figure is drawn, not with this module: the page and the
record of what is current (:mod:`sim.studies.paper.drawn`) need only the names.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from armctl.base.npz import read_npz
from sim.controllers import color
from sim.controllers import title as controller_title
from sim.core.saved_runs import trajectory_path

__all__ = ["write_figures", "write_figure", "figure_names", "figure_stems", "FIGURES",
           "figure_caption"]

#: File stem -> caption of each figure :func:`write_figures` draws (the paper's Figs. 5-9)
FIGURES = {
    "fig5_case1_step_response": "Fig. 5: Case I, every link steps to 0.7854 rad",
    "fig6_tracking": "Fig. 6: tracking in Cases II and III",
    "fig7_mse": "Fig. 7: MSE of the tracking error, eq. (33)",
    "fig8_control_inputs": "Fig. 8: joint torques",
    "fig9_eci": "Fig. 9: energy of the control input (ECI), eq. (34)",
}


def _file(stem: str, reading: str) -> str:
    return f"{stem}.png" if reading == "paper" else f"{stem}_{reading}.png"


def figure_names(results: dict, reading: str) -> list[str]:
    """The files :func:`write_figures` writes for ``reading``, in its order: Fig. 5 when
    Case I was run, Fig. 6 when another case was, Figs. 7-9 always."""
    return [_file(stem, reading) for stem in figure_stems(results)]


def figure_caption(name: str) -> str:
    """The caption of a file :func:`write_figures` wrote, with its reading if not ``paper``."""
    stem = Path(name).stem
    for key, caption in FIGURES.items():
        if stem == key:
            return caption
        if stem.startswith(key + "_"):
            return f"{caption} [{stem[len(key) + 1:]}]"
    return stem


def _load(out: Path, results: dict, reading: str, cases: list[str]) -> dict:
    """The stored arrays of every run of ``cases`` with a trajectory file (a run that
    diverged has one up to its divergence), with ``"error"`` holding its divergence message
    or None."""
    runs = {}
    for r in results["runs"]:
        if r["variant"] == reading and r["trajectory"] and r["case"] in cases:
            runs[(r["case"], r["controller"])] = read_npz(trajectory_path(out, r["trajectory"]),
                                                          names=("t", "q", "q_ref", "u"))
            runs[(r["case"], r["controller"])]["error"] = r.get("error")
    return runs


def _label(ctl: str, d: dict) -> str:
    title = controller_title(ctl)
    return f"{title} (diverged at t = {d['t'][-1]:.4g} s)" if d.get("error") else title


def _mark_divergence(ax, d: dict, values, colour) -> None:
    """A cross where a diverged run's last kept sample is."""
    if d.get("error") and len(values):
        ax.plot(d["t"][len(values) - 1], values[-1], "x", color=colour, ms=9, mew=2)


def _response(ax, runs, case, link, controllers, title):
    ref_drawn = False
    for ctl in controllers:
        d = runs.get((case, ctl))
        if d is None:
            continue
        if not ref_drawn:
            ax.plot(d["t"], d["q_ref"][:, link], "k--", lw=1.0, label="reference")
            ref_drawn = True
        ax.plot(d["t"], d["q"][:, link], color=color(ctl), lw=1.2, label=_label(ctl, d))
        _mark_divergence(ax, d, d["q"][:, link], color(ctl))
    _clip_to_completed(ax, [runs[(case, c)] for c in controllers if (case, c) in runs], link, "q")
    ax.set(title=title, xlabel="time t (s)", ylabel=f"q{link + 1} (rad)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def _bars(ax, values: dict, groups: list[str], controllers: list[str], ylabel: str, title: str):
    """Bars per group and controller; log scale when there is something positive to show."""
    width = 0.8 / max(1, len(controllers))
    x = np.arange(len(groups))
    shown = []
    for i, ctl in enumerate(controllers):
        heights = [values.get((g, ctl), np.nan) for g in groups]
        shown += [h for h in heights if h is not None and np.isfinite(h) and h > 0]
        ax.bar(x + (i - (len(controllers) - 1) / 2) * width, heights, width,
               color=color(ctl), label=controller_title(ctl))
    ax.set_xticks(x, groups)
    if shown:
        ax.set_yscale("log")
    else:
        ax.text(0.5, 0.5, "no completed run", transform=ax.transAxes, ha="center", va="center")
    ax.set(ylabel=ylabel, title=title)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)


#: Most panels of one group (a case) in a row: more joints wrap onto further rows
PANEL_COLUMNS = 4


def _grid(groups: int, n: int, height: float):
    """``(fig, at)``: a figure of ``groups`` x ``n`` panels, ``at(group, link)`` giving the
    panel; up to :data:`PANEL_COLUMNS` joints a group is one row (the paper's layout), more
    wrap onto ``ceil(n / PANEL_COLUMNS)`` rows, and the panels left over are hidden."""
    import matplotlib.pyplot as plt

    cols = n if n <= PANEL_COLUMNS else PANEL_COLUMNS
    per_group = -(-n // cols)
    fig, axes = plt.subplots(groups * per_group, cols, figsize=(5.5 * cols, height * groups * per_group),
                             squeeze=False)
    for k in range(n, per_group * cols):
        for g in range(groups):
            axes[g * per_group + k // cols, k % cols].set_visible(False)
    return fig, lambda group, link: axes[group * per_group + link // cols, link % cols]


def _clip_to_completed(ax, runs: list[dict], link: int, key: str) -> None:
    """Where a run diverged, the panel's y range is the completed runs' (10 % margin), so one
    diverged spike does not flatten the others; the diverged run's end is marked x."""
    done = [d[key][:, link] for d in runs if not d.get("error") and len(d[key])]
    if len(done) == len(runs) or not done:
        return
    lo, hi = min(float(v.min()) for v in done), max(float(v.max()) for v in done)
    pad = 0.1 * (hi - lo) or 0.1 * max(abs(hi), 1.0)
    ax.set_ylim(lo - pad, hi + pad)


#: The cases each figure draws trajectories of (None: every case; empty: none, it draws
#: results.json's numbers only)
_CASES_DRAWN = {"fig5_case1_step_response": ("I",), "fig6_tracking": "tracking",
                "fig7_mse": (), "fig8_control_inputs": None, "fig9_eci": ()}


def _setup(out: Path, results: dict, reading: str, stem: str):
    """``(controllers, cases, runs, n, tag)`` for drawing ``stem``: ``runs`` holds the stored
    arrays of the cases that figure draws (:data:`_CASES_DRAWN`), ``n`` the joints."""
    controllers = list(results["config"]["controllers"])
    cases = list(results["config"]["cases"])
    wanted = _CASES_DRAWN[stem]
    wanted = [c for c in cases if c != "I"] if wanted == "tracking" else \
        cases if wanted is None else list(wanted)
    runs = _load(out, results, reading, wanted)
    n = results["config"].get("joints") or _joints_stored(out, results, reading)
    tag = "" if reading == "paper" else f" [{reading}]"  # one set of files per reading
    return controllers, cases, runs, n, tag


def _joints_stored(out: Path, results: dict, reading: str) -> int:
    """The joints of a results.json without ``config.joints`` (an older one): the columns
    of the first trajectory file of ``reading``'s runs (1 when there is none)."""
    for r in results["runs"]:
        if r["variant"] == reading and r["trajectory"]:
            return read_npz(trajectory_path(out, r["trajectory"]), names=("q",))["q"].shape[1]
    return 1


def _fig5(out: Path, results: dict, reading: str):
    controllers, _, runs, n, tag = _setup(out, results, reading, "fig5_case1_step_response")
    fig, at = _grid(1, n, 4)
    for link in range(n):
        _response(at(0, link), runs, "I", link, controllers, f"Case I: link {link + 1} step{tag}")
    return fig


def _fig6(out: Path, results: dict, reading: str):
    controllers, cases, runs, n, tag = _setup(out, results, reading, "fig6_tracking")
    tracking = [c for c in cases if c != "I"]
    fig, at = _grid(len(tracking), n, 3.6)
    for row, case in enumerate(tracking):
        for link in range(n):
            _response(at(row, link), runs, case, link, controllers, f"Case {case}: link {link + 1}{tag}")
    return fig


def _fig7(out: Path, results: dict, reading: str):
    import matplotlib.pyplot as plt

    controllers, cases, _, n, tag = _setup(out, results, reading, "fig7_mse")
    ok = [r for r in results["runs"] if r["variant"] == reading and not r["error"]]
    groups = [f"{c} / L{i + 1}" for c in cases for i in range(n)]
    mse = {(f"{r['case']} / L{i + 1}", r["controller"]): v for r in ok for i, v in enumerate(r["mse"])}
    fig, ax = plt.subplots(figsize=(9, 4))
    _bars(ax, mse, groups, controllers, "MSE (rad^2)", f"MSE of the tracking error, eq. (33){tag}")
    return fig


def _fig8(out: Path, results: dict, reading: str):
    controllers, cases, runs, n, tag = _setup(out, results, reading, "fig8_control_inputs")
    fig, at = _grid(len(cases), n, 3.2)
    for row, case in enumerate(cases):
        for link in range(n):
            ax = at(row, link)
            for ctl in controllers:
                d = runs.get((case, ctl))
                if d is not None:
                    ax.plot(d["t"][: len(d["u"])], d["u"][:, link], color=color(ctl), lw=0.6,
                            label=_label(ctl, d))
                    _mark_divergence(ax, d, d["u"][:, link], color(ctl))
            _clip_to_completed(ax, [runs[(case, c)] for c in controllers if (case, c) in runs],
                               link, "u")
            ax.set(title=f"Case {case}: torque of joint {link + 1}{tag}", xlabel="time t (s)",
                   ylabel=f"tau{link + 1} (N m)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    return fig


def _fig9(out: Path, results: dict, reading: str):
    import matplotlib.pyplot as plt

    controllers, cases, _, _, tag = _setup(out, results, reading, "fig9_eci")
    ok = [r for r in results["runs"] if r["variant"] == reading and not r["error"]]
    eci = {(r["case"], r["controller"]): r["eci_total"] for r in ok}
    fig, ax = plt.subplots(figsize=(7, 4))
    _bars(ax, eci, cases, controllers, "ECI (N^2 m^2 s)", f"Energy of control input, eq. (34){tag}")
    ax.set_xlabel("case")
    return fig


_DRAW = {"fig5_case1_step_response": _fig5, "fig6_tracking": _fig6, "fig7_mse": _fig7,
         "fig8_control_inputs": _fig8, "fig9_eci": _fig9}


def figure_stems(results: dict) -> list[str]:
    """The figures (:data:`FIGURES` keys) drawn for ``results``, in :func:`figure_names`' order."""
    cases = list(results["config"]["cases"])
    return (["fig5_case1_step_response"] if "I" in cases else []) + \
        (["fig6_tracking"] if any(c != "I" for c in cases) else []) + \
        ["fig7_mse", "fig8_control_inputs", "fig9_eci"]


def write_figure(out: Path, results: dict, reading: str, stem: str) -> str:
    """Draw the figure ``stem`` (a :data:`FIGURES` key) of ``reading`` from ``out``'s
    trajectory files and ``results`` into ``out``; returns its file name. Each figure is
    drawn from its own data alone, so the figures may be drawn in any order, or at once in
    several processes (:mod:`sim.studies.common.drawing_pool`), with the same files."""
    import matplotlib

    matplotlib.use("Agg")
    from sim.studies.common.figures import save_figure, settle_layout

    if stem not in _DRAW:
        raise ValueError(f"no figure {stem!r}; the figures are {', '.join(_DRAW)}")
    out = Path(out)
    fig = _DRAW[stem](out, results, reading)
    settle_layout(fig)
    return save_figure(fig, out / _file(stem, reading))


def write_figures(out: Path, results: dict, reading: str) -> list[str]:
    """Write fig5..fig9 PNGs into ``out`` for one reading (``fig5_..._<reading>.png`` for a
    reading other than ``paper``), one after the other (:func:`write_figure`); returns
    their file names (:func:`figure_names`)."""
    return [write_figure(out, results, reading, stem) for stem in figure_stems(results)]
