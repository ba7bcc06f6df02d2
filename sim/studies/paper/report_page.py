"""``DIR/report.html``: the study in one self-contained page, built from ``results.json``
and the files beside it (never from runs).

The page holds Table 2 and Appendices III-IV with the paper's value beside each of ours,
the energy gravity alone demands, the claims with their criteria and verdicts, the
readings run and their effect, the figures and the Case I animation embedded as data
URIs, and relative links to ``results.json`` and the trajectory files. It loads nothing
from any server. The claims are a table, a row per claim (claim and scope, criterion, our
verdict, the paper's), with each claim's items, ours beside the paper's, folded under a
summary that counts them; a claim field the page does not know is shown as it is under
them, and distances are rendered from whatever fields ``results.json`` gives them, so new
fields show up without a change here.
"""
from __future__ import annotations

import base64
import html
import re
import warnings
from pathlib import Path

from sim.controllers import title as controller_title
from sim.core.outputs import atomic_write
from sim.studies.common.tables import Cell, Section, Table, num
from sim.studies.paper.report import appendix_iii, appendix_iv, gravity_floor, table2

__all__ = ["report_page", "write_report_page", "write_report", "reading_order", "drawing_pool",
           "PAGE_NAME", "ANIMATED_CASE", "ANIMATION_FPS"]

PAGE_NAME = "report.html"
#: The case the report animates, and its frames per second of playback
ANIMATED_CASE, ANIMATION_FPS = "I", 20.0
_MIME = {".png": "image/png", ".gif": "image/gif"}
#: The fields of a claim (:func:`sim.studies.paper.claims.evaluate_claims`) this page lays
#: out; any other is shown as it is, under the claim's items
_CLAIM_FIELDS = ("id", "variant", "claim", "scope", "criterion", "horizon", "verdict", "reason",
                 "numbers", "items", "context", "paper_verdict", "paper_reason", "paper_numbers",
                 "paper_items", "paper_context")
