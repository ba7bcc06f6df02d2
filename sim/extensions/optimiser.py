"""Constrained minimisation by differential evolution, with memo and progress.

``optimise`` wraps ``scipy.optimize.differential_evolution`` for problems whose
objective and constraints come from one expensive evaluation (a batch of
simulations): each distinct point is evaluated once, and only points that satisfy
every constraint can become the best.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import NonlinearConstraint, differential_evolution

__all__ = ["Optimum", "optimise"]


@dataclass
class Optimum:
    """Result of :func:`optimise`.

    Attributes
    ----------
    x : ndarray or None
        Best feasible point (None if no evaluated point was feasible).
    objective : float
        Objective at ``x`` (inf if none feasible).
    history : list of dict
        Per generation: evaluations so far, best feasible objective so far.
    evaluations : int
    """

    x: np.ndarray | None
    objective: float
    history: list = field(default_factory=list)
    evaluations: int = 0


def optimise(evaluate, bounds, *, seed: int, maxiter: int, popsize: int,
             progress=None, x0=None) -> Optimum:
    """Minimise ``objective`` subject to ``violations <= 0`` with differential evolution.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(x) -> (objective, violations)``, violations an array that must be
        <= 0 everywhere. Each distinct ``x`` is evaluated once (memoised).
    bounds : list of (low, high)
    seed, maxiter, popsize : int
        Passed to ``scipy.optimize.differential_evolution``.
    progress : callable, optional
        ``progress(generation, maxiter, best_objective)`` after each generation.
    x0 : array_like, optional
        A point included in the initial population (e.g. the paper's weights).
    """
    memo: dict[bytes, tuple[float, np.ndarray]] = {}
    best = {"x": None, "f": math.inf}
    history = []

    def cached(x):
        key = np.asarray(x, dtype=float).tobytes()
        if key not in memo:
            f, v = evaluate(np.asarray(x, dtype=float))
            v = np.atleast_1d(np.asarray(v, dtype=float))
            memo[key] = (float(f), v)
            if np.all(v <= 0) and f < best["f"]:
                best["x"], best["f"] = np.array(x, dtype=float), float(f)
        return memo[key]

    def callback(*_args, **_kwargs):
        history.append({"generation": len(history) + 1, "evaluations": len(memo),
                        "best_feasible_objective": best["f"]})
        if progress is not None:
            progress(len(history), maxiter, best["f"])

    constraint = NonlinearConstraint(lambda x: cached(x)[1], -np.inf, 0.0)
    differential_evolution(lambda x: cached(x)[0], bounds, constraints=(constraint,), seed=seed,
                           maxiter=maxiter, popsize=popsize, polish=False, tol=0.0,
                           callback=callback, x0=x0, init="sobol")
    return Optimum(x=best["x"], objective=best["f"], history=history, evaluations=len(memo))
