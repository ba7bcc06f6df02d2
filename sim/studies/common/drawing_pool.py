"""Drawing in worker processes: figures and an animation at once, on every core.

Matplotlib draws in one thread and holds the GIL, so drawings made at the same time need
processes. A :class:`DrawingPool` forks its workers when it is made (they share everything
already imported and loaded, and first run ``warm``, e.g. importing matplotlib, while the
command goes on: a study simulates meanwhile). :meth:`DrawingPool.run` then hands out jobs,
each a task's name among the ``tasks`` given at construction and its arguments as JSON, to
whichever worker is free, in the order given (give the longest first), and returns each
job's JSON result in that order. Nothing that comes through a pipe runs code or is
unpickled: a job names a function the worker already holds, and what a task reports on
its way (``progress``) and its result come back as JSON.

A failure in a worker comes back as plain JSON (the nearest of its types among
:data:`_ERRORS`, message, and an ``OSError``'s number and file) and is raised here as that
type, after every worker is ended. Leaving the pool (its ``with`` block, or :meth:`close`) stops the workers; when
the block fails or a signal ends the command they are ended (SIGTERM, which a worker
answers by unwinding, so that its temporary files are removed; SIGKILL after
:data:`_GRACE_S`). Without ``fork`` (not Linux) or with a single core the jobs run here,
one after the other.
"""
from __future__ import annotations

import json
import multiprocessing
import os
import signal
import sys
from multiprocessing.connection import wait

__all__ = ["DrawingPool"]

_GRACE_S = 1.0
_ERRORS = {e.__name__: e for e in (OSError, ValueError, KeyError, IndexError, TypeError,
                                   AttributeError, RuntimeError)}


class _Ended(BaseException):
    """SIGTERM in a worker: unwinds it (``finally`` clauses remove its temporary files)."""


def _ended(signum, frame):
    raise _Ended()


def _failure(err: BaseException) -> dict:
    """``err`` as JSON: the nearest of its classes among :data:`_ERRORS` (a ``ValueError``
    subclass as ``ValueError``, a ``FileNotFoundError`` as ``OSError`` with its number), its
    message, and an ``OSError``'s number and file."""
    kind = next((c.__name__ for c in type(err).__mro__ if _ERRORS.get(c.__name__) is c),
                "RuntimeError")
    message = err.args[0] if kind == "KeyError" and err.args else str(err)
    filename = getattr(err, "filename", None)
    return {"type": kind, "message": str(message), "errno": getattr(err, "errno", None),
            "strerror": getattr(err, "strerror", None),
            "filename": None if filename is None else str(filename)}


def _raise(about: dict):
    kind = _ERRORS.get(about.get("type"), RuntimeError)
    if kind is OSError and about.get("errno") is not None:
        raise OSError(about["errno"], about.get("strerror") or about["message"],
                      about.get("filename"))
    raise kind(about.get("message"))


def _send(connection, message: dict) -> None:
    connection.send_bytes(json.dumps(message).encode())


def _worker(connection, tasks: dict, warm) -> None:
    """A worker's life: ``warm()``, then jobs until told to stop or the pipe closes. It
    never returns into the code it was forked from (``os._exit``)."""
    status = 1
    try:
        signal.signal(signal.SIGTERM, _ended)
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the command's process ends us
        if warm is not None:
            warm()
        while True:
            try:
                job = json.loads(connection.recv_bytes().decode())
            except EOFError:  # the command has gone
                break
            if job.get("stop"):
                status = 0
                break
            try:
                result = tasks[job["task"]](**job["args"],
                                            progress=lambda k: _send(connection, {"progress": k}))
            except Exception as err:  # noqa: BLE001 - every failure goes back to the command
                _send(connection, {"error": _failure(err)})
                continue
            _send(connection, {"done": result})
    except BaseException as err:  # noqa: BLE001 - ended, or warm failed: said if it can be
        try:
            _send(connection, {"error": _failure(err) if isinstance(err, Exception) else
                               {"type": "RuntimeError", "message": "the drawing process was ended"}})
        except (OSError, ValueError):
            pass
    finally:
        try:
            connection.close()
        finally:
            os._exit(status)


