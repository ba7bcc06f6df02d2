"""Figures matching the paper's Figs. 5-9, drawn from a results directory (never simulating)."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["write_figures"]

COLORS = {"ismc": "tab:blue", "oismc": "tab:orange", "lqrt": "tab:green"}
TITLES = {"ismc": "ISMC", "oismc": "OISMC", "lqrt": "LQRT"}


def _save(fig, path: Path) -> str:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".png")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110)
        os.replace(tmp, path)
    finally:
        Path(tmp).unlink(missing_ok=True)
        plt.close(fig)
    return path.name


def _load(out: Path, results: dict, variant: str) -> dict:
    runs = {}
    for r in results["runs"]:
        if r["variant"] == variant and r["trajectory"]:
            with np.load(out / r["trajectory"]) as data:
                runs[(r["case"], r["controller"])] = {k: data[k] for k in data.files}
    return runs


def _response(ax, runs, case, link, controllers, title):
    ref_drawn = False
    for ctl in controllers:
        d = runs.get((case, ctl))
        if d is None:
            continue
        if not ref_drawn:
            ax.plot(d["t"], d["q_ref"][:, link], "k--", lw=1.0, label="reference")
            ref_drawn = True
        ax.plot(d["t"], d["q"][:, link], color=COLORS.get(ctl), lw=1.2, label=TITLES.get(ctl, ctl))
    ax.set(title=title, xlabel="time t (s)", ylabel=f"q{link + 1} (rad)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def _bars(ax, values: dict, groups: list[str], controllers: list[str], ylabel: str, title: str):
    width = 0.8 / max(1, len(controllers))
    x = np.arange(len(groups))
    for i, ctl in enumerate(controllers):
        heights = [values.get((g, ctl), np.nan) for g in groups]
        ax.bar(x + (i - (len(controllers) - 1) / 2) * width, heights, width,
               color=COLORS.get(ctl), label=TITLES.get(ctl, ctl))
    ax.set_xticks(x, groups)
    ax.set_yscale("log")
    ax.set(ylabel=ylabel, title=title)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)


def write_figures(out: Path, results: dict, variant: str) -> list[str]:
    """Write fig5..fig9 PNGs into ``out`` for one variant (``fig5_..._<variant>.png`` for a
    variant other than ``paper``); returns their file names."""
    out = Path(out)
    controllers = list(results["config"]["controllers"])
    cases = list(results["config"]["cases"])
    runs = _load(out, results, variant)
    n = next(iter(runs.values()))["q"].shape[1] if runs else 2
    written = []
    tag = "" if variant == "paper" else f" [{variant}]"
    suffix = "" if variant == "paper" else f"_{variant}"  # one set of files per reading

    if "I" in cases:
        fig, axes = plt.subplots(1, n, figsize=(5.5 * n, 4), squeeze=False)
        for link in range(n):
            _response(axes[0, link], runs, "I", link, controllers, f"Case I: link {link + 1} step{tag}")
        fig.tight_layout()
        written.append(_save(fig, out / f"fig5_case1_step_response{suffix}.png"))

    tracking = [c for c in cases if c != "I"]
    if tracking:
        fig, axes = plt.subplots(len(tracking), n, figsize=(5.5 * n, 3.6 * len(tracking)), squeeze=False)
        for row, case in enumerate(tracking):
            for link in range(n):
                _response(axes[row, link], runs, case, link, controllers, f"Case {case}: link {link + 1}{tag}")
        fig.tight_layout()
        written.append(_save(fig, out / f"fig6_tracking{suffix}.png"))

    ok = [r for r in results["runs"] if r["variant"] == variant and not r["error"]]
    groups = [f"{c} / L{i + 1}" for c in cases for i in range(n)]
    mse = {(f"{r['case']} / L{i + 1}", r["controller"]): v for r in ok for i, v in enumerate(r["mse"])}
    fig, ax = plt.subplots(figsize=(9, 4))
    _bars(ax, mse, groups, controllers, "MSE (rad^2)", f"MSE of the tracking error, eq. (33){tag}")
    fig.tight_layout()
    written.append(_save(fig, out / f"fig7_mse{suffix}.png"))

    fig, axes = plt.subplots(len(cases), n, figsize=(5.5 * n, 3.2 * len(cases)), squeeze=False)
    for row, case in enumerate(cases):
        for link in range(n):
            ax = axes[row, link]
            for ctl in controllers:
                d = runs.get((case, ctl))
                if d is not None:
                    ax.plot(d["t"][:-1], d["u"][:, link], color=COLORS.get(ctl), lw=0.6,
                            label=TITLES.get(ctl, ctl))
            ax.set(title=f"Case {case}: torque of joint {link + 1}{tag}", xlabel="time t (s)",
                   ylabel=f"tau{link + 1} (N m)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.tight_layout()
    written.append(_save(fig, out / f"fig8_control_inputs{suffix}.png"))

    eci = {(r["case"], r["controller"]): r["eci_total"] for r in ok}
    fig, ax = plt.subplots(figsize=(7, 4))
    _bars(ax, eci, cases, controllers, "ECI (N^2 m^2 s)", f"Energy of control input, eq. (34){tag}")
    ax.set_xlabel("case")
    fig.tight_layout()
    written.append(_save(fig, out / f"fig9_eci{suffix}.png"))
    return written


def write_tune_figure(out: Path, tune: dict) -> str:
    """Convergence of ``python -m sim.tune``: best feasible energy per generation."""
    out = Path(out)
    history = tune["history"]
    gens = [h["generation"] for h in history]
    best = [h["best_feasible_objective"] if h["best_feasible_objective"] is not None else np.nan
            for h in history]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(gens, best, "o-", color=COLORS["oismc"], label="best feasible OISMC")
    nominal = tune.get("nominal")
    if nominal:
        ax.axhline(nominal["ismc"]["eci_total"], color=COLORS["ismc"], ls="--", label="ISMC")
        ax.axhline(nominal["oismc_paper"]["eci_total"], color="gray", ls=":",
                   label="OISMC, paper's weights (MSE above ISMC's)")
    ax.set_yscale("log")
    ax.set(xlabel="generation", ylabel="sum of total ECI over cases (N^2 m^2 s)",
           title=f"Tuning OISMC ({tune['config']['variant']}): energy at ISMC's MSE")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, out / "fig_tune_convergence.png")


def write_robustness_figure(out: Path, data: dict) -> str:
    """Box plots per case and controller of MSE (links summed), ECI, max error, TV(u)/s."""
    out = Path(out)
    runs = data["runs"]
    controllers = list(runs)
    cases = list(next(iter(runs.values())))
    panels = [("MSE, links summed (rad^2)", lambda s: sum(s["mse"])),
              ("ECI, total (N^2 m^2 s)", lambda s: sum(s["eci"])),
              ("max |e| after T/2 (rad)", lambda s: max(s["max_error"])),
              ("TV(u) per second (N m/s)", lambda s: sum(s["tv_rate"]))]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    width = 0.8 / len(controllers)
    for ax, (label, value) in zip(axes.ravel(), panels):
        for i, ctl in enumerate(controllers):
            series = [[value(s) for s in runs[ctl][c] if not s["diverged"]] for c in cases]
            pos = np.arange(len(cases)) + (i - (len(controllers) - 1) / 2) * width
            box = ax.boxplot(series, positions=pos, widths=width * 0.9, patch_artist=True,
                             showfliers=False, whis=(5, 95))
            for patch in box["boxes"]:
                patch.set_facecolor(COLORS.get(ctl, "gray"))
                patch.set_alpha(0.6)
            ax.plot([], [], color=COLORS.get(ctl, "gray"), lw=6, alpha=0.6, label=TITLES.get(ctl, ctl))
        ax.set_xticks(np.arange(len(cases)), [f"Case {c}" for c in cases])
        ax.set_yscale("log")
        ax.set(ylabel=label)
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=8)
    n = data["config"]["samples"]
    fig.suptitle(f"Robustness over {n} perturbed samples (whiskers 5-95 %)")
    fig.tight_layout()
    return _save(fig, out / "fig_robustness_boxplots.png")


def write_phi_figure(out: Path, sweep: dict) -> str:
    """MSE, ECI and chattering against the boundary-layer width phi."""
    out = Path(out)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    keys = [("mse_sum", "MSE, cases and links summed (rad^2)"), ("eci_sum", "ECI, cases summed (N^2 m^2 s)"),
            ("tv_rate", "TV(u) per second (N m/s)")]
    for ax, (key, label) in zip(axes, keys):
        for name, rows in sweep.items():
            pts = [(r["phi"], r[key]) for r in rows if r["phi"] > 0 and not r["diverged"]]
            if pts:
                ax.plot(*zip(*pts), "o-", color=COLORS.get(name), label=f"{TITLES.get(name, name)}, sat(s/phi)")
            sign = next((r for r in rows if r["phi"] == 0 and not r["diverged"]), None)
            if sign:
                ax.axhline(sign[key], color=COLORS.get(name), ls="--", lw=1, label=f"{TITLES.get(name, name)}, sign(s)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set(xlabel="boundary layer phi", ylabel=label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, out / "fig_boundary_layer_sweep.png")
