"""``acs report``: run every homework for every arm it applies to and write one browsable report.

The main job of acs. For each registered experiment (``acs.experiments.load_all()``) and each
arm in its ``robots``, the run writes its plots into ``<out>/<homework>/<robot>/`` and its runs
(``Output.results``) become meshcat pages beside them (one shared copy of meshcat's viewer
script, ``<out>/meshcat.min.js``). A failing run is reported — on the progress line, on the
index and on its page, with the traceback — and the others still run.

Written:

* ``<out>/index.html``: first every number that differs from the reports (homework, arm, quantity,
  acs, report, deviation, reason; sortable by a click, a small inline script), then every homework ×
  arm with a thumbnail of the homework's first plot (``<out>/thumbs/``), its status ("ok, 1 warning"
  with the warnings one click away), time and how many of its numbers agree with the reports;
  ``<out>/<homework>.html``: one page per homework with a contents list and, per arm, a folding
  section (the first one open): the printed text, the table *acs value / published value /
  deviation / reason*, the plots and an embedded animation (links to the others);
  ``<out>/summary.json``: the same, machine-readable. The pages come from jinja2 templates with
  autoescaping; every comparison row carries its status as a mark and a word (✓ agrees, ✗ differs),
  its tolerance, and each number formatted by its magnitude (`cell_number`), never ``-0``; a
  run's warnings fold below its comparisons, and a run with warnings shows amber (⚠).
* with ``--docs``: ``docs/figures/<homework>_<robot>_<plot>.png`` (the plots, downscaled to at
  most `DOCS_FIGURE_WIDTH` px and palette-compressed) and ``docs/results.md`` (every
  comparison table).

Runs go to `JOBS` worker processes (2 on a 2-core machine); ``--quick`` uses each
experiment's smoke mode. The progress goes to stderr (`Progress`): elapsed time, ETA and the
runs in flight, redrawn in place on a terminal, one line per finished run otherwise.

The report is built in a temporary folder beside the target (``<out>.tmp-<pid>-XXXX``, with the mode
any new folder gets) and moved into place only when it is complete (the old folder is swapped out,
then what it recorded is deleted): an interrupted or failed run leaves the previous report as it
was. Every report folder holds ``<out>/.acs-report`` (`MARKER`), the list of what acs wrote
there; ``--out`` must be a new or empty folder or such a report folder holding nothing else, so a
folder of the user's is never emptied (it is refused with one line naming it, or the files acs did
not write). ``--out`` a symbolic link replaces the folder it names and keeps the link. Ctrl-C
(SIGINT) or SIGTERM stops the worker processes at once (none is left behind), removes the temporary
folder and ends the command with exit code 130 or 143; the workers ignore SIGINT themselves (the
main process stops them) and die with the main process should it be killed outright (Linux
``PR_SET_PDEATHSIG``; the next report then removes the temporary folder such a kill leaves). Every
file is written atomically (`acs.io`).
"""
from __future__ import annotations

import contextlib
import ctypes
import io
import json
import math
import multiprocessing
import os
import platform
import re
import shutil
import signal
import stat
import sys
import tempfile
import threading
import time
import traceback
import warnings
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

import jinja2
import markupsafe

from .errors import AcsError, unknown_name
from .io import OutputError, atomic_write_bytes, atomic_write_text, describe_os_error, make_temp_dir
from .io import jsonable as _jsonable
from .tables import DIGITS, format_number, format_percent, number_formatter

#: worker processes for the runs
JOBS = max(1, min(2, os.cpu_count() or 1))
#: most meshcat pages written per run (an experiment may log many Results)
MAX_PAGES_PER_RUN = 8
#: animation frame rate of the report's pages [frames per simulated second]
REPORT_FPS = 25.0
#: widest docs figure [px]
DOCS_FIGURE_WIDTH = 800
#: colours of the docs figures' palette
DOCS_FIGURE_COLORS = 128
#: most figures a run contributes to docs/figures (the first ones it writes)
DOCS_FIGURES_PER_RUN = 4
#: the committed docs figures stop growing past this total [bytes]
DOCS_FIGURE_BUDGET = 5_000_000
#: how long a worker is given to end after SIGTERM before it is killed [s]
WORKER_STOP_TIMEOUT = 0.5
#: the signals that stop a report
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class ReportError(AcsError):
    """The report cannot be written (an unwritable folder, an unknown homework, ...)."""


class Interrupted(KeyboardInterrupt):
    """The report was stopped by a signal; ``exit_code`` is 128 + the signal number (130, 143)."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"stopped by {signal.Signals(signum).name}")
        self.signum = signum
        self.exit_code = 128 + signum


@dataclass
class RunRecord:
    """One experiment on one arm, reduced to what the report shows (picklable, JSON-able)."""

    name: str
    robot: str
    title: str = ""
    group: str = ""
    seed: str = ""
    status: str = "ok"          # "ok", "failed" (an exception), or the experiment's own status
    seconds: float = 0.0       # wall-clock time of the run [s]
    cpu_seconds: float = 0.0   # CPU time of the run (its process) [s]
    text: str = ""
    metrics: dict[str, Any] = field(default_factory=dict)
    comparisons: list[dict[str, Any]] = field(default_factory=list)
    figures: list[str] = field(default_factory=list)   # PNG paths relative to the report folder
    pages: list[str] = field(default_factory=list)     # animation pages, relative
    files: list[str] = field(default_factory=list)     # every other file the run wrote, relative
    warnings: list[str] = field(default_factory=list)
    error: str = ""
    write_error: str = ""      # the run could not write its files (full disk, ...): the report stops

    @property
    def key(self) -> str:
        return f"{self.name}/{self.robot}"


# ------------------------------------------------------------------------------ running



def _comparison_dict(c: Any) -> dict[str, Any]:
    dev = c.deviation
    rel = None
    try:
        pub = float(c.published)
        if dev is not None and pub != 0.0:
            rel = dev / abs(pub)
    except (TypeError, ValueError):
        pass
    agrees = c.agrees  # False on NaN or inf (acs.checks.within)
    return _jsonable({"quantity": c.quantity, "acs": c.acs, "published": c.published, "deviation": dev,
                      "relative": rel, "reason": c.reason, "tolerance": c.tolerance, "agrees": agrees})


def run_one(name: str, robot: str, out_root: str, quick: bool, animate: bool) -> RunRecord:
    """Run experiment ``name`` on ``robot`` into ``<out_root>/<name>/<robot>``; never raises."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    from . import experiments

    root = Path(out_root)
    out_dir = root / name / Path(robot).stem
    rec = RunRecord(name, robot)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        exp = experiments.get(name)
        rec.title, rec.group, rec.seed = exp.title, exp.group, exp.seed
        out_dir.mkdir(parents=True, exist_ok=True)
        opts = experiments.Options(out_dir=out_dir, quick=quick, plots=True, animate=False, live=False)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            out = exp.run(robot, opts)
            from .experiments.linear import report_section  # issue 13: poles and margins beside the runs

            report_section(name, robot, out, out_dir, quick=quick)
        rec.warnings = list(dict.fromkeys([*out.warnings, *(str(w.message) for w in caught)]))
        rec.text = out.text or ""
        rec.metrics = _jsonable(out.metrics if isinstance(out.metrics, dict) else {})
        rec.status = out.status.value  # typed: ok, warning, diverged, failed
        if not out.status.passed and out.message:
            rec.error = out.message
        rec.comparisons = [_comparison_dict(c) for c in out.comparisons]
        for f in out.files:
            p = Path(f)
            rel = _relative(p, root)
            (rec.figures if p.suffix.lower() == ".png" else rec.files).append(rel)
        for fig in list(out.figures.values()):  # experiments close them; make sure
            _close_figure(fig)
        if animate:
            rec.pages = _write_pages(out.results, robot, out_dir, root, f"{name} ({Path(robot).stem}): ")
        rec.files = [f for f in rec.files if f not in rec.pages]
    except OSError as exc:  # OutputError and its like: a full disk ends the report, not just the run
        rec.status = "failed"
        rec.write_error = str(exc) if isinstance(exc, OutputError) else \
            f"cannot write into {out_dir}: {describe_os_error(exc)}"
        rec.error = f"{type(exc).__name__}: {exc}\n\n" + traceback.format_exc(limit=12)
    except Exception as exc:  # noqa: BLE001 - one failure is reported, the rest still run
        rec.status = "failed"
        rec.error = f"{type(exc).__name__}: {exc}\n\n" + traceback.format_exc(limit=12)
    finally:
        _close_all_figures()
    rec.seconds = time.perf_counter() - t0
    rec.cpu_seconds = time.process_time() - c0
    return rec


