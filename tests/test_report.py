"""``acs report``: quick runs of a couple of homeworks into a temporary folder.

Checks that the index and the homework pages hold what the runs produced (the comparison
table of every Comparison an experiment returned, the plots it wrote, its animation pages
with the shared viewer script), that a failing run is reported while the others still run,
that ``--docs`` writes compressed figures and the results tables, and that bad input
(an unwritable folder, an unknown homework) ends in one line and exit code 2.
"""
from __future__ import annotations

import html
import json
from pathlib import Path

import pytest

from acs import cli, experiments, report, viz

ONLY = ["hw6", "hw3", "seed001_os_pd"]  # a simulated homework and a table-only one (3 arms each), a study (1 arm)


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    rc = cli.main(["report", "--quick", "--only", *ONLY, "--out", str(out)])
    summary = json.loads((out / "summary.json").read_text())
    return rc, out, summary


@pytest.mark.slow  # needs quick_report: `acs report --quick` of 3 homeworks, ~20 s
def test_report_writes_index_and_pages(quick_report, capsys) -> None:
    rc, out, summary = quick_report
    runs = summary["runs"]
    reg = experiments.load_all()
    order = [n for n in report.homework_order(reg) if n in ONLY]  # hw3 before hw6 whatever --only says
    assert [(r["name"], r["robot"]) for r in runs] == [(n, rob) for n in order for rob in reg[n].robots]
    assert rc == (0 if all(r["status"] in ("ok", "warning") for r in runs) else 1)
    index = (out / "index.html").read_text()
    for r in runs:
        assert f'href="{r["name"]}.html#{r["robot"]}"' in index
    for name in ONLY:
        page = (out / f"{name}.html").read_text()
        for r in (r for r in runs if r["name"] == name):
            assert f'<details class="run" id="{r["robot"]}"' in page and f'<a href="#{r["robot"]}">' in page
            # every comparison is a row: status, quantity, acs value, published value (each by its magnitude)
            for c in r["comparisons"]:
                assert html.escape(str(c["quantity"])) in page
                digits = max(report.DIGITS, report.printed_digits(c["published"]))
                assert f'>{html.escape(report.cell_number(c["acs"], digits))}</td>' in page
                assert f'>{html.escape(report.published_number(c["published"]))}</td>' in page
                assert f'>{report.COMPARISON_STATUS[c["agrees"]]}</td>' in page
            for fig in r["figures"]:
                assert (out / fig).is_file() and fig.endswith(".png") and f'src="{fig}"' in page
            for anim in r["pages"]:
                text = (out / anim).read_text()
                assert '<script src="../../meshcat.min.js">' in text
                assert viz.page_commands(text)  # the scene is embedded
                assert f'src="{anim}"' in page or f'href="{anim}"' in page
    assert (out / "meshcat.min.js").stat().st_size == len(viz.meshcat_js().encode())


@pytest.mark.slow  # needs quick_report: `acs report --quick` of 3 homeworks, ~20 s
def test_report_compares_against_published_values(quick_report) -> None:
    _, out, summary = quick_report
    comps = [c for r in summary["runs"] if r["name"] == "hw3" for c in r["comparisons"]]
    assert comps, "hw3 sets acs's gravity table beside the report's"
    for c in comps:
        if isinstance(c["acs"], (int, float)) and isinstance(c["published"], (int, float)):
            assert c["deviation"] == pytest.approx(c["acs"] - c["published"], abs=1e-12)
    assert "<th>published</th>" in (out / "hw3.html").read_text()


@pytest.mark.slow  # needs quick_report: `acs report --quick` of 3 homeworks, ~20 s
def test_simulated_homework_has_plots_and_animations(quick_report) -> None:
    _, out, summary = quick_report
    sim = [r for r in summary["runs"] if r["name"] == "seed001_os_pd" and r["status"] in ("ok", "warning")]
    assert sim, "seed001_os_pd did not run"
    assert all(r["figures"] for r in sim) and all(r["pages"] for r in sim)


