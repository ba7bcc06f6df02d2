"""The tuning study as text and figures."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.core.scenarios import CASE_NAMES
from sim.studies.tuning.result import TuningResult

__all__ = ["format_tuning", "write_figures"]


def _case_labels(result: TuningResult, count: int) -> list[str]:
    """Cases I-III, or a scenario file's cases by number (``tune.json`` keeps them in order)."""
    return list(CASE_NAMES) if result.spec.scenario_file is None else [
        str(i + 1) for i in range(count)]


def format_tuning(result: TuningResult) -> str:
    """The tuned weights, each law's total ECI and MSE per case, the energy saved, and the
    check on perturbed plants."""
    if result.spec.controller is not None:
        return _format_law(result)
    if not result.feasible:
        return "no feasible weights found: OISMC never reached ISMC's MSE in every case"
    w = {k: np.asarray(v) for k, v in result.weights.items()}
    lines = [f"weights: Q_o = {np.round(w['Q_o'], 4).tolist()}, "
             f"R_o = {np.round(w['R_o'], 5).tolist()}, "
             f"delta_o = {np.round(w['delta_o'], 4).tolist()}"]
    links = ", ".join(f"joint {i + 1}" for i in range(result.n))
    for label in ("ismc", "oismc_paper", "oismc_tuned"):
        r = result.nominal[label]
        lines.append(f"{label:12s} total ECI {r['eci_total']:10.2f}   MSE per case ({links}): "
                     + "  ".join(f"{c}: " + ", ".join(f"{v:.3g}" for v in m)
                                 for c, m in zip(_case_labels(result, len(r["mse"])), r["mse"])))
    saving = result.saving_percent
    lines.append(f"energy saved: {saving['vs_paper_oismc']:.1f} % against the paper's OISMC, "
                 f"{saving['vs_ismc']:.1f} % against ISMC (the paper reports "
                 f"{saving['paper_reported_oismc_vs_ismc']:g} % for its OISMC against ISMC)")
    if result.robustness is not None:
        rob = result.robustness
        for label in ("oismc_paper", "oismc_tuned"):
            lines.append(f"{rob['samples']} perturbed plants, {label}: MSE within ISMC's on "
                         f"{100 * rob[label]['fraction_mse_within_ismc']:.0f} % of them, median "
                         f"energy saving against ISMC "
                         f"{rob[label]['median_eci_saving_vs_ismc_percent']:.1f} %")
    return "\n".join(lines)


def write_figures(out: Path, result: TuningResult) -> list[str]:
    """The convergence figure; its file name."""
    from sim.studies.tuning.figures import write_tune_figure

    return [write_tune_figure(out, result.as_json())]


def _format_law(result: TuningResult) -> str:
    """:func:`format_tuning` of a law tuned at its default design's MSE."""
    name = result.spec.controller
    if not result.feasible:
        return (f"no feasible design found: no candidate of {name} reached its default "
                "design's MSE in every case")
    lines = [f"tuned {name}: " + ", ".join(
        f"{k} = {np.round(v, 4).tolist() if isinstance(v, list) else f'{v:.4g}'}"
        for k, v in result.weights.items())]
    joints = ", ".join(f"joint {i + 1}" for i in range(result.n))
    for label, r in result.nominal.items():
        lines.append(f"{label:24s} total ECI {r['eci_total']:12.6g}   MSE per case ({joints}): "
                     + "  ".join(f"{i + 1}: " + ", ".join(f"{v:.3g}" for v in m)
                                 for i, m in enumerate(r["mse"])))
    lines.append(f"energy saved against the default design: "
                 f"{result.saving_percent['vs_default']:.1f} %")
    if result.robustness is not None:
        rob, tuned = result.robustness, f"{name}_tuned"
        lines.append(f"{rob['samples']} perturbed plants: MSE within the default design's on "
                     f"{100 * rob[tuned]['fraction_mse_within_default']:.0f} % of them, median "
                     f"energy saving {rob[tuned]['median_eci_saving_vs_default_percent']:.1f} %")
    return "\n".join(lines)