def _relative(p: Path, root: Path) -> str:
    try:
        return str(p.resolve().relative_to(root.resolve()))
    except ValueError:
        return str(p)


def _close_figure(fig: Any) -> None:
    try:
        import matplotlib.pyplot as plt

        plt.close(fig)
    except Exception:  # noqa: BLE001 - not a matplotlib figure
        pass


def _close_all_figures() -> None:
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


def _write_pages(results: dict[str, Any], robot: str, out_dir: Path, root: Path, prefix: str) -> list[str]:
    from . import viz
    from .robot import configuration_list, load

    items = dict(list(results.items())[:MAX_PAGES_PER_RUN])
    scenes = viz.scenes_from_results(items, robot, fps=REPORT_FPS, title_prefix=prefix)
    if not scenes:  # a kinematics/dynamics homework: the arm at its home pose
        rob = load(robot)
        scenes = {"pose": viz.pose_scene(rob, configuration_list(rob, None), title=f"{prefix}home pose")}
    depth = len(out_dir.resolve().relative_to(root.resolve()).parts)
    script = "/".join([".."] * depth + ["meshcat.min.js"])
    return [_relative(p, root) for p in viz.write_pages(scenes, out_dir, script_src=script)]


# ------------------------------------------------------------------------------ HTML


_CSS = """
body { font-family: -apple-system, 'Segoe UI', Helvetica, Arial, sans-serif; margin: 0 auto; max-width: 1200px;
       padding: 0 1.2em 3em; color: #1d1d1f; line-height: 1.4; }
h1 { font-size: 1.6em; margin-top: 1em; } h2 { margin-top: 1.8em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.92em; }
th, td { border: 1px solid #d0d0d6; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #f0f0f4; } td.num { text-align: right; font-family: monospace; white-space: nowrap; }
table.sortable th { cursor: pointer; user-select: none; } table.sortable th::after { content: " ⇅"; color: #999; }
.ok { color: #11772d; font-weight: 600; } .failed, .diverged { color: #b0181b; font-weight: 600; }
.other, .warn { color: #a35a00; font-weight: 600; } .differs { background: #fff4e0; } .agrees { background: #eefaf0; }
td.mark { white-space: nowrap; } .differs td.mark { color: #b0181b; font-weight: 600; } .agrees td.mark { color: #11772d; }
pre { background: #f6f6f8; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
img.plot { max-width: 100%; border: 1px solid #e4e4ea; margin: 0.3em 0; }
img.thumb { display: block; width: 160px; margin-top: 4px; border: 1px solid #e4e4ea; }
iframe.anim { width: 100%; height: 460px; border: 1px solid #ccc; }
nav.bar { display: flex; flex-wrap: wrap; gap: 0.2em 0.8em; padding: 0.5em 0; border-bottom: 1px solid #eee; }
nav.bar a.here { font-weight: 700; color: #1d1d1f; text-decoration: none; }
.muted { color: #6e6e73; font-size: 0.9em; } td details summary, td details ul { margin: 0; }
details.run > summary { cursor: pointer; list-style: none; } details.run > summary::-webkit-details-marker { display: none; }
details.run > summary > h2::before { content: "▸ "; color: #6e6e73; } details.run[open] > summary > h2::before { content: "▾ "; }
"""

#: click a column head to sort (numbers by their value, the rest in natural order); no network
_SORT_JS = """
document.querySelectorAll('table.sortable').forEach(function (t) {
  t.querySelectorAll('th').forEach(function (th, col) {
    th.addEventListener('click', function () {
      var body = t.tBodies[0], rows = Array.prototype.slice.call(body.rows);
      var dir = th.dataset.dir === 'asc' ? -1 : 1; th.dataset.dir = dir === 1 ? 'asc' : 'desc';
      function key(r) { var c = r.cells[col]; return c.dataset.v !== undefined ? c.dataset.v : c.textContent.trim(); }
      rows.sort(function (a, b) {
        var x = key(a), y = key(b), fx = parseFloat(x), fy = parseFloat(y);
        if (!isNaN(fx) && !isNaN(fy) && String(fx) === x && String(fy) === y) return dir * (fx - fy);
        return dir * x.localeCompare(y, undefined, {numeric: true});
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
"""

#: a link to a folded section opens it
_OPEN_JS = """
function acsOpen() { var e = document.getElementById(decodeURIComponent(location.hash.slice(1)));
  if (e && e.tagName === 'DETAILS') { e.open = true; e.scrollIntoView(); } }
window.addEventListener('hashchange', acsOpen); acsOpen();
"""