def test_a_failing_run_is_reported_and_the_rest_still_run(tmp_path, monkeypatch) -> None:
    def broken(run: experiments.Run, cfg: experiments.NoConfig) -> None:
        raise ZeroDivisionError("deliberately broken for the test")

    reg = experiments.load_all()
    monkeypatch.setitem(reg, "zz_broken", experiments.Experiment("zz_broken", "a broken experiment", broken,
                                                                 ("rrr",), "test"))
    monkeypatch.setattr(report, "JOBS", 1)
    rc = cli.main(["report", "--quick", "--no-animate", "--only", "zz_broken", "hw3", "--out", str(tmp_path)])
    assert rc == 1
    runs = json.loads((tmp_path / "summary.json").read_text())["runs"]
    status = {(r["name"], r["robot"]): r["status"] for r in runs}
    assert status[("zz_broken", "rrr")] == "failed"
    assert all(s == "ok" for (n, _), s in status.items() if n == "hw3")
    page = (tmp_path / "zz_broken.html").read_text()
    assert "ZeroDivisionError: deliberately broken for the test" in page and "Traceback" in page
    assert "zz_broken/rrr" in (tmp_path / "index.html").read_text()


@pytest.mark.slow  # needs quick_report: `acs report --quick` of 3 homeworks, ~20 s
def test_docs_refresh_writes_small_figures_and_tables(quick_report, tmp_path) -> None:
    _, out, summary = quick_report
    records = [report.RunRecord(**r) for r in summary["runs"]]
    by_name: dict[str, list[report.RunRecord]] = {}
    for r in records:
        by_name.setdefault(r.name, []).append(r)
    report.refresh_docs(by_name, out, tmp_path, quick=True)
    md = (tmp_path / "results.md").read_text()
    for r in records:
        assert f"### {r.name} on {r.robot}" in md
        for fig in r.figures[:report.DOCS_FIGURES_PER_RUN]:
            dst = tmp_path / "figures" / f"{r.name}_{r.robot}_{Path(fig).stem}.png"
            assert dst.is_file() and dst.stat().st_size < (out / fig).stat().st_size
            assert f"](figures/{dst.name})" in md
            from PIL import Image

            with Image.open(dst) as im:
                assert im.width <= report.DOCS_FIGURE_WIDTH and im.mode == "P"


