"""Two pieces of drawing at once: one in a forked child process, one here.

Matplotlib draws in one thread and holds the GIL, so figures and an animation drawn side by
side need two processes. :func:`side_by_side` forks a child (which shares everything already
imported and loaded, and writes its files itself, atomically) for ``there`` and runs
``here`` meanwhile. A failure in the child comes back as plain JSON (its type among
:data:`_ERRORS`, message, and an ``OSError``'s number and file), never pickled, and is raised
here as the same type. If ``here`` fails or a signal ends the command, the child is ended
(SIGTERM, which it answers as the command would: temporary files removed; SIGKILL after
:data:`_GRACE_S`).
"""
from __future__ import annotations

import json
import multiprocessing
import os
import sys

__all__ = ["side_by_side"]

_GRACE_S = 1.0
_ERRORS = {e.__name__: e for e in (OSError, ValueError, KeyError, IndexError, TypeError,
                                   AttributeError, RuntimeError)}


def _child(there, connection) -> None:
    try:
        there()
    except BaseException as err:  # noqa: BLE001 - every failure goes back to the parent
        kind = next((name for name, e in _ERRORS.items() if type(err) is e), "RuntimeError")
        message = err.args[0] if kind == "KeyError" and err.args else str(err)
        filename = getattr(err, "filename", None)
        about = {"type": kind, "message": str(message), "errno": getattr(err, "errno", None),
                 "strerror": getattr(err, "strerror", None),
                 "filename": None if filename is None else str(filename)}
        connection.send_bytes(json.dumps(about).encode())
        connection.close()
        os._exit(1)
    connection.send_bytes(b"{}")
    connection.close()


def _raise(about: dict):
    kind = _ERRORS.get(about.get("type"), RuntimeError)
    if kind is OSError and about.get("errno") is not None:
        raise OSError(about["errno"], about.get("strerror") or about["message"],
                      about.get("filename"))
    raise kind(about.get("message"))


def side_by_side(here, there) -> None:
    """Run ``there()`` in a forked child and ``here()`` in this process; returns when both
    have ended, raising the first failure (``here``'s, else the child's). Without ``fork``
    (not Linux) or with a single core both run here, one after the other."""
    if "fork" not in multiprocessing.get_all_start_methods() or (os.cpu_count() or 1) < 2:
        here()
        there()
        return
    context = multiprocessing.get_context("fork")
    receive, send = context.Pipe(duplex=False)
    sys.stdout.flush()  # or the child would write what is buffered a second time
    sys.stderr.flush()
    child = context.Process(target=_child, args=(there, send), daemon=True)
    child.start()
    send.close()
    try:
        here()
        try:
            message = receive.recv_bytes()
        except EOFError:  # it ended without a word (killed)
            message = b""
        child.join()
    except BaseException:
        child.terminate()
        child.join(_GRACE_S)
        if child.is_alive():
            child.kill()
            child.join()
        raise
    finally:
        receive.close()
    about = json.loads(message.decode()) if message else {
        "type": "RuntimeError", "message": f"the drawing process ended with status {child.exitcode}"}
    if about:
        _raise(about)
