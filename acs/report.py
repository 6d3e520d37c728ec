"""``acs report``: run every homework for every arm it applies to and write one browsable report.

The main job of acs. For each registered experiment (``acs.experiments.load_all()``) and each
arm in its ``robots``, the run writes its plots into ``<out>/<homework>/<robot>/`` and its runs
(``Output.results``) become meshcat pages beside them (one shared copy of meshcat's viewer
script, ``<out>/meshcat.min.js``). A failing run is reported — on the progress line, on the
index and on its page, with the traceback — and the others still run.

Written:

* ``<out>/index.html``: every homework × arm with its status, time and how many of its numbers
  agree with the reports; ``<out>/<homework>.html``: one page per homework with, per arm, the
  printed text, the table *acs value / published value / deviation / reason*, the plots and an
  embedded animation (links to the others); ``<out>/summary.json``: the same, machine-readable.
* with ``--docs``: ``docs/figures/<homework>_<robot>_<plot>.png`` (the plots, downscaled to at
  most :data:`DOCS_FIGURE_WIDTH` px and palette-compressed) and ``docs/results.md`` (every
  comparison table).

Runs go to :data:`JOBS` worker processes (2 on a 2-core machine); ``--quick`` uses each
experiment's smoke mode.

The report is built in a temporary folder beside the target (``<out>.tmp-<pid>-XXXX``) and moved into
place only when it is complete (the old folder is swapped out, then deleted): an interrupted or
failed run leaves the previous report as it was. Ctrl-C (SIGINT) or SIGTERM stops the worker
processes at once (none is left behind), removes the temporary folder and ends the command with
exit code 130 or 143; the workers ignore SIGINT themselves (the main process stops them) and die
with the main process should it be killed outright (Linux ``PR_SET_PDEATHSIG``; the next report
then removes the temporary folder such a kill leaves). Every file is written atomically (:mod:`acs.io`).
"""
from __future__ import annotations

import contextlib
import ctypes
import html
import io
import json
import multiprocessing
import os
import platform
import shutil
import signal
import sys
import tempfile
import threading
import time
import traceback
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

