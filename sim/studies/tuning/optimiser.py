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
             progress=None, x0=None, evaluate_many=None) -> Optimum:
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
    evaluate_many : callable, optional
        ``evaluate_many(X) -> [(objective, violations) per row of X]``: a whole population
        at once. The search then runs SciPy's vectorised form (``vectorized=True``,
        ``updating="deferred"``: each generation is evaluated as one batch).
    """
    memo: dict[bytes, tuple[float, np.ndarray]] = {}
    best = {"x": None, "f": math.inf}
    history = []

    def remember(x, f, v):
        v = np.atleast_1d(np.asarray(v, dtype=float))
        memo[np.asarray(x, dtype=float).tobytes()] = (float(f), v)
        if np.all(v <= 0) and f < best["f"]:
            best["x"], best["f"] = np.array(x, dtype=float), float(f)

    def cached(x):
        key = np.asarray(x, dtype=float).tobytes()
        if key not in memo:
            remember(x, *evaluate(np.asarray(x, dtype=float)))
        return memo[key]

    def cached_rows(X):
        """``X`` of shape (dimensions, S): each column's (objective, violations)."""
        points = [np.ascontiguousarray(X[:, j], dtype=float) for j in range(X.shape[1])]
        new = [x for x in dict.fromkeys(x.tobytes() for x in points) if x not in memo]
        if new:
            fresh = [np.frombuffer(key) for key in new]
            for x, (f, v) in zip(fresh, evaluate_many(np.array(fresh))):
                remember(x, f, v)
        return [memo[x.tobytes()] for x in points]

    def callback(*_args, **_kwargs):
        history.append({"generation": len(history) + 1, "evaluations": len(memo),
                        "best_feasible_objective": best["f"]})
        if progress is not None:
            progress(len(history), maxiter, best["f"])

    common = dict(seed=seed, maxiter=maxiter, popsize=popsize, polish=False, tol=0.0,
                  callback=callback, x0=x0, init="sobol")
    if evaluate_many is None:
        constraint = NonlinearConstraint(lambda x: cached(x)[1], -np.inf, 0.0)
        differential_evolution(lambda x: cached(x)[0], bounds, constraints=(constraint,), **common)
    else:
        def objectives(X):
            X = X.reshape(len(bounds), -1)
            return np.array([f for f, _ in cached_rows(X)])

        def violations(X):
            X = X.reshape(len(bounds), -1)
            return np.column_stack([v for _, v in cached_rows(X)])

        constraint = NonlinearConstraint(violations, -np.inf, 0.0)
        differential_evolution(objectives, bounds, constraints=(constraint,), vectorized=True,
                               updating="deferred", **common)
    return Optimum(x=best["x"], objective=best["f"], history=history, evaluations=len(memo))
