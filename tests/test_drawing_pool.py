"""Drawing in worker processes: jobs in the workers, results in order, failures raised here,
workers ended."""
import errno
import os
import time

import pytest

from sim.studies.common.drawing_pool import DrawingPool


def _pid(progress):
    progress({"pid": os.getpid()})
    return os.getpid()


def _write(path, text, progress):
    with open(path, "w") as handle:
        handle.write(text)
    progress(1)
    return [text, os.getpid()]


def _full(path, progress):
    raise OSError(errno.ENOSPC, "No space left on device", path)


def _missing(progress):
    return {}["joints"]


def _not_npz(path, progress):
    from armctl.base.npz import read_npz

    return read_npz(path)


def _gone(path, progress):
    return open(path).read()


def _sleep(pid_file, progress):
    # whole or not at all: the other side may end this one as soon as the file exists
    with open(pid_file + ".tmp", "w") as handle:
        handle.write(str(os.getpid()))
    os.replace(pid_file + ".tmp", pid_file)
    time.sleep(60)


TASKS = {"pid": _pid, "write": _write, "full": _full, "missing": _missing, "sleep": _sleep,
         "not_npz": _not_npz, "gone": _gone}


def test_jobs_run_in_the_workers_and_come_back_in_order(tmp_path):
    warmed = tmp_path / "warm"

    def warm():
        (warmed / str(os.getpid())).write_text("")

    warmed.mkdir()
    told = []
    with DrawingPool(TASKS, workers=2, warm=warm) as pool:
        assert pool.processes == 2
        jobs = [("write", {"path": str(tmp_path / f"f{k}"), "text": f"job {k}"}) for k in range(6)]
        done = pool.run(jobs, progress=told.append, meanwhile=lambda: told.append("here"))
    assert [text for text, _ in done] == [f"job {k}" for k in range(6)]
    workers = {pid for _, pid in done}
    assert os.getpid() not in workers and len(workers) <= 2
    assert all((tmp_path / f"f{k}").read_text() == f"job {k}" for k in range(6))
    assert told.count(1) == 6 and told.count("here") == 1  # each job's progress, reported here
    assert {int(p.name) for p in warmed.iterdir()} >= workers  # each warmed before its jobs


def test_without_workers_the_jobs_run_here(tmp_path):
    told = []
    with DrawingPool(TASKS, workers=1) as pool:
        assert pool.processes == 0
        assert pool.run([("pid", {})], progress=told.append) == [os.getpid()]
    assert told == [{"pid": os.getpid()}]


def test_a_failure_in_a_worker_is_raised_here_as_the_same_error(tmp_path):
    with DrawingPool(TASKS, workers=2) as pool:
        with pytest.raises(OSError) as err:
            pool.run([("pid", {}), ("full", {"path": str(tmp_path / "fig.png")})])
        assert pool.processes == 0  # every worker ended
    assert err.value.errno == errno.ENOSPC and err.value.filename == str(tmp_path / "fig.png")
    with DrawingPool(TASKS, workers=2) as pool, pytest.raises(KeyError, match="joints"):
        pool.run([("missing", {})])
    (tmp_path / "run.npz").write_text("not a zip")
    with DrawingPool(TASKS, workers=2) as pool, pytest.raises(ValueError, match="run.npz"):
        pool.run([("not_npz", {"path": str(tmp_path / "run.npz")})])  # a ValueError's subclass
    with DrawingPool(TASKS, workers=2) as pool, pytest.raises(FileNotFoundError) as gone:
        pool.run([("gone", {"path": str(tmp_path / "gone.npz")})])
    assert gone.value.filename == str(tmp_path / "gone.npz")


def test_when_the_command_fails_the_workers_are_ended(tmp_path):
    pid_file = tmp_path / "pid"

    def fail():
        while not pid_file.exists():
            time.sleep(0.01)
        raise ValueError("here")

    start = time.monotonic()
    with pytest.raises(ValueError, match="here"):
        with DrawingPool(TASKS, workers=2) as pool:
            pool.run([("sleep", {"pid_file": str(pid_file)})], meanwhile=fail)
    assert time.monotonic() - start < 10
    with pytest.raises(ProcessLookupError):
        os.kill(int(pid_file.read_text()), 0)


def test_a_worker_that_dies_is_a_failure_not_a_hang(tmp_path):
    pid_file = tmp_path / "pid"

    def kill():
        while not pid_file.exists():
            time.sleep(0.01)
        os.kill(int(pid_file.read_text()), 9)

    with DrawingPool(TASKS, workers=2) as pool, pytest.raises(RuntimeError, match="ended"):
        pool.run([("sleep", {"pid_file": str(pid_file)})], meanwhile=kill)
