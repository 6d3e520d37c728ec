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

ONLY = ["hw3", "seed001_os_pd"]  # a table-only homework (3 arms) and a simulated study (1 arm)


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    rc = cli.main(["report", "--quick", "--only", *ONLY, "--out", str(out)])
    summary = json.loads((out / "summary.json").read_text())
    return rc, out, summary


def test_report_writes_index_and_pages(quick_report, capsys) -> None:
    rc, out, summary = quick_report
    runs = summary["runs"]
    reg = experiments.load_all()
    assert [(r["name"], r["robot"]) for r in runs] == [(n, rob) for n in ONLY for rob in reg[n].robots]
    assert rc == (0 if all(r["status"] == "ok" for r in runs) else 1)
    index = (out / "index.html").read_text()
    for r in runs:
        assert f'href="{r["name"]}.html#{r["robot"]}"' in index
    for name in ONLY:
        page = (out / f"{name}.html").read_text()
        for r in (r for r in runs if r["name"] == name):
            assert f'<h2 id="{r["robot"]}">' in page
            # every comparison is a row: quantity, acs value, published value
            for c in r["comparisons"]:
                assert html.escape(str(c["quantity"])) in page
                assert report._fmt(c["acs"]) in page and report._fmt(c["published"]) in page
            for fig in r["figures"]:
                assert (out / fig).is_file() and fig.endswith(".png") and f'src="{fig}"' in page
            for anim in r["pages"]:
                text = (out / anim).read_text()
                assert '<script src="../../meshcat.min.js">' in text
                assert viz.page_commands(text)  # the scene is embedded
                assert f'src="{anim}"' in page or f'href="{anim}"' in page
    assert (out / "meshcat.min.js").stat().st_size == len(viz.meshcat_js().encode())


def test_report_compares_against_published_values(quick_report) -> None:
    _, out, summary = quick_report
    comps = [c for r in summary["runs"] if r["name"] == "hw3" for c in r["comparisons"]]
    assert comps, "hw3 sets acs's gravity table beside the report's"
    for c in comps:
        if isinstance(c["acs"], (int, float)) and isinstance(c["published"], (int, float)):
            assert c["deviation"] == pytest.approx(c["acs"] - c["published"], abs=1e-12)
    assert "<th>published</th>" in (out / "hw3.html").read_text()


def test_simulated_homework_has_plots_and_animations(quick_report) -> None:
    _, out, summary = quick_report
    sim = [r for r in summary["runs"] if r["name"] == "seed001_os_pd" and r["status"] == "ok"]
    assert sim, "seed001_os_pd did not run"
    assert all(r["figures"] for r in sim) and all(r["pages"] for r in sim)


def test_a_failing_run_is_reported_and_the_rest_still_run(tmp_path, monkeypatch) -> None:
    def broken(robot_name: str, opts: experiments.Options) -> experiments.Output:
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
    out.mkdir()
    (out / "summary.json").write_text("{}")
    (out / "stale.html").write_text("from an earlier run")
    assert cli.main(["report", "--quick", "--only", "hw3", "--out", str(out), "--no-animate"]) in (0, 1)
    assert not (out / "stale.html").exists() and (out / "index.html").is_file()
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
    build.mkdir()
    (build / "index.html").write_text("new")
    report._move_into_place(build, target)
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