from .errors import AcsError, unknown_name
from .experiments import jsonable as _jsonable
from .io import OutputError, atomic_write_bytes, atomic_write_text, describe_os_error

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
        status = rec.metrics.get("status", "ok")
        rec.status = "ok" if status in ("ok", None) else str(status)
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
.ok { color: #11772d; font-weight: 600; } .failed, .diverged { color: #b0181b; font-weight: 600; }
.other { color: #a35a00; font-weight: 600; } .differs { background: #fff4e0; } .agrees { background: #eefaf0; }
pre { background: #f6f6f8; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
img.plot { max-width: 100%; border: 1px solid #e4e4ea; margin: 0.3em 0; }
iframe.anim { width: 100%; height: 460px; border: 1px solid #ccc; }
nav a { margin-right: 0.8em; } .muted { color: #6e6e73; font-size: 0.9em; }
"""


def _status_html(status: str) -> str:
    cls = "ok" if status == "ok" else ("failed" if status in ("failed", "diverged") else "other")
    return f'<span class="{cls}">{html.escape(status)}</span>'


def _fmt(x: Any) -> str:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, (int, float)):
        if isinstance(x, float) and (x != x):
            return "nan"
        return f"{x:.6g}"
    if isinstance(x, list):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    return html.escape(str(x))


def _comparison_table(comps: list[dict[str, Any]]) -> str:
    if not comps:
        return '<p class="muted">No number of the reports to compare with for this arm.</p>'
    rows = ["<table><tr><th>quantity</th><th>acs</th><th>published</th><th>deviation</th>"
            "<th>relative</th><th>reason where they differ</th></tr>"]
    for c in comps:
        cls = "" if c["agrees"] is None else (' class="agrees"' if c["agrees"] else ' class="differs"')
        rel = "—" if c["relative"] is None else f"{100 * c['relative']:+.3g} %"
        rows.append(f"<tr{cls}><td>{html.escape(str(c['quantity']))}</td><td class=num>{_fmt(c['acs'])}</td>"
                    f"<td class=num>{_fmt(c['published'])}</td><td class=num>{_fmt(c['deviation'])}</td>"
                    f"<td class=num>{rel}</td><td>{html.escape(str(c['reason'] or ''))}</td></tr>")
    rows.append("</table>")
    return "\n".join(rows)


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


def _page(title: str, body: str) -> str:
    return (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
            f"<style>{_CSS}</style></head><body>\n{body}\n</body></html>\n")


def _homework_page(name: str, records: list[RunRecord], names: list[str]) -> str:
    title = records[0].title or name
    nav = "<nav><a href=\"index.html\">↑ index</a>" + "".join(
        f'<a href="{n}.html">{html.escape(n)}</a>' for n in names) + "</nav>"
    parts = [nav, f"<h1>{html.escape(name)} — {html.escape(title)}</h1>",
             f'<p class="muted">group {html.escape(records[0].group)} · seed {html.escape(records[0].seed)} · '
             f'command <code>acs {html.escape(name)} --robot ROBOT</code></p>']
    for r in records:
        parts.append(f'<h2 id="{html.escape(r.robot)}">{html.escape(r.robot)} · {_status_html(r.status)} '
                     f'<span class="muted">({r.seconds:.1f} s)</span></h2>')
        if r.error:
            parts.append(f"<p class=failed>The run failed:</p><pre>{html.escape(r.error)}</pre>")
        if r.warnings:
            parts.append("<p><b>Warnings</b></p><ul>" + "".join(f"<li>{html.escape(w)}</li>" for w in r.warnings)
                         + "</ul>")
        parts.append("<h3>acs against the report</h3>" + _comparison_table(r.comparisons))
        if r.text:
            parts.append(f"<details open><summary>Printed output</summary><pre>{html.escape(r.text)}</pre></details>")
        for fig in r.figures:
            parts.append(f'<div><img class="plot" loading="lazy" src="{html.escape(fig)}" alt="{html.escape(fig)}"></div>')
        if r.pages:
            parts.append(f'<h3>Animation</h3><iframe class="anim" loading="lazy" src="{html.escape(r.pages[0])}"></iframe>')
            parts.append("<p>" + " · ".join(f'<a href="{html.escape(p)}">{html.escape(Path(p).stem)}</a>'
                                            for p in r.pages) + "</p>")
        if r.metrics:
            parts.append("<details><summary>Metrics (JSON)</summary><pre>"
                         f"{html.escape(json.dumps(r.metrics, indent=1)[:60000])}</pre></details>")
        other = [f for f in r.files if not f.endswith(".png")]
        if other:
            parts.append("<p class=muted>Files: " + " · ".join(f'<a href="{html.escape(f)}">{html.escape(Path(f).name)}</a>'
                                                         for f in other) + "</p>")
    return _page(f"acs · {name}", "\n".join(parts))


def _index_page(by_name: dict[str, list[RunRecord]], wall: float, quick: bool) -> str:
    allrec = [r for rs in by_name.values() for r in rs]
    failed = [r for r in allrec if r.status != "ok"]
    agree, differ, other = _counts(allrec)
    import numpy as np
    import pinocchio as pin

    from . import __version__ as acs_version

    parts = ["<h1>acs report — the three course reports, recomputed</h1>",
             f"<p>{len(allrec)} runs of {len(by_name)} homeworks and studies in {wall:.1f} s "
             f"({'quick mode' if quick else 'normal mode'}, {JOBS} worker processes) · "
             f"{sum(r.cpu_seconds for r in allrec):.1f} s of CPU in the runs · "
             f"{len(allrec) - len(failed)} ok, {len(failed)} not ok · comparisons with the reports: "
             f"<span class=ok>{agree} agree</span> (within the comparison's tolerance, or 0.5 % when it gives none), "
             f"<span class=other>{differ} differ</span> "
             f"(each with its reason), {other} not numeric.</p>",
             f'<p class="muted">acs {html.escape(str(acs_version))} · Python {platform.python_version()} · '
             f"Pinocchio {html.escape(pin.__version__)} · NumPy {np.__version__} · {time.strftime('%Y-%m-%d %H:%M:%S %Z')}</p>",
             "<table><tr><th>homework</th><th>title</th><th>arm</th><th>status</th><th>time [s]</th>"
             "<th>agree / differ</th><th>plots</th><th>animations</th></tr>"]
    for name, recs in by_name.items():
        for i, r in enumerate(recs):
            a, d, _ = _counts([r])
            head = (f'<td rowspan="{len(recs)}"><a href="{html.escape(name)}.html">{html.escape(name)}</a></td>'
                    f'<td rowspan="{len(recs)}">{html.escape(r.title)}</td>') if i == 0 else ""
            parts.append(f"<tr>{head}<td><a href=\"{html.escape(name)}.html#{html.escape(r.robot)}\">"
                         f"{html.escape(r.robot)}</a></td><td>{_status_html(r.status)}</td>"
                         f"<td class=num>{r.seconds:.1f}</td><td class=num>{a} / {d}</td>"
                         f"<td class=num>{len(r.figures)}</td><td class=num>{len(r.pages)}</td></tr>")
    parts.append("</table>")
    if failed:
        parts.append("<h2>Not ok</h2><ul>" + "".join(
            f'<li><a href="{html.escape(r.name)}.html#{html.escape(r.robot)}">{html.escape(r.key)}</a>: '
            f"{_status_html(r.status)} {html.escape(r.error.splitlines()[0] if r.error else '')}</li>"
            for r in failed) + "</ul>")
    return _page("acs report", "\n".join(parts))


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
            im = im.resize((DOCS_FIGURE_WIDTH, round(im.height * DOCS_FIGURE_WIDTH / im.width)), Image.LANCZOS)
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
             "number a report prints, the deviation (acs − published) and, where they differ, the reason.",
             f"{'Quick-mode runs (shortened simulations).' if quick else 'Normal-mode runs.'}",
             "Figures: `docs/figures/<homework>_<robot>_<plot>.png`.", ""]
    for name, recs in by_name.items():
        lines += [f"## {name} — {recs[0].title}", ""]
        for r in recs:
            lines.append(f"### {name} on {r.robot} ({r.status})")
            lines.append("")
            if r.error:
                lines += ["The run failed: `" + r.error.splitlines()[0].replace("`", "'") + "`", ""]
            if r.comparisons:
                lines += ["| quantity | acs | published | deviation | reason |", "| --- | --- | --- | --- | --- |"]
                for c in r.comparisons:
                    cells = [str(c["quantity"]), _md(c["acs"]), _md(c["published"]), _md(c["deviation"]),
                             str(c["reason"] or "")]
                    lines.append("| " + " | ".join(x.replace("|", "\\|").replace("\n", " ") for x in cells) + " |")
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


def _md(x: Any) -> str:
    if x is None:
        return "—"
    if isinstance(x, float):
        return f"{x:.6g}"
    if isinstance(x, list):
        return "[" + ", ".join(_md(v) for v in x) + "]"
    return str(x)


# ------------------------------------------------------------------------------ main


def _check_writable(folder: Path, what: str) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_text(folder / ".acs-write-test", "ok")
        (folder / ".acs-write-test").unlink()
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
    """hw1 … hw14 in number order; every other study right after the last homework of its group."""
    import re

    def number(name: str) -> int | None:
        m = re.fullmatch(r"hw(\d+)", name)
        return int(m.group(1)) if m else None

    last_of_group: dict[str, int] = {}
    for name, exp in reg.items():
        k = number(name)
        if k is not None:
            last_of_group[exp.group] = max(last_of_group.get(exp.group, 0), k)
    first_seen = {name: i for i, name in enumerate(reg)}

    def key(name: str) -> tuple[float, int, int]:
        k = number(name)
        if k is not None:
            return (float(k), 0, 0)
        return (last_of_group.get(reg[name].group, 1000) + 0.5, 1, first_seen[name])

    return sorted(reg, key=key)


# ------------------------------------------------------------------------------ signals and the pool


class _StopOnSignals:
    """Turn SIGINT and SIGTERM into :class:`Interrupted` (once; a second signal while stopping is ignored).

    Only in the main thread (Python delivers signals there); elsewhere a no-op.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self._previous: dict[int, Any] = {}

    def _handler(self, signum: int, frame: Any) -> None:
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


def _exit_now(signum: int, frame: Any) -> None:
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


def _worker_init(parent: int) -> None:
    """A worker: Ctrl-C is the main process's business; SIGTERM ends it; it dies with the main process."""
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
    """Run ``jobs`` ((homework, robot) pairs) on ``workers`` processes (default :data:`JOBS`); records in job order.

    Any exception in the main process while the pool runs (:class:`Interrupted` from a signal,
    KeyboardInterrupt, ...) terminates the workers before it propagates: no run goes on, none is
    orphaned. A run that cannot write its files (``RunRecord.write_error``) stops the others too.
    """
    progress = progress or (lambda i, n, rec: None)
    workers = JOBS if workers is None else workers
    records: dict[int, RunRecord] = {}
    if workers <= 1 or len(jobs) <= 1:
        for i, (name, robot) in enumerate(jobs):
            records[i] = run_one(name, robot, str(out_root), quick, animate)
            progress(len(records), len(jobs), records[i])
            if records[i].write_error:
                raise OutputError(records[i].write_error)
    else:
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("fork" if "fork" in methods else None)
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                                   initargs=(os.getpid(),))
        try:
            with _signals_blocked():  # the workers are forked at the first submit
                futures = {pool.submit(run_one, name, robot, str(out_root), quick, animate): i
                           for i, (name, robot) in enumerate(jobs)}
            for fut in as_completed(futures):
                i = futures[fut]
                try:
                    rec = fut.result()
                except Exception as exc:  # noqa: BLE001 - a worker died (e.g. a crash in C++)
                    name, robot = jobs[i]
                    rec = RunRecord(name, robot, status="failed", error=f"the worker process died: {exc!r}")
                records[i] = rec
                progress(len(records), len(jobs), rec)
                if rec.write_error:
                    raise OutputError(rec.write_error)
        except BaseException:
            _stop_pool(pool)
            raise
        pool.shutdown(wait=True)
    return [records[i] for i in range(len(jobs))]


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


def _move_into_place(build: Path, target: Path) -> None:
    """Put the complete report ``build`` at ``target``; the previous report is swapped out, then deleted."""
    if not target.exists():
        os.rename(build, target)
        return
    if _exchange(build, target):  # build now holds the previous report
        shutil.rmtree(build, ignore_errors=True)
        return
    old = Path(tempfile.mkdtemp(prefix=f"{target.name}.old-{os.getpid()}-", dir=target.parent))
    os.rmdir(old)
    os.rename(target, old)
    try:
        os.rename(build, target)
    except OSError:
        os.rename(old, target)
        raise
    shutil.rmtree(old, ignore_errors=True)


def _remove_stale_builds(out_root: Path) -> None:
    """Delete ``<out>.tmp-<pid>-*`` / ``<out>.old-<pid>-*`` folders left by a report whose process is gone
    (killed with SIGKILL, or a power cut); a running report's folders are left alone."""
    parent = out_root.parent if str(out_root.parent) else Path(".")
    if not parent.is_dir():
        return
    for p in parent.iterdir():
        if not p.name.startswith((f"{out_root.name}.tmp-", f"{out_root.name}.old-")) or not p.is_dir():
            continue
        pid = p.name[len(out_root.name) + 5:].split("-", 1)[0]
        if not pid.isdigit():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            shutil.rmtree(p, ignore_errors=True)
        except OSError:  # alive (another user's): not ours to delete
            pass


def _check_target(out_root: Path) -> None:
    """The report replaces ``out_root`` as a whole: refuse anything but a new, empty or report folder."""
    if out_root.exists() and not out_root.is_dir():
        raise ReportError(f"cannot write the report into {out_root}: it exists and is not a folder")
    here = Path.cwd().resolve()
    full = out_root.resolve()
    if full == here or full in here.parents or out_root.name in ("", ".", ".."):
        raise ReportError(f"cannot write the report into {out_root}: it is the current folder or holds it; "
                          "give --out a folder of its own (default out/report)")
    if full.is_dir() and any(full.iterdir()) and not (full / "summary.json").is_file():
        raise ReportError(f"cannot write the report into {out_root}: the folder is not empty and holds no "
                          "earlier acs report (no summary.json); the report replaces its folder as a whole, "
                          "so give --out a new folder or remove this one")


def main(args: Any) -> int:
    """``acs report``: ``args`` has ``out``, ``docs``, ``quick``, ``only``, ``no_animate``. Returns the exit code.

    0 when every run is ok, 1 when some run failed or reported a status other than ok (the
    report is written all the same), 2 for bad input (an unwritable folder, an unknown homework,
    a full disk). A signal raises :class:`Interrupted` (the CLI exits with 128 + its number).
    """
    os.environ.setdefault("MPLBACKEND", "Agg")
    out_root = Path(args.out if args.out is not None else "out/report")
    _check_target(out_root)
    docs = _docs_dir() if getattr(args, "docs", False) else None
    if docs is not None:
        _check_writable(docs / "figures", "docs figures")
    jobs = _jobs(getattr(args, "only", None))
    animate = not getattr(args, "no_animate", False)
    quick = bool(getattr(args, "quick", False))
    parent = out_root.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReportError(f"cannot write the report into {out_root}: {describe_os_error(exc)}") from None
    _remove_stale_builds(out_root)
    with _StopOnSignals():
        try:
            build = Path(tempfile.mkdtemp(prefix=f"{out_root.name}.tmp-{os.getpid()}-", dir=parent))
        except OSError as exc:
            raise ReportError(f"cannot write the report into {out_root}: {describe_os_error(exc)}") from None
        try:
            code = _build(build, out_root, jobs, docs, quick=quick, animate=animate)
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
           animate: bool) -> int:
    """Run ``jobs`` into ``build``, write the pages, move ``build`` to ``out_root``; returns the exit code."""
    if animate:
        from . import viz

        atomic_write_text(build / "meshcat.min.js", viz.meshcat_js())
    print(f"acs report: {len(jobs)} runs into {out_root}/ ({'quick' if quick else 'normal'} mode, "
          f"{JOBS} worker{'s' if JOBS > 1 else ''})", flush=True)
    width = len(str(len(jobs)))

    def progress(done: int, total: int, rec: RunRecord) -> None:
        bar = "#" * round(20 * done / total)
        line = (f"[{bar:<20}] {done:>{width}}/{total} {rec.name} ({rec.robot}): {rec.status} "
                f"{rec.seconds:.1f} s")
        if rec.error:
            line += " — " + rec.error.splitlines()[0][:160]
        print(line, flush=True)

    t0 = time.perf_counter()
    records = run_all(jobs, build, quick=quick, animate=animate, progress=progress)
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
    atomic_write_text(build / "index.html", _index_page(by_name, wall, quick))  # last: the folder is complete
    notes = refresh_docs(by_name, build, docs, quick) if docs is not None else []
    with _signals_blocked():
        try:
            _move_into_place(build, out_root)
        except OSError as exc:
            raise OutputError(f"cannot move the finished report to {out_root}: {describe_os_error(exc)}") from None
    index = out_root / "index.html"
    bad = [r for r in records if r.status != "ok"]
    agree, differ, _ = _counts(records)
    slow = sorted(records, key=lambda r: -r.cpu_seconds)[:3]
    cpu = sum(r.cpu_seconds for r in records)
    print(f"acs report: {len(records) - len(bad)}/{len(records)} runs ok in {wall:.1f} s "
          f"({cpu:.1f} s of CPU in the runs); "
          f"{agree} numbers agree with the reports, {differ} differ (with reasons); slowest: "
          + ", ".join(f"{r.key} {r.cpu_seconds:.1f} s" for r in slow))
    for r in bad:
        print(f"acs report: not ok: {r.key}: {r.status}" + (f" — {r.error.splitlines()[0]}" if r.error else ""),
              file=sys.stderr)
    for n in notes:
        print(f"acs report: {n}")
    print(f"open {index.resolve()}")
    return 1 if bad else 0