_TEMPLATES = {
    "base.html": """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><meta name="viewport" content="width=device-width, initial-scale=1">
<title>{{ title }}</title><style>{{ css }}</style></head><body>
{% block body %}{% endblock %}
<script>{{ sort_js }}</script>
</body></html>
""",
    "macros.html": """
{% macro status(label, cls, mark) %}<span class="{{ cls }}">{{ mark }} {{ label }}</span>{% endmacro %}
{% macro status_cell(r) -%}
{% if r.warnings %}<details><summary>{{ status(r.label, r.cls, r.mark) }}</summary><ul>
{% for w in r.warnings %}<li>{{ w }}</li>{% endfor %}</ul></details>
{%- else %}{{ status(r.label, r.cls, r.mark) }}{% endif %}
{%- endmacro %}
{% macro comparison_table(t) -%}
{% if not t.rows %}<p class="muted">No number of the reports to compare with for this arm.</p>
{% else %}<table class="sortable"><thead><tr><th>status</th><th>quantity</th><th>acs</th><th>published</th><th>deviation</th>
<th>tolerance</th><th>relative</th><th>reason where they differ</th></tr></thead><tbody>
{% for c in t.rows %}<tr class="{{ c.cls }}"><td class="mark" data-v="{{ c.status }}">{{ c.status }}</td><td>{{ c.quantity }}</td><td class="num" data-v="{{ c.acs_v }}">{{ c.acs }}</td>
<td class="num" data-v="{{ c.published_v }}">{{ c.published }}</td><td class="num" data-v="{{ c.deviation_v }}">{{ c.deviation }}</td>
<td class="num" data-v="{{ c.tolerance_v }}">{{ c.tolerance }}</td>
<td class="num" data-v="{{ c.relative_v }}">{{ c.relative }}</td><td>{{ c.reason|links }}</td></tr>
{% endfor %}</tbody></table>{% endif %}
{%- endmacro %}
""",
    "homework.html": """{% extends "base.html" %}{% import "macros.html" as m %}{% block body %}
<nav class="bar"><a href="index.html">↑ index</a>{% for n in names %}<a href="{{ n }}.html"
{%- if n == name %} class="here"{% endif %}>{{ n }}</a>{% endfor %}</nav>
<h1>{{ name }} — {{ hw_title }}</h1>
<p class="muted">group {{ group }} · seed {{ seed }} · command <code>acs {{ name }} --robot ROBOT</code></p>
<p><b>Contents</b></p><ol class="toc">
{% for r in runs %}<li><a href="#{{ r.robot }}">{{ r.robot }}</a>: {{ m.status(r.label, r.cls, r.mark) }} · {{ r.agree }} agree,
{{ r.differ }} differ · {{ r.figures|length }} plots · {{ r.seconds }} s</li>
{% endfor %}</ol>
{% for r in runs %}
<details class="run" id="{{ r.robot }}"{% if loop.first %} open{% endif %}>
<summary><h2>{{ r.robot }} · {{ m.status(r.label, r.cls, r.mark) }} <span class="muted">({{ r.seconds }} s)</span></h2></summary>
{% if r.error %}<p class="failed">The run failed:</p><pre>{{ r.error }}</pre>{% endif %}
<h3>acs against the report</h3>
{{ m.comparison_table(r.table) }}
{% if r.warnings %}<details class="warnings"><summary class="warn">⚠ {{ r.warnings|length }} warning{{ 's' if r.warnings|length != 1 }}</summary>
<ul>{% for w in r.warnings %}<li>{{ w|links }}</li>{% endfor %}</ul></details>{% endif %}
{% if r.text %}<details open><summary>Printed output</summary><pre>{{ r.text }}</pre></details>{% endif %}
{% for fig in r.figures %}<div><img class="plot" loading="lazy" src="{{ fig }}" alt="{{ fig }}"></div>
{% endfor %}
{% if r.pages %}<h3>Animation: {{ r.pages[0].name }}</h3><iframe class="anim" loading="lazy" src="{{ r.pages[0].href }}" title="{{ r.pages[0].name }}"></iframe>
<p>{% for p in r.pages %}<a href="{{ p.href }}" title="{{ p.case }}">{{ p.name }}</a>{% if not loop.last %} · {% endif %}{% endfor %}</p>{% endif %}
{% if r.metrics %}<details><summary>Metrics (JSON)</summary><pre>{{ r.metrics }}</pre></details>{% endif %}
{% if r.other_files %}<p class="muted">Files: {% for f in r.other_files %}<a href="{{ f }}">{{ f.split('/')[-1] }}</a>
{%- if not loop.last %} · {% endif %}{% endfor %}</p>{% endif %}
</details>
{% endfor %}
<script>{{ open_js }}</script>
{% endblock %}
""",
    "index.html": """{% extends "base.html" %}{% import "macros.html" as m %}{% block body %}
<h1>acs report — the three course reports, recomputed</h1>
<p>{{ n_runs }} runs of {{ n_homeworks }} homeworks and studies in {{ wall }} s ({{ mode }}, {{ jobs }} worker processes)
· {{ cpu }} s of CPU in the runs · {{ n_ok }} ok, {{ failed|length }} not ok · comparisons with the reports:
<span class="ok">✓ {{ agree }} agree</span> (within the comparison's tolerance, or 0.5 % when it gives none),
<a href="#differ" class="failed">✗ {{ differ }} differ</a> (each with its reason, listed below), {{ other }} not numeric
{%- if n_warned %} · <span class="warn">⚠ {{ n_warned }} run{{ 's' if n_warned != 1 }} with warnings</span>{% endif %}.</p>
<p class="muted">acs {{ versions.acs }} · Python {{ versions.python }} · Pinocchio {{ versions.pinocchio }} ·
NumPy {{ versions.numpy }} · {{ stamp }}</p>
{% if failed %}<h2 id="not-ok">Not ok</h2><ul>
{% for r in failed %}<li><a href="{{ r.name }}.html#{{ r.robot }}">{{ r.key }}</a>: {{ m.status(r.label, r.cls, r.mark) }} {{ r.first_error }}</li>
{% endfor %}</ul>{% endif %}
<h2 id="differ">Numbers that differ from the reports ({{ differ }})</h2>
{% if diffs.rows %}<p class="muted">Click a column head to sort.</p>
<table class="sortable" id="differ-table"><thead><tr><th>homework</th><th>arm</th><th>quantity</th><th>acs</th>
<th>report</th><th>deviation</th><th>tolerance</th><th>relative</th><th>reason</th></tr></thead><tbody>
{% for c in diffs.rows %}<tr><td data-v="{{ c.name }}"><a href="{{ c.name }}.html">{{ c.name }}</a></td>
<td><a href="{{ c.name }}.html#{{ c.robot }}">{{ c.robot }}</a></td><td>{{ c.quantity }}</td>
<td class="num" data-v="{{ c.acs_v }}">{{ c.acs }}</td><td class="num" data-v="{{ c.published_v }}">{{ c.published }}</td>
<td class="num" data-v="{{ c.deviation_v }}">{{ c.deviation }}</td><td class="num" data-v="{{ c.tolerance_v }}">{{ c.tolerance }}</td>
<td class="num" data-v="{{ c.relative_v }}">{{ c.relative }}</td><td>{{ c.reason|links }}</td></tr>
{% endfor %}</tbody></table>
{% else %}<p>Every numeric comparison agrees.</p>{% endif %}
<h2 id="runs">Runs</h2>
<table class="runs"><thead><tr><th>homework</th><th>title</th><th>arm</th><th>status</th><th>time [s]</th>
<th>agree / differ</th><th>plots</th><th>animations</th></tr></thead><tbody>
{% for h in homeworks %}{% for r in h.runs %}<tr>
{% if loop.first %}<td rowspan="{{ h.runs|length }}"><a href="{{ h.name }}.html">{{ h.name }}</a>
{%- if h.thumb %}<a href="{{ h.name }}.html"><img class="thumb" loading="lazy" src="{{ h.thumb }}" alt="{{ h.name }}: first plot"></a>{% endif %}</td>
<td rowspan="{{ h.runs|length }}">{{ h.title }}</td>{% endif %}
<td><a href="{{ h.name }}.html#{{ r.robot }}">{{ r.robot }}</a></td><td>{{ m.status_cell(r) }}</td>
<td class="num">{{ r.seconds }}</td><td class="num">{{ r.agree }} / {{ r.differ }}</td>
<td class="num">{{ r.figures|length }}</td><td class="num">{{ r.pages|length }}</td></tr>
{% endfor %}{% endfor %}</tbody></table>
{% endblock %}
""",
}

_ENV = jinja2.Environment(loader=jinja2.DictLoader(_TEMPLATES), autoescape=True, trim_blocks=False,
                          undefined=jinja2.StrictUndefined)
_DOCS_REF = re.compile(r"\bdocs/([\w-]+\.md)(#[\w-]+)?")


def links(text: Any) -> markupsafe.Markup:
    """``text`` escaped, each ``docs/<page>.md[#anchor]`` in it a link to that page of the checkout's docs
    (a ``file:`` address; the text stays plain when the page is not there)."""
    escaped = str(markupsafe.escape(text))
    docs = _docs_dir()

    def link(m: re.Match[str]) -> str:
        page = docs / m[1]
        if not page.is_file():
            return m[0]
        href = page.resolve().as_uri() + (m[2] or "")
        return f'<a href="{markupsafe.escape(href)}">{m[0]}</a>'

    return markupsafe.Markup(_DOCS_REF.sub(link, escaped))


_ENV.filters["links"] = links

_NEG_ZERO = re.compile(r"-(?=0(\.0*)?(e[+-]?\d+)?( %)?$)")
#: the tolerance of a comparison that gives none: the reports' 3–4 printed digits (acs.experiments.Comparison.agrees)
DEFAULT_RELATIVE_TOLERANCE = 5e-3


def no_negative_zero(s: str) -> str:
    """``"-0"``, ``"-0.000"``, ``"-0.0e+00"`` → the same without the sign (a rounded tiny negative is 0)."""
    return _NEG_ZERO.sub("", s, count=1)


