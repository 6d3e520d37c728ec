"""acs never loses a user's files: the report folder, the files every command writes, the output flags.

* ``acs report --out DIR`` replaces only a folder it made itself (its marker ``.acs-report`` lists
  every entry it wrote); a folder acs did not make, or an acs report that has gained other files,
  is refused with one line naming it and left as it was.
* A write replaces a symbolic link found at its path (a temporary file in the same folder, then
  ``os.replace``), never the file the link points to.
* ``--out`` a symbolic link to an earlier report keeps the link and leaves no temporary folder;
  the report folder gets the umask's mode, not mkdtemp's 0700.
* ``--robot ""`` and ``--out ""`` are refused; ``--live --host`` an address of another machine is
  refused before the run; a v4-mapped loopback address (``::ffff:127.0.0.1``) is loopback.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from acs import cli, report, viz
from acs.io import atomic_write_text

#: an address no machine has (TEST-NET-1, RFC 5737)
FOREIGN_HOST = "192.0.2.1"


def _tree(folder: Path) -> dict[str, bytes | str]:
    """Every entry under ``folder``: a file's bytes, a link's target, ``"dir"`` for a folder."""
    out: dict[str, bytes | str] = {}
    for p in sorted(folder.rglob("*")):
        rel = str(p.relative_to(folder))
        out[rel] = f"-> {os.readlink(p)}" if p.is_symlink() else ("dir" if p.is_dir() else p.read_bytes())
    return out


def _report(out: Path, only: str = "hw1") -> int:
    return cli.main(["report", "--quick", "--no-animate", "--only", only, "--out", str(out)])


def _one_error_line(capsys) -> str:
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if not ln.startswith("[")]  # not the progress
    assert len(err) == 1 and err[0].startswith("acs: error: "), err
    return err[0]


# ------------------------------------------------------------------------------ the report folder


def test_a_folder_with_a_summary_json_of_its_own_is_not_emptied(tmp_path, capsys) -> None:
    """The hostile tester's case: any file named summary.json made the folder look like a report."""
    v = tmp_path / "V"
    (v / "sub").mkdir(parents=True)
    (v / "thesis.tex").write_text("precious\n")
    (v / "summary.json").write_text("x\n")
    (v / "sub" / "chapter.tex").write_text("also precious\n")
    before = _tree(v)
    assert _report(v) == 2
    line = _one_error_line(capsys)
    assert str(v) in line and "not made by acs" in line, line
    assert _tree(v) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["V"]  # no temporary folder either


def test_an_earlier_report_with_a_file_of_the_user_is_not_replaced(tmp_path, capsys) -> None:
    out = tmp_path / "report"
    assert _report(out) in (0, 1)
    (out / "notes.txt").write_text("mine\n")
    (out / "hw1" / "drafts").mkdir()
    before = _tree(out)
    capsys.readouterr()
    assert _report(out) == 2
    line = _one_error_line(capsys)
    assert "notes.txt" in line and "hw1/drafts" in line and str(out) in line, line
    assert _tree(out) == before


def test_a_user_symlink_in_place_of_a_report_file_is_not_replaced(tmp_path, capsys) -> None:
    """A link where acs wrote a file is the user's: refused, the link and its target kept."""
    out = tmp_path / "report"
    assert _report(out) in (0, 1)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (out / "index.html").unlink()
    (out / "index.html").symlink_to(victim)
    capsys.readouterr()
    assert _report(out) == 2
    assert "index.html" in _one_error_line(capsys)
    assert (out / "index.html").is_symlink() and victim.read_text() == "precious\n"


@pytest.mark.slow  # two reports, one with hw3 (about 10 s)
def test_a_report_replaces_exactly_what_it_wrote(tmp_path) -> None:
    out = tmp_path / "report"
    assert _report(out, "hw3") in (0, 1)
    assert (out / "hw3.html").is_file()
    assert _report(out, "hw1") in (0, 1)
    assert not (out / "hw3.html").exists() and not (out / "hw3").exists() and (out / "hw1.html").is_file()
    marker = json.loads((out / report.MARKER).read_text())
    listed = set(marker["entries"])
    on_disk = {str(p.relative_to(out)) + ("/" if p.is_dir() else "") for p in out.rglob("*")} - {report.MARKER}
    assert listed == on_disk
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


def test_an_empty_folder_of_the_user_takes_the_report(tmp_path) -> None:
    out = tmp_path / "empty"
    out.mkdir()
    assert _report(out) in (0, 1)
    assert (out / "index.html").is_file() and (out / report.MARKER).is_file()


