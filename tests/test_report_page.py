"""``DIR/report.html``: one self-contained page from results.json and the files beside it."""
import copy
import json
import re

import pytest

from sim.compare import main as compare
from sim.report import main as report
from sim.studies.paper.report_page import report_page

SHORT = ["--duration", "0.5", "--dt", "1e-3"]


@pytest.fixture(scope="module")
def tables_only(tmp_path_factory):
    """A run without figures, of two readings."""
    out = tmp_path_factory.mktemp("tables")
    assert compare([*SHORT, "--no-plots", "--quiet", "--out", str(out), "--variant", "paper",
                    "ismc-inertia"]) == 0
    return out


def _results(out):
    return json.loads((out / "results.json").read_text())


def test_compare_writes_the_page_with_every_table(tables_only):
    page = (tables_only / "report.html").read_text()
    for title in ["Table 2(a): Case I, Link 1", "Table 2(b): Case I, Link 2",
                  "Appendix III: MSE, eq. (33)", "Appendix IV: ECI", "int G(q_r(t))^2 dt",
                  "Claims, reading <code>paper</code>", "Claims, reading <code>ismc-inertia</code>",
                  "Verdict of each claim under each reading", "Distance to the paper"]:
        assert title in page, title
    assert '<span class="paper">(paper 0.11)</span>' in page  # ISMC's t_r of link 1, Table 2
    assert "<img" not in page and "Not drawn" in page  # --no-plots: no figures, said so
    links = re.findall(r'href="([^"#]+)"', page)
    assert "results.json" in links and "trajectories/I_ismc.npz" in links
    assert all((tables_only / link).is_file() for link in links)
    assert not re.search(r"https?://", page)


def test_page_is_deterministic(tables_only):
    results = _results(tables_only)
    assert report_page(tables_only, results, [], None) == (tables_only / "report.html").read_text()


def test_claims_render_from_their_fields_and_tolerate_new_ones(tables_only):
    results = copy.deepcopy(_results(tables_only))
    claim = results["claims"][0]
    claim.update(verdict="partly reproduced", scope="cases I-III, both links",
                 reviewer={"I": {"link1": 0.25, "link2": [1, 2]}, "margin %": -3.0})
    del results["claims"][1]["paper_items"]
    page = report_page(tables_only, results, [], None)
    assert '<span class="verdict partly-reproduced">partly reproduced</span>' in page
    assert "Scope: cases I-III, both links" in page
    # a field the page does not know is shown as it is, under the items
    assert "<b>reviewer</b>" in page and "link1 0.25; link2 1, 2" in page and "<b>margin %</b>: -3" in page


def test_claims_are_a_table_of_verdicts_with_the_items_folded(tables_only):
    """Issue 24: the claims printed their raw fields (items, paper_items, context, ...) as
    bullets, 14,000 of the page's 23,650 px; now a row per claim, the items under a summary."""
    results = _results(tables_only)
    page = report_page(tables_only, results, [], None)
    section = page[page.index('id="claims"'):page.index('id="readings"')]
    claims = [c for c in results["claims"] if c["variant"] == "paper"]
    first = section.split("</details>")[0]
    assert section.count('<table class="claims">') == 2  # one per reading
    assert first.count("<details>") == 1 and re.search(r"<summary>\d+ items?: ", first)
    for raw in ("<b>items</b>", "<b>paper_items</b>", "<b>context</b>", "bound:", "label:",
                "status:", "<b>reason</b>", "<b>horizon</b>"):
        assert raw not in section, raw
    ours = claims[0]["items"][0]
    assert f"<td>{ours['label']}</td>" in section
    assert section.count("<details>") == len(results["claims"])  # one per claim's items
    # a reading other than the first is folded whole, its verdicts counted in the summary
    assert section.count('<details class="reading"><summary>Claims, reading <code>'
                         'ismc-inertia</code>: ') == 1