def cell_number(x: Any, digits: int = DIGITS) -> str:
    """A number of a comparison table: each row is its own quantity, so each number is formatted by
    its own magnitude ([`acs.tables.format_number`][acs.tables.format_number]: 4 significant digits, fixed point between
    1e-3 and 1e4, whole numbers as integers); a list by the magnitudes of its entries, as ``[a, b]``;
    None as ``—``, text as it is. Never ``-0``."""
    if isinstance(x, list):
        fmt = number_formatter(x, digits)
        return "[" + ", ".join(no_negative_zero(fmt(v)) for v in x) + "]"
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return "—" if x is None else str(x)
    return no_negative_zero(format_number(x, digits))


def printed_digits(x: Any) -> int:
    """The significant digits a report's number was printed with (``-29.7672`` → 6, ``0.154`` → 3; at most 6)."""
    if isinstance(x, list):
        return max((printed_digits(v) for v in x), default=0)
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or x == 0:
        return 0
    mantissa = f"{abs(float(x)):.6g}".split("e")[0].replace(".", "").lstrip("0")
    return len(mantissa)


def published_number(x: Any) -> str:
    """A report's number as it printed it, at most 6 significant digits (``0.154``, not ``0.1540``),
    else as `cell_number`."""
    if isinstance(x, float) and math.isfinite(x) and x != 0.0 and 1e-3 <= abs(x) < 1e4:
        return no_negative_zero(f"{x:.6g}")
    return cell_number(x)


def tolerance_of(c: dict[str, Any]) -> float | None:
    """The tolerance a comparison is judged by: its own, else 0.5 % of the published number (the
    reports' printed digits); None when there is nothing numeric to compare."""
    if c.get("agrees") is None:
        return None
    if c.get("tolerance") is not None:
        return float(c["tolerance"])
    try:
        return 1e-9 + DEFAULT_RELATIVE_TOLERANCE * abs(float(c["published"]))
    except (TypeError, ValueError):
        return None


def tolerance_text(c: dict[str, Any]) -> str:
    """``± 1e-06`` (the comparison's own), ``± 0.5 % = 0.00077`` (the default), ``—`` (not compared)."""
    tol = tolerance_of(c)
    if tol is None:
        return "—"
    if c.get("tolerance") is not None:
        return f"± {cell_number(tol)}"
    return f"± {format_percent(100 * DEFAULT_RELATIVE_TOLERANCE)} = {cell_number(tol)}"


#: a comparison's status as the report writes it: a mark and a word, never the colour alone
COMPARISON_STATUS = {True: "✓ agrees", False: "✗ differs", None: "— not compared"}


def _sort_value(x: Any) -> str:
    """What a sortable cell sorts by (``data-v``): the number itself, else the text."""
    if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x):
        return repr(float(x)) if x != 0 else "0"
    return "" if x is None else str(x)


