"""Issue #25 rows 16 and 17: SIGTERM ends the C compiler's whole process group (no orphaned
cc1, no temporaries left), and a signal that a library swallows (CasADi's wrappers catch bare
``except:``) still ends derive before it swaps anything in."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from armctl.base.interrupts import Interrupted, signals_end_the_block


def _processes() -> dict:
    """pid -> (name, parent pid, process group) of every live process (zombies, which an init
    that does not reap leaves, are not running)."""
    out = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            name = stat[stat.index("(") + 1:stat.rindex(")")]
            fields = stat[stat.rindex(")") + 2:].split()
            if fields[0] != "Z":
                out[int(entry.name)] = (name, int(fields[1]), int(fields[2]))
    return out


def _descendants(pid: int, table: dict) -> list[int]:
    found, frontier = [], [pid]
    while frontier:
        here = frontier.pop()
        children = [p for p, (_, ppid, _) in table.items() if ppid == here]
        found += children
        frontier += children
    return found


def _swallowing_sigterm():
    """Send this process SIGTERM and swallow what its handler raises, as CasADi's wrappers do."""
    try:
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.5)  # the handler runs here
    except BaseException:  # noqa: BLE001 - the point: a library that catches everything
        pass


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_sigterm_during_the_c_build_ends_the_compiler_and_its_temporaries(tmp_path):
    from sim.engine.backends.cache import find_compiler

    if find_compiler() is None:
        pytest.skip("no C compiler")
    cache = tmp_path / "cache"
    run = subprocess.Popen(
        [sys.executable, "-m", "sim.compare", "--duration", "0.05", "--no-plots", "--case", "I",
         "--controller", "ismc", "--quiet", "--out", str(tmp_path / "R")],
        env={**os.environ, "ARMCTL_CACHE": str(cache), "PYTHONPATH": os.getcwd()},
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    group = None
    deadline = time.time() + 240
    while group is None and time.time() < deadline and run.poll() is None:
        table = _processes()
        compilers = [p for p in _descendants(run.pid, table) if table[p][0] in ("cc1", "as")]
        group = table[compilers[0]][2] if compilers else None
        time.sleep(0.02)
    if group is None:
        run.kill()
        pytest.skip("the compiler was never seen running (too fast, or cached)")
    run.send_signal(signal.SIGTERM)
    start = time.time()
    _, err = run.communicate(timeout=30)
    assert run.returncode == 128 + signal.SIGTERM and time.time() - start < 5, err
    time.sleep(0.2)
    left = [p for p, (_, _, pgrp) in _processes().items() if pgrp == group]
    assert left == [], f"the compiler's group {group} still runs: {left}"
    assert not list(cache.rglob("cc*")) and not list(cache.rglob("*.c")), list(cache.rglob("*"))
    assert not (tmp_path / "R").exists()


def test_a_swallowed_signal_still_ends_the_translation():
    import casadi as ca
    import sympy as sp

    from derive.codegen.to_casadi import SympyToCasadi

    x = sp.Symbol("x")
    with pytest.raises(Interrupted) as exc:
        with signals_end_the_block():
            _swallowing_sigterm()
            SympyToCasadi({x: ca.SX.sym("x")})(sp.sin(x) + 1)
    assert exc.value.code == 128 + signal.SIGTERM


def test_derive_never_swaps_in_after_a_swallowed_signal(tmp_path, monkeypatch, capsys):
    import derive.codegen.planar as planar
    from derive.__main__ import main

    real = planar.build_functions

    def swallowing(*args, **kwargs):
        out = real(*args, **kwargs)
        _swallowing_sigterm()  # after the last translated node: only the swap check is left
        return out

    monkeypatch.setattr(planar, "build_functions", swallowing)
    with pytest.raises(Interrupted):
        main(["--links", "2", "--out", str(tmp_path / "arm2"), "--quiet"])
    assert list(tmp_path.iterdir()) == []
