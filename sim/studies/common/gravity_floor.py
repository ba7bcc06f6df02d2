"""What gravity alone demands along a reference: a floor under every ECI and every drive.

Along the reference ``q_r(t)``, summed and maximised over the control instants
``t_k = k dt`` (k = 0..N-1, the instants at which a held torque is applied), per joint:

    ECI_G = sum_k G(q_r(t_k))^2 dt           (N^2 m^2 s; the energy of holding the reference)
    tau_G = max_k |G(q_r(t_k))|              (N m; the torque that holds it anywhere along it)

both in one compiled loop (for a scenario the engine streams, ``Scenario.streamed``: via
points, recordings, the reference is sampled in NumPy a chunk at a time and ``G`` mapped
over the chunk instead). With a C compiler the samples go through the SIMD lanes
(:class:`~sim.engine.backends.reduction.LaneReduction`): lane ``l`` of ``W`` takes the
instants ``k = l, l + W, ...`` and the lanes are added at the end, a few nanoseconds per
sample; without one, :class:`~sim.engine.backends.reduction.Reduction` runs the instants in
turn in CasADi's virtual machine. The two agree to rounding (the lanes sum in another order
and take sin/cos from libmvec).
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from sim.core.scenarios import Scenario
from sim.engine.backends.reduction import LaneReduction, Reduction
from sim.engine.graph import reference_sample
from sim.engine.layout import REFERENCE, Blocks, reference_input
from sim.engine.settings import SimulationSettings

__all__ = ["floor_state", "gravity_reference_eci", "gravity_reference_eci_at",
           "gravity_holding_torque"]


def floor_state(n: int) -> Blocks:
    """The carried ``z``: ``k`` (the next instant), ``energy`` (n, sum of G^2 so far, N^2 m^2)
    and ``peak`` (n, max |G| so far, N m)."""
    return Blocks.of(k=1, energy=n, peak=n)


@lru_cache(maxsize=8)
def _floor_loop(model_functions_G: ca.Function, n: int, n_p: int, dt: float) -> Reduction:
    """:func:`floor_state` advanced by one control instant."""
    blocks = floor_state(n)
    z, r, p = ca.SX.sym("z", blocks.size), ca.SX.sym("r", REFERENCE.size(n)), ca.SX.sym("p", n_p)
    zs = blocks.split(z)
    G = model_functions_G(reference_sample(r, zs["k"] * dt, n).q, p)
    step = ca.Function("floor", [z, r, p], [blocks.pack(
        k=zs["k"] + 1, energy=zs["energy"] + G * G, peak=ca.fmax(zs["peak"], ca.fabs(G)))],
                       ["z", "r", "p"], ["z_next"])
    return Reduction(step, "gravity_floor")


@lru_cache(maxsize=8)
def _floor_lanes(model_functions_G: ca.Function, n: int, n_p: int, dt: float) -> LaneReduction:
    """The same loop in lanes: each lane advances ``k`` by the lane count ``W``, and counts
    only instants before ``end`` (the last, partial block of a horizon)."""
    from sim.engine.backends.lanes import native_width

    width = native_width()
    blocks = floor_state(n)
    z, r, p = ca.SX.sym("z", blocks.size), ca.SX.sym("r", REFERENCE.size(n)), ca.SX.sym("p", n_p)
    end = ca.SX.sym("end")
    zs = blocks.split(z)
    G = model_functions_G(reference_sample(r, zs["k"] * dt, n).q, p)
    counted = zs["k"] < end
    step = ca.Function("floor", [z, r, p, end],
                       [blocks.pack(k=zs["k"] + width, energy=zs["energy"] + counted * (G * G),
                                    peak=ca.fmax(zs["peak"], counted * ca.fabs(G)))],
                       ["z", "r", "p", "end"], ["z_next"])
    return LaneReduction(step, "gravity_floor", width=width)


#: Instants per chunk of a sampled reference
_CHUNK = 1 << 14


def _along_samples(model, scenario: Scenario, dt: float, ends) -> list[dict]:
    """:func:`_along_reference` for a streamed scenario: ``q_r`` sampled in chunks of
    :data:`_CHUNK` instants, ``G`` mapped over each."""
    n, G = model.n, model.functions["G"]
    energy, peak, done, at = np.zeros(n), np.zeros(n), 0, {}
    for end in sorted(set(ends)):
        while done < end:
            count = min(_CHUNK, end - done)
            q = scenario.reference_angles((done + np.arange(count)) * dt)
            g = np.asarray(G.map(count)(q.T, model.p), dtype=float)
            energy, peak = energy + (g * g).sum(axis=1), np.maximum(peak, np.abs(g).max(axis=1))
            done += count
        at[end] = {"k": np.array([end]), "energy": energy.copy(), "peak": peak.copy()}
    return [at[end] for end in ends]


def _along_reference(model, scenario: Scenario, dt: float, ends) -> list[dict]:
    """:func:`floor_state` (split by block) along ``scenario``'s reference after each of
    ``ends`` instants (one pass along the longest)."""
    if getattr(scenario, "streamed", False):
        return _along_samples(model, scenario, dt, ends)
    n, r = model.n, reference_input(scenario)
    blocks = floor_state(n)
    lanes = _floor_lanes(model.functions["G"], n, model.p.size, dt)
    at = {}
    if not lanes.available:
        loop = _floor_loop(model.functions["G"], n, model.p.size, dt)
        z, done = np.zeros(blocks.size), 0
        for end in sorted(set(ends)):
            z = loop.run(z, {"r": r, "p": model.p}, end - done)
            done, at[end] = end, blocks.split(z)
        return [at[end] for end in ends]
    W = lanes.width
    lane_z = np.zeros((W, blocks.size))
    lane_z[:, blocks.slice("k")] = np.arange(W)[:, None]
    constants = {"r": np.tile(r, (W, 1)), "p": np.tile(model.p, (W, 1))}
    done = 0  # whole blocks of W instants
    for end in sorted(set(ends)):
        lane_z = lanes.run(lane_z, {**constants, "end": np.full(W, np.inf)}, end // W - done)
        done = end // W
        # the instants of the last, partial block: counted on a copy, the pass goes on
        last = lane_z if end % W == 0 else lanes.run(lane_z, {**constants, "end": np.full(W, end)}, 1)
        at[end] = {"k": np.array([end]),
                   "energy": last[:, blocks.slice("energy")].sum(axis=0),
                   "peak": last[:, blocks.slice("peak")].max(axis=0)}
    return [at[end] for end in ends]


def gravity_reference_eci(model, scenario: Scenario, settings: SimulationSettings) -> list[float]:
    """``int_0^T G(q_r(t))^2 dt`` per joint (N^2 m^2 s): the energy of the torque that
    holds the arm on its reference against gravity alone.

    Not a strict lower bound for every trajectory (dynamic torques can cancel part
    of G while moving), but every controller that tracks the reference closely
    must deliver about this much.
    """
    return gravity_reference_eci_at(model, scenario, settings.dt, [settings.duration])[0]


def gravity_reference_eci_at(model, scenario: Scenario, dt: float, horizons) -> list[list[float]]:
    """:func:`gravity_reference_eci` for each of ``horizons`` (s, whole multiples of ``dt``),
    in one pass of the compiled loop along the longest."""
    ends = [int(round(h / dt)) for h in horizons]
    return [(z["energy"] * dt).tolist() for z in _along_reference(model, scenario, dt, ends)]


def gravity_holding_torque(model, scenario: Scenario, settings: SimulationSettings) -> list[float]:
    """``max_k |G(q_r(t_k))|`` per joint (N m): the smallest torque limit under which the
    drive can hold the arm still at every point of the reference.

    A drive limited below it cannot track the reference even quasi-statically; tracking
    (acceleration, the controllers' corrections) needs more on top.
    """
    return _along_reference(model, scenario, settings.dt, [settings.steps])[0]["peak"].tolist()