def test_unwritable_output_folder_exits_2(tmp_path, capsys) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    assert cli.main(["report", "--quick", "--only", "hw3", "--out", str(blocker / "report")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("acs: error: cannot write the report into")
    assert cli.main(["report", "--quick", "--only", "hw3", "--out", str(blocker)]) == 2
    assert "it exists and is not a folder" in capsys.readouterr().err


def test_unknown_homework_exits_2(tmp_path, capsys) -> None:
    assert cli.main(["report", "--quick", "--only", "hw99", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "hw99" in err and "hw3" in err  # the valid names are listed


# ------------------------------------------------------------------------------ signals (issue 9 §6)

import hashlib  # noqa: E402
import os  # noqa: E402
import signal  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

#: runs long enough (quick mode) that the pool is busy when the signal arrives
SIGNAL_ONLY = ["hw6", "hw7"]
#: the issue's bound on the time from the signal to the exit [s]
EXIT_WITHIN = 2.0


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (from /proc)."""
    kids = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                stat = Path(f"/proc/{d}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                kids.append(int(d))
    return kids


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _tree(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def earlier_report(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("earlier") / "report"
    assert cli.main(["report", "--quick", "--only", "hw3", "--out", str(out), "--no-animate"]) in (0, 1)
    return out


def _interrupt(out: Path, signals: list[int], *, group: bool = False) -> tuple[int, float, list[int], str]:
    """Start ``acs report`` into ``out``; once its two workers run, send ``signals``; returns
    (exit code, seconds from the first signal to the exit, the workers, stderr)."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([sys.executable, "-m", "acs", "report", "--quick", "--only", *SIGNAL_ONLY,
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, start_new_session=group)
    try:
        assert proc.stdout is not None
        first = proc.stdout.readline()  # "acs report: N runs into ...": the pool starts next
        assert first.startswith("acs report:"), first + proc.stderr.read()
        deadline = time.monotonic() + 30
        while len(_children(proc.pid)) < report.JOBS and time.monotonic() < deadline:
            time.sleep(0.02)
        time.sleep(0.5)  # the workers are inside their first runs
        workers = _children(proc.pid)
        assert len(workers) == report.JOBS and proc.poll() is None
        t0 = time.monotonic()
        for s in signals:
            os.killpg(proc.pid, s) if group else proc.send_signal(s)
            time.sleep(0.05)
        _, err = proc.communicate(timeout=30)  # a hang fails here
        return proc.returncode, time.monotonic() - t0, workers, err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
@pytest.mark.slow  # ~2 s of CPU time
def test_a_signal_stops_the_pool_and_keeps_the_earlier_report(earlier_report, sig, code) -> None:
    before = _tree(earlier_report)
    rc, seconds, workers, err = _interrupt(earlier_report, [sig])
    assert rc == code, err
    assert seconds < EXIT_WITHIN
    assert err.strip().splitlines()[-1].startswith("acs: interrupted")
    time.sleep(0.1)
    assert [w for w in workers if _alive(w)] == []  # no orphan goes on writing
    assert _tree(earlier_report) == before  # byte for byte
    assert [p.name for p in earlier_report.parent.iterdir()] == [earlier_report.name]  # no .tmp- folder left


def test_two_ctrl_c_to_the_process_group_do_not_hang(earlier_report) -> None:
    """A terminal's Ctrl-C reaches the workers too (they ignore it; the main process stops them)."""
    before = _tree(earlier_report)
    rc, seconds, workers, err = _interrupt(earlier_report, [signal.SIGINT, signal.SIGINT], group=True)
    # the second Ctrl-C arrives while acs stops (ignored: the clean-up is bounded) or after it (exit at once)
    assert rc == 130, err
    assert seconds < EXIT_WITHIN
    time.sleep(0.1)
    assert [w for w in workers if _alive(w)] == []
    assert _tree(earlier_report) == before


def test_sigterm_then_ctrl_c_exits_with_the_first_signal(earlier_report) -> None:
    rc, seconds, workers, err = _interrupt(earlier_report, [signal.SIGTERM, signal.SIGINT])
    assert rc == 143 and seconds < EXIT_WITHIN, err
    time.sleep(0.1)
    assert [w for w in workers if _alive(w)] == []


def test_workers_die_with_a_killed_main_process(tmp_path) -> None:
    """kill -9 of acs cannot run any clean-up: the workers end all the same (PR_SET_PDEATHSIG)."""
    out = tmp_path / "report"
    rc, _, workers, _ = _interrupt(out, [signal.SIGKILL])
    assert rc == -signal.SIGKILL
    deadline = time.monotonic() + EXIT_WITHIN
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert [w for w in workers if _alive(w)] == []
    assert not out.exists()  # the half-built report never took the target's name
    stale = [p.name for p in tmp_path.iterdir()]
    assert len(stale) == 1 and stale[0].startswith("report.tmp-")  # nothing could remove it at SIGKILL
    assert cli.main(["report", "--quick", "--only", "hw3", "--out", str(out), "--no-animate"]) in (0, 1)
    assert [p.name for p in tmp_path.iterdir()] == ["report"]  # the next report removes it


def test_a_completed_report_replaces_the_earlier_one_whole(tmp_path) -> None:
    out = tmp_path / "report"
    assert cli.main(["report", "--quick", "--only", "hw1", "--out", str(out), "--no-animate"]) in (0, 1)
    stale = out / "hw1.html"  # a page of the earlier report that the next one does not write
    assert stale.is_file()
    assert cli.main(["report", "--quick", "--only", "hw3", "--out", str(out), "--no-animate"]) in (0, 1)
    assert not stale.exists() and (out / "index.html").is_file()
    assert json.loads((out / "summary.json").read_text())["runs"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


def test_a_folder_that_is_not_a_report_is_not_replaced(tmp_path, capsys) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    assert cli.main(["report", "--quick", "--only", "hw3", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "holds no earlier acs report" in err[0]
    assert (tmp_path / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two renames"])
def test_move_into_place_swaps_whole_folders(tmp_path, monkeypatch, exchange) -> None:
    if not exchange:  # a system without renameat2(RENAME_EXCHANGE): rename the old one away, the new one in
        monkeypatch.setattr(report, "_exchange", lambda a, b: False)
    target, build = tmp_path / "report", tmp_path / "report.tmp-1-x"
    target.mkdir()
    (target / "old.html").write_text("old")
    report._write_marker(target)  # an earlier report: what it wrote is recorded
    build.mkdir()
    (build / "index.html").write_text("new")
    assert report._move_into_place(build, target) is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    assert [p.name for p in target.iterdir()] == ["index.html"] and (target / "index.html").read_text() == "new"


def test_a_failed_swap_puts_the_earlier_report_back(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(report, "_exchange", lambda a, b: False)
    target, build = tmp_path / "report", tmp_path / "report.tmp-1-x"
    target.mkdir()
    (target / "index.html").write_text("old")
    build.mkdir()
    real = os.rename

    def rename(src, dst):
        if Path(src) == build:
            raise OSError(28, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr(report.os, "rename", rename)
    with pytest.raises(OSError):
        report._move_into_place(build, target)
    assert (target / "index.html").read_text() == "old"


# ------------------------------------------------------------------------------ what the pages show (issue 12)

import io as _io  # noqa: E402
import re  # noqa: E402
import shutil  # noqa: E402
import warnings as _warnings  # noqa: E402

from acs.errors import natural_key  # noqa: E402


def _cells(row: str) -> list[tuple[str, str]]:
    """(data-v or "", text) of each <td> of a table row."""
    out = []
    for attrs, inner in re.findall(r"<td([^>]*)>(.*?)</td>", row, flags=re.S):
        v = re.search(r'data-v="([^"]*)"', attrs)
        out.append((html.unescape(v.group(1)) if v else "", html.unescape(re.sub(r"<[^>]+>", "", inner)).strip()))
    return out


def _differ_rows(index: str) -> list[list[tuple[str, str]]]:
    table = index.split('id="differ-table"', 1)[1].split("</table>", 1)[0]
    return [_cells(row) for row in re.findall(r"<tr>(.*?)</tr>", table.split("<tbody>", 1)[1], flags=re.S)]


@pytest.mark.slow  # needs quick_report: `acs report --quick` of 3 homeworks, ~20 s
def test_index_lists_every_differing_number(quick_report) -> None:
    _, out, summary = quick_report
    index = (out / "index.html").read_text()
    expected = [(r["name"], r["robot"], c) for r in summary["runs"] for c in r["comparisons"] if c["agrees"] is False]
    assert expected, "hw3 on rpr has numbers that differ from the report (B11, B33)"
    rows = _differ_rows(index)
    assert len(rows) == len(expected)
    assert f"Numbers that differ from the reports ({len(expected)})" in index
    for (name, robot, c), cells in zip(expected, rows):
        (_, hw), (_, arm), (_, quantity), (acs_v, _), (pub_v, _), (dev_v, _), (tol_v, _), _, (_, reason) = cells
        assert (hw, arm, quantity, reason) == (name, robot, str(c["quantity"]), str(c["reason"]))
        # the sortable values are the run's own numbers, bit for bit
        assert float(acs_v) == c["acs"] and float(pub_v) == c["published"] and float(dev_v) == c["deviation"]
        assert float(tol_v) == report.tolerance_of(c) and abs(c["deviation"]) > float(tol_v)  # why it differs
    assert "table.sortable" in index and "addEventListener('click'" in index  # the inline sort, no network
    from PIL import Image

    for name in ONLY:  # a thumbnail per homework that has a plot: its first one, small
        first = next((f for r in summary["runs"] if r["name"] == name for f in r["figures"]), None)
        if first is None:
            assert f'src="thumbs/{name}.png"' not in index
            continue
        assert f'src="thumbs/{name}.png"' in index
        with Image.open(out / "thumbs" / f"{name}.png") as thumb, Image.open(out / first) as full:
            assert thumb.width == report.THUMB_WIDTH and thumb.height == pytest.approx(
                full.height * report.THUMB_WIDTH / full.width, abs=1)
    assert "http://" not in index and "https://" not in index


@pytest.mark.slow  # needs quick_report: `acs report --quick` of 3 homeworks, ~20 s
def test_pages_have_no_negative_zero_in_their_tables(quick_report) -> None:
    _, out, _ = quick_report
    neg_zero = re.compile(r"(^|[\s\[,(])-0(\.0+)?(e[+-]?\d+)?(?=$|[\s\],)%])")
    cells = [text for page in out.glob("*.html") for row in re.findall(r"<tr[^>]*>(.*?)</tr>", page.read_text(), re.S)
             for _, text in _cells(row)]
    assert cells and [c for c in cells if neg_zero.search(c)] == []
    for values in ([-1e-12, 0.5], [-0.0, 1.0], [-1e-9, -2e-9, 1e-8], [-0.0], [[-0.0, 2.5e-7]], [-3, 0]):
        assert all(not neg_zero.search(report.cell_number(v)) for v in values), values
    assert report.cell_number(-0.0) == "0" and report.cell_number([-0.0, 0.5]) == "[0, 0.5000]"
    assert report.no_negative_zero("-0.000 %") == "0.000 %" and report.no_negative_zero("-0.001") == "-0.001"


def test_each_number_of_a_comparison_by_its_magnitude() -> None:
    # a row is its own quantity: no column-wide decimals, no e-notation between 1e-3 and 1e4, counts as integers
    assert report.cell_number(1.0292) == "1.029" and report.cell_number(4.0) == "4" and report.cell_number(3) == "3"
    assert report.cell_number(-7e-6) == "-7.000e-06" and report.cell_number(12.0) == "12"
    assert report.published_number(0.154) == "0.154" and report.published_number(358.7) == "358.7"
    assert report.cell_number(None) == "—" and report.cell_number("n/a") == "n/a"
    c = {"agrees": True, "tolerance": None, "published": 0.154}
    assert report.tolerance_of(c) == pytest.approx(1e-9 + 5e-3 * 0.154, rel=1e-15)
    assert report.tolerance_text(c) == "± 0.5 % = 7.700e-04"
    assert report.tolerance_text({"agrees": False, "tolerance": 1e-6, "published": 0.0}) == "± 1.000e-06"
    assert report.tolerance_text({"agrees": None, "tolerance": None, "published": "n/a"}) == "—"


def test_natural_order_of_homework_names(tmp_path, capsys) -> None:
    reg = experiments.load_all()
    hws = [n for n in report.homework_order(reg) if re.fullmatch(r"hw\d+", n)]
    assert hws == sorted(hws, key=natural_key) and hws.index("hw2") < hws.index("hw10")
    assert cli.main(["report", "--quick", "--only", "hw99", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    listed = err.split("known: ", 1)[1].strip().split(", ")
    assert listed == sorted(reg, key=natural_key) and listed.index("hw2") < listed.index("hw10")


def _fake(title: str, warn: list[str], comparisons: list[experiments.Comparison]):
    def run(r: experiments.Run, cfg: experiments.NoConfig) -> None:
        for w in warn:
            _warnings.warn(w, stacklevel=1)
        r.print("printed <b>text</b>")
        r.out.comparisons.extend(comparisons)

    return experiments.Experiment("zz_fake", title, run, ("rrr",), "test")


@pytest.fixture
def fake_report(tmp_path, monkeypatch, capsys):
    """A report of one made-up experiment: a title with a <script>, two warnings, a -0 and a differing number."""
    reg = experiments.load_all()
    comps = [experiments.Comparison("<i>q</i> zero", -1e-13, 0.0, "rounds to zero"),
             experiments.Comparison("tau [N m]", 1.25, 1.5, "a <made-up> reason")]
    monkeypatch.setitem(reg, "zz_fake", _fake("<script>alert(1)</script> & co", [
        "q_final[1] = 3.1416 is beyond joint 2's limits", "a second <warning>"], comps))
    monkeypatch.setattr(report, "JOBS", 1)
    rc = cli.main(["report", "--quick", "--no-animate", "--only", "zz_fake", "hw3", "--out", str(tmp_path)])
    return rc, tmp_path, capsys.readouterr()


def test_warnings_show_in_the_status_one_click_away(fake_report) -> None:
    rc, out, _ = fake_report
    assert rc == 0  # warnings do not make a run fail
    index = (out / "index.html").read_text()
    runs_table = index.split('<table class="runs">', 1)[1]
    row = next(r for r in re.findall(r"<tr>(.*?)</tr>", runs_table, re.S) if 'href="zz_fake.html#rrr"' in r)
    details = re.search(r"<details><summary>(.*?)</summary>(.*?)</details>", row, re.S)
    assert details and re.sub(r"<[^>]+>", "", details.group(1)) == "⚠ ok, 2 warnings"
    assert '<span class="warn">⚠ ok, 2 warnings</span>' in details.group(1)  # amber, not the green of ok
    assert "q_final[1] = 3.1416 is beyond joint 2&#39;s limits" in details.group(2)
    assert "a second &lt;warning&gt;" in details.group(2)
    assert "⚠ ok, 2 warnings" in (out / "zz_fake.html").read_text()
    one = report.RunRecord("x", "rrr", warnings=["w"])
    assert report.status_label(one) == "ok, 1 warning" and report.status_label(report.RunRecord("x", "rrr")) == "ok"


def test_pages_are_escaped(fake_report) -> None:
    _, out, _ = fake_report
    for page in ("zz_fake.html", "index.html"):
        text = (out / page).read_text()
        assert "<script>alert(1)" not in text and "&lt;script&gt;alert(1)&lt;/script&gt; &amp; co" in text, page
        assert "<i>q</i>" not in text and "<made-up>" not in text
    text = (out / "zz_fake.html").read_text()
    assert "&lt;i&gt;q&lt;/i&gt; zero" in text and "printed &lt;b&gt;text&lt;/b&gt;" in text
    rows = _differ_rows((out / "index.html").read_text())
    # each number by its own magnitude; the tolerance beside it (0.5 % of the published number by default)
    assert [(c[2][1], c[3][1], c[4][1], c[6][1]) for c in rows if c[0][1] == "zz_fake"] == [
        ("tau [N m]", "1.250", "1.5", "± 0.5 % = 0.007500")]


_PROGRESS = re.compile(r"^\[\s*(\d+)/(\d+)\] (\S+) \((\S+)\): (ok(, \d+ warnings?)?|failed|\S+) in \d+\.\d s · "
                       r"elapsed \d+\.\d s · ETA \d+ s · in flight: .+$")


def test_progress_lines_when_not_on_a_terminal(fake_report) -> None:
    _, out, captured = fake_report
    runs = json.loads((out / "summary.json").read_text())["runs"]
    lines = [ln for ln in captured.err.splitlines() if ln.startswith("[")]
    assert len(lines) == len(runs) and "\r" not in captured.err  # one line per run, nothing redrawn
    parsed = [_PROGRESS.match(ln) for ln in lines]
    assert all(parsed), lines
    assert [int(m.group(1)) for m in parsed] == list(range(1, len(runs) + 1))
    assert {(m.group(3), m.group(4)) for m in parsed} == {(r["name"], r["robot"]) for r in runs}
    assert "zz_fake (rrr): ok, 2 warnings in" in captured.err
    assert lines[-1].endswith("in flight: —")
    slowest = captured.out.split("slowest (wall): ", 1)[1].splitlines()[0]
    best = max(runs, key=lambda r: r["seconds"])
    assert slowest.startswith(f"{best['name']}/{best['robot']} {best['seconds']:.1f} s")  # wall seconds


def test_progress_in_flight_and_redrawn_on_a_terminal() -> None:
    jobs = [("hw1", "rrr"), ("hw1", "rpr"), ("hw2", "rrr")]
    log = _io.StringIO()
    p = report.Progress(jobs, log, tty=False)
    p.start(0)
    p.start(1)
    p.finish(0, report.RunRecord("hw1", "rrr", seconds=1.0))
    assert log.getvalue().rstrip().endswith("in flight: hw1/rpr") and log.getvalue().startswith("[1/3] hw1 (rrr): ok")
    term = _io.StringIO()
    p = report.Progress(jobs, term, tty=True)
    p.start(0)
    p.start(2)
    p.finish(0, report.RunRecord("hw1", "rrr", seconds=1.0))
    p.finish(2, report.RunRecord("hw2", "rrr", status="failed", error="Boom: broken"))
    p.close()
    text = term.getvalue()
    assert "\r" in text and "1/3" in text and "2/3" in text and "ETA" in text and "elapsed" in text
    assert "in flight: hw1/rrr, hw2/rrr" in text
    assert "[2/3] hw2 (rrr): failed in 0.0 s" in text and "Boom: broken" in text  # a run not ok gets its own line


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
#: the viewport of the issue's screenshots [px]
VIEWPORT = (1265, 900)


def _in_chromium(page: Path, tmp_path: Path, expression: str, fragment: str = "") -> str:
    """The value of the JavaScript ``expression`` (a string) once ``page`` has loaded in headless Chromium at
    :data:`VIEWPORT`, every image loaded (it is handed back through the document's title)."""
    probe = page.with_name(".probe-" + page.name)
    script = ("<script>window.addEventListener('load', function () { document.title = 'value:' + (" + expression
              + "); });</script>")
    probe.write_text(page.read_text().replace('loading="lazy"', "").replace("</body>", script + "</body>"))
    try:
        dom = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                              "--no-first-run", "--disable-background-networking", "--disable-component-update",
                              f"--window-size={VIEWPORT[0]},{VIEWPORT[1]}", f"--user-data-dir={tmp_path / 'profile'}",
                              "--virtual-time-budget=5000", "--dump-dom",
                              probe.resolve().as_uri() + (f"#{fragment}" if fragment else "")],
                             capture_output=True, text=True, timeout=120).stdout
    finally:
        probe.unlink()
    m = re.search(r"<title>value:(.*?)</title>", dom, re.S)
    assert m, f"Chromium did not evaluate the probe on {page.name}"
    return html.unescape(m.group(1))


def _page_size(page: Path, tmp_path: Path) -> tuple[int, int]:
    """(scrollWidth, scrollHeight) of ``page`` in headless Chromium [px]."""
    w, h = _in_chromium(page, tmp_path, "document.documentElement.scrollWidth + 'x' + "
                        "document.documentElement.scrollHeight").split("x")
    return int(w), int(h)


@pytest.mark.slow  # needs quick_report: `acs report --quick` of 3 homeworks, ~20 s
@pytest.mark.browser
@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (apt-get install chromium)")
def test_hw6_page_fits_the_viewport_in_chromium(quick_report, tmp_path) -> None:
    """With the navigation bar of a full report (every homework), hw6.html is no wider than the window."""
    _, out, summary = quick_report
    recs = [report.RunRecord(**r) for r in summary["runs"] if r["name"] == "hw6"]
    page = out / "hw6-full-nav.html"
    page.write_text(report._homework_page("hw6", recs, report.homework_order(experiments.load_all())))
    try:
        width, height = _page_size(page, tmp_path)
        # a link to an arm's section (the index's hw6.html#rpr) opens it; the others stay folded
        second = recs[1].robot
        assert _in_chromium(page, tmp_path, f"document.getElementById('{second}').open") == "false"
        assert _in_chromium(page, tmp_path, f"document.getElementById('{second}').open + ',' + "
                            f"document.getElementById('{recs[0].robot}').open", fragment=second) == "true,true"
    finally:
        page.unlink()
    assert width <= VIEWPORT[0]
    # folded: only the first run's section is open, so the page is shorter than the three sections laid out
    assert height < 3 * VIEWPORT[1] * len(recs)


@pytest.mark.slow  # needs quick_report: `acs report --quick` of 3 homeworks, ~20 s
@pytest.mark.browser
@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (apt-get install chromium)")
def test_differing_numbers_sort_by_a_click_in_chromium(quick_report, tmp_path) -> None:
    """A click on the "relative" head sorts the rows by their value (twice: descending); on "homework", by name."""
    _, out, summary = quick_report
    rel = sorted(100 * c["relative"] for r in summary["runs"] for c in r["comparisons"] if c["agrees"] is False)
    assert len(rel) >= 2
    col = "Array.prototype.map.call(document.querySelectorAll('#differ-table tbody tr'), " \
          "function (r) { return r.cells[%d].dataset.v; }).join(';')"
    click = "document.querySelectorAll('#differ-table th')[%d].click(), "
    once = _in_chromium(out / "index.html", tmp_path, "(" + click % 7 + col % 7 + ")")  # column 7: relative
    assert [float(v) for v in once.split(";")] == pytest.approx(rel, rel=1e-12)
    twice = _in_chromium(out / "index.html", tmp_path, "(" + click % 7 + click % 7 + col % 7 + ")")
    assert [float(v) for v in twice.split(";")] == pytest.approx(rel[::-1], rel=1e-12)
