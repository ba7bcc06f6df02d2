"""Several planar models in one command: one start-up, shared SymPy work, one process per core.

``python -m derive --committed`` (``make derive``) derives the models of :data:`COMMITTED`
this way, each into its own folder exactly as :func:`derive.codegen.planar.write_model`
alone writes it (the same function is called, so the files are the same bytes):

- **one start-up**: Python, SymPy and CasADi are imported once, by this process, before the
  workers are forked from it (the imports are most of a single model's time);
- **shared work**: the models are grouped by their number of links. The arms of a group
  differ only in where ``q1 = 0`` points, so they share the kinetic energy and M, C, V
  (:func:`derive.planar.lagrange.kinetic_terms`) and Appendix II's printed linearisation,
  which the process deriving the group derives once for all of them;
- **one process per core**: the groups are spread over at most ``jobs`` worker processes,
  longest first onto the least loaded (the work of an n-link arm grows about as n^3), and
  the workers run at the same time.

A worker reports each model as one JSON line on a pipe (:class:`Outcome`: no pickle); a
refused folder or a full disk is an outcome, not a traceback. A worker that ends without
reporting all its models is a :class:`WorkerError`. When this process is interrupted
(SIGTERM, Ctrl-C) it ends its workers with SIGTERM and waits for them: each removes its
temporary folder as a single ``write_model`` does (:mod:`armctl.base.interrupts`).
"""
from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from derive.codegen.artifacts import OutputFolderError
from derive.codegen.forked import WorkerError, cores
from derive.codegen.planar import write_model

__all__ = ["COMMITTED", "Outcome", "WorkerError", "derive_models", "derive_in_turn",
           "plan", "cores"]

#: The planar models committed under ``generated/``, in the order ``make derive`` reports
#: them: (folder name, links, where q1 = 0 points).
COMMITTED = (("arm2", 2, "horizontal"), ("arm3", 3, "horizontal"),
             ("arm2_hanging", 2, "hanging"), ("arm2_upright", 2, "upright"))


@dataclass(frozen=True)
class Outcome:
    """What became of one model.

    ``status`` 0: written into ``out``, ``links`` joints and ``functions`` functions in
    ``seconds`` (s, wall, in its worker); 1: the disk was full, 2: ``out`` was refused, with
    ``message`` the one line saying so (``out`` is left as it was).
    """

    name: str
    out: str
    status: int
    message: str = ""
    links: int = 0
    functions: int = 0
    seconds: float = 0.0


def plan(specs, jobs: int) -> list[list[tuple]]:
    """``specs`` ((name, links, q1_zero) each) in at most ``jobs`` bins, one per worker:
    grouped by ``links`` (a group stays in one bin, which derives its shared terms once),
    the groups placed longest first (``count * links**3``) onto the least loaded bin; the
    models keep their order in ``specs`` within a bin. Empty bins are dropped."""
    groups: dict[int, list[tuple]] = {}
    for spec in specs:
        groups.setdefault(spec[1], []).append(spec)
    bins: list[list[tuple]] = [[] for _ in range(max(1, jobs))]
    loads = [0] * len(bins)
    for links, group in sorted(groups.items(), key=lambda g: (-len(g[1]) * g[0] ** 3, g[0])):
        lightest = loads.index(min(loads))
        bins[lightest].extend(group)
        loads[lightest] += len(group) * links ** 3
    return [b for b in bins if b]


def _derive_one(name: str, links: int, q1_zero: str, root: Path) -> Outcome:
    from armctl.base.disk import full_message, is_full

    out = root / name
    start = time.perf_counter()
    try:
        manifest = write_model(links, out, q1_zero)
    except OutputFolderError as err:
        return Outcome(name, str(out), 2, str(err))
    except OSError as err:
        if not is_full(err):
            raise
        return Outcome(name, str(out), 1, f"{full_message(err, out)}; {out} is as it was")
    return Outcome(name, str(out), 0, links=manifest["links"],
                   functions=len(manifest["functions"]), seconds=time.perf_counter() - start)


def derive_in_turn(specs, root: Path, report=None) -> list[Outcome]:
    """Derive ``specs`` one after the other in this process, into ``root/<name>``;
    ``report(outcome)`` is told each as it is done."""
    outcomes = []
    for name, links, q1_zero in specs:
        outcomes.append(_derive_one(name, links, q1_zero, Path(root)))
        if report is not None:
            report(outcomes[-1])
    return outcomes


def _worker(specs, root: Path, conn) -> None:
    try:
        for name, links, q1_zero in specs:
            outcome = _derive_one(name, links, q1_zero, root)
            conn.send_bytes(json.dumps(asdict(outcome)).encode())
    finally:
        conn.close()


def derive_models(specs, root: Path, jobs: int | None = None, report=None) -> list[Outcome]:
    """Derive ``specs`` ((folder name, links, q1_zero) each) into ``root/<name>``, in at
    most ``jobs`` worker processes (default :func:`cores`) forked from this one, as the
    module describes; ``report(outcome)`` is told each model as it is done. Returns the
    outcomes in the order of ``specs``. With one bin (one core, or one group) the models
    are derived in this process."""
    import multiprocessing
    from multiprocessing.connection import wait

    root = Path(root)
    bins = plan(specs, cores() if jobs is None else jobs)
    if len(bins) <= 1:
        return derive_in_turn(specs, root, report)
    context = multiprocessing.get_context("fork")  # the imports are inherited, not redone
    workers, done = [], {}
    try:
        for specs_of_bin in bins:
            receive, send = context.Pipe(duplex=False)
            process = context.Process(target=_worker, args=(specs_of_bin, root, send),
                                      daemon=True)
            process.start()
            send.close()
            workers.append((process, receive, specs_of_bin))
        pending = {receive: specs_of_bin for _, receive, specs_of_bin in workers}
        while pending:
            for conn in wait(list(pending)):
                try:
                    outcome = Outcome(**json.loads(conn.recv_bytes()))
                except EOFError:
                    del pending[conn]
                    continue
                done[outcome.name] = outcome
                if report is not None:
                    report(outcome)
        for process, _, specs_of_bin in workers:
            process.join()
            missing = [name for name, _, _ in specs_of_bin if name not in done]
            if missing:
                raise WorkerError(f"the process deriving {', '.join(missing)} ended with "
                                  f"status {process.exitcode} before it was done")
    finally:
        for process, receive, _ in workers:
            if process.is_alive():
                process.terminate()
        for process, receive, _ in workers:
            process.join()
            receive.close()
    return [done[name] for name, _, _ in specs]
