"""Probe: how long ``acs sweep`` takes to give up, in one line, on a scheduler that cannot work.

``python benchmarks/probe_sweep_hangs.py [--stall S]``: runs ``acs sweep hw7`` (40 samples, chunks of 4)
against, in turn, a server on 127.0.0.1 that accepts and never answers, one that sends junk, a real
``dask scheduler`` without workers, the same with one healthy worker, with that worker frozen by SIGSTOP,
and with the scheduler killed (SIGKILL) mid-sweep; prints each case's exit code, the seconds from the start (or from
the kill) to the exit, and the last line of stderr. Default timeouts unless ``--stall`` is given.
"""
import argparse
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(REPO), "MPLBACKEND": "Agg"}
DASK = str(Path(sys.executable).with_name("dask"))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def fake(send: bytes | None) -> tuple[socket.socket, int]:
    srv = socket.create_server(("127.0.0.1", 0))
    conns = []

    def serve() -> None:
        while True:
            try:
                c, _ = srv.accept()
            except OSError:
                return
            conns.append(c)
            if send:
                c.sendall(send)

    threading.Thread(target=serve, daemon=True).start()
    return srv, srv.getsockname()[1]


def sweep(port: int, out: Path, extra: list[str]) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "acs", "sweep", "hw7", "--grid", "b_scale=0.1:2:40", "--quick",
                             "--t-final", "1", "--chunk-size", "4", "--no-plots", "--out", str(out),
                             "--scheduler", f"tcp://127.0.0.1:{port}", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)


def report(label: str, proc: subprocess.Popen, t0: float) -> None:
    _, err = proc.communicate(timeout=900)
    last = err.strip().splitlines()[-1] if err.strip() else ""
    print(f"{label:34} rc={proc.returncode} {time.monotonic() - t0:6.1f} s  {last[:150]}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--stall", type=float, default=None, help="--stall-timeout for the frozen-worker case")
    args = ap.parse_args()
    root = Path(tempfile.mkdtemp(prefix="acs-hang-probe-"))
    try:
        for label, payload in (("silent server", None), ("server sending junk", b"\xff" * 64)):
            srv, port = fake(payload)
            t0 = time.monotonic()
            report(label, sweep(port, root / label.replace(" ", "_"), []), t0)
            srv.close()
        port = free_port()
        sched = subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV)
        time.sleep(4)
        t0 = time.monotonic()
        report("scheduler without workers", sweep(port, root / "noworker", []), t0)
        worker = subprocess.Popen([DASK, "worker", f"tcp://127.0.0.1:{port}", "--nthreads", "1", "--no-dashboard",
                                   "--host", "127.0.0.1"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                  env=ENV)
        t0 = time.monotonic()
        report("healthy (one worker)", sweep(port, root / "healthy", ["--connect-timeout", "60"]), t0)
        kids = [int(c) for task in Path(f"/proc/{worker.pid}/task").iterdir()
                for c in (task / "children").read_text().split()]
        frozen = [worker.pid, *kids]
        for pid in frozen:
            os.kill(pid, signal.SIGSTOP)
        t0 = time.monotonic()
        stall = ["--stall-timeout", str(args.stall)] if args.stall else []
        report("one worker frozen (SIGSTOP)", sweep(port, root / "frozen", stall), t0)
        for pid in frozen:
            os.kill(pid, signal.SIGCONT)
        out = root / "killed"
        proc = sweep(port, out, [])
        while not list(out.glob("samples-partial-*.jsonl")) or \
                len(next(out.glob("samples-partial-*.jsonl")).read_text().splitlines()) < 12:
            time.sleep(0.05)
        sched.kill()
        t0 = time.monotonic()
        report("scheduler killed mid-sweep", proc, t0)
        worker.kill()
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