def _comparison_rows(comps: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Cells of a comparison table: a status mark and word, each number by its magnitude, the tolerance."""
    rows = []
    for c in comps:
        rel = None if c["relative"] is None else 100 * c["relative"]
        rows.append({"quantity": str(c["quantity"]), "reason": str(c["reason"] or ""),
                     "cls": "" if c["agrees"] is None else ("agrees" if c["agrees"] else "differs"),
                     "status": COMPARISON_STATUS[c["agrees"]],
                     # acs's value with at least the digits the report printed: -29.7672 beside -29.7672, not -29.77
                     "acs": cell_number(c["acs"], max(DIGITS, printed_digits(c["published"]))),
                     "published": published_number(c["published"]),
                     "deviation": cell_number(c["deviation"]),
                     **{f"{k}_v": _sort_value(c[k]) for k in ("acs", "published", "deviation")},
                     "tolerance": tolerance_text(c), "tolerance_v": _sort_value(tolerance_of(c)),
                     "relative": format_percent(rel), "relative_v": _sort_value(rel)})
    return rows


def passed(status: str) -> bool:
    """A run that finished with its checks holding (status ``ok`` or ``warning``)."""
    return status in ("ok", "warning")


def _status_class(status: str, warned: bool = False) -> str:
    """The colour class of a status: green ``ok``, amber ``warn`` (finished with warnings), red ``failed``."""
    if passed(status):
        return "warn" if warned or status == "warning" else "ok"
    return "failed" if status in ("failed", "diverged") else "other"


def status_mark(r: RunRecord) -> str:
    """✓ (ok), ⚠ (finished, with warnings to read) or ✗ (failed, diverged): readable without colour."""
    if not passed(r.status):
        return "✗"
    return "⚠" if r.warnings or r.status == "warning" else "✓"


def status_label(r: RunRecord) -> str:
    """The run's status as the report shows it: ``ok``, ``ok, 1 warning``, ``failed, 3 warnings``."""
    n = len(r.warnings)
    shown = "ok" if r.status == "warning" else r.status
    return shown if not n else f"{shown}, {n} warning{'s' if n != 1 else ''}"


#: names of the animated runs (``Output.results`` keys) as the report links them
CASE_NAMES = {
    "pd": "PD without gravity compensation", "pd_gravity": "PD + g(q)", "pd_gravity_qd": "PD + g(q_d), constant",
    "pd_gravity_noise": "PD + g(q), noisy reference", "pd_gravity_wrong": "PD + g(q) with a wrong model",
    "pd_gravity_tracking": "PD + g(q), tracking", "inverse_dynamics": "inverse dynamics",
    "inverse_dynamics_off": "inverse dynamics, model off", "inverse_dynamics_0.95g": "inverse dynamics, 0.95 g",
    "independent_joint": "independent joint control", "wrong_matrices": "inverse dynamics with wrong B, C, g",
    "gravity_0.95": "inverse dynamics with 0.95 g", "nominal": "nominal", "setpoint": "set point",
    "line": "straight line", "pose": "the configuration shown", "report": "the report's configuration",
}
_CASE_WORDS = {"pd": "PD", "id": "inverse dynamics", "os": "operational-space", "ts": "task-space",
               "ijc": "independent joint control", "qd": "q_d", "alpha": "α", "g": "g", "gravity": "+ g(q)"}


def case_name(key: str) -> str:
    """A run's name for a reader: ``pd_gravity_qd`` → ``PD + g(q_d), constant``; a key made of known
    cases and words (``rrr_pd_gravity``, ``pd_alpha_0.1``) by its parts."""
    if key in CASE_NAMES:
        return CASE_NAMES[key]
    for known in sorted(CASE_NAMES, key=len, reverse=True):  # a known case after a prefix: "<case>_pd_gravity"
        if key.endswith("_" + known):
            return f"{case_name(key[:-len(known) - 1])}: {CASE_NAMES[known]}"
    words = [_CASE_WORDS.get(w, w) for w in key.split("_") if w]
    return " ".join(words).replace("α ", "α = ") or key


def _counts(records: Iterable[RunRecord]) -> tuple[int, int, int]:
    agree = differ = other = 0
    for r in records:
        for c in r.comparisons:
            if c["agrees"] is True:
                agree += 1
            elif c["agrees"] is False:
                differ += 1
            else:
                other += 1
    return agree, differ, other


def _run_view(r: RunRecord) -> dict[str, Any]:
    a, d, _ = _counts([r])
    return {"name": r.name, "robot": r.robot, "key": r.key, "label": status_label(r), "mark": status_mark(r),
            "cls": _status_class(r.status, bool(r.warnings)),
            "warnings": r.warnings, "seconds": f"{r.seconds:.1f}", "agree": a, "differ": d, "figures": r.figures,
            "pages": [{"href": p, "case": Path(p).stem, "name": case_name(Path(p).stem)} for p in r.pages],
            "error": r.error, "first_error": r.error.splitlines()[0] if r.error else "",
            "text": r.text, "metrics": json.dumps(r.metrics, indent=1)[:60000] if r.metrics else "",
            "other_files": [f for f in r.files if not f.endswith(".png")],
            "table": {"rows": _comparison_rows(r.comparisons)}}


def _render(template: str, **context: Any) -> str:
    # the style sheet and the scripts are acs's own constants (not data): inserted as they are
    safe = {k: markupsafe.Markup(v) for k, v in (("css", _CSS), ("sort_js", _SORT_JS), ("open_js", _OPEN_JS))}
    return _ENV.get_template(template).render(**safe, **context)


def _homework_page(name: str, records: list[RunRecord], names: list[str]) -> str:
    first = records[0]
    return _render("homework.html", title=f"acs · {name}", name=name, names=names, group=first.group,
                   seed=first.seed, hw_title=first.title or name, runs=[_run_view(r) for r in records]).replace("\n\n\n", "\n")


def _differing_rows(records: Iterable[RunRecord]) -> list[dict[str, Any]]:
    """Every comparison that differs from the reports, as index rows (homework, arm, quantity, values, reason)."""
    pairs = [(r, c) for r in records for c in r.comparisons if c["agrees"] is False]
    rows = _comparison_rows([c for _, c in pairs])
    for (r, _), row in zip(pairs, rows):
        row.update(name=r.name, robot=r.robot)
    return rows


def _index_page(by_name: dict[str, list[RunRecord]], wall: float, quick: bool,
                thumbs: dict[str, str] | None = None) -> str:
    allrec = [r for rs in by_name.values() for r in rs]
    failed = [r for r in allrec if not passed(r.status)]
    agree, differ, other = _counts(allrec)
    import numpy as np
    import pinocchio as pin

    from . import __version__ as acs_version

    thumbs = thumbs or {}
    homeworks = [{"name": n, "title": rs[0].title, "thumb": thumbs.get(n, ""), "runs": [_run_view(r) for r in rs]}
                 for n, rs in by_name.items()]
    return _render("index.html", title="acs report", n_runs=len(allrec), n_homeworks=len(by_name),
                   wall=f"{wall:.1f}", mode="quick mode" if quick else "normal mode", jobs=JOBS,
                   cpu=f"{sum(r.cpu_seconds for r in allrec):.1f}", n_ok=len(allrec) - len(failed),
                   failed=[_run_view(r) for r in failed], agree=agree, differ=differ, other=other,
                   n_warned=sum(1 for r in allrec if r.warnings),
                   versions={"acs": acs_version, "python": platform.python_version(), "pinocchio": pin.__version__,
                             "numpy": np.__version__},
                   stamp=time.strftime("%Y-%m-%d %H:%M:%S %Z"), diffs={"rows": _differing_rows(allrec)},
                   homeworks=homeworks)


#: width of the index's thumbnails [px] (the first plot of each homework, downscaled)
THUMB_WIDTH = 240


def _write_thumbnails(by_name: dict[str, list[RunRecord]], root: Path) -> dict[str, str]:
    """``<root>/thumbs/<homework>.png``: the homework's first plot, `THUMB_WIDTH` px wide; name → path."""
    out: dict[str, str] = {}
    for name, recs in by_name.items():
        fig = next((f for r in recs for f in r.figures if (root / f).is_file()), None)
        if fig is None:
            continue
        try:
            from PIL import Image

            buf = io.BytesIO()
            with Image.open(root / fig) as im:
                im = im.convert("RGB")
                im.thumbnail((THUMB_WIDTH, THUMB_WIDTH * 4), Image.Resampling.LANCZOS)
                im.quantize(colors=64).save(buf, format="PNG", optimize=True)
            atomic_write_bytes(root / "thumbs" / f"{name}.png", buf.getvalue())
            out[name] = f"thumbs/{name}.png"
        except ImportError:  # no Pillow: the browser scales the plot itself
            out[name] = fig
    return out


# ------------------------------------------------------------------------------ docs


def _docs_dir() -> Path:
    """``docs/`` of the checkout acs runs from, else ``./docs``."""
    repo = Path(__file__).resolve().parent.parent
    if (repo / "docs").is_dir() and (repo / "pyproject.toml").is_file():
        return repo / "docs"
    return Path("docs")


def _compress_png(src: Path, dst: Path) -> None:
    """Copy a plot into docs: at most DOCS_FIGURE_WIDTH px wide, a DOCS_FIGURE_COLORS-colour palette."""
    try:
        from PIL import Image
    except ImportError:
        atomic_write_bytes(dst, src.read_bytes())
        return
    buf = io.BytesIO()
    with Image.open(src) as im:
        im = im.convert("RGB")
        if im.width > DOCS_FIGURE_WIDTH:
            im = im.resize((DOCS_FIGURE_WIDTH, round(im.height * DOCS_FIGURE_WIDTH / im.width)), Image.Resampling.LANCZOS)
        im.quantize(colors=DOCS_FIGURE_COLORS, method=Image.Quantize.MEDIANCUT).save(buf, format="PNG", optimize=True)
    atomic_write_bytes(dst, buf.getvalue())


def refresh_docs(by_name: dict[str, list[RunRecord]], out_root: Path, docs: Path, quick: bool) -> list[str]:
    """Refresh ``docs/figures/<hw>_<robot>_<plot>.png`` and ``docs/results.md``; returns notes."""
    notes: list[str] = []
    figdir = docs / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    refreshed = [r for recs in by_name.values() for r in recs if r.status != "failed"]
    for r in refreshed:  # a run that failed this time keeps its last good figures
        for old in figdir.glob(f"{r.name}_{Path(r.robot).stem}_*.png"):
            old.unlink()
    total = sum(p.stat().st_size for p in figdir.glob("*.png"))
    written: dict[str, list[str]] = {}
    for name, recs in by_name.items():
        for r in recs:
            if r.status == "failed":
                continue
            stem = f"{name}_{Path(r.robot).stem}_"
            for fig in r.figures[:DOCS_FIGURES_PER_RUN]:
                src = out_root / fig
                if not src.is_file():
                    continue
                dst = figdir / f"{stem}{Path(fig).stem}.png"
                _compress_png(src, dst)
                size = dst.stat().st_size
                if total + size > DOCS_FIGURE_BUDGET:
                    dst.unlink()
                    notes.append(f"docs figure budget ({DOCS_FIGURE_BUDGET / 1e6:.0f} MB) reached: {dst.name} not kept")
                    continue
                total += size
                written.setdefault(r.key, []).append(dst.name)
    lines = ["# Results: acs against the three reports", "",
             "Generated by `acs report --docs` — do not edit by hand. Each table sets acs's value beside the",
             "number a report prints, the deviation (acs − published), the tolerance it is judged by (its own,",
             "or 0.5 % of the published number) and, where they differ, the reason. Status: ✓ agrees (within",
             "the tolerance), ✗ differs, — not compared (not a number).",
             f"{'Quick-mode runs (shortened simulations).' if quick else 'Normal-mode runs.'}",
             "Figures: `docs/figures/<homework>_<robot>_<plot>.png`.", ""]
    for name, recs in by_name.items():
        lines += [f"## {name} — {recs[0].title}", ""]
        for r in recs:
            lines.append(f"### {name} on {r.robot} ({status_mark(r)} {status_label(r)})")
            lines.append("")
            if r.error:
                lines += ["The run failed: `" + r.error.splitlines()[0].replace("`", "'") + "`", ""]
            if r.comparisons:
                lines += ["| status | quantity | acs | published | deviation | tolerance | reason |",
                          "| --- | --- | --- | --- | --- | --- | --- |"]
                for c in r.comparisons:
                    digits = max(DIGITS, printed_digits(c["published"]))
                    cells = [COMPARISON_STATUS[c["agrees"]], str(c["quantity"]), cell_number(c["acs"], digits),
                             published_number(c["published"]), cell_number(c["deviation"]), tolerance_text(c),
                             str(c["reason"] or "")]
                    cells = [x.replace("|", "\\|").replace("\n", " ") for x in cells]
                    cells[-1] = _DOCS_REF.sub(lambda m: f"[{m[0]}]({m[1]}{m[2] or ''})", cells[-1])  # a page beside
                    lines.append("| " + " | ".join(cells) + " |")
                lines.append("")
            else:
                lines += ["No number of the reports to compare with.", ""]
            for fig in written.get(r.key, []):
                lines += [f"![{name} {r.robot} {Path(fig).stem}](figures/{fig})", ""]
    atomic_write_text(docs / "results.md", "\n".join(lines))
    kept = sum(p.stat().st_size for p in figdir.glob("*.png"))
    notes.append(f"docs: {sum(len(v) for v in written.values())} figures refreshed "
                 f"({kept / 1e6:.2f} MB in {figdir}), {docs / 'results.md'} written")
    return notes


# ------------------------------------------------------------------------------ main


def _check_writable(folder: Path, what: str) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".acs-write-test-", dir=folder)  # a new name: never a file of the user's
        os.close(fd)
        os.unlink(probe)
    except (OSError, OutputError) as exc:
        cause = exc if isinstance(exc, OutputError) else describe_os_error(exc)
        raise ReportError(f"cannot write the {what} into {folder}: {cause}") from None


