"""Drawing in two processes: the child's files, its failures raised here, a child ended."""
import errno
import os
import time

import pytest

from sim.studies.common.two_processes import side_by_side


def test_both_run_and_the_child_writes_its_file(tmp_path):
    done = []
    side_by_side(lambda: done.append(os.getpid()),
                 lambda: (tmp_path / "child").write_text(str(os.getpid())))
    assert done == [os.getpid()] and int((tmp_path / "child").read_text()) != os.getpid()


def test_a_failure_in_the_child_is_raised_here_as_the_same_error(tmp_path):
    def full():
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "fig.png"))

    with pytest.raises(OSError) as err:
        side_by_side(lambda: None, full)
    assert err.value.errno == errno.ENOSPC and err.value.filename == str(tmp_path / "fig.png")
    with pytest.raises(KeyError, match="joints"):
        side_by_side(lambda: None, lambda: {}["joints"])


def test_when_this_side_fails_the_child_is_ended(tmp_path):
    def slow():
        # whole or not at all: the other side may end this one as soon as the file exists
        (tmp_path / "pid.tmp").write_text(str(os.getpid()))
        os.replace(tmp_path / "pid.tmp", tmp_path / "pid")
        time.sleep(60)

    def fail():
        while not (tmp_path / "pid").exists():
            time.sleep(0.01)
        raise ValueError("here")

    start = time.monotonic()
    with pytest.raises(ValueError, match="here"):
        side_by_side(fail, slow)
    assert time.monotonic() - start < 10
    pid = int((tmp_path / "pid").read_text())
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
