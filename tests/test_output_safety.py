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

import os
from pathlib import Path

from acs import cli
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