def _forking(workers: int) -> bool:
    return workers > 1 and "fork" in multiprocessing.get_all_start_methods() \
        and (os.cpu_count() or 1) > 1


class DrawingPool:
    """``workers`` processes forked now, each running ``warm()`` first, then the jobs
    :meth:`run` gives it; ``tasks`` maps a task's name to a function
    ``f(**args, progress) -> JSON value``, where ``progress(value)`` hands a JSON value (how
    much more is done, say) to the ``progress`` that :meth:`run` was given.

    Use as a context manager. With fewer than two workers or cores, or without ``fork``,
    no process is made and the jobs run in this one.
    """

    def __init__(self, tasks: dict, workers: int | None = None, warm=None):
        self.tasks = dict(tasks)
        self._workers: list = []
        count = min(2, os.cpu_count() or 1) if workers is None else workers
        if not _forking(count):
            return
        context = multiprocessing.get_context("fork")
        sys.stdout.flush()  # or a worker would write what is buffered a second time
        sys.stderr.flush()
        try:
            for _ in range(count):
                here, there = context.Pipe(duplex=True)
                process = context.Process(target=_worker, args=(there, self.tasks, warm),
                                          daemon=True)
                process.start()
                there.close()
                self._workers.append((process, here))
        except BaseException:
            self._end()
            raise

    @property
    def processes(self) -> int:
        """Worker processes (0: the jobs run in this process)."""
        return len(self._workers)

    def run(self, jobs: list[tuple[str, dict]], progress=None, meanwhile=None) -> list:
        """Each job ``(task, args)`` done by a free worker, in the order given; their
        results in that order. ``progress(value)`` is called here as the tasks report;
        ``meanwhile()``, if given, once the first jobs are handed out (work of this
        process's own). The first failure ends every worker and is raised here (the pool
        is then closed)."""
        if not self._workers:
            report = progress or (lambda value: None)
            # the arguments as a worker would get them, through JSON
            done = [self.tasks[task](**json.loads(json.dumps(args)), progress=report)
                    for task, args in jobs]
            if meanwhile is not None:
                meanwhile()
            return done
        results: list = [None] * len(jobs)
        pending = list(enumerate(jobs))
        busy: dict = {}  # connection -> index of its job
        try:
            while pending or busy:
                for _, connection in self._workers:
                    if pending and connection not in busy:
                        index, (task, args) = pending.pop(0)
                        _send(connection, {"task": task, "args": args})
                        busy[connection] = index
                if meanwhile is not None:
                    meanwhile, then = None, meanwhile
                    then()
                for connection in wait(list(busy)):
                    message = self._receive(connection)
                    if "progress" in message:
                        if progress is not None:
                            progress(message["progress"])
                        continue
                    index = busy.pop(connection)
                    if "error" in message:
                        _raise(message["error"])
                    results[index] = message["done"]
        except BaseException:
            self._end()
            raise
        return results

    def _receive(self, connection) -> dict:
        try:
            return json.loads(connection.recv_bytes().decode())
        except EOFError:  # it ended without a word (killed)
            process = next(p for p, c in self._workers if c is connection)
            process.join(_GRACE_S)
            return {"error": {"type": "RuntimeError", "message": "a drawing process ended "
                              f"with status {process.exitcode}"}}

    def close(self) -> None:
        """Stop the workers (they finish no job: :meth:`run` has returned)."""
        for _, connection in self._workers:
            try:
                _send(connection, {"stop": True})
            except (OSError, ValueError):
                pass
        for process, _ in self._workers:
            process.join(_GRACE_S)
        self._end()

    def _end(self) -> None:
        """End every worker: SIGTERM, SIGKILL after :data:`_GRACE_S`."""
        workers, self._workers = self._workers, []
        for process, _ in workers:
            if process.is_alive():
                process.terminate()
        for process, connection in workers:
            process.join(_GRACE_S)
            if process.is_alive():
                process.kill()
                process.join()
            connection.close()

    def __enter__(self) -> DrawingPool:
        return self

    def __exit__(self, kind, value, traceback) -> bool:
        if kind is None:
            self.close()
        else:
            self._end()
        return False