def _jobs(names: Sequence[str] | None) -> list[tuple[str, str]]:
    from . import experiments

    reg = experiments.load_all()
    if names:
        for n in names:
            if n not in reg:
                raise unknown_name("homework", n, reg)
    chosen = [n for n in homework_order(reg) if not names or n in set(names)]
    return [(n, r) for n in chosen for r in reg[n].robots]


def homework_order(reg: dict[str, Any]) -> list[str]:
    """The registry's one order ([`acs.experiments.order`][acs.experiments.order])."""
    from .experiments import order

    return order(reg)


# ------------------------------------------------------------------------------ signals and the pool


class _StopOnSignals:
    """Turn SIGINT and SIGTERM into `Interrupted` (once; a second signal while stopping is ignored).

    Only in the main thread (Python delivers signals there); elsewhere a no-op.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self._previous: dict[int, Any] = {}

    def _handler(self, signum: int, frame: Any) -> None:  # noqa: ARG002 (signal handler signature)
        if self.signum is not None:  # already stopping: let the clean-up finish (it is bounded)
            return
        self.signum = signum
        raise Interrupted(signum)

    def __enter__(self) -> "_StopOnSignals":
        if threading.current_thread() is threading.main_thread():
            for s in STOP_SIGNALS:
                self._previous[s] = signal.signal(s, self._handler)
        return self

    def __exit__(self, *exc: Any) -> None:
        for s, h in self._previous.items():
            # once stopping, a further signal (a second Ctrl-C while acs exits) ends the process at once
            signal.signal(s, h if self.signum is None else _exit_now)


def _exit_now(signum: int, frame: Any) -> None:  # noqa: ARG001 (signal handler signature)
    with contextlib.suppress(Exception):
        sys.stderr.flush()
    os._exit(128 + signum)


@contextlib.contextmanager
def _signals_blocked():
    """Hold SIGINT/SIGTERM back (they are delivered on exit): workers are forked with them blocked, so a
    signal in the instant of a fork cannot run the parent's handler in the child."""
    if not hasattr(signal, "pthread_sigmask"):  # Windows: no signal masks
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


#: in a worker: where it says which run it starts (the progress line's "in flight"); set by _worker_init
_STARTED: Any = None


def _run_indexed(i: int, name: str, robot: str, out_root: str, quick: bool, animate: bool) -> RunRecord:
    """`run_one` in a worker, after telling the main process that job ``i`` starts."""
    if _STARTED is not None:
        with contextlib.suppress(Exception):
            _STARTED.put(i)
    return run_one(name, robot, out_root, quick, animate)


def _worker_init(parent: int, started: Any = None) -> None:
    """A worker: Ctrl-C is the main process's business; SIGTERM ends it; it dies with the main process."""
    global _STARTED
    _STARTED = started
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:  # Linux: SIGKILL this worker when its parent dies (a kill -9 of acs leaves no orphan)
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Terminate every worker of ``pool`` now (SIGTERM, then SIGKILL) and drop the queued runs."""
    procs = list((getattr(pool, "_processes", None) or {}).values())  # the executor offers no public handle
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    deadline = time.monotonic() + WORKER_STOP_TIMEOUT
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(max(0.0, deadline - time.monotonic()))
    for p in procs:
        with contextlib.suppress(Exception):
            if p.is_alive():
                p.kill()
                p.join(WORKER_STOP_TIMEOUT)
    with contextlib.suppress(Exception):
        pool.shutdown(wait=False, cancel_futures=True)


def run_all(jobs: list[tuple[str, str]], out_root: Path, *, quick: bool, animate: bool, workers: int | None = None,
            progress: Any = None) -> list[RunRecord]:
    """Run ``jobs`` ((homework, robot) pairs) on ``workers`` processes (default `JOBS`); records in job order.

    ``progress``, if given, has ``start(i)`` (job ``i`` began in a worker) and ``finish(i, rec)``
    (it ended with ``rec``), both called in the main process. Any exception in the main process
    while the pool runs (`Interrupted` from a signal, KeyboardInterrupt, ...) terminates the
    workers before it propagates: no run goes on, none is orphaned. A run that cannot write its
    files (``RunRecord.write_error``) stops the others too.
    """
    progress = progress or _NoProgress()
    workers = JOBS if workers is None else workers
    records: dict[int, RunRecord] = {}
    if workers <= 1 or len(jobs) <= 1:
        for i, (name, robot) in enumerate(jobs):
            progress.start(i)
            records[i] = run_one(name, robot, str(out_root), quick, animate)
            progress.finish(i, records[i])
            if records[i].write_error:
                raise OutputError(records[i].write_error)
    else:
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("fork" if "fork" in methods else None)
        started = ctx.SimpleQueue()
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                                   initargs=(os.getpid(), started))

        def drain() -> None:
            with contextlib.suppress(Exception):
                while not started.empty():
                    progress.start(started.get())

        try:
            with _signals_blocked():  # the workers are forked at the first submit
                futures = {pool.submit(_run_indexed, i, name, robot, str(out_root), quick, animate): i
                           for i, (name, robot) in enumerate(jobs)}
            pending = set(futures)
            while pending:
                done, pending = wait(pending, timeout=PROGRESS_TICK, return_when=FIRST_COMPLETED)
                drain()
                for fut in done:
                    i = futures[fut]
                    try:
                        rec = fut.result()
                    except Exception as exc:  # noqa: BLE001 - a worker died (e.g. a crash in C++)
                        name, robot = jobs[i]
                        rec = RunRecord(name, robot, status="failed", error=f"the worker process died: {exc!r}")
                    records[i] = rec
                    progress.finish(i, rec)
                    if rec.write_error:
                        raise OutputError(rec.write_error)
                progress.tick()
        except BaseException:
            _stop_pool(pool)
            raise
        pool.shutdown(wait=True)
        with contextlib.suppress(Exception):
            started.close()
    return [records[i] for i in range(len(jobs))]


# ------------------------------------------------------------------------------ progress

#: how often the progress display is refreshed while runs are in flight [s]
PROGRESS_TICK = 0.5


class _NoProgress:
    def start(self, i: int) -> None: ...

    def finish(self, i: int, rec: RunRecord) -> None: ...

    def tick(self) -> None: ...

    def close(self) -> None: ...


class Progress(_NoProgress):
    """Progress of a report on ``stream`` (stderr): elapsed time, ETA and the runs in flight.

    On a terminal one line redrawn in place (tqdm), with a line of its own for each run that is not
    ok; otherwise (a log, a pipe) one line per finished run:

        [ 3/6] hw3 (rpr): ok in 3.7 s · elapsed 7.1 s · ETA 14 s · in flight: hw6/rrr, hw6/rpr

    Times are wall-clock seconds; the ETA is the elapsed time per finished run times the runs left.
    """

    def __init__(self, jobs: list[tuple[str, str]], stream: Any = None, *, tty: bool | None = None) -> None:
        self.jobs, self.stream = jobs, stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)()) if tty is None else tty
        self.t0 = time.perf_counter()
        self.flight: dict[int, None] = {}
        self.done = 0
        self.width = len(str(len(jobs)))
        self.bar = None
        if self.tty:
            from tqdm import tqdm

            self.bar = tqdm(total=len(jobs), file=self.stream, unit="run", dynamic_ncols=True, leave=True,
                            desc="acs report", bar_format="{desc}: {n_fmt}/{total_fmt} |{bar}| "
                            "{elapsed} elapsed, ETA {remaining}{postfix}")

    def _in_flight(self) -> str:
        return ", ".join(f"{n}/{r}" for n, r in (self.jobs[i] for i in self.flight)) or "—"

    def eta(self) -> float | None:
        """Seconds left, estimated from the pace so far (None before the first run ends)."""
        if not self.done:
            return None
        return (time.perf_counter() - self.t0) / self.done * (len(self.jobs) - self.done)

    def start(self, i: int) -> None:
        self.flight[i] = None
        if self.bar is not None:
            self.bar.set_postfix_str(f"in flight: {self._in_flight()}", refresh=True)

    def finish(self, i: int, rec: RunRecord) -> None:
        self.flight.pop(i, None)
        self.done += 1
        elapsed = time.perf_counter() - self.t0
        eta = self.eta()
        line = (f"[{self.done:>{self.width}}/{len(self.jobs)}] {rec.name} ({rec.robot}): {status_label(rec)} in "
                f"{rec.seconds:.1f} s · elapsed {elapsed:.1f} s · ETA {eta:.0f} s · in flight: {self._in_flight()}")
        if rec.error:
            line += " — " + rec.error.splitlines()[0][:160]
        if self.bar is None:
            print(line, file=self.stream, flush=True)
            return
        if not passed(rec.status) or rec.warnings:
            self.bar.write(line, file=self.stream)
        self.bar.set_postfix_str(f"in flight: {self._in_flight()}", refresh=False)
        self.bar.update(1)

    def tick(self) -> None:
        if self.bar is not None:
            self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


# ------------------------------------------------------------------------------ the report folder


def _exchange(a: Path, b: Path) -> bool:
    """Swap two folders in one step (Linux ``renameat2(RENAME_EXCHANGE)``); False where not available."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    rc = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    return rc == 0


