"""Checks a command makes before any work, beyond its options': the run and the cluster.

:func:`refuse_idle_profile`: a hardware profile must leave the run something to do (a
control period no longer than the run, a delay that lets a torque arrive before it ends).

``--scheduler``: before any sample runs, :func:`connect_or_exit` first probes the address
with a plain TCP connection (a Dask scheduler greets every connection at once, so a port that
accepts and then stays silent is named after ``timeout`` seconds, where ``distributed.Client``
would wait forever), then connects, then waits up to ``timeout`` seconds for a worker, with a
notice if none has joined (the study then waits for one). :func:`scheduler_gone` tells a run
that ended because the scheduler went away, for one line instead of a traceback.
"""
from __future__ import annotations

import socket
import sys
import time

__all__ = ["refuse_idle_profile", "connect_or_exit", "probe", "scheduler_gone",
           "CONNECT_TIMEOUT"]


def refuse_idle_profile(parser, flag: str, profile, settings) -> None:
    """``parser.error`` (one line naming ``flag``) unless ``profile``'s control period fits in
    the run of ``settings`` and its delay lets a torque arrive before the run ends
    (:meth:`sim.engine.hardware.HardwareProfile.check_run`)."""
    from sim.engine.hardware import HardwareProfileError

    try:
        profile.check_run(settings.duration, settings.dt)
    except HardwareProfileError as err:
        parser.error(f"argument {flag}: {err}")


#: Seconds to reach the scheduler, and to wait for its first worker before the notice.
CONNECT_TIMEOUT = 10.0


def probe(address: str, timeout: float) -> str | None:
    """Why ``address`` is not a scheduler that answers within ``timeout`` s, or None (only
    ``tcp://`` addresses are probed; others are left to Dask)."""
    from distributed.comm.addressing import get_address_host_port, parse_address

    scheme, _ = parse_address(address)
    if scheme != "tcp":
        return None
    host, port = get_address_host_port(address)
    try:
        with socket.create_connection((host, port), timeout=timeout) as sock:
            sock.settimeout(timeout)
            first = sock.recv(1)
    except TimeoutError:
        return (f"cannot reach the Dask scheduler at {address}: it accepts connections but "
                f"says nothing within {timeout:g} s (not a Dask scheduler, or a stuck one)")
    except OSError as err:
        return f"cannot reach the Dask scheduler at {address} ({err.strerror or err})"
    if not first:
        return f"cannot reach the Dask scheduler at {address}: it closes every connection"
    return None


def _workers(client) -> int:
    try:
        return len(client.scheduler_info().get("workers", {}))
    except Exception:  # noqa: BLE001 - a scheduler that went away: the run will say so
        return 0


def connect_or_exit(parser, address: str | None, timeout: float = CONNECT_TIMEOUT):
    """A ``distributed.Client`` of ``address`` (None for local threads); a scheduler that
    cannot be reached within ``timeout`` s exits 2 naming ``--scheduler``, before anything
    runs; no worker within ``timeout`` s gives a notice."""
    if address is None:
        return None
    import logging

    from sim.studies.robustness.run import SchedulerError, connect

    why = probe(address, timeout)
    if why is not None:
        parser.error(f"argument --scheduler: {why}")
    try:
        client = connect(address, timeout)
    except SchedulerError as err:
        parser.error(f"argument --scheduler: {err}")
    # the client's own INFO records (a closed connection's traceback among them, logged as it
    # happens, before the run can end in one line) are not the command's output; its
    # warnings and errors still are
    logging.getLogger("distributed").setLevel(logging.WARNING)
    deadline = time.monotonic() + timeout
    while not _workers(client) and time.monotonic() < deadline:
        time.sleep(0.1)
    if not _workers(client):
        print(f"armctl: no Dask worker has joined the scheduler at {address} within "
              f"{timeout:g} s; the study waits for one (start one with `dask worker "
              f"{address}`)", file=sys.stderr, flush=True)
    return client


def scheduler_gone(err: BaseException) -> bool:
    """Whether ``err`` ended a run because the Dask scheduler went away."""
    try:
        from distributed.comm.core import CommClosedError
    except ImportError:
        return False
    import asyncio
    import concurrent.futures

    return isinstance(err, (CommClosedError, ConnectionError, asyncio.TimeoutError,
                            concurrent.futures.CancelledError, TimeoutError))
