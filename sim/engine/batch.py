"""Many runs of one closed loop: SIMD lanes where the CPU has them, threads across groups.

:func:`run_batch` takes K runs (their inputs from :meth:`Simulator.prepare`, and optionally
a per-step input stream each), puts them W at a time into the lanes of
:mod:`sim.engine.backends.lanes`, advances every group chunk by chunk and returns each
run's :class:`~sim.core.metrics.RunMetrics`. Groups are fixed by the runs' order alone, and each
group's numbers depend only on its own runs, so the results do not depend on the number of
threads. Without a compiler (or with ``lanes=False``) each run goes through the scalar
engine instead.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

from sim.engine.simulator import CHUNK_STEPS, Simulator

__all__ = ["run_batch", "lockstep"]


def lockstep(groups: list, w=None, per_group: bool = False) -> list[list]:
    """Run lane groups to the end of the horizon in lockstep, chunk by chunk.

    ``groups`` holds ``(simulator, lanes backend, [prepared inputs per run])``, all with the
    same horizon; ``w(start, count)``, if given, returns one array of per-step rows per lane
    for the chunk, shared by every group (the same exogenous input drives lane ``l`` of each
    group), or with ``per_group`` ``w(g, start, count)`` those of group ``g`` (each group's
    own references streamed after a shared noise). Returns each group's run metrics, in
    order.
    """
    steps = groups[0][0].settings.steps
    states = [backend.start([sim.initial_state(i) for i in inputs], inputs)
              for sim, backend, inputs in groups]
    done = 0
    while done < steps:
        count = min(CHUNK_STEPS, steps - done)
        live = [(g, st) for g, st in zip(groups, states) if st.taken == done]
        if not live:  # every lane of every group has diverged
            break
        shared = None if w is None or per_group else w(done, count)
        for g, ((_, backend, _), state) in enumerate(zip(groups, states)):
            if state.taken != done:
                continue
            backend.advance(state, count, w(g, done, count) if per_group else shared)
        done += count
    return [[sim.metrics_of(backend.lane(state, l), inputs, min(state.taken, steps))
             for l, inputs in enumerate(runs)]
            for (sim, backend, runs), state in zip(groups, states)]


def run_batch(simulator: Simulator, runs: list[dict], streams=None, *, threads: int = 2,
              lanes: bool = True, math: str = "fast") -> list:
    """The metrics of every run (``runs[k]`` from :meth:`Simulator.prepare`; ``streams[k]``,
    if given, a callable ``(start, count) -> rows`` of run k's per-step input)."""
    backend = simulator.lanes(math) if lanes else None
    if backend is None:
        def scalar(k):
            traj = simulator.run(runs[k], None if streams is None else streams[k], record=False)
            return traj.metrics
        indices = range(len(runs))
        if threads > 1 and len(runs) > 1:
            with ThreadPoolExecutor(max_workers=threads) as pool:
                return list(pool.map(scalar, indices))
        return [scalar(k) for k in indices]

    W = backend.width
    starts = list(range(0, len(runs), W))

    def group(start: int):
        members = runs[start: start + W]

        def rows(first, count):
            return [streams[start + j](first, count) for j in range(len(members))]

        return lockstep([(simulator, backend, members)], None if streams is None else rows)[0]

    if threads > 1 and len(starts) > 1:
        with ThreadPoolExecutor(max_workers=threads) as pool:
            parts = list(pool.map(group, starts))
    else:
        parts = [group(s) for s in starts]
    return [m for part in parts for m in part]
