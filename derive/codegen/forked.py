"""CasADi functions built in a forked process while this one builds others.

``python -m derive --urdf`` builds the regressor ``Y, pi`` (:mod:`derive.codegen.regressor`,
its own Newton-Euler pass in symbolic parameters) in a child forked once the URDF is read,
while this process derives M ... points (:mod:`derive.codegen.chain`): on two cores the
two run at the same time.

The functions come back as their tapes (:mod:`armctl.base.tape`: plain arrays, a JSON
header and the arrays' bytes on a pipe; no pickle, no CasADi deserialisation) and are
rebuilt with :func:`~armctl.base.tape.function_from_tape`, which checks every instruction;
a rebuilt function has the same algorithm, instruction for instruction, so its ``.casadi``
file, tape and C source are the same bytes (``tests/test_derive_speed.py``).

The child inherits this process's signal handling (:mod:`armctl.base.interrupts`); when
this process is interrupted, or fails, before the result is in, the child is ended with
SIGTERM and waited for.
"""
from __future__ import annotations

import json
import os

import numpy as np

from armctl.base.tape import TAPE_KEYS, function_from_tape, tape_of

__all__ = ["Forked", "WorkerError", "cores"]


class WorkerError(RuntimeError):
    """A forked worker process ended before it sent all it was to send."""


def cores() -> int:
    """The cores this process may run on (at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def _send(conn, functions: dict) -> None:
    header, blobs = {}, []
    for key, fun in functions.items():
        tape = tape_of(fun)
        header[key] = {"name": fun.name(), "in": fun.name_in(), "out": fun.name_out(),
                       "arrays": {part: [str(tape[part].dtype), list(tape[part].shape)]
                                  for part in TAPE_KEYS}}
        blobs += [np.ascontiguousarray(tape[part]).tobytes() for part in TAPE_KEYS]
    conn.send_bytes(json.dumps(header).encode())
    for blob in blobs:
        conn.send_bytes(blob)


def _receive(conn) -> dict:
    header, functions = json.loads(conn.recv_bytes()), {}
    for key, spec in header.items():
        tape = {}
        for part in TAPE_KEYS:
            dtype, shape = spec["arrays"][part]
            if dtype not in ("int64", "float64"):
                raise WorkerError(f"tape {key}.{part}: dtype {dtype}")
            tape[part] = np.frombuffer(conn.recv_bytes(), dtype=dtype).reshape(shape)
        functions[key] = function_from_tape(spec["name"], tape, spec["in"], spec["out"],
                                            where=f"the forked {key}")
    return functions


def _child(build, args, conn) -> None:
    try:
        _send(conn, build(*args))
    finally:
        conn.close()


class Forked:
    """``build(*args)`` (a dict of CasADi functions) in a process forked now;
    :meth:`result` waits for it and returns the functions. Use as a context manager: on
    leaving it the child is ended if it still runs, and waited for."""

    def __init__(self, build, *args, what: str = "functions"):
        import multiprocessing

        self.what = what
        context = multiprocessing.get_context("fork")
        self._receive, send = context.Pipe(duplex=False)
        self._process = context.Process(target=_child, args=(build, args, send), daemon=True)
        self._process.start()
        send.close()
        self._done = False

    def result(self) -> dict:
        try:
            functions = _receive(self._receive)
            self._done = True
            return functions
        except EOFError:
            self._process.join()
            raise WorkerError(f"the process building the {self.what} ended with status "
                              f"{self._process.exitcode} before it was done") from None

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> bool:
        if not self._done and self._process.is_alive():
            self._process.terminate()
        self._process.join()
        self._receive.close()
        return False