def test_the_report_folder_has_the_umask_mode(tmp_path) -> None:
    old = os.umask(0o022)
    try:
        assert _report(tmp_path / "report") in (0, 1)
    finally:
        os.umask(old)
    assert (tmp_path / "report").stat().st_mode & 0o777 == 0o755  # not mkdtemp's 0700


@pytest.mark.slow  # two reports, one with hw3 (about 10 s)
def test_out_a_symlink_to_an_earlier_report_keeps_the_link(tmp_path) -> None:
    real = tmp_path / "real"
    assert _report(real, "hw3") in (0, 1)
    link = tmp_path / "link"
    link.symlink_to(real)
    assert _report(link) in (0, 1)
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert (real / "hw1.html").is_file() and not (real / "hw3.html").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "real"]  # no <out>.tmp-PID-xxx left


def test_out_a_dangling_symlink_is_refused(tmp_path, capsys) -> None:
    link = tmp_path / "link"
    link.symlink_to(tmp_path / "nowhere")
    assert _report(link) == 2
    assert str(link) in _one_error_line(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link"] and link.is_symlink()


def test_a_folder_named_like_a_stale_build_is_kept(tmp_path) -> None:
    """Only folders acs marked as its builds are removed as stale, whatever their name."""
    mine = tmp_path / f"report.tmp-{2**22 + 1}-mine"  # a pid above Linux's largest: no such process
    mine.mkdir()
    (mine / "data.csv").write_text("1,2\n")
    assert _report(tmp_path / "report") in (0, 1)
    assert (mine / "data.csv").read_text() == "1,2\n"


# ------------------------------------------------------------------------------ writes and symlinks


def test_a_write_replaces_a_symlink_never_its_target(tmp_path) -> None:
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / "pose.html").symlink_to("../victim.txt")
    atomic_write_text(out / "pose.html", "<html></html>")
    assert victim.read_text() == "precious\n"
    assert not (out / "pose.html").is_symlink() and (out / "pose.html").read_text() == "<html></html>"


def test_a_homework_never_writes_through_a_symlink_in_its_folder(tmp_path) -> None:
    victims = {name: tmp_path / f"victim_{name}" for name in ("pose.html", "metrics.json")}
    out = tmp_path / "out"
    out.mkdir()
    for name, victim in victims.items():
        victim.write_text("precious\n")
        (out / name).symlink_to(victim)
    assert cli.main(["hw1", "--animate", "--out", str(out)]) == 0
    for name, victim in victims.items():
        assert victim.read_text() == "precious\n", name
        assert not (out / name).is_symlink() and (out / name).stat().st_size > 0