_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 75em; padding: 0 1em;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.5em; } h2 { font-size: 1.25em; margin-top: 2em; border-bottom: 1px solid #ccc; }
h3 { font-size: 1.05em; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #f3f3f3; }
caption { text-align: left; font-weight: 600; padding: 0.3em 0; }
td.num { font-variant-numeric: tabular-nums; white-space: nowrap; }
.paper { color: #777; font-size: 0.88em; }
.verdict { display: inline-block; padding: 0.05em 0.5em; border-radius: 0.8em; font-weight: 600;
           font-size: 0.85em; white-space: nowrap; background: #ddd; }
.verdict.reproduced { background: #cdeccf; color: #14591b; }
.verdict.partly-reproduced { background: #fbe7b5; color: #6b4b00; }
.verdict.not-reproduced { background: #f6cccc; color: #7a1111; }
.verdict.not-evaluable { background: #e4e4e4; color: #555; }
ul.numbers { margin: 0; padding-left: 1.1em; }
table.claims { table-layout: fixed; width: 100%; } table.claims .verdict { white-space: normal; }
table.claims > tbody > tr > td:nth-child(2) { font-size: 0.9em; color: #444; }
.scope, .reason { color: #555; font-size: 0.88em; margin-top: 0.2em; }
details summary { cursor: pointer; color: #345; font-size: 0.9em; margin-top: 0.3em; }
details table { font-size: 0.95em; margin: 0.3em 0; } ul.notes { font-size: 0.88em; color: #555; }
figure { margin: 1em 0 2em; } figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { color: #555; font-size: 0.92em; }
dl.config { display: grid; grid-template-columns: max-content auto; gap: 0.1em 1em; }
dl.config dt { font-weight: 600; } dl.config dd { margin: 0; }
nav a { margin-right: 1em; }
"""


def _e(value) -> str:
    return html.escape(str(value))


def _data_uri(path: Path) -> str:
    return f"data:{_MIME[path.suffix.lower()]};base64," + base64.b64encode(path.read_bytes()).decode()


def _cell(value) -> str:
    if isinstance(value, Cell):
        paper = "" if value.paper is None else f' <span class="paper">(paper {_e(value.paper)})</span>'
        return f'<td class="num">{_e(value.ours)}{paper}</td>'
    return f"<td>{_e(value)}</td>"


def _table(table: Table) -> str:
    head = "".join(f"<th>{_e(h)}</th>" for h in table.header)
    body = "".join("<tr>" + "".join(_cell(c) for c in row) + "</tr>" for row in table.rows)
    note = "" if table.note is None else f'<p class="note">{_e(table.note)}</p>'
    return (f"<table><caption>{_e(table.title.rstrip(':'))}</caption><thead><tr>{head}</tr></thead>"
            f"<tbody>{body}</tbody></table>{note}")


def _section(section: Section | None) -> str:
    if section is None:
        return ""
    heading = "" if section.heading is None else f"<h3>{_e(section.heading)}</h3>"
    return heading + "".join(_table(t) for t in section.tables)


def _value(value, inline: bool = False) -> str:
    """Any JSON value, readably: a dict as a list (inline, ``k v; k v``, when asked or when
    its values are all plain), numbers to 3-4 digits."""
    if isinstance(value, dict):
        if not value:
            return "-"
        plain = not any(isinstance(v, dict) or isinstance(v, list) and any(isinstance(i, (dict, list))
                                                                            for i in v)
                        for v in value.values())
        if inline or plain and len(value) <= 3:
            return "; ".join(f"{_e(k)} {_value(v, True)}" for k, v in value.items())
        return '<ul class="numbers">' + "".join(f"<li><b>{_e(k)}</b>: {_value(v)}</li>"
                                                 for k, v in value.items()) + "</ul>"
    if isinstance(value, list):
        return ", ".join(_value(v) for v in value)
    if isinstance(value, bool) or value is None:
        return _e("-" if value is None else value)
    if isinstance(value, (int, float)):
        return _e(num(value, 3))
    return _e(value)


def _verdict(text) -> str:
    slug = re.sub(r"[^a-z0-9]+", "-", str(text).lower()).strip("-")
    return f'<span class="verdict {slug}">{_e(text)}</span>'


def _item(item: dict | None) -> str:
    """One item as a cell: ``value status (margin)``, a note as a tooltip and a mark."""
    if item is None:
        return "<td>-</td>"
    value = "-" if item.get("value") is None else \
        f"{item.get('bound') or ''} {num(item['value'], 3)}".strip()
    margin = item.get("margin")
    margin = "" if margin is None or item.get("status") == "undetermined" else f" ({margin:+.3g})"
    note = item.get("note") or ""
    mark = f' <span class="note" title="{_e(note)}">*</span>' if note else ""
    return f'<td class="num">{_e(value)} {_e(item.get("status", ""))}{_e(margin)}{mark}</td>'


def _notes(items: list[dict], who: str) -> str:
    notes: dict[str, list[str]] = {}
    for i in items:
        if i.get("note"):
            notes.setdefault(i["note"], []).append(str(i.get("label")))
    return "".join(f"<li>* {_e(who)}, {_e(', '.join(labels))}: {_e(note)}</li>"
                   for note, labels in notes.items())


def _items(c: dict) -> str:
    """The claim's items, ours beside the paper's, their notes, its context and any field this
    page does not know, folded under a summary that counts them."""
    ours, paper = c.get("items") or [], c.get("paper_items") or []
    by_label = {i.get("label"): i for i in paper}
    labels = [i.get("label") for i in ours] + [k for k in by_label if k not in
                                                {i.get("label") for i in ours}]
    mine = {i.get("label"): i for i in ours}
    counts = [f"{n} {s}" for s in ("holds", "fails", "undetermined")
              if (n := sum(i.get("status") == s for i in ours))]
    summary = f"{len(ours)} item{'s' if len(ours) != 1 else ''}" + (
        f": {', '.join(counts)}" if counts else "")
    rows = "".join(f"<tr><td>{_e(label)}</td>{_item(mine.get(label))}{_item(by_label.get(label))}</tr>"
                   for label in labels)
    table = (f"<table><caption>Items of {_e(c.get('id', '?'))}</caption><thead><tr><th>Item</th>"
             "<th>Ours</th><th>Paper's tables</th></tr></thead>"
             f"<tbody>{rows}</tbody></table>") if rows else ""
    notes = _notes(ours, "ours") + _notes(paper, "paper")
    notes = f'<ul class="notes">{notes}</ul>' if notes else ""
    context = "".join(f"<p><b>Outside the scope ({who})</b>: {_value(ctx, True)}</p>"
                      for who, ctx in (("ours", c.get("context")), ("paper", c.get("paper_context")))
                      if ctx)
    why = "".join(f"<p><b>Why ({who})</b>: {_e(c[k])}</p>"
                  for who, k in (("ours", "reason"), ("paper", "paper_reason")) if c.get(k))
    extra = "".join(f"<p><b>{_e(k)}</b>: {_value(v)}</p>" for k, v in c.items()
                    if k not in _CLAIM_FIELDS or k.endswith("numbers") and v and not ours)
    if not (table or notes or why or context or extra):
        return ""
    return f"<details><summary>{_e(summary)}</summary>{table}{notes}{why}{context}{extra}</details>"


#: The reading whose verdicts the claims table shows beside the primary reading's, when run:
#: OISMC with the gravity and Coriolis terms it leaves out as written
COMPENSATED = "oismc-compensated"


def _claims(claims: list[dict], reading: str, beside: dict | None = None) -> str:
    """One row per claim: the claim and its scope, the criterion, our verdict and the paper's
    own (with the reason when not evaluable), and the items folded beneath; ``beside``
    (claim id -> verdict) adds the :data:`COMPENSATED` reading's verdicts in a column."""
    rows = []
    for c in claims:
        reasons = ['<div class="reason">why: under the items</div>' if c.get(k) else ""
                   for k in ("reason", "paper_reason")]
        scope = f'<div class="scope">Scope: {_e(c["scope"])}</div>' if c.get("scope") else ""
        rows.append(f"<tr><td><b>{_e(c.get('id', '?'))}</b>: {_e(c.get('claim', '-'))}{scope}"
                    f"{_items(c)}</td><td>{_e(c.get('criterion', '-'))}</td>"
                    f"<td>{_verdict(c.get('verdict', '-'))}{reasons[0]}</td>"
                    + (f"<td>{_verdict(beside.get(c.get('id'), '-'))}</td>" if beside else "")
                    + f"<td>{_verdict(c.get('paper_verdict', '-'))}{reasons[1]}</td></tr>")
    if not rows:
        return f"<p>No claims for the reading <code>{_e(reading)}</code>.</p>"
    horizon = claims[0].get("horizon")
    at = f", {horizon:g} s" if isinstance(horizon, (int, float)) else ""
    widths = (38, 34, 14, 14) if not beside else (34, 30, 12, 12, 12)
    cols = "".join(f'<col style="width: {w}%">' for w in widths)
    extra = f"<th>OISMC compensated (<code>{COMPENSATED}</code>)</th>" if beside else ""
    return (f"<table class=\"claims\"><caption>Claims, reading <code>{_e(reading)}</code>{_e(at)}"
            f"</caption><colgroup>{cols}</colgroup>"
            "<thead><tr><th>Claim (items beneath)</th><th>Criterion</th><th>Our runs</th>"
            f"{extra}<th>The paper's own tables</th></tr></thead><tbody>{''.join(rows)}</tbody>"
            "</table>")


def _verdict_matrix(results: dict, readings: list[str]) -> str:
    """Claim x reading -> verdict: what each reading changes."""
    verdicts: dict[str, dict[str, str]] = {}
    titles: dict[str, str] = {}
    for c in results.get("claims", []):
        key = c.get("id", c.get("claim"))
        titles.setdefault(key, c.get("claim", key))
        verdicts.setdefault(key, {})[c.get("variant")] = c.get("verdict", "-")
    head = "".join(f"<th><code>{_e(v)}</code></th>" for v in readings)
    body = "".join(f"<tr><td>{_e(titles[k])}</td>" + "".join(f"<td>{_verdict(per.get(v, '-'))}</td>"
                                                            for v in readings) + "</tr>"
                   for k, per in verdicts.items())
    return (f"<table><caption>Verdict of each claim under each reading</caption><thead><tr>"
            f"<th>Claim</th>{head}</tr></thead><tbody>{body}</tbody></table>")


def _distances(closest: dict) -> str:
    """``closest_reading`` as a table: one row per controller and reading, a column per field."""
    rows, columns = [], []
    for ctl, per_variant in closest.items():
        for reading, d in per_variant.items():
            flat = {}
            for key, value in d.items():
                if isinstance(value, dict):
                    flat.update({f"{key} {k}": v for k, v in value.items()})
                else:
                    flat[key] = value
            columns.extend(k for k in flat if k not in columns)
            rows.append((ctl, reading, flat))
    if not rows:
        return ""
    head = "".join(f"<th>{_e(c)}</th>" for c in columns)
    body = "".join(f"<tr><td>{_e(controller_title(ctl))}</td><td><code>{_e(v)}</code></td>"
                   + "".join(f'<td class="num">{_value(flat.get(c))}</td>' for c in columns) + "</tr>"
                   for ctl, v, flat in rows)
    return ("<table><caption>Distance to the paper's tables: median |log10(ours/paper)| (0 = equal, "
            f"1 = a factor of 10)</caption><thead><tr><th>Controller</th><th>Reading</th>{head}</tr>"
            f"</thead><tbody>{body}</tbody></table>")


def _config(config: dict) -> str:
    shown = {"model": config.get("model"), "parameters": config.get("parameters"),
             "time step": f"{config.get('dt')} s", "horizon": f"{config.get('duration')} s",
             "integrator": config.get("integrator"), "backend": config.get("backend"),
             "cases": config.get("cases"), "controllers": config.get("controllers"),
             "versions": config.get("versions")}
    return '<dl class="config">' + "".join(f"<dt>{_e(k)}</dt><dd>{_value(v, inline=True)}</dd>"
                                           for k, v in shown.items() if v is not None) + "</dl>"


def reading_order(results: dict) -> list[str]:
    """The readings in the order they were run (results.json stores ``config.variants`` with
    sorted keys; its runs keep the order): the first is the primary reading."""
    ran = list(dict.fromkeys(r["variant"] for r in results["runs"]))
    return ran + sorted(set(results["config"].get("variants", {})) - set(ran))


def report_page(out: Path, results: dict, figures: list[str], animation: str | None) -> str:
    """The HTML text of the page for ``results`` (the parsed ``out/results.json``), embedding
    the files ``figures`` and ``animation`` of ``out`` (names relative to it; None: no
    animation)."""
    out = Path(out)
    config = results["config"]
    readings = reading_order(results)
    primary = readings[0]
    parts = [f"<h1>armctl: the paper's study on {_e(config.get('model'))}</h1>",
             '<nav><a href="#animation">Animation</a><a href="#tables">Tables</a>'
             '<a href="#claims">Claims</a><a href="#readings">Readings</a>'
             '<a href="#figures">Figures</a><a href="#files">Files</a></nav>', _config(config)]

    parts.append('<h2 id="animation">Case I: the arms moving</h2>')
    if "I" not in config.get("cases", []):
        parts.append("<p>Case I was not run.</p>")
    elif animation:
        parts.append(f'<figure><img src="{_data_uri(out / animation)}" alt="animation of Case I">'
                     f"<figcaption>Case I, reading <code>{_e(primary)}</code>: each controller's arm "
                     "(coloured), the reference pose (grey ghost) and the tip's path, in real time "
                     f"(<a href=\"{_e(animation)}\">{_e(animation)}</a>).</figcaption></figure>")
    else:
        parts.append("<p>Not drawn (run without <code>--no-plots</code>, or "
                     "<code>armctl report DIR</code>, to draw it).</p>")

    parts.append(f'<h2 id="tables">Tables, reading <code>{_e(primary)}</code></h2>')
    parts.append("<p>Each of our values with the paper's beside it, where the paper has one.</p>")
    for section in (table2(results, primary), appendix_iii(results, primary),
                    appendix_iv(results, primary), gravity_floor(results, primary)):
        parts.append(_section(section))
    errors = [r["error"] for r in results["runs"] if r.get("error")]
    if errors:
        parts.append("<h3>Diverged runs</h3><ul>" + "".join(f"<li>{_e(e)}</li>" for e in errors) + "</ul>")

    parts.append('<h2 id="claims">Claims of the paper</h2>')
    claims = results.get("claims", [])
    compensated = {c.get("id"): c.get("verdict") for c in claims if c.get("variant") == COMPENSATED}
    if claims and not compensated and results.get("paper"):
        parts.append("<p>OISMC as written leaves out gravity, and some of its verdicts hinge on "
                     f"that: <code>armctl compare --reading {_e(primary)} {COMPENSATED}</code> "
                     "shows the compensated OISMC's verdicts beside these.</p>")
    for v in readings:
        table = _claims([c for c in claims if c.get("variant") == v], v,
                        compensated if v == primary and v != COMPENSATED else None)
        if v != primary:  # the verdict matrix below gives them all; each table on demand
            mine = [c.get("verdict", "-") for c in claims if c.get("variant") == v]
            counts = ", ".join(f"{mine.count(k)} {k}" for k in dict.fromkeys(mine))
            table = (f'<details class="reading"><summary>Claims, reading <code>{_e(v)}</code>: '
                     f"{_e(counts or 'none')}</summary>{table}</details>")
        parts.append(table)

    parts.append('<h2 id="readings">Readings of the paper and their effect</h2>')
    parts.append("<table><caption>Readings run</caption><thead><tr><th>Reading</th><th>What it "
                 "changes</th></tr></thead><tbody>" + "".join(
                     f"<tr><td><code>{_e(v)}</code></td><td>{_e(config['variants'].get(v, ''))}</td></tr>"
                     for v in readings) + "</tbody></table>")
    if len(readings) > 1:
        parts.append(_verdict_matrix(results, readings))
        parts.append(_distances(results.get("closest_reading") or {}))
    else:
        parts.append("<p>One reading was run; <code>--reading all</code> compares them.</p>")

    parts.append('<h2 id="figures">Figures</h2>')
    if figures:
        from sim.studies.paper.figures import figure_caption

        parts.extend(f'<figure><img src="{_data_uri(out / name)}" alt="{_e(figure_caption(name))}">'
                     f'<figcaption>{_e(figure_caption(name))} (<a href="{_e(name)}">{_e(name)}</a>)'
                     "</figcaption></figure>" for name in figures)
    else:
        parts.append("<p>Not drawn (run without <code>--no-plots</code>, or "
                     "<code>armctl report DIR</code>, to draw them).</p>")

    trajectories = [r["trajectory"] for r in results["runs"] if r.get("trajectory")]
    parts.append('<h2 id="files">Files</h2><ul><li><a href="results.json">results.json</a>: '
                 "everything above, and more, as JSON</li>" + "".join(
                     f'<li><a href="{_e(t)}">{_e(t)}</a></li>' for t in trajectories) + "</ul>")
    body = "\n".join(p for p in parts if p)
    return (f'<!doctype html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f"<title>armctl study: {_e(config.get('model'))}</title>\n<style>{_STYLE}</style>\n"
            f"</head>\n<body>\n{body}\n</body>\n</html>\n")


def write_report_page(out: Path, results: dict, figures: list[str], animation: str | None) -> Path:
    """Write :func:`report_page` to ``out/report.html`` atomically; returns its path."""
    path = Path(out) / PAGE_NAME
    text = report_page(out, results, figures, animation)
    atomic_write(path, lambda h: h.write(text.encode("utf-8")))
    return path


def _animation_name(reading: str) -> str:
    return "arm_case1.gif" if reading == "paper" else f"arm_case1_{reading}.gif"


def _animated_runs(results: dict, reading: str) -> list[dict]:
    """The runs of :data:`ANIMATED_CASE` under ``reading`` that have a trajectory file."""
    return [r for r in results["runs"]
            if r["case"] == ANIMATED_CASE and r["variant"] == reading and r.get("trajectory")]


def _animate_case(out: Path, results: dict, reading: str, progress=None) -> str | None:
    """Every run of :data:`ANIMATED_CASE` under ``reading`` that has a trajectory file, side
    by side, into a GIF; its name (None if there is none). ``progress`` is told
    ``{"frames": K}`` before the first frame, then ``1`` after each."""
    from sim.animation.writers import plan_animation, write_animation
    from sim.core.saved_runs import read_trajectory, trajectory_path

    files = [r["trajectory"] for r in _animated_runs(results, reading)]
    if not files:
        return None
    out = Path(out)
    runs = [read_trajectory(trajectory_path(out, f)) for f in files]
    name = _animation_name(reading)
    with warnings.catch_warnings():  # the study names its diverged runs already
        warnings.simplefilter("ignore")
        plan = plan_animation(runs, out / name, ANIMATION_FPS)
    if progress is not None:
        progress({"frames": plan.frames})
    write_animation(runs, plan, progress=progress)
    return name


def _figure_task(out: str, results: dict, reading: str, stem: str, progress=None) -> str:
    from sim.studies.paper.figures import write_figure

    return write_figure(Path(out), results, reading, stem)


def _animation_task(out: str, results: dict, reading: str, progress=None) -> str | None:
    return _animate_case(Path(out), results, reading, progress)


def _warm() -> None:
    """What every drawing needs first, done in a worker before its first job: matplotlib
    and Pillow imported, a font loaded and a text measured."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import sim.animation.writers  # noqa: F401
    import sim.studies.paper.figures  # noqa: F401

    fig = plt.figure(figsize=(1, 1))
    fig.text(0.5, 0.5, "t = 0.00 s")
    fig.canvas.draw()
    plt.close(fig)


#: The tasks a drawing pool's worker runs for the report (:mod:`sim.studies.common.drawing_pool`)
_TASKS = {"figure": _figure_task, "animation": _animation_task}
#: The figures from the longest to draw to the shortest (the pool takes them in this order)
_BY_COST = ("fig8_control_inputs", "fig6_tracking", "fig5_case1_step_response", "fig9_eci",
            "fig7_mse")


def drawing_pool(jobs: int | None = None):
    """A :class:`~sim.studies.common.drawing_pool.DrawingPool` for :func:`write_report`, its
    workers forked now (start it before the work whose results it will draw: its workers
    import matplotlib meanwhile); no more workers than ``jobs``, when known (one job is
    drawn in this process)."""
    import os

    from sim.studies.common.drawing_pool import DrawingPool

    workers = min(2, os.cpu_count() or 1, jobs or 2)
    return DrawingPool(_TASKS, workers=workers, warm=_warm)


def _draw(out: Path, results: dict, readings: list[str], previous: Path | None,
          frame_bar, pool) -> tuple[list[str], str | None, list[str]]:
    """The figures of every reading and the animation of the first: those current in
    ``previous`` reused (:mod:`sim.studies.paper.drawn`), the others drawn by ``pool`` (one
    made here if None), every figure and the animation a job, the longest first;
    ``(figures, animation, lines)``."""
    from sim.studies.paper.drawn import Drawings, unit_name
    from sim.studies.paper.figures import figure_stems

    drawings = Drawings(out, results, previous)
    unit_a = unit_name("animation", readings[0])
    inputs: dict[str, str] = {}

    def digests():  # of what each drawing is drawn from (its trajectory files hashed)
        for v in readings:
            inputs[unit_name("figures", v)] = drawings.inputs(
                "figures", v, [r for r in results["runs"] if r["variant"] == v])
        inputs[unit_a] = drawings.inputs("animation", readings[0],
                                         _animated_runs(results, readings[0]),
                                         {"case": ANIMATED_CASE, "fps": ANIMATION_FPS})

    figures: dict[str, list[str]] = {}
    reused, animation = set(), None
    if previous is not None:  # else nothing can be reused: hashed while the workers draw
        digests()
        for v in readings:
            names = drawings.reuse(unit_name("figures", v), inputs[unit_name("figures", v)])
            if names is not None:
                figures[v] = names
                reused.add(unit_name("figures", v))
        animation = drawings.reuse(unit_a, inputs[unit_a])
        if animation is not None:
            reused.add(unit_a)
    pending = [v for v in readings if v not in figures]
    jobs = [] if animation is not None else \
        [("animation", {"out": str(out), "results": results, "reading": readings[0]})]
    stems = figure_stems(results)
    jobs += [("figure", {"out": str(out), "results": results, "reading": v, "stem": stem})
             for stem in sorted(stems, key=_BY_COST.index) for v in pending]
    drawn: list = [animation[0] if animation else None]
    if jobs:
        bar: list = []

        def progress(value):
            if isinstance(value, dict):  # the animation's frames, before the first
                if frame_bar is not None:
                    bar.append(frame_bar(value["frames"]))
            elif bar:
                bar[0].update(value)

        meanwhile = None if inputs else digests
        try:
            if pool is None:
                with drawing_pool(len(jobs)) as own:
                    done = own.run(jobs, progress, meanwhile)
            else:
                done = pool.run(jobs, progress, meanwhile)
        finally:
            for b in bar:
                b.close()
        written = {(args["reading"], args.get("stem")): name
                   for (_, args), name in zip(jobs, done)}
        if animation is None:
            drawn[0] = written[(readings[0], None)]
        figures.update({v: [written[(v, stem)] for stem in stems] for v in pending})
    if not inputs:
        digests()
    for v in pending:
        drawings.drawn(unit_name("figures", v), inputs[unit_name("figures", v)], figures[v])
    if animation is None:
        drawings.drawn(unit_a, inputs[unit_a], [drawn[0]] if drawn[0] else [])
    drawings.write()
    lines = [f"figures ({v}{', current: kept' if unit_name('figures', v) in reused else ''}): "
             + ", ".join(figures[v]) for v in readings]
    if drawn[0]:
        lines.append(f"animation: {drawn[0]}" + (" (current: kept)" if unit_a in reused else ""))
    return [name for v in readings for name in figures[v]], drawn[0], lines


def write_report(out: Path, results: dict, plots: bool = True, frame_bar=None,
                 previous: Path | None = None, pool=None) -> list[str]:
    """Draw the figures of every reading and the Case I animation of the first (when
    ``plots``), then write ``out/report.html``; returns lines that tell what was written.

    A drawing that ``previous`` (a results folder: ``out`` itself, or the folder an earlier
    run wrote) holds and that is current, drawn from the same inputs by the same code
    (:mod:`sim.studies.paper.drawn`), is reused instead of drawn again. ``frame_bar(frames)``,
    if given, makes a progress bar (``update(k)``, ``close()``) for the animation's frames.
    The drawings are made by ``pool`` (:func:`drawing_pool`, started early by the caller),
    or by one made here when there is something to draw.
    """
    out = Path(out)
    readings = reading_order(results)
    lines, figures, animation = [], [], None
    if plots:
        figures, animation, lines = _draw(out, results, readings, previous, frame_bar, pool)
    lines.append(f"report: {write_report_page(out, results, figures, animation)}")
    return lines
