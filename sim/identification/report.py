"""An identification as ``identification.json``, as text, and as figures.

The JSON holds the settings (model, data files and their SHA-256, filter, rank rule,
regulariser), the base parameters (each as a combination of standard ones, with the URDF's
value, the OLS and WLS estimates, their standard deviations and relative standard
deviations, and the consistent fit's value), the standard parameters (URDF, consistent,
and the least-squares estimate nearest the URDF), each body's smallest pseudo-inertia
eigenvalue for both, the condition numbers, the residuals per joint and, when held-out
experiments were given, the errors on them. The text is the same tables; the figures are
measured against predicted efforts per joint and the histograms of the residuals.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.identification.base import RANK_RULE
from sim.identification.consistent import consistency

__all__ = ["identification_record", "format_identification", "format_validation",
           "write_figures", "RESULT_NAME", "REPORT_NAME", "FIGURES"]

RESULT_NAME = "identification.json"
REPORT_NAME = "identification.txt"
FIGURES = ("torques.png", "residuals.png")


def _floats(a) -> list:
    return [float(v) for v in np.asarray(a, dtype=float).ravel()]


def _validation_record(validation: list) -> list:
    return [{"file": v["file"], "noise_floor": _floats(v["noise_floor"]),
             **{name: {"rms": _floats(v[name]["rms"]), "max": _floats(v[name]["max"])}
                for name in v["models"]}} for v in validation]


def identification_record(result, validation: list) -> dict:
    """The JSON of the module docstring."""
    reg, base, s = result.regressor, result.base, result.settings
    urdf_beta = base.of(reg.nominal)
    consistent_beta = base.of(result.consistent.pi)
    return {
        "config": {
            "model": result.model.name, "joints": result.model.joint_names,
            "data": [{"file": e.source, "sha256": e.sha256, "kind": e.kind,
                      "samples": int(e.samples), "rate_hz": 1.0 / e.dt}
                     for e in result.experiments],
            "filter": {"kind": "Butterworth, zero-phase (filtfilt)", "order": s.filter.order,
                       "cutoff_hz": s.filter.cutoff, "decimate": s.filter.decimate,
                       "parallel": "regressor and efforts filtered alike"},
            "base_rank_rule": RANK_RULE, "base_tolerance": base.tolerance,
            "consistency": {"regularisation": s.consistency.regularisation,
                            "margin": s.consistency.margin, "solver": s.consistency.solver},
            "seed": s.seed,
        },
        "samples_fitted": int(result.samples),
        "condition_number": {"OLS": result.ols.condition, "WLS": result.wls.condition},
        "base_parameters": [
            {"name": f"beta_{k + 1}", "combination": base.combination(k),
             "urdf": float(urdf_beta[k]), "ols": float(result.ols.beta[k]),
             "ols_sd": float(result.ols.sd[k]), "wls": float(result.wls.beta[k]),
             "wls_sd": float(result.wls.sd[k]),
             "wls_relative_sd_percent": float(min(result.wls.relative_sd[k], 1e300)),
             "consistent": float(consistent_beta[k])} for k in range(base.rank)],
        "standard_parameters": [
            {"name": name, "unit": unit, "urdf": float(u), "consistent": float(c),
             "least_squares_nearest_urdf": float(ls)}
            for name, unit, u, c, ls in zip(reg.names, reg.units, reg.nominal,
                                            result.consistent.pi, result.ls_standard)],
        "consistency": {
            "consistent_fit_status": result.consistent.status,
            "consistent_min_pseudo_inertia_eigenvalue": _floats(result.consistent.min_eigenvalues),
            "least_squares_consistent": result.consistent.least_squares_consistent,
            "wls_to_consistent_mahalanobis_squared_per_parameter": result.consistent.distance,
            "least_squares_nearest_urdf_min_eigenvalue": _floats(
                consistency(result.ls_standard, reg.n)),
        },
        "residual_rms_per_joint": {k: _floats(v) for k, v in result.fit_rms.items()},
        "wls_sigma_per_joint": _floats(result.wls.sigma),
        "validation": _validation_record(validation),
    }


def format_validation(validation: list, joints: list) -> str:
    """RMS and largest error per joint of each model on each held-out experiment."""
    lines = []
    for v in validation:
        lines.append(f"{v['file']}: errors against the measured efforts (N m or N)")
        names = list(v["models"])
        width = {m: max(12, len(m) + 5) for m in names}
        head = f"  {'joint':<18s}" + "".join(f"{m + ' RMS':>{width[m]}s}{m + ' max':>{width[m]}s}"
                                              for m in names)
        lines.append(head + f"{'noise floor':>13s}")
        for j, joint in enumerate(joints):
            row = f"  {joint:<18s}" + "".join(
                f"{v[m]['rms'][j]:{width[m]}.4g}{v[m]['max'][j]:{width[m]}.4g}" for m in names)
            lines.append(row + f"{v['noise_floor'][j]:13.4g}")
        lines.append("  (noise floor: RMS of the measured efforts above the cut-off)")
    return "\n".join(lines)


def format_identification(record: dict) -> str:
    """The record as text: condition numbers, base parameters, consistency, residuals."""
    cfg = record["config"]
    lines = [f"identification of {cfg['model']} from {len(cfg['data'])} experiment(s), "
             f"{record['samples_fitted']} samples fitted (cut-off "
             f"{cfg['filter']['cutoff_hz']:g} Hz)",
             f"condition number of the stacked base regressor: OLS "
             f"{record['condition_number']['OLS']:.4g}, "
             f"WLS {record['condition_number']['WLS']:.4g}",
             f"{len(record['base_parameters'])} base parameters (rank rule: "
             f"{cfg['base_rank_rule']})", "",
             f"{'':8s}{'URDF':>12s}{'WLS':>12s}{'sd':>10s}{'sd %':>8s}{'consistent':>12s}  "
             "combination"]
    for b in record["base_parameters"]:
        rel = b["wls_relative_sd_percent"]
        lines.append(f"{b['name']:8s}{b['urdf']:12.5g}{b['wls']:12.5g}{b['wls_sd']:10.3g}"
                     f"{rel if rel < 1e4 else float('inf'):8.3g}{b['consistent']:12.5g}  "
                     f"{b['combination']}")
    c = record["consistency"]
    eig = c["least_squares_nearest_urdf_min_eigenvalue"]
    bad = [str(i + 1) for i, e in enumerate(eig) if e < 0]
    lines += ["", "physical consistency (smallest pseudo-inertia eigenvalue per body, kg m^2):",
              "  consistent fit (" + c["consistent_fit_status"] + "): "
              + ", ".join(f"{e:.3g}" for e in c["consistent_min_pseudo_inertia_eigenvalue"]),
              "  least squares, nearest the URDF: " + ", ".join(f"{e:.3g}" for e in eig)
              + (f"  -> inconsistent bodies {', '.join(bad)}" if bad else ""),
              "  the WLS base parameters are "
              + ("" if c["least_squares_consistent"] else "NOT ")
              + "those of a physical arm: the nearest physical ones lie "
              + f"{c['wls_to_consistent_mahalanobis_squared_per_parameter']:.3g} squared "
              "standard deviations per base parameter away", "",
              "residual RMS per joint on the fitted (filtered) data:"]
    for name, values in record["residual_rms_per_joint"].items():
        lines.append(f"  {name:<11s}" + " ".join(f"{v:9.4g}" for v in values))
    lines += ["", f"{'standard parameter':<20s}{'unit':>10s}{'URDF':>13s}{'consistent':>13s}"]
    for p in record["standard_parameters"]:
        lines.append(f"{p['name']:<20s}{p['unit']:>10s}{p['urdf']:13.5g}{p['consistent']:13.5g}")
    return "\n".join(lines)


def write_figures(folder: Path, validation: list, joints: list) -> list:
    """``torques.png`` (measured and predicted efforts per joint, the first held-out
    experiment) and ``residuals.png`` (histograms of the identified model's errors)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v = validation[0]
    n = len(joints)
    cols = min(n, 4)
    rows = -(-n // cols)
    written = []
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.8 * rows), squeeze=False)
    for j, ax in enumerate(axes.flat):
        if j >= n:
            ax.axis("off")
            continue
        ax.plot(v["t"], v["measured"][:, j], color="0.6", lw=0.6, label="measured")
        for name, colour in zip(v["models"], ("tab:red", "tab:blue", "tab:green")):
            ax.plot(v["t"], v[name]["tau"][:, j], color=colour, lw=0.9, label=name)
        ax.set_title(joints[j], fontsize=9)
        ax.set_xlabel("t (s)")
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(folder / FIGURES[0], dpi=90, metadata={"Software": None})
    plt.close(fig)
    written.append(FIGURES[0])
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.5 * rows), squeeze=False)
    last = list(v["models"])[-1]
    for j, ax in enumerate(axes.flat):
        if j >= n:
            ax.axis("off")
            continue
        ax.hist(v[last]["tau"][:, j] - v["measured"][:, j], bins=50, color="tab:blue")
        ax.set_title(f"{joints[j]}: {last} - measured", fontsize=9)
    fig.tight_layout()
    fig.savefig(folder / FIGURES[1], dpi=90, metadata={"Software": None})
    plt.close(fig)
    written.append(FIGURES[1])
    return written
