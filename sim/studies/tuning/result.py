"""The tuning study's result: ``tune.json``.

``tune.json`` holds ``config`` (the reading, seed, budget, objective, constraint, search
space), ``evaluations``, ``history`` (the best feasible energy per generation),
``feasible``, and when a feasible point was found ``weights`` (Q_o, R_o, delta_o),
``gains``, ``nominal`` (MSE and ECI per case of ISMC, the paper's OISMC and the tuned
OISMC), ``saving_percent`` (beside the paper's reported saving) and, when the check ran,
``robustness``; then ``seconds``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from sim.core.outputs import write_json
from sim.studies.tuning.spec import TuningSpec

__all__ = ["TuningResult", "RESULT_NAME"]

RESULT_NAME = "tune.json"


@dataclass
class TuningResult:
    """A finished tuning run.

    Attributes
    ----------
    spec : TuningSpec
        What ran.
    n : int
        The arm's number of joints.
    evaluations : int
        Candidates simulated.
    history : list of dict
        Per generation: ``generation`` and ``best_feasible_objective`` (N^2 m^2 s or None).
    weights : dict or None
        ``Q_o`` (2n,), ``R_o`` (n,), ``delta_o`` (n,) of the best feasible point (None if none).
    gains : list or None
        The LQR gain of the tuned weights (n, 2n).
    nominal : dict or None
        ``{"ismc" | "oismc_paper" | "oismc_tuned": {"mse", "eci", "eci_total"}}``.
    saving_percent : dict or None
        Energy saved against the paper's OISMC and against ISMC (%), beside the paper's figure.
    robustness : dict or None
        The check on perturbed plants (:func:`sim.studies.tuning.run.robustness_check`).
    seconds : float
        Wall time (s).
    search : dict or None
        With ``spec.controller``: the tunable fields and the log10 range of each one's factor;
        ``weights`` then holds the tuned fields, ``nominal`` the default and tuned designs.
    """

    spec: TuningSpec
    n: int
    evaluations: int
    history: list
    weights: dict | None = None
    gains: list | None = None
    nominal: dict | None = None
    saving_percent: dict | None = None
    robustness: dict | None = None
    seconds: float = field(default=0.0)
    search: dict | None = None

    @property
    def feasible(self) -> bool:
        return self.weights is not None

    def as_json(self) -> dict:
        """The content of ``tune.json``."""
        s, n = self.spec, self.n
        config = {"variant": s.reading, "seed": s.seed, "maxiter": s.maxiter,
                  "popsize": s.popsize, "dt": s.dt, "duration": s.duration,
                  "objective": "sum over cases I-III of total ECI (N^2 m^2 s)",
                  "constraint": "MSE of OISMC <= MSE of ISMC for every case and link",
                  "search": f"log10 of diag Q_o ({2 * n}), diag R_o ({n}), delta_o ({n})"}
        if s.controller is not None:
            config.update(controller=s.controller,
                          constraint=f"MSE of the tuned {s.controller}, summed over the "
                                     f"joints, <= (1 + {s.mse_tolerance:g}) x that of its "
                                     "default design, in every case",
                          search={k: {"log10_factor": list(v)} for k, v in self.search.items()})
        data = {"config": config,
                "evaluations": self.evaluations, "history": self.history,
                "feasible": self.feasible}
        if self.feasible:
            data.update(weights=self.weights, gains=self.gains, nominal=self.nominal,
                        saving_percent=self.saving_percent)
            if self.robustness is not None:
                data["robustness"] = self.robustness
        data["seconds"] = self.seconds
        return data

    def write(self, folder: Path) -> Path:
        """Write ``tune.json`` into ``folder`` (atomically); its path."""
        path = Path(folder) / RESULT_NAME
        write_json(path, self.as_json())
        return path