#: the file acs report writes into every report folder it makes: what it wrote there (JSON, "entries":
#: paths relative to the folder, a folder's with a trailing "/"); a folder is replaced only if it holds
#: this file and nothing the file does not list
MARKER = ".acs-report"


def _entries(folder: Path) -> dict[str, str]:
    """Every entry under ``folder`` (links never followed): relative path → ``"d"`` folder, ``"f"``
    regular file, ``"l"`` symbolic link, ``"o"`` anything else; a folder's path ends with "/"."""
    out: dict[str, str] = {}
    stack = [""]
    while stack:
        rel = stack.pop()
        with os.scandir(folder / rel if rel else folder) as it:
            for e in it:
                if e.is_dir(follow_symlinks=False):
                    out[f"{rel}{e.name}/"] = "d"
                    stack.append(f"{rel}{e.name}/")
                else:
                    out[f"{rel}{e.name}"] = "l" if e.is_symlink() else ("f" if e.is_file(follow_symlinks=False) else "o")
    return out


def _recorded(folder: Path) -> set[str] | None:
    """The entries the marker of ``folder`` lists; None if ``folder`` holds no (finished) marker of acs.

    A report written before the marker existed has none; its ``summary.json`` lists what it wrote
    (`_recorded_by_summary`), and that list stands in for the marker's.
    """
    try:
        data = json.loads((folder / MARKER).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return _recorded_by_summary(folder)
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("acs_report") != 1 or not isinstance(data.get("entries"), list):
        return None
    return {str(e) for e in data["entries"]}


def _recorded_by_summary(folder: Path) -> set[str] | None:
    """What a report without `MARKER` wrote, read from its ``summary.json``: the pages, the
    thumbnails and every run's figures, files and meshcat pages (and their folders); None if there
    is no such summary."""
    try:
        data = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("runs"), list) or "wall_seconds" not in data:
        return None
    files = {"index.html", "summary.json", "meshcat.min.js"}
    for run in data["runs"]:
        if not isinstance(run, dict) or not isinstance(run.get("name"), str):
            return None
        files |= {f"{run['name']}.html", f"thumbs/{run['name']}.png"}
        for key in ("figures", "files", "pages"):
            files |= {f for f in run.get(key) or [] if isinstance(f, str)}
    files = {f for f in files if f and not f.startswith("/") and ".." not in Path(f).parts}
    folders = {"/".join(Path(f).parts[:i]) + "/" for f in files for i in range(1, len(Path(f).parts))}
    return files | folders


def _foreign(folder: Path, recorded: set[str]) -> list[str]:
    """The topmost entries of ``folder`` acs did not write: not listed, or listed as a file and now
    something else (a link, a FIFO)."""
    out: list[str] = []
    for rel, kind in sorted(_entries(folder).items()):
        if rel == MARKER or any(rel.startswith(f) for f in out if f.endswith("/")):
            continue
        if rel not in recorded or (kind != "d" and kind != "f"):
            out.append(rel)
    return out


def _write_marker(build: Path, *, building: bool = False) -> None:
    """Record what ``build`` holds (``building``: an empty record that marks an unfinished build)."""
    entries = [] if building else sorted(e for e in _entries(build) if e != MARKER)
    atomic_write_text(build / MARKER, json.dumps({"acs_report": 1, "building": building, "entries": entries},
                                                 indent=0))


def _remove_recorded(old: Path) -> bool:
    """Delete what the marker of ``old`` lists (its regular files, then its emptied folders), the
    marker and ``old`` itself; anything else in it stays. Returns False if ``old`` was kept."""
    recorded = _recorded(old) or set()
    for rel in sorted((r for r in recorded if not r.endswith("/")), reverse=True):
        p = old / rel
        with contextlib.suppress(OSError):
            if stat.S_ISREG(os.lstat(p).st_mode):
                os.unlink(p)
    for rel in sorted((r for r in recorded if r.endswith("/")), key=lambda r: -r.count("/")):
        with contextlib.suppress(OSError):
            os.rmdir(old / rel)  # only if empty
    if set(os.listdir(old)) <= {MARKER}:
        with contextlib.suppress(OSError):
            os.unlink(old / MARKER)
    try:
        os.rmdir(old)
    except OSError:
        with contextlib.suppress(OSError):  # what is left is the user's: never removed as a stale build
            os.unlink(old / MARKER)
        return False
    return True


def _move_into_place(build: Path, target: Path) -> Path | None:
    """Put the complete report ``build`` at ``target``; the previous one is swapped out and what it
    recorded deleted. Returns the folder holding what was left of it (files that are not acs's), or None."""
    if not target.exists():
        os.rename(build, target)
        return None
    if _exchange(build, target):  # build now holds the previous report
        return None if _remove_recorded(build) else build
    old = Path(tempfile.mkdtemp(prefix=f"{target.name}.old-{os.getpid()}-", dir=target.parent))
    os.rmdir(old)
    os.rename(target, old)
    try:
        os.rename(build, target)
    except OSError:
        os.rename(old, target)
        raise
    return None if _remove_recorded(old) else old


