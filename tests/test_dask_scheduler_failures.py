"""Issue #25 row 21: ``--scheduler`` on a port that accepts and never replies is refused after
``--connect-timeout``; a scheduler without workers gives a notice; a scheduler that dies
mid-run gives one line (exit 1), not a traceback."""
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

pytest.importorskip("distributed")

from tests.test_dask_cluster import _address, _start, _stop  # noqa: E402

ARGV = ["--duration", "1", "--dt", "1e-3", "--no-plots", "--phi", "--case", "I",
        "--controller", "ismc"]


def _robustness(args, tmp_path, env=None, **kwargs):
    return subprocess.Popen([sys.executable, "-m", "sim.robustness", *args, "--out",
                             str(tmp_path / "rob")], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            env={**os.environ, **(env or {})}, **kwargs)


def test_a_port_that_never_replies_is_refused_after_the_timeout(tmp_path):
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    held = []
    threading.Thread(target=lambda: held.extend(server.accept() for _ in range(8)),
                     daemon=True).start()
    start = time.monotonic()
    run = _robustness([*ARGV, "--samples", "2", "--connect-timeout", "1", "--scheduler",
                       f"tcp://127.0.0.1:{server.getsockname()[1]}"], tmp_path)
    _, err = run.communicate(timeout=60)
    lines = err.strip().splitlines()
    assert run.returncode == 2 and len(lines) == 1, err
    assert "--scheduler" in lines[0] and "says nothing within 1 s" in lines[0]
    assert time.monotonic() - start < 30 and not (tmp_path / "rob").exists()
    server.close()


@pytest.fixture
def scheduler(tmp_path):
    """``(address, process)`` of a scheduler with no worker yet."""
    env = {**os.environ, "ARMCTL_CACHE": str(tmp_path / "worker-cache")}
    log_path = tmp_path / "scheduler.log"
    with open(log_path, "w") as log:
        process = _start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
                          "--no-dashboard"], log, env)
    try:
        yield _address(log_path, process, time.monotonic() + 30), process, env
    finally:
        _stop(process)


def test_a_scheduler_without_workers_gives_a_notice(scheduler, tmp_path):
    address, _, _ = scheduler
    run = _robustness([*ARGV, "--samples", "2", "--connect-timeout", "1", "--scheduler", address],
                      tmp_path)
    notice = run.stderr.readline()
    assert f"no Dask worker has joined the scheduler at {address} within 1 s" in notice
    run.send_signal(signal.SIGTERM)
    _, err = run.communicate(timeout=30)
    # before or after its output folder is set up (where the signal ends it with 128 + 15)
    assert run.returncode in (-signal.SIGTERM, 128 + signal.SIGTERM), err
    assert "Traceback" not in err and not (tmp_path / "rob").exists(), err


def test_a_scheduler_that_dies_mid_run_is_one_line(scheduler, tmp_path):
    address, process, env = scheduler
    with open(tmp_path / "worker.log", "w") as log:
        worker = _start(["distributed.cli.dask_worker", address, "--nthreads", "1",
                         "--no-dashboard", "--no-nanny"], log, env)
    try:
        run = _robustness([*ARGV, "--samples", "100000", "--scheduler", address], tmp_path)
        deadline = time.monotonic() + 240
        while not list((tmp_path / "worker-cache").glob("*.so")) and time.monotonic() < deadline:
            time.sleep(0.2)  # the worker has compiled: chunks are running
        time.sleep(1)
        os.killpg(process.pid, signal.SIGKILL)
        _, err = run.communicate(timeout=120)
    finally:
        _stop(worker)
    lines = err.strip().splitlines()
    assert run.returncode == 1 and len(lines) == 1, err[-3000:]
    assert f"the Dask scheduler at {address} went away during the run" in lines[0]
    assert not (tmp_path / "rob").exists()
