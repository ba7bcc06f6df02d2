"""Messages read as sentences (issue 24): no Python reprs of lists (``['compiled']``, "must
end in one of ['.gif', '.mp4', '.html']"), counts with their plural ("1 run"), and rounding
noise shown as 0 (2.57e-23, 3.25e-09 in the gravity-energy table)."""
import contextlib
import io

import pytest

from sim.animation.writers import plan_animation
from sim.compare import main as compare


@pytest.fixture(scope="module")
def one_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("one")
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        assert compare(["--duration", "0.5", "--dt", "1e-3", "--case", "I", "--controller", "ismc",
                        "--no-plots", "--quiet", "--out", str(out)]) == 0
    return text.getvalue()


def test_the_study_line_says_1_run_and_the_backend_as_a_word(one_run):
    line = next(s for s in one_run.splitlines() if s.startswith("armctl: ") and " on arm2" in s)
    assert line.startswith("armctl: 1 run on arm2,") and ", compiled, simulated in" in line, line
    assert "['" not in one_run


def test_rounding_noise_in_the_gravity_floor_is_0(one_run):
    """G2 along Case I's reference (q1 + q2 = pi/2) is cos(pi/2) = 6e-17 times m2 g l2 / 2:
    its energy (3.25e-09 over 10 s, 1.6e-10 over 0.5 s) is noise against the table's largest,
    link 1's (one unit for the whole table)."""
    lines = one_run.splitlines()
    start = next(i for i, s in enumerate(lines) if s.startswith("int G(q_r(t))^2 dt"))
    assert lines[start + 1].split()[:5] == ["Case", "Joint", "1", "Joint", "2"]  # G is per joint
    row = lines[start + 3].split()
    assert row[:3] == ["I", "37.59", "0"], row
    assert "0: below 1e-09 of the table's largest" in "\n".join(lines[start:start + 6])


def test_column_noise_is_relative_to_the_column():
    from sim.studies.common.tables import column_nums

    assert column_nums([3.25e-09, 94.75, 94.75]) == ["0", "94.75", "94.75"]
    assert column_nums([2.57e-23, 1282.0]) == ["0", "1282"]
    assert column_nums([3.25e-09]) == ["3.25e-09"]  # alone, a small value is its own scale
    assert column_nums([1e-8, 0.45]) == ["1e-08", "0.45"]  # small but no noise: 2e-8 relative


def test_an_animation_suffix_is_listed_as_words(tmp_path):
    with pytest.raises(ValueError, match=r"must end in \.gif, \.mp4 or \.html$"):
        plan_animation([], tmp_path / "arm.png")


@pytest.mark.parametrize("command", ["compare", "robustness", "tune", "hardware", "readings"])
def test_help_texts_hold_no_python_lists(command, capsys):
    import importlib

    main = importlib.import_module(f"sim.{command}").main
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    assert "['" not in text and "', '" not in text, text
