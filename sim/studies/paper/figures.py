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

__all__ = ["write_figures", "figure_names", "FIGURES", "figure_caption"]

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
    cases = list(results["config"]["cases"])
    stems = (["fig5_case1_step_response"] if "I" in cases else []) + \
        (["fig6_tracking"] if any(c != "I" for c in cases) else []) + \
        ["fig7_mse", "fig8_control_inputs", "fig9_eci"]
    return [_file(stem, reading) for stem in stems]


def figure_caption(name: str) -> str:
    """The caption of a file :func:`write_figures` wrote, with its reading if not ``paper``."""
    stem = Path(name).stem
    for key, caption in FIGURES.items():
        if stem == key:
            return caption
        if stem.startswith(key + "_"):
            return f"{caption} [{stem[len(key) + 1:]}]"
    return stem


def _load(out: Path, results: dict, reading: str) -> dict:
    """The stored arrays of every run with a trajectory file (a run that diverged has one up
    to its divergence), with ``"error"`` holding its divergence message or None."""
    runs = {}
    for r in results["runs"]:
        if r["variant"] == reading and r["trajectory"]:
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


def write_figures(out: Path, results: dict, reading: str) -> list[str]:
    """Write fig5..fig9 PNGs into ``out`` for one reading (``fig5_..._<reading>.png`` for a
    reading other than ``paper``); returns their file names (:func:`figure_names`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sim.studies.common.figures import save_figure, settle_layout

    out = Path(out)
    controllers = list(results["config"]["controllers"])
    cases = list(results["config"]["cases"])
    runs = _load(out, results, reading)
    n = results["config"].get("joints") or (next(iter(runs.values()))["q"].shape[1] if runs else 1)
    written = []
    tag = "" if reading == "paper" else f" [{reading}]"  # one set of files per reading

    if "I" in cases:
        fig, at = _grid(1, n, 4)
        for link in range(n):
            _response(at(0, link), runs, "I", link, controllers, f"Case I: link {link + 1} step{tag}")
        settle_layout(fig)
        written.append(save_figure(fig, out / _file("fig5_case1_step_response", reading)))

    tracking = [c for c in cases if c != "I"]
    if tracking:
        fig, at = _grid(len(tracking), n, 3.6)
        for row, case in enumerate(tracking):
            for link in range(n):
                _response(at(row, link), runs, case, link, controllers, f"Case {case}: link {link + 1}{tag}")
        settle_layout(fig)
        written.append(save_figure(fig, out / _file("fig6_tracking", reading)))

    ok = [r for r in results["runs"] if r["variant"] == reading and not r["error"]]
    groups = [f"{c} / L{i + 1}" for c in cases for i in range(n)]
    mse = {(f"{r['case']} / L{i + 1}", r["controller"]): v for r in ok for i, v in enumerate(r["mse"])}
    fig, ax = plt.subplots(figsize=(9, 4))
    _bars(ax, mse, groups, controllers, "MSE (rad^2)", f"MSE of the tracking error, eq. (33){tag}")
    settle_layout(fig)
    written.append(save_figure(fig, out / _file("fig7_mse", reading)))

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
    settle_layout(fig)
    written.append(save_figure(fig, out / _file("fig8_control_inputs", reading)))

    eci = {(r["case"], r["controller"]): r["eci_total"] for r in ok}
    fig, ax = plt.subplots(figsize=(7, 4))
    _bars(ax, eci, cases, controllers, "ECI (N^2 m^2 s)", f"Energy of control input, eq. (34){tag}")
    ax.set_xlabel("case")
    settle_layout(fig)
    written.append(save_figure(fig, out / _file("fig9_eci", reading)))
    return written


