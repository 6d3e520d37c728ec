"""Atomic writes (issue 9 §7): a full disk or an unwritable target is one clear error, exit 2, and
no truncated file — the target keeps its earlier content (or stays absent) and no temporary file
is left behind.

The full disk is simulated at the file object the writer gets (:func:`acs.io._open_temp`): its
``write`` puts part of the data on disk, then raises ``OSError(ENOSPC)`` — what a real full disk
does (probed on a 2 MB tmpfs as well, see the issue's closing note).
"""
from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import matplotlib
import numpy as np
import pytest

import acs.io as aio
from acs import cli, plotting, report
from acs.io import OutputError, atomic_write_bytes, atomic_write_text

matplotlib.use("Agg")


class _FullDisk:
    """A file object that writes ``room`` bytes in all, then fails with ENOSPC."""

    def __init__(self, fh, room: int) -> None:
        self._fh, self._room = fh, room

    def write(self, data):
        raw = data.encode() if isinstance(data, str) else bytes(data)
        if len(raw) > self._room:
            self._fh.write(raw[: self._room] if "b" in self._fh.mode else raw[: self._room].decode(errors="ignore"))
            self._fh.flush()
            self._room = 0
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self._room -= len(raw)
        return self._fh.write(data)

    def __getattr__(self, name):
        return getattr(self._fh, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._fh.close()


@pytest.fixture
def full_disk(monkeypatch):
    """After ``room`` bytes (default 100) every write to a file whose name matches fails with ENOSPC."""
    state = {"room": 100, "match": ""}
    real = aio._open_temp

    def fake(fd, mode, **kwargs):
        fh = real(fd, mode, **kwargs)
        name = os.path.basename(os.readlink(f"/proc/self/fd/{fd}")) if os.path.exists(f"/proc/self/fd/{fd}") else ""
        if state["match"] in name:
            return _FullDisk(fh, state["room"])
        return fh

    monkeypatch.setattr(aio, "_open_temp", fake)
    return state


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*") if ".tmp-" in p.name)


def test_atomic_write_replaces_the_whole_file(tmp_path) -> None:
    target = tmp_path / "sub" / "a.txt"
    atomic_write_text(target, "first\n")
    atomic_write_text(target, "second, longer\n")
    assert target.read_text() == "second, longer\n"
    atomic_write_bytes(target, b"\x00\x01")
    assert target.read_bytes() == b"\x00\x01"
    assert _leftovers(tmp_path) == []
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask  # not mkstemp's 0600


def test_a_full_disk_keeps_the_old_file_and_leaves_no_temporary(tmp_path, full_disk) -> None:
    target = tmp_path / "summary.json"
    target.write_text('{"old": true}')
    with pytest.raises(OutputError, match=r"cannot write .*summary\.json: no space left on device"):
        atomic_write_text(target, json.dumps({"x": list(range(10_000))}))
    assert target.read_text() == '{"old": true}'
    assert _leftovers(tmp_path) == []
    with pytest.raises(OutputError, match="no space left on device"):
        atomic_write_bytes(tmp_path / "new.bin", b"x" * 1000)
    assert not (tmp_path / "new.bin").exists() and _leftovers(tmp_path) == []


def test_a_full_disk_at_fsync_is_the_same_error(tmp_path, monkeypatch) -> None:
    def no_space(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(aio.os, "fsync", no_space)
    with pytest.raises(OutputError, match="no space left on device"):
        atomic_write_text(tmp_path / "a.html", "<html></html>")
    assert list(tmp_path.iterdir()) == []


def test_png_npz_csv_on_a_full_disk(rrr, tmp_path, full_disk) -> None:
    from matplotlib.figure import Figure

    from acs.sim import Plant, simulate
    from acs.trajectory import constant

    fig = Figure()
    fig.add_subplot().plot([0, 1], [1, 0])
    with pytest.raises(OutputError, match=r"plot\.png: no space left on device"):
        plotting.save(fig, tmp_path / "plot.png")

    class Zero:
        def reset(self):
            pass

        def __call__(self, t, state, ref):
            return np.zeros(3)

    res = simulate(Plant(rrr), Zero(), q0=np.zeros(3), reference=constant(np.zeros(3)), t_final=0.05, dt=0.01)
    with pytest.raises(OutputError, match=r"run\.npz: no space left on device"):
        res.save_npz(tmp_path / "run.npz")
    with pytest.raises(OutputError, match=r"run\.csv: no space left on device"):
        res.save_csv(tmp_path / "run.csv")
    assert list(tmp_path.iterdir()) == []
    full_disk["room"] = 10**9  # room again: the same calls write complete files
    assert _roundtrip(res, tmp_path)


def _roundtrip(res, tmp_path: Path) -> bool:
    from acs.sim import Result

    back = Result.load_npz(res.save_npz(tmp_path / "run.npz"))
    rows = res.save_csv(tmp_path / "run.csv").read_text().count("\n")
    return bool(np.array_equal(back.q, res.q)) and rows == len(res.t) + 1


def test_a_device_or_folder_is_never_replaced(tmp_path) -> None:
    with pytest.raises(OutputError, match="not a regular file"):
        atomic_write_text("/dev/full", "x")
    assert Path("/dev/full").is_char_device()
    (tmp_path / "d").mkdir()
    with pytest.raises(OutputError, match="it is a folder"):
        atomic_write_text(tmp_path / "d", "x")


def test_a_symlink_is_replaced_and_its_target_kept(tmp_path) -> None:
    real = tmp_path / "real.txt"
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    atomic_write_text(link, "new")
    assert not link.is_symlink() and link.read_text() == "new" and real.read_text() == "old"


def test_out_at_a_file_or_dev_full_is_one_error_line(tmp_path, capsys) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for out, says in (("/dev/full", "--out /dev/full: it exists and is not a folder"),
                      (str(blocker), "it exists and is not a folder"),
                      (str(blocker / "sub"), f"{blocker} exists and is not a folder")):
        assert cli.main(["hw3", "--out", out]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [f"acs: error: {err[0][len('acs: error: '):]}"] and says in err[0], err
    assert cli.main(["report", "--quick", "--only", "hw3", "--out", "/dev/full"]) == 2
    assert capsys.readouterr().err.strip() == \
        "acs: error: cannot write the report into /dev/full: it exists and is not a folder"


@pytest.mark.slow  # ~2 s of CPU time
def test_a_command_on_a_full_disk_exits_2_with_one_line(tmp_path, full_disk, capsys) -> None:
    full_disk["match"] = ".png"
    out = tmp_path / "hw6"
    assert cli.main(["hw6", "--quick", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    errors = [ln for ln in err if ln.startswith("acs: error:")]
    assert len(errors) == 1 and errors[0].endswith(".png: no space left on device"), err
    assert "Traceback" not in "\n".join(err) and "internal error" not in "\n".join(err)
    assert not list(out.glob("*.png")) and _leftovers(tmp_path) == []


def test_a_report_on_a_full_disk_keeps_the_earlier_report(tmp_path, full_disk, capsys) -> None:
    out = tmp_path / "report"
    full_disk["room"] = 10**9
    assert cli.main(["report", "--quick", "--only", "hw3", "--out", str(out), "--no-animate"]) in (0, 1)
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    capsys.readouterr()
    # the probe cut summary.json at 24 576 of 68 612 bytes; here at half its size
    full_disk.update(room=(out / "summary.json").stat().st_size // 2, match="summary.json")
    assert cli.main(["report", "--quick", "--only", "hw3", "--out", str(out), "--no-animate"]) == 2
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if not ln.startswith("[")]  # not the progress
    assert len(err) == 1 and "no space left on device" in err[0] and "previous report" in err[0], err
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


@pytest.mark.slow  # ~6 s of CPU time
def test_a_run_that_cannot_write_stops_the_report(tmp_path, full_disk, capsys) -> None:
    """The write fails inside a worker process (a plot): the report stops, exit 2, nothing at --out."""
    full_disk["match"] = ".png"
    out = tmp_path / "report"
    assert cli.main(["report", "--quick", "--only", "seed001_os_pd", "hw6", "--out", str(out), "--no-animate"]) == 2
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if not ln.startswith("[")]  # not the progress
    assert len(err) == 1 and err[0].startswith("acs: error: the report was not written") \
        and ".png: no space left on device" in err[0], err
    assert not out.exists() and list(tmp_path.iterdir()) == []
    assert report.JOBS >= 1
