"""The report and the HTML animation in headless Chromium (Debian's ``chromium``, driven by
Playwright without a browser download): every image loads, the tables are there, it plays,
and no request leaves the machine. ``.ci/run`` installs chromium; without it the tests
skip, except under CI, where they fail."""
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from sim.animate import main as animate
from sim.compare import main as compare

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
# as this machine's notes advise: no background traffic to Google's services, no sandbox as root
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is missing: .ci/run installs it with apt-get")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    playwright = pytest.importorskip("playwright.sync_api")
    with playwright.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield chromium
        chromium.close()


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    assert compare(["--duration", "0.5", "--dt", "1e-3", "--quiet", "--out", str(out)]) == 0
    return out


def _open(browser, path: Path):
    """A page showing ``path``, and the list every request it makes is added to."""
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    requests = []
    page.on("request", lambda request: requests.append(request.url))
    page.goto(path.as_uri(), wait_until="load")
    return page, requests


def _not_blank(png: Path) -> bool:
    pixels = np.asarray(Image.open(png).convert("L"), dtype=float)
    return pixels.std() > 10


def test_report_renders_with_every_figure_and_table(browser, study, tmp_path):
    page, requests = _open(browser, study / "report.html")
    images = page.evaluate("[...document.images].map(i => [i.alt, i.complete, i.naturalWidth])")
    assert len(images) == 6  # the Case I animation and Figs. 5-9
    assert all(complete and width > 0 for _, complete, width in images), images
    captions = page.evaluate("[...document.querySelectorAll('table caption')].map(c => c.textContent)")
    for title in ["Table 2(a): Case I, Link 1", "Table 2(b): Case I, Link 2", "Case I", "Case III",
                  "Claims, reading paper", "Readings run"]:
        assert any(c.startswith(title) for c in captions), title
    rows = page.evaluate("[...document.querySelectorAll('table')].map(t => t.tBodies[0].rows.length)")
    assert len(rows) == len(captions) >= 11 and min(rows) >= 1
    claims = json.loads((study / "results.json").read_text())["claims"]
    assert page.evaluate("document.querySelectorAll('#claims ~ table .verdict').length") >= len(claims)
    shot = tmp_path / "report.png"
    page.screenshot(path=str(shot), full_page=True)
    assert Image.open(shot).size[1] > 3000 and _not_blank(shot)
    page.close()
    assert requests == [(study / "report.html").as_uri()], "a request left the page"


def test_html_animation_plays_offline(browser, study, tmp_path):
    out = tmp_path / "arm.html"
    files = [str(study / "trajectories" / f"I_{c}.npz") for c in ("ismc", "lqrt")]
    assert animate([*files, "--out", str(out), "--quiet"]) == 0
    page, requests = _open(browser, out)
    page.wait_for_function("document.getElementById('readout').textContent !== 'frame 1 / 11'",
                           timeout=5000)  # real time: frame 2 is due after 50 ms
    assert page.evaluate("document.getElementById('frame').naturalWidth") == 640
    page.click("#play")  # pause
    page.fill("#slider", "7")
    assert page.text_content("#readout") == "frame 8 / 11"
    page.wait_for_timeout(200)
    assert page.text_content("#readout") == "frame 8 / 11"  # paused stays
    shot = tmp_path / "player.png"
    page.screenshot(path=str(shot))
    assert _not_blank(shot)
    page.close()
    assert requests == [out.as_uri()]


def _section_heights(page) -> dict:
    """Each ``<h2 id>`` section's height in px: from its heading to the next one's."""
    return dict(page.evaluate("""(() => { const h = [...document.querySelectorAll('h2[id]')];
        return h.map((e, i) => [e.id, (i + 1 < h.length ? h[i + 1].offsetTop
                                       : document.body.scrollHeight) - e.offsetTop]); })()"""))


def test_report_at_1400_px_is_no_taller_than_its_figures_and_tables_need(browser, study):
    """Issue 24: the claims' raw fields took about 14,000 of the page's 23,650 px at 1400 px;
    a row per claim with its items folded keeps the page within what the figures and tables
    need (twice the animation, tables and figures sections; old: 4.1 times)."""
    page = browser.new_page(viewport={"width": 1400, "height": 900})
    page.goto((study / "report.html").as_uri(), wait_until="load")
    heights = _section_heights(page)
    total = page.evaluate("document.documentElement.scrollHeight")
    page.close()
    claims = json.loads((study / "results.json").read_text())["claims"]
    assert heights["claims"] <= 250 * len(claims), heights
    assert total <= 2 * (heights["animation"] + heights["tables"] + heights["figures"]), heights