def _remove_stale_builds(out_root: Path) -> None:
    """Delete ``<out>.tmp-<pid>-*`` / ``<out>.old-<pid>-*`` folders left by a report whose process is gone
    (killed with SIGKILL, or a power cut) and marked as acs's (`MARKER`); a running report's
    folders, and any folder without the marker, are left alone."""
    parent = out_root.parent if str(out_root.parent) else Path(".")
    if not parent.is_dir():
        return
    for p in parent.iterdir():
        if not p.name.startswith((f"{out_root.name}.tmp-", f"{out_root.name}.old-")) or p.is_symlink() \
                or not p.is_dir() or not (p / MARKER).is_file():
            continue
        pid = p.name[len(out_root.name) + 5:].split("-", 1)[0]
        if not pid.isdigit():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            if p.name.startswith(f"{out_root.name}.tmp-"):  # a build: every file in it is acs's
                shutil.rmtree(p, ignore_errors=True)
            else:  # an earlier report swapped out: what it recorded
                _remove_recorded(p)
        except OSError:  # alive (another user's): not ours to delete
            pass


def _check_target(out_root: Path) -> Path:
    """The folder the report replaces as a whole (``out_root``, or the folder it links to): refuse
    anything but a new or empty folder, or a report folder acs made that holds nothing else."""
    dest = out_root
    if out_root.is_symlink():  # the user's link: the report replaces the folder it names, the link stays
        dest = Path(os.path.realpath(out_root))
        if not dest.exists():
            raise ReportError(f"cannot write the report into {out_root}: it is a symbolic link to {dest}, "
                              "which does not exist")
    if dest.exists() and not dest.is_dir():
        raise ReportError(f"cannot write the report into {out_root}: it exists and is not a folder")
    here = Path.cwd().resolve()
    full = dest.resolve()
    if full == here or full in here.parents or out_root.name in ("", ".", ".."):
        raise ReportError(f"cannot write the report into {out_root}: it is the current folder or holds it; "
                          "give --out a folder of its own (default out/report)")
    if dest.is_dir() and any(dest.iterdir()):
        recorded = _recorded(dest)
        if recorded is None:
            raise ReportError(f"cannot write the report into {out_root}: the folder is not empty and holds no "
                              f"earlier acs report (it was not made by acs: no {MARKER} in it); the report "
                              "replaces its folder as a whole, so give --out a new or empty folder")
        foreign = _foreign(dest, recorded)
        if foreign:
            shown = ", ".join(foreign[:5]) + (f" and {len(foreign) - 5} more" if len(foreign) > 5 else "")
            raise ReportError(f"cannot write the report into {out_root}: it holds files acs did not write "
                              f"({shown}); the report replaces its folder as a whole, so move them out or "
                              "give --out another folder")
    return dest


def main(args: Any) -> int:
    """``acs report``: ``args`` has ``out``, ``docs``, ``quick``, ``only``, ``no_animate``. Returns the exit code.

    0 when every run is ok, 1 when some run failed or reported a status other than ok (the
    report is written all the same), 2 for bad input (an unwritable folder, an unknown homework,
    a full disk). A signal raises `Interrupted` (the CLI exits with 128 + its number).
    """
    os.environ.setdefault("MPLBACKEND", "Agg")
    out_root = Path(args.out if args.out is not None else "out/report")
    dest = _check_target(out_root)
    docs = _docs_dir() if getattr(args, "docs", False) else None
    if docs is not None:
        _check_writable(docs / "figures", "docs figures")
    jobs = _jobs(getattr(args, "only", None))
    animate = not getattr(args, "no_animate", False)
    quick = bool(getattr(args, "quick", False))
    parent = dest.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReportError(f"cannot write the report into {out_root}: {describe_os_error(exc)}") from None
    _remove_stale_builds(dest)
    with _StopOnSignals():
        try:
            build = make_temp_dir(parent, f"{dest.name}.tmp-{os.getpid()}-")  # the umask's mode, not 0700
        except OSError as exc:
            raise ReportError(f"cannot write the report into {out_root}: {describe_os_error(exc)}") from None
        try:
            _write_marker(build, building=True)
            code = _build(build, out_root, jobs, docs, quick=quick, animate=animate, dest=dest)
        except BaseException as exc:
            with _signals_blocked():  # a second Ctrl-C must not leave the half-built folder behind
                shutil.rmtree(build, ignore_errors=True)
            if isinstance(exc, OutputError):
                cause = str(exc).replace(str(build), str(out_root))  # name the file, not the temporary folder
                raise ReportError(f"the report was not written ({cause}); the previous report, if any, "
                                  f"is unchanged in {out_root}") from None
            raise
    return code


def _build(build: Path, out_root: Path, jobs: list[tuple[str, str]], docs: Path | None, *, quick: bool,
           animate: bool, dest: Path | None = None) -> int:
    """Run ``jobs`` into ``build``, write the pages, move ``build`` to ``dest`` (the folder ``out_root``
    names); returns the exit code."""
    dest = out_root if dest is None else dest
    if animate:
        from . import viz

        atomic_write_text(build / "meshcat.min.js", viz.meshcat_js())
    print(f"acs report: {len(jobs)} runs into {out_root}/ ({'quick' if quick else 'normal'} mode, "
          f"{JOBS} worker{'s' if JOBS > 1 else ''})", flush=True)
    t0 = time.perf_counter()
    progress = Progress(jobs)
    try:
        records = run_all(jobs, build, quick=quick, animate=animate, progress=progress)
    finally:
        progress.close()
    wall = time.perf_counter() - t0
    by_name: dict[str, list[RunRecord]] = {}
    for r in records:
        by_name.setdefault(r.name, []).append(r)
    names = list(by_name)
    for name, recs in by_name.items():
        atomic_write_text(build / f"{name}.html", _homework_page(name, recs, names))
    summary = {"wall_seconds": wall, "cpu_seconds": sum(r.cpu_seconds for r in records), "quick": quick,
               "workers": JOBS,
               "runs": [asdict(r) for r in records]}
    atomic_write_text(build / "summary.json", json.dumps(_jsonable(summary), indent=1))
    thumbs = _write_thumbnails(by_name, build)
    atomic_write_text(build / "index.html", _index_page(by_name, wall, quick, thumbs))  # last: the folder is complete
    notes = refresh_docs(by_name, build, docs, quick) if docs is not None else []
    _write_marker(build)
    with _signals_blocked():
        if dest.is_dir() and any(dest.iterdir()):  # checked again: the user may have written into it meanwhile
            recorded = _recorded(dest)
            foreign = ["files not written by acs"] if recorded is None else _foreign(dest, recorded)
            if foreign:
                raise ReportError(f"cannot write the report into {out_root}: files acs did not write appeared "
                                  f"in it while the report ran ({', '.join(foreign[:5])}); it is unchanged")
        try:
            kept = _move_into_place(build, dest)
        except OSError as exc:
            raise OutputError(f"cannot move the finished report to {out_root}: {describe_os_error(exc)}") from None
    if kept is not None:
        print(f"acs report: files that appeared in {out_root} while the report ran are kept in {kept}",
              file=sys.stderr)
    index = out_root / "index.html"
    bad = [r for r in records if not passed(r.status)]
    agree, differ, _ = _counts(records)
    slow = sorted(records, key=lambda r: -r.seconds)[:3]  # wall seconds, as on the progress lines
    cpu = sum(r.cpu_seconds for r in records)
    print(f"acs report: {len(records) - len(bad)}/{len(records)} runs ok in {wall:.1f} s "
          f"({cpu:.1f} s of CPU in the runs); "
          f"{agree} numbers agree with the reports, {differ} differ (with reasons); slowest (wall): "
          + ", ".join(f"{r.key} {r.seconds:.1f} s" for r in slow))
    for r in bad:
        print(f"acs report: not ok: {r.key}: {r.status}" + (f" — {r.error.splitlines()[0]}" if r.error else ""),
              file=sys.stderr)
    for n in notes:
        print(f"acs report: {n}")
    print(f"open {index.resolve()}")
    return 1 if bad else 0