def test_a_plot_never_writes_through_a_symlink(tmp_path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from acs import plotting

    victim = tmp_path / "victim.png"
    victim.write_bytes(b"precious")
    (tmp_path / "plot.png").symlink_to(victim)
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    plotting.save(fig, tmp_path / "plot.png")
    assert victim.read_bytes() == b"precious"
    assert (tmp_path / "plot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_sweep_table_and_page_never_write_through_a_link_at_their_temporary_name(tmp_path) -> None:
    from acs import sweep

    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (tmp_path / "samples.csv.part").symlink_to(victim)
    sweep.write_table([{"wn": 1.0, "status": "ok"}], tmp_path / "samples.csv")
    assert victim.read_text() == "precious\n"
    assert (tmp_path / "samples.csv").read_text().splitlines() == ["wn,status", "1.0,ok"]


def test_a_batch_npz_never_writes_through_a_link_at_its_temporary_name(tmp_path, rrr) -> None:
    import numpy as np

    from acs.batch import BatchResult

    victim = tmp_path / "victim.bin"
    victim.write_bytes(b"precious")
    (tmp_path / "b.npz.part.npz").symlink_to(victim)
    n = rrr.nv
    res = BatchResult(t=np.zeros(2), length=np.array([2]), status=np.array(["ok"]), fail_time=np.array([np.nan]),
                      fail_joint=np.array([-1]), message=["ok"], final_q=np.zeros((1, n)), final_v=np.zeros((1, n)),
                      metrics={"final_error": np.zeros((1, n))}, robot_name="rrr")
    res.save_npz(tmp_path / "b.npz")
    assert victim.read_bytes() == b"precious"
    back = BatchResult.load_npz(tmp_path / "b.npz")
    assert back.robot_name == "rrr" and list(back.status) == ["ok"]


# ------------------------------------------------------------------------------ the flags


@pytest.mark.parametrize("argv", [
    ["linear", "hw6", "--robot", ""],
    ["linear", "hw6", "--robot", "  "],
    ["linear", "hw6", "--out", ""],
    ["report", "--out", ""],
    ["hw1", "--robot", ""],
    ["hw1", "--out", ""],
])
def test_an_empty_robot_or_out_is_refused(tmp_path, monkeypatch, capsys, argv) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "must not be empty" in err[0], err
    assert list(tmp_path.iterdir()) == []  # nothing written into the current folder


def test_live_on_an_address_of_another_machine_is_refused_before_the_run(tmp_path, capsys) -> None:
    assert cli.main(["hw1", "--live", "--host", FOREIGN_HOST, "--out", str(tmp_path / "o")]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""  # refused before the homework ran
    err = cap.err.strip().splitlines()
    assert len(err) == 1 and FOREIGN_HOST in err[0] and "not an address of this machine" in err[0], err
    assert not (tmp_path / "o").exists()


def test_a_v4_mapped_loopback_address_is_loopback() -> None:
    assert viz.check_host("::ffff:127.0.0.1") == "127.0.0.1"
    assert viz.check_host("[::ffff:127.0.0.2]") == "127.0.0.2"
    assert viz.is_loopback("::ffff:127.0.0.1")
    assert not viz.is_loopback("::ffff:192.0.2.1")


def test_the_port_search_names_the_real_reason(capsys) -> None:
    with pytest.raises(viz.VizError, match=f"{FOREIGN_HOST}.*not an address of this machine"):
        viz.free_port(7020, host=FOREIGN_HOST)
    capsys.readouterr()


def test_a_live_server_on_a_v4_mapped_loopback_address(rrr) -> None:
    import warnings

    scene = viz.pose_scene(rrr, [0.0, 0.5, -0.5])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # loopback: no "anyone who can reach this address" warning
        server = viz.serve(scene, host="::ffff:127.0.0.1", port=None)
    with server:
        (url,) = server.urls.values()
        assert url.startswith("http://127.0.0.1:")


def _legacy_report(folder: Path, *, extra: bool = False) -> None:
    """A report as acs wrote it before the marker: its files, listed in its summary.json."""
    (folder / "hw1" / "rrr").mkdir(parents=True)
    (folder / "thumbs").mkdir()
    for rel in ("index.html", "hw1.html", "meshcat.min.js", "thumbs/hw1.png", "hw1/rrr/metrics.json",
                "hw1/rrr/pose.html", "hw1/rrr/plot.png"):
        (folder / rel).write_text("old\n")
    runs = [{"name": "hw1", "robot": "rrr", "figures": ["hw1/rrr/plot.png"], "files": ["hw1/rrr/metrics.json"],
             "pages": ["hw1/rrr/pose.html"]}]
    (folder / "summary.json").write_text(json.dumps({"wall_seconds": 1.0, "runs": runs}))
    if extra:
        (folder / "hw1" / "rrr" / "notes.txt").write_text("mine\n")


def test_a_report_written_before_the_marker_is_replaced(tmp_path) -> None:
    out = tmp_path / "report"
    _legacy_report(out)
    assert _report(out) in (0, 1)
    assert (out / "hw1.html").read_text() != "old\n" and (out / report.MARKER).is_file()
    assert not (out / "hw1" / "rrr" / "plot.png").exists() and not (out / "meshcat.min.js").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


def test_a_report_written_before_the_marker_with_a_file_of_the_user_is_refused(tmp_path, capsys) -> None:
    out = tmp_path / "report"
    _legacy_report(out, extra=True)
    before = _tree(out)
    assert _report(out) == 2
    assert "hw1/rrr/notes.txt" in _one_error_line(capsys)
    assert _tree(out) == before


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two renames"])
def test_a_file_written_into_the_old_report_during_the_swap_is_kept(tmp_path, monkeypatch, exchange) -> None:
    """What the old report did not record is never deleted: its folder stays, named, without the marker."""
    if not exchange:
        monkeypatch.setattr(report, "_exchange", lambda a, b: False)
    target, build = tmp_path / "report", tmp_path / "report.tmp-1-x"
    (target / "hw1").mkdir(parents=True)
    (target / "hw1" / "old.html").write_text("old")
    report._write_marker(target)
    (target / "hw1" / "late.txt").write_text("mine")  # after the report recorded its files
    build.mkdir()
    (build / "index.html").write_text("new")
    kept = report._move_into_place(build, target)
    assert kept is not None and kept.parent == tmp_path and kept.name.startswith("report.")
    assert _tree(kept) == {"hw1": "dir", "hw1/late.txt": b"mine"}
    assert _tree(target) == {"index.html": b"new"}
    report._remove_stale_builds(target)  # no marker: never taken for a stale build
    assert kept.is_dir()