def test_report_rebuilds_page_figures_and_animation(tables_only, tmp_path, capsys):
    for path in tables_only.rglob("*"):
        if path.is_file():
            (tmp_path / path.relative_to(tables_only)).parent.mkdir(parents=True, exist_ok=True)
            (tmp_path / path.relative_to(tables_only)).write_bytes(path.read_bytes())
    assert report([str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "animation: arm_case1.gif" in out and f"report: {tmp_path / 'report.html'}" in out
    page = (tmp_path / "report.html").read_text()
    images = re.findall(r'<img src="data:image/(png|gif);base64,', page)
    assert images.count("gif") == 1 and images.count("png") == 10  # 5 figures x 2 readings
    assert (tmp_path / "fig5_case1_step_response_ismc-inertia.png").is_file()


def _copy(source, target):
    for path in source.rglob("*"):
        if path.is_file():
            (target / path.relative_to(source)).parent.mkdir(parents=True, exist_ok=True)
            (target / path.relative_to(source)).write_bytes(path.read_bytes())


def test_figures_with_their_legends_placed_once_are_the_same_files(tables_only, tmp_path,
                                                                    monkeypatch):
    """The layout without the legends and each "best" legend fixed where its search puts it
    (:func:`sim.studies.common.figures.settle_layout`) give the PNG files, byte for byte,
    that matplotlib's own ``tight_layout`` and a search on every draw give."""
    from sim.studies.common import figures as common
    from sim.studies.paper import figures

    results = _results(tables_only)
    fast, plain = tmp_path / "fast", tmp_path / "plain"
    _copy(tables_only, fast)
    _copy(tables_only, plain)
    names = figures.write_figures(fast, results, "ismc-inertia")
    monkeypatch.setattr(common, "settle_layout", lambda fig: fig.tight_layout())
    assert figures.write_figures(plain, results, "ismc-inertia") == names and len(names) == 5
    assert figures.figure_names(results, "ismc-inertia") == names  # what a second process draws
    for name in names:
        assert (fast / name).read_bytes() == (plain / name).read_bytes(), name


def test_drawings_of_the_pool_are_those_drawn_here(drawn, tmp_path):
    """``drawn`` was drawn by two worker processes (a job per figure and the animation,
    both readings' jobs interleaved): each file equals, byte for byte, the one drawn in
    this process, figure by figure (each from its own data) and the animation."""
    from sim.studies.paper import figures
    from sim.studies.paper.report_page import _animate_case, drawing_pool

    source, files = drawn
    with drawing_pool(6) as pool:
        assert pool.processes == 2
    here = tmp_path / "here"
    _copy(source, here)
    for path in here.iterdir():
        if path.suffix in (".png", ".gif"):
            path.unlink()
    results = _results(here)
    names = [figures.write_figure(here, results, reading, stem)
             for reading in ("paper", "ismc-inertia") for stem in figures.figure_stems(results)]
    names.append(_animate_case(here, results, "paper"))
    assert sorted(names) == sorted(files)
    for name in names:
        assert (here / name).read_bytes() == files[name], name


@pytest.fixture(scope="module")
def drawn(tables_only, tmp_path_factory):
    """``tables_only`` with its figures and animation drawn by ``report``: the files' bytes."""
    out = tmp_path_factory.mktemp("drawn")
    _copy(tables_only, out)
    assert report([str(out), "--quiet"]) == 0
    return out, {p.name: p.read_bytes() for p in out.iterdir() if p.suffix in (".png", ".gif")}


def _report_lines(out, capsys) -> list[str]:
    capsys.readouterr()
    assert report([str(out), "--quiet"]) == 0
    return capsys.readouterr().out.splitlines()


def test_report_keeps_current_drawings_and_redraws_what_changed(drawn, tmp_path, capsys):
    source, files = drawn
    assert len(files) == 11  # 5 figures x 2 readings, and the animation
    out = tmp_path / "res"
    _copy(source, out)
    lines = _report_lines(out, capsys)
    assert lines[0].startswith("figures (paper, current: kept): fig5_case1_step_response.png")
    assert lines[1].startswith("figures (ismc-inertia, current: kept): ")
    assert lines[2] == "animation: arm_case1.gif (current: kept)"
    # a run of one reading changed: its figures are drawn again, the rest kept
    results = _results(out)
    run = next(r for r in results["runs"] if r["variant"] == "ismc-inertia")
    run["mse"] = [2 * v for v in run["mse"]]
    (out / "results.json").write_text(json.dumps(results))
    lines = _report_lines(out, capsys)
    assert lines[0].startswith("figures (paper, current: kept): ")
    assert lines[1].startswith("figures (ismc-inertia): ")
    assert lines[2] == "animation: arm_case1.gif (current: kept)"
    assert (out / "fig7_mse_ismc-inertia.png").read_bytes() != files["fig7_mse_ismc-inertia.png"]
    assert (out / "fig6_tracking_ismc-inertia.png").read_bytes() == \
        files["fig6_tracking_ismc-inertia.png"]  # drawn again from the same data


@pytest.mark.parametrize("change", ["a figure's bytes", "a trajectory", "the record"])
def test_a_drawing_is_never_trusted_because_it_exists(drawn, tmp_path, capsys, change):
    """A file changed since it was drawn or gone, a trajectory it was drawn from, a record
    that is not one: the drawing is drawn again, to the same bytes."""
    source, files = drawn
    out = tmp_path / "res"
    _copy(source, out)
    if change == "a figure's bytes":  # and another figure gone
        (out / "fig9_eci.png").write_bytes(files["fig5_case1_step_response.png"])
        (out / "fig7_mse.png").unlink()
    elif change == "a trajectory":
        path = out / "trajectories" / "I_ismc.npz"
        path.write_bytes(path.read_bytes() + b"\0")
    elif change == "the record":
        (out / ".armctl-drawn.json").write_text('{"format": "armctl-drawn/1", "drawings": 7}')
    lines = _report_lines(out, capsys)
    assert lines[0].startswith("figures (paper): ")
    assert lines[2] == "animation: arm_case1.gif" + (
        " (current: kept)" if change == "a figure's bytes" else "")
    for name in ("fig9_eci.png", "fig7_mse.png"):
        assert (out / name).read_bytes() == files[name]


def test_compare_into_its_own_folder_copies_its_current_drawings(tmp_path, capsys):
    out = tmp_path / "res"
    args = [*SHORT, "--quiet", "--out", str(out)]
    assert compare(args) == 0
    first = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    capsys.readouterr()
    assert compare(args) == 0
    printed = capsys.readouterr().out
    assert "figures (paper, current: kept): " in printed
    assert "animation: arm_case1.gif (current: kept)" in printed
    again = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert again.keys() == first.keys()
    assert all(again[k] == first[k] for k in first if k != ".armctl-output")


@pytest.mark.parametrize("setup, needle", [
    (lambda d: None, "argument DIR: cannot read"),
    (lambda d: (d / "results.json").write_text("[1, 2]"), "is not the results.json of compare"),
    (lambda d: (d / "results.json").write_text("{not json"), "argument DIR: cannot read"),
])
def test_bad_folder_exits_2_with_one_line(tmp_path, capsys, setup, needle):
    setup(tmp_path)
    with pytest.raises(SystemExit) as exc:
        report([str(tmp_path)])
    assert exc.value.code == 2
    assert needle in capsys.readouterr().err.strip().splitlines()[-1]
    assert not (tmp_path / "report.html").exists()


def test_missing_trajectory_exits_2_with_one_line(tables_only, tmp_path, capsys):
    (tmp_path / "results.json").write_text((tables_only / "results.json").read_text())
    assert report([str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "I_ismc.npz" in err[0]


def test_the_compensated_oismc_s_verdicts_are_beside_the_claims(tables_only):
    """Issue 24: verdicts that hinge on OISMC's missing gravity term are shown beside the
    compensated OISMC's when that reading ran, and the page says how to run it otherwise."""
    results = _results(tables_only)
    page = report_page(tables_only, results, [], None)
    assert "armctl compare --reading paper oismc-compensated</code>" in page
    assert "OISMC compensated (" not in page
    results = copy.deepcopy(results)
    for c in results["claims"]:
        if c["variant"] == "ismc-inertia":
            c["variant"], c["verdict"] = "oismc-compensated", "not evaluable"
    page = report_page(tables_only, results, [], None)
    first = page.split('<table class="claims">')[1]  # the primary reading's claims
    assert "<th>OISMC compensated (<code>oismc-compensated</code>)</th>" in first
    assert first.count('<span class="verdict not-evaluable">not evaluable</span>') >= 10
    assert "armctl compare --reading paper oismc-compensated</code>" not in page


def test_a_folder_the_report_rebuilt_stays_armctls_for_the_next_compare(tmp_path, capsys):
    """The report's new files join the folder's marker (when armctl could prove the folder
    its own before), so compare --out DIR replaces the folder afterwards instead of refusing
    it; a folder armctl did not write keeps its (missing) marker."""
    from armctl.base.ownership import foreign_entry
    from sim.compare import main as compare
    from sim.report import main as report

    out = tmp_path / "r"
    options = ["--duration", "0.05", "--case", "I", "--no-plots", "--quiet", "--out", str(out)]
    assert compare(options) == 0
    (out / "report.html").unlink()  # so that the report writes a file the marker lacks
    assert report([str(out), "--no-plots", "--quiet"]) == 0
    assert foreign_entry(out) is None
    assert compare(options) == 0
    capsys.readouterr()
    (out / "notes.txt").write_text("mine")
    assert report([str(out), "--no-plots", "--quiet"]) == 0
    assert foreign_entry(out) == "notes.txt, which armctl did not write"
