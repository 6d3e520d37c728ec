"""acs sweep under stress: shared output folders, full disks, interrupted and resumed sweeps, schedulers that
hang, lie or vanish, signals, and sizes or values that must be refused before anything is built.

Every server here is a small fake on 127.0.0.1 (threads and sockets, closed at the end) or a Dask cluster
bound to 127.0.0.1; every wait is bounded by a timeout of a few seconds.
"""
from __future__ import annotations

import csv
import errno
import math
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
import tracemalloc
from pathlib import Path

import pytest
from test_sweep import same_rows  # bit-identical tables, NaN equal to NaN

from acs import cli, sweep
from acs.errors import AcsError, InputValueError
from acs.io import OutputError
from acs.sweep import read_table, run_sweep

REPO = Path(__file__).resolve().parents[1]
#: a small, fast sweep: 4 samples of hw7 on the RRR, 5 control periods each
SMALL = dict(grids=["b_scale=0.5,0.8,1.1,1.4"], quick=True, t_final=0.01, workers=0)




def one_line_error(argv, capsys):
    try:
        rc = cli.main(argv)
    except SystemExit as exc:  # argparse's own refusals (an empty --robot) exit from the parser
        rc = exc.code
    err = capsys.readouterr().err.strip()
    return rc, err


class FakeServer:
    """A TCP server on 127.0.0.1 that accepts and then does ``behaviour`` (never answers, sends bytes)."""

    def __init__(self, send: bytes | None = None) -> None:
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.send = send
        self.conns: list[socket.socket] = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        while not self.stop.is_set():
            try:
                c, _ = self.sock.accept()
            except OSError:
                continue
            self.conns.append(c)
            if self.send is not None:
                try:
                    c.sendall(self.send)
                except OSError:
                    pass

    @property
    def address(self) -> str:
        return f"tcp://127.0.0.1:{self.port}"

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=5)
        for c in self.conns:
            c.close()
        self.sock.close()


