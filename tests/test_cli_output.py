"""What the commands print (issue 24): help for every option and no pointer to files an
installed user lacks; "joint N" and 100 columns in the robustness table; the real wall time;
a progress line now and then when stderr is not a terminal."""
import argparse
import importlib
import io
import re
import time

import pytest

from sim.cli.progress import ProgressLines
from sim.studies.robustness.report import WIDTH, format_table

COMMANDS = ["compare", "robustness", "tune", "hardware", "readings", "animate", "report", "check"]


class _Parsed(Exception):
    pass


@pytest.mark.parametrize("name", COMMANDS)
def test_every_option_has_help_and_no_pointer_to_docs(name, monkeypatch):
    """`robustness --help` pointed to docs/guarantees.md, which an installed armctl lacks, and
    --no-plots (robustness, tune) had no help text."""
    seen = {}

    def grab(self, *args, **kwargs):
        seen["parser"] = self
        raise _Parsed

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", grab)
    with pytest.raises(_Parsed):
        importlib.import_module(f"sim.cli.{name}").main([])
    parser = seen["parser"]
    assert [a.option_strings or a.dest for a in parser._actions if not a.help] == []
    text = parser.format_help()
    assert not re.search(r"\bdocs/", text) and "['" not in text, text


def _rows(n: int) -> list[dict]:
    stat = {"median": 4.94e4, "p5": 3.91e4, "p95": 5.44e4}
    keys = [f"mse_link{i + 1}" for i in range(n)] + ["eci_total", "max_error", "tv_rate",
                                                      "sign_change_rate", "reversal_rate"]
    return [{"case": case, "controller": ctl, "diverged": 0, "samples": 20,
             **{k: stat for k in keys}} for case in ("I", "II", "III") for ctl in ("ismc", "lqrt")]


@pytest.mark.parametrize("n", [1, 2, 6, 7])
def test_the_robustness_table_fits_100_columns_and_says_joint(n):
    """It was 339 characters wide; its MSE columns said "link N" where figures say "joint N"."""
    text = format_table(_rows(n))
    assert max(map(len, text.splitlines())) <= WIDTH
    for i in range(n):
        assert f"MSE joint {i + 1} (rad^2)" in text
    assert "link" not in text.lower()
    for quantity in ("ECI", "max |e|", "TV(u)/s", "sign chg/s", "reversals/s"):
        assert text.count(quantity) == 1  # every quantity once, none lost in the wrapping
    assert text.count("4.94e+04 [3.91e+04, 5.44e+04]") == 6 * (n + 5)


def test_robustness_reports_the_wall_time_of_the_whole_command(tmp_path, capsys):
    """It printed "180 runs in 71.2 s" after 138 s: the samples' time, not the command's."""
    from sim.robustness import main

    start = time.monotonic()
    assert main(["--samples", "2", "--duration", "0.2", "--dt", "1e-3", "--case", "I",
                 "--controller", "ismc", "--phi", "0.1", "--quiet", "--out", str(tmp_path)]) == 0
    wall = time.monotonic() - start
    line = capsys.readouterr().out.strip().splitlines()[-1]
    match = re.match(r"2 runs, ([\d.]+) s in all \(the samples ([\d.]+) s; ", line)
    assert match, line
    total, samples = map(float, match.groups())
    assert samples <= total <= wall + 0.05 and total >= 0.8 * wall - 0.05, (line, wall)


def test_progress_lines_come_every_so_often_when_stderr_is_no_terminal():
    clock = iter([0.0, 1.0, 16.0, 17.0, 31.5, 40.0]).__next__
    out = io.StringIO()
    bar = ProgressLines(180, "runs", every=15.0, stream=out, clock=clock)
    for _ in range(5):
        bar.update(36)
    bar.close()
    assert out.getvalue().splitlines() == ["armctl: 72 of 180 runs (40 %), 16 s",
                                           "armctl: 144 of 180 runs (80 %), 32 s"]
    assert bar.n == 180  # what tqdm's bar counts, which the commands read (tune)
    quick = io.StringIO()
    bar = ProgressLines(None, "run", stream=quick, clock=iter([0.0, 1.0]).__next__)
    bar.update(1)
    assert quick.getvalue() == ""  # a short command prints no progress line


def test_progress_bar_is_lines_without_a_terminal(monkeypatch):
    import sys

    from sim.cli.progress import progress_bar

    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert isinstance(progress_bar(10, "run"), ProgressLines)
    assert not isinstance(progress_bar(10, "run", quiet=True), ProgressLines)
