"""``python -m sim.robustness --scheduler`` on a real cluster: a ``dask scheduler`` and a
``dask worker`` started as separate processes on the loopback interface.

An in-process ``LocalCluster`` shares the client's ``__main__`` and modules, so it cannot
show a task pickled by reference to ``__main__`` (which a worker, another program, does not
have); separate processes can. The worker gets its own engine cache, as a worker on another
machine would.
"""
import json
import os
import re
import subprocess
import sys
import time

import pytest

pytest.importorskip("distributed")

ARGV = ["--samples", "4", "--duration", "0.5", "--dt", "1e-3", "--no-plots", "--phi"]  # no sweep


def _start(args, log, env):
    return subprocess.Popen([sys.executable, "-m", *args], stdout=log, stderr=subprocess.STDOUT,
                            env=env, start_new_session=True)


def _stop(process) -> None:
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def _address(log_path, scheduler, deadline: float) -> str:
    while time.monotonic() < deadline:
        found = re.search(r"Scheduler at:\s+(tcp://127\.0\.0\.1:\d+)", log_path.read_text())
        if found:
            return found.group(1)
        if scheduler.poll() is not None:
            break
        time.sleep(0.2)
    pytest.fail(f"the scheduler did not start:\n{log_path.read_text()[-2000:]}")


@pytest.fixture
def cluster(tmp_path):
    """``tcp://127.0.0.1:PORT`` of a scheduler with one single-threaded worker."""
    env = {**os.environ, "ARMCTL_CACHE": str(tmp_path / "worker-cache")}
    logs = {name: tmp_path / f"{name}.log" for name in ("scheduler", "worker")}
    processes = []
    try:
        with open(logs["scheduler"], "w") as log:
            processes.append(_start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                     "--port", "0", "--no-dashboard"], log, env))
        address = _address(logs["scheduler"], processes[0], time.monotonic() + 30)
        with open(logs["worker"], "w") as log:
            processes.append(_start(["distributed.cli.dask_worker", address, "--nthreads", "1",
                                     "--no-dashboard", "--no-nanny"], log, env))
        yield address
    finally:
        for process in reversed(processes):  # the worker first, then its scheduler
            _stop(process)


def _robustness(argv, out, env):
    done = subprocess.run([sys.executable, "-m", "sim.robustness", *argv, "--out", str(out)],
                          capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr[-3000:]
    return json.loads((out / "robustness.json").read_text())


def test_the_documented_command_on_a_cluster_equals_the_local_run(cluster, tmp_path):
    env = {**os.environ, "ARMCTL_CACHE": str(tmp_path / "client-cache")}
    remote = _robustness([*ARGV, "--scheduler", cluster], tmp_path / "remote", env)
    local = _robustness(ARGV, tmp_path / "local", env)
    assert remote["config"]["scheduler"] == cluster
    for key in ("samples", "runs", "table"):
        assert remote[key] == local[key], key
    assert list((tmp_path / "worker-cache").glob("*.so")), "the worker compiled into its own cache"