def bounded(fn, timeout: float):
    """Run ``fn`` in a thread; (finished, exception or result, seconds). A call still running after
    ``timeout`` is a hang: the test fails (the thread is a daemon and dies with the test process)."""
    box: dict = {}

    def target():
        try:
            box["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - handed back to the test
            box["value"] = exc

    t0 = time.monotonic()
    th = threading.Thread(target=target, daemon=True)
    th.start()
    th.join(timeout)
    return not th.is_alive(), box.get("value"), time.monotonic() - t0


# ----------------------------------------------------------------------------- sizes and values refused up front


def test_grid_product_is_capped_before_it_is_built():
    """1100 × 1000 = 1.1 M samples is refused from the axes' lengths: no table is built (peak < 20 MB;
    building it would take ~400 MB)."""
    robot = sweep._robot("rrr")
    spec = sweep.get_spec("hw7")
    tracemalloc.start()
    try:
        with pytest.raises(InputValueError, match=r"1100 × 1000 = 1100000 samples; at most 1000000"):
            sweep.sample_table(spec, robot, grids=["b_scale=0:1:1100", "n_scale=0:1:1000"])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20e6


@pytest.mark.parametrize("argv, needle", [
    (["--seed", "-1"], "--seed: expected a whole number in [0, 2**64 − 1], got -1"),
    (["--threads", "100000"], "--threads: expected a whole number in [1, 256], got 100000"),
    (["--grid", "wn=1e200"], "wn = 1e+200 is beyond the sweepable range"),
    (["--scheduler", ""], "--scheduler: must not be empty"),
    (["--scheduler", "   "], "--scheduler: must not be empty"),
    (["--scheduler", "garbage"], "expected tcp://HOST:PORT"),
    (["--scheduler", "http://127.0.0.1:8786"], "the http:// transport is not supported"),
    (["--scheduler", "inproc://x"], "the inproc:// transport is not supported"),
    (["--scheduler", "ucx://127.0.0.1:8786"], "the ucx:// transport is not supported"),
    (["--scheduler", "tls://127.0.0.1:8786"], "the tls:// transport is not supported"),
    (["--scheduler", "tcp://127.0.0.1:99999"], "port in 1–65535"),
    (["--scheduler", "tcp://127.0.0.1"], "expected tcp://HOST:PORT"),
    (["--robot", ""], "--robot: must not be empty"),
    (["--out", ""], "--out: must not be empty"),
    (["--connect-timeout", "0"], "--connect-timeout: expected a positive number of seconds"),
    (["--stall-timeout", "nan"], "--stall-timeout: expected a positive number of seconds"),
])
def test_bad_sweep_options_are_one_line_and_exit_2(argv, needle, capsys, tmp_path, monkeypatch):
    """Refused before anything runs: no chunk computed, no cluster started (both would fail the test)."""
    def no(*a, **k):
        raise AssertionError("nothing may run on bad input")

    monkeypatch.setattr(sweep, "run_chunk", no)
    monkeypatch.setattr(sweep, "_import_dask", no)
    out = [] if "--out" in argv else ["--out", str(tmp_path)]
    rc, err = one_line_error(["sweep", "hw7", *argv, *out], capsys)
    assert rc == 2, err
    assert err.count("\n") == 0 and err.startswith("acs: error:") and needle in err, err


def test_values_below_the_cap_still_run_without_numpy_warnings(recwarn):
    """The largest accepted ωn diverges (status 'diverged'), and says nothing through numpy."""
    import warnings

    warnings.simplefilter("always")
    out = run_sweep("hw6", "rrr", grids=["law=pd_g", "wn=1e6"], quick=True, t_final=0.05, workers=0)
    assert [r["status"] for r in out.rows] == ["diverged"]
    assert [str(w.message) for w in recwarn.list] == []


# ----------------------------------------------------------------------------- output folder, disk, store, resume


def test_two_sweeps_into_one_folder_each_write_their_own_temporary_file(tmp_path, monkeypatch):
    """Both sweeps are inside writing their table at the same moment (a barrier in the CSV header):
    each has its own temporary file, both succeed, and samples.csv is one of the two tables, whole."""
    barrier = threading.Barrier(2, timeout=20)
    real = csv.DictWriter

    class Meeting(real):
        def writeheader(self):
            barrier.wait()
            return super().writeheader()

    monkeypatch.setattr(csv, "DictWriter", Meeting)
    d = tmp_path / "D"
    kw = dict(quick=True, t_final=0.01, workers=0, plots=False, out_dir=d)
    results: dict = {}

    def run(tag, grid):
        try:
            results[tag] = run_sweep("hw7", "rrr", grids=[grid], **kw)
        except BaseException as exc:  # noqa: BLE001
            results[tag] = exc

    threads = [threading.Thread(target=run, args=("a", "b_scale=0.5:1.5:6")),
               threading.Thread(target=run, args=("b", "b_scale=2.0:3.0:6"))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert all(not isinstance(r, BaseException) for r in results.values()), results
    table = read_table(d / "samples.csv")
    assert [r["b_scale"] for r in table] in ([r["b_scale"] for r in results["a"].rows],
                                             [r["b_scale"] for r in results["b"].rows])
    assert sorted(p.name for p in d.iterdir()) == ["index.html", "samples.csv"]


def test_out_that_cannot_be_written_is_refused_before_the_first_chunk(tmp_path, monkeypatch):
    calls = []
    real = sweep.run_chunk
    monkeypatch.setattr(sweep, "run_chunk", lambda *a, **k: calls.append(1) or real(*a, **k))
    (tmp_path / "file").write_text("x")
    for bad in ("/dev/full", tmp_path / "file", tmp_path / "file" / "sub"):
        with pytest.raises(OutputError, match="--out"):
            run_sweep("hw7", "rrr", **SMALL, out_dir=bad)
    assert calls == []


def test_full_disk_keeps_the_earlier_set_names_the_file_and_leaves_no_temporary_file(tmp_path, monkeypatch):
    d = tmp_path / "D"
    run_sweep("hw7", "rrr", **SMALL, out_dir=d)
    before = {p.name: p.read_bytes() for p in d.iterdir()}
    assert sorted(before) == ["index.html", "samples.csv", "sweep_hw7.png"]

    class Full(csv.DictWriter):
        def writerow(self, row):
            raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(csv, "DictWriter", Full)
    with pytest.raises(OutputError) as info:
        run_sweep("hw7", "rrr", **{**SMALL, "grids": ["b_scale=2,3"]}, out_dir=d)
    msg = str(info.value)
    assert f"cannot write {d / 'samples.csv'}: no space left on device" in msg
    stores = sorted(d.glob(f"{sweep.STORE_PREFIX}*.jsonl"))
    assert len(stores) == 1 and f"2 finished samples kept in {stores[0]}" in msg
    assert {p.name: p.read_bytes() for p in d.iterdir() if p not in stores} == before  # nothing else changed


def test_interrupted_sweep_keeps_its_rows_and_resume_computes_only_the_rest(tmp_path, monkeypatch):
    d = tmp_path / "D"
    kw = dict(grids=["b_scale=0.3:1.5:5"], quick=True, t_final=0.02, workers=0, chunk_size=1, out_dir=d)
    fresh = run_sweep("hw7", "rrr", **{**kw, "out_dir": tmp_path / "fresh"})
    real = sweep.run_chunk
    seen: list[int] = []

    def interrupted(name, robot, rows, settings):
        if len(seen) == 2:
            raise KeyboardInterrupt
        seen.extend(r["sample"] for r in rows)
        return real(name, robot, rows, settings)

    monkeypatch.setattr(sweep, "run_chunk", interrupted)
    with pytest.raises(KeyboardInterrupt) as info:
        run_sweep("hw7", "rrr", **kw)
    stores = sorted(d.glob(f"{sweep.STORE_PREFIX}*.jsonl"))
    assert len(stores) == 1 and len(stores[0].read_text().splitlines()) == 2
    assert f"2 finished samples kept in {stores[0]}" in str(info.value)
    assert not (d / "samples.csv").exists()

    computed: list[int] = []

    def counting(name, robot, rows, settings):
        computed.extend(r["sample"] for r in rows)
        return real(name, robot, rows, settings)

    monkeypatch.setattr(sweep, "run_chunk", counting)
    resumed = run_sweep("hw7", "rrr", **kw, resume=True)
    assert computed == [2, 3, 4]  # samples 0 and 1 are read back, not recomputed
    same_rows(resumed.rows, fresh.rows)
    same_rows(read_table(d / "samples.csv"), read_table(tmp_path / "fresh" / "samples.csv"))
    assert not list(d.glob(f"{sweep.STORE_PREFIX}*"))  # the finished sweep leaves no store


def test_resume_ignores_a_store_of_another_sweep(tmp_path):
    d = tmp_path / "D"
    run_sweep("hw7", "rrr", **SMALL, out_dir=d)
    stray = d / f"{sweep.STORE_PREFIX}0000000000000000-1-abcd.jsonl"
    stray.write_text('{"sample": 0, "b_scale": 99.0}\n')
    out = run_sweep("hw7", "rrr", **SMALL, out_dir=d, resume=True)
    assert [r["b_scale"] for r in out.rows] == [0.5, 0.8, 1.1, 1.4]
    assert stray.exists()


# ----------------------------------------------------------------------------- estimate, progress, workers


def test_estimate_and_progress_lines_when_stderr_is_not_a_terminal(capsys, monkeypatch):
    monkeypatch.setattr(sweep, "ESTIMATE_FROM", 0.0, raising=False)
    monkeypatch.setattr(sweep, "PROGRESS_EVERY", 0.0, raising=False)
    run_sweep("hw7", "rrr", **SMALL, chunk_size=1, progress=True)
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("acs sweep hw7: 1 samples took ") and "the other 3: about" in lines[0]
    assert [ln.split(": ")[1].split(" ")[0] for ln in lines[1:]] == ["1/4", "2/4", "3/4", "4/4"]


def test_workers_are_capped_by_the_cores_and_the_chunks(capsys, monkeypatch):
    seen: dict = {}

    def fake_dask(name, robot_name, chunks, settings, **kw):
        seen.update(kw)
        rows = [r for c in chunks for r in sweep.run_chunk(name, robot_name, c, settings)]
        if "emit" in kw:
            kw["emit"](rows)
        return rows

    monkeypatch.setattr(sweep, "_run_dask", fake_dask)
    monkeypatch.setattr(sweep, "_import_dask", lambda: None)
    from acs.control import batch

    cores = batch.default_threads()
    run_sweep("hw7", "rrr", **{**SMALL, "workers": 12}, chunk_size=1, progress=True)
    assert seen["workers"] == min(12, cores, 3)  # 4 chunks, the first one measured here
    assert f"note: --workers 12: using {min(cores, 3)} ({cores} cores here, 3 chunks left)" in capsys.readouterr().err


# ----------------------------------------------------------------------------- schedulers that hang or lie


SCHED = dict(**{**SMALL, "workers": None}, chunk_size=1)


def test_silent_scheduler_fails_within_the_connect_timeout(monkeypatch):
    calls = []
    real = sweep.run_chunk
    monkeypatch.setattr(sweep, "run_chunk", lambda *a, **k: calls.append(1) or real(*a, **k))
    srv = FakeServer()
    try:
        done, value, dt = bounded(lambda: run_sweep("hw7", "rrr", **SCHED, scheduler=srv.address,
                                                    connect_timeout=1.0), timeout=30)
    finally:
        srv.close()
    assert done, "the sweep still waits on a server that never answers"
    assert isinstance(value, InputValueError), value
    assert str(value) == f"--scheduler {srv.address}: no answer within 1 s (--connect-timeout); is a Dask " \
                         "scheduler listening there?"
    assert dt < 15 and calls == []  # told before a chunk is computed


@pytest.mark.parametrize("payload, needle", [
    (b"\xff" * 64, "not a Dask scheduler"),
    (struct.pack("<Q", 2**62) + b"\x00" * 16, "not a Dask scheduler"),  # an oversized frame length
    (b"HTTP/1.1 200 OK\r\n\r\n", "not a Dask scheduler"),
])
def test_server_sending_junk_is_one_line(payload, needle):
    srv = FakeServer(send=payload)
    try:
        done, value, _ = bounded(lambda: run_sweep("hw7", "rrr", **SCHED, scheduler=srv.address,
                                                   connect_timeout=2.0), timeout=30)
    finally:
        srv.close()
    assert done and isinstance(value, InputValueError), value
    assert str(value).startswith(f"--scheduler {srv.address}: ") and "\n" not in str(value)
    assert needle in str(value) or "no answer within" in str(value)


def test_nothing_listening_is_one_line():
    s = socket.create_server(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    with pytest.raises(InputValueError, match=rf"--scheduler tcp://127.0.0.1:{port}: cannot connect"):
        run_sweep("hw7", "rrr", **SCHED, scheduler=f"tcp://127.0.0.1:{port}", connect_timeout=2.0)


def _scheduler_only():
    """A Dask scheduler on 127.0.0.1 with no worker (in this process)."""
    distributed = pytest.importorskip("distributed")
    return distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp", host="127.0.0.1",
                                    dashboard_address="127.0.0.1:0", silence_logs=50)


def test_scheduler_without_workers_fails_within_the_connect_timeout():
    cluster = _scheduler_only()
    try:
        done, value, dt = bounded(lambda: run_sweep("hw7", "rrr", **SCHED, scheduler=cluster.scheduler_address,
                                                    connect_timeout=1.5), timeout=40)
    finally:
        cluster.close()
    assert done and isinstance(value, InputValueError), value
    assert str(value) == (f"--scheduler {cluster.scheduler_address}: the scheduler has no worker (none joined "
                          "within 1.5 s, --connect-timeout)")
    assert dt < 20


@pytest.mark.slow  # a worker process starts (~5 s)
def test_frozen_worker_stops_the_sweep_after_the_stall_timeout_and_keeps_the_rows(tmp_path):
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address="127.0.0.1:0", silence_logs=50)
    pid = next(iter(cluster.scheduler.workers.values())).pid
    os.kill(pid, signal.SIGSTOP)
    try:
        done, value, dt = bounded(lambda: run_sweep("hw7", "rrr", **SCHED, scheduler=cluster.scheduler_address,
                                                    stall_timeout=2.0, out_dir=tmp_path), timeout=60)
    finally:
        os.kill(pid, signal.SIGCONT)
        cluster.close()
    assert done and isinstance(value, AcsError), value
    msg = str(value)
    assert msg.startswith(f"--scheduler {cluster.scheduler_address}: no chunk finished in 2 s (0 of 3 done): no "
                          "worker, a frozen worker or a silent scheduler (--stall-timeout); 1 finished samples kept "
                          "in ")
    stores = list(tmp_path.glob(f"{sweep.STORE_PREFIX}*.jsonl"))
    assert len(stores) == 1 and len(stores[0].read_text().splitlines()) == 1  # the first chunk, run here
    assert dt < 40


# ----------------------------------------------------------------------------- the local cluster


@pytest.mark.slow  # a LocalCluster starts (~5 s)
def test_local_cluster_opens_no_http_port(monkeypatch):
    """Neither the scheduler nor a worker of the sweep's cluster listens for HTTP (the dashboard's 8787
    is probed too when nothing else holds it)."""
    distributed = pytest.importorskip("distributed")
    with socket.socket() as probe:
        probe.settimeout(1)
        free_8787 = probe.connect_ex(("127.0.0.1", 8787)) != 0
    seen: dict = {}
    real = distributed.Client.submit

    def submit(self, *a, **k):
        if not seen:
            with socket.socket() as s:
                s.settimeout(1)
                seen["8787"] = s.connect_ex(("127.0.0.1", 8787))
            seen["scheduler"] = len(getattr(self.cluster.scheduler.http_server, "_sockets", {}))
            seen["workers"] = self.run(lambda dask_worker: len(getattr(dask_worker.http_server, "_sockets", {})))
        return real(self, *a, **k)

    monkeypatch.setattr(distributed.Client, "submit", submit)
    out = run_sweep("hw7", "rrr", **{**SMALL, "workers": 1}, chunk_size=1)
    assert len(out.rows) == 4
    assert seen["scheduler"] == 0 and list(seen["workers"].values()) == [0]  # no listening HTTP socket
    if free_8787:
        assert seen["8787"] != 0  # refused: nothing listens on the dashboard's port


def _children(pid: int) -> list[int]:
    """Every descendant of ``pid`` (the children of all its threads: Dask's nannies spawn from a loop thread)."""
    out = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            text = (task / "children").read_text()
        except OSError:
            continue
        for c in map(int, text.split()):
            out += [c, *_children(c)]
    return out


@pytest.mark.slow  # starts `acs sweep --workers 2` twice (~10 s each)
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_during_a_dask_sweep_is_one_line_and_keeps_the_rows(sig, code, tmp_path):
    pytest.importorskip("distributed")
    env = {**os.environ, "PYTHONPATH": str(REPO), "MPLBACKEND": "Agg"}
    cmd = [sys.executable, "-m", "acs", "sweep", "hw7", "--grid", "b_scale=0.1:2:800", "--t-final", "0.5",
           "--quick", "--workers", "2", "--chunk-size", "4", "--no-plots", "--out", str(tmp_path)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:  # until the workers have streamed a few chunks
            stores = list(tmp_path.glob(f"{sweep.STORE_PREFIX}*.jsonl"))
            if stores and len(stores[0].read_text().splitlines()) >= 12 and len(_children(proc.pid)) >= 2:
                break
            time.sleep(0.1)
        kids = _children(proc.pid)
        os.killpg(proc.pid, sig) if sig == signal.SIGINT else proc.send_signal(sig)  # Ctrl-C goes to the group
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == code, err
    lines = err.strip().splitlines()
    stores = list(tmp_path.glob(f"{sweep.STORE_PREFIX}*.jsonl"))
    assert len(stores) == 1
    n = len(stores[0].read_text().splitlines())
    assert lines[-1] == f"acs: interrupted ({n} finished samples kept in {stores[0]} (the same command with " \
                        "--resume finishes the sweep))"
    assert all(ln.startswith("acs sweep hw7:") for ln in lines[:-1]), err  # the estimate and progress, no traceback
    time.sleep(1.0)
    assert [k for k in kids if Path(f"/proc/{k}").exists() and "zombie" not in
            Path(f"/proc/{k}/status").read_text().lower()] == []  # the workers are gone


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow  # a scheduler and a worker process start (~10 s)
def test_scheduler_killed_mid_sweep_is_one_line_keeps_the_rows_and_resume_finishes(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    dask = Path(sys.executable).with_name("dask")
    if not dask.exists():
        pytest.skip("the dask command is not installed")
    port = _free_port()
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    sched = subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    worker = subprocess.Popen([str(dask), "worker", f"tcp://127.0.0.1:{port}", "--nthreads", "1", "--no-dashboard",
                               "--host", "127.0.0.1"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    kw = dict(grids=["b_scale=0.1:2:200"], quick=True, t_final=0.5, chunk_size=4, out_dir=tmp_path / "D")
    box: dict = {}

    def run():
        try:
            box["value"] = run_sweep("hw7", "rrr", **kw, scheduler=f"tcp://127.0.0.1:{port}", connect_timeout=30.0,
                                     stall_timeout=30.0)
        except BaseException as exc:  # noqa: BLE001 - handed back to the test
            box["value"] = exc

    th = threading.Thread(target=run, daemon=True)
    try:
        th.start()
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and th.is_alive():  # until 20 samples are streamed
            stores = list((tmp_path / "D").glob(f"{sweep.STORE_PREFIX}*.jsonl"))
            if stores and len(stores[0].read_text().splitlines()) >= 20:
                break
            time.sleep(0.05)
        sched.kill()
        t_kill = time.monotonic()
        th.join(30)
        dt = time.monotonic() - t_kill
    finally:
        for proc in (sched, worker):
            proc.kill()
            proc.wait(10)
    assert not th.is_alive() and dt < 30
    value = box["value"]
    assert isinstance(value, AcsError), value
    assert str(value).startswith(f"--scheduler tcp://127.0.0.1:{port}: lost the scheduler (it stopped, or the "
                                 "connection to it broke); ")
    stores = list((tmp_path / "D").glob(f"{sweep.STORE_PREFIX}*.jsonl"))
    assert len(stores) == 1
    kept = [int(line.split('"sample": ')[1].split(",")[0]) for line in stores[0].read_text().splitlines()]
    assert len(kept) >= 20 and f"{len(kept)} finished samples kept in {stores[0]}" in str(value)
    real = sweep.run_chunk
    computed: list[int] = []

    def counting(name, robot, rows, settings):
        computed.extend(r["sample"] for r in rows)
        return real(name, robot, rows, settings)

    monkeypatch.setattr(sweep, "run_chunk", counting)
    resumed = run_sweep("hw7", "rrr", **kw, workers=0, resume=True)
    assert sorted(computed + kept) == list(range(200)) and not set(computed) & set(kept)
    same_rows(resumed.rows, run_sweep("hw7", "rrr", **{**kw, "out_dir": None}, workers=0).rows)


# ----------------------------------------------------------------------------- physics guards per sample


@pytest.mark.slow  # 6 samples of 2 s and a single run with 16 substeps (~6 s here)
def test_integrator_artefact_is_marked_and_a_resolved_fast_sample_stays_ok():
    """hw6 PD + g(q) at ωn = 200 rad/s, ζ = 0.05 (h = 1 ms) ends 0.66 rad away with one RK4 step per period,
    but the single run with 16 substeps diverges: the sweep marks it. ωn = 50, ζ = 1 has |λ| h > 0.2 too,
    yet 2 substeps end at the same error: it stays ok. ωn = 4 is below the rule."""
    import warnings

    import numpy as np

    from acs import sim, trajectory
    from acs.control.joint import PDGravity, decoupled_pd_gains
    from acs.experiments.scenarios import HW6_TARGETS, arm_plant

    out = run_sweep("hw6", "rrr", grids=["law=pd_g", "wn=4,50,200", "zeta=0.05,1"], t_final=2.0, workers=0)
    by = {(r["wn"], r["zeta"]): r for r in out.rows}
    art = by[(200.0, 0.05)]
    assert art["status"] == "step_too_large" and math.isnan(art["err_max"]) and art["step_omega_h"] > 0.2
    assert by[(50.0, 1.0)]["status"] == "ok" and by[(50.0, 1.0)]["step_omega_h"] > 0.2
    assert by[(50.0, 1.0)]["err_max"] < 1e-9
    assert by[(4.0, 1.0)]["status"] == "ok" and by[(4.0, 1.0)]["step_omega_h"] < 0.2
    assert by[(200.0, 1.0)]["status"] == "diverged"  # diverged on its own: not relabelled
    assert out.counts == {"samples": 6, "ok": 4, "diverged": 1, "step_too_large": 1}
    # the independent check: the single run of that sample with 16 substeps per period
    robot = sweep._robot("rrr")
    q_d = np.asarray(HW6_TARGETS["rrr"], dtype=float)
    plant, arm = arm_plant(robot)
    J = decoupled_pd_gains(robot, q_d, 1.0, armature=arm)[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = sim.simulate(plant, PDGravity(robot, 200.0**2 * J, 2 * 0.05 * 200.0 * J), q0=robot.home(),
                           reference=trajectory.step(robot.home(), q_d, 1.0), t_final=2.0, dt=1e-3, substeps=16)
    assert res.status == "diverged"


def _energy_from_logs(plant, res, b):
    """|E(T) − E(0) − W_τ(T) + D(T)| of rollout b from its logs: Plant.energy at both ends, the work of
    the held torques Σ τ_k·(q_{k+1} − q_k), and the friction loss by the trapezoidal rule."""
    import numpy as np

    q, v, tau, t = res.q[b], res.v[b], res.tau[b], res.t
    work = float(np.sum(np.einsum("ij,ij->i", tau[:-1], np.diff(q, axis=0))))
    f = plant.viscous * v + plant.coulomb * np.tanh(v / plant.coulomb_eps)
    p = np.einsum("ij,ij->i", f, v)
    loss = float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)))
    return abs(plant.energy(q[-1], v[-1]) - plant.energy(q[0], v[0]) - work + loss)


def test_batch_energy_balance_per_rollout_matches_the_logs_in_lockstep_and_per_rollout():
    """The lockstep's per-rollout energy residual (accumulated without logs) equals the balance taken from
    the logs with Plant.energy, viscous and Coulomb friction included; the per-rollout path (a BatchLoop of
    single-run laws) gives the same figures; RK4 at 1 ms balances to < 1e-5 of the energy scale, semi-implicit
    Euler at 5 ms does not (the single run's ENERGY_DRIFT_TOL tells them apart)."""
    import numpy as np

    from acs import load, sim
    from acs.batch import simulate_batch
    from acs.control import batch as cb
    from acs.control.base import Reference
    from acs.control.joint import PD

    robot = load("rrr")
    motors = sim.MotorModel(np.full(3, 1e-4), np.full(3, 50.0), np.full(3, 2e-4), np.full(3, 0.02), 1e-3)
    plant = sim.Plant(robot, motors=motors)
    assert plant.has_friction and plant.has_coulomb
    kp, kd = np.array([[400.0] * 3, [900.0] * 3, [100.0] * 3]), np.array([[40.0] * 3, [60.0] * 3, [5.0] * 3])
    q0 = np.array([[0.1, 0.5, -0.4], [0.2, 0.3, -0.2], [0.0, 0.8, -1.0]])
    ref = Reference(np.array([0.4, 0.9, -0.6]), np.zeros(3), np.zeros(3))
    kw = dict(q0=q0, reference=ref, t_final=0.6, dt=1e-3)
    lock = simulate_batch(plant, cb.BatchPD(robot, kp, kd), **kw)
    loop = simulate_batch(plant, cb.BatchLoop([PD(robot, kp[b], kd[b]) for b in range(3)]), **kw)
    assert list(lock.status) == ["ok"] * 3 and list(loop.status) == ["ok"] * 3
    for b in range(3):
        ref_b = _energy_from_logs(plant, lock, b)
        assert ref_b > 0
        np.testing.assert_allclose(lock.metrics["energy_residual"][b], ref_b, rtol=1e-6, atol=1e-13)
        np.testing.assert_allclose(loop.metrics["energy_residual"][b], _energy_from_logs(plant, loop, b),
                                   rtol=1e-6, atol=1e-13)
    np.testing.assert_allclose(loop.metrics["energy_residual_relative"], lock.metrics["energy_residual_relative"],
                               rtol=1e-3, atol=1e-12)
    assert np.all(lock.metrics["energy_residual_relative"] < 1e-5)  # 4e-8, 8e-7, 2e-8 (the stiff tanh's trapezoid)
    coarse = simulate_batch(plant, cb.BatchPD(robot, kp, kd), q0=q0, reference=ref, t_final=0.6, dt=5e-3,
                            method="euler", log=False)
    assert np.all(coarse.metrics["energy_residual_relative"] > sim.ENERGY_DRIFT_TOL)


def test_energy_balance_alone_marks_the_integrator_artefact(monkeypatch):
    """hw6 PD + g at ωn = 200 rad/s, ζ = 0.05 (the artefact of the test above): its energy balance misses by
    58 % of the run's energy scale, so with the step-size rule switched off the energy guard alone sends
    it to the re-run with substeps, which marks it; ωn = 4 balances to 1e-9 and stays ok."""
    from acs import sim

    monkeypatch.setitem(sim.STEP_FRACTION, "rk4", math.inf)
    out = run_sweep("hw6", "rrr", grids=["law=pd_g", "wn=4,200", "zeta=0.05"], t_final=2.0, workers=0)
    by = {r["wn"]: r for r in out.rows}
    assert by[200.0]["status"] == "step_too_large" and by[200.0]["energy_residual"] > 0.1
    assert by[4.0]["status"] == "ok" and by[4.0]["energy_residual"] < 1e-8
