"""Issue 9 §6 probe: signals to a running ``acs report`` (Linux, /proc).

``python benchmarks/probe_signals.py [REPEATS]``: builds a small report into out/sigprobe/report,
then, REPEATS times per case (SIGINT, SIGTERM, Ctrl-C to the process group once and twice,
SIGTERM then SIGINT, SIGKILL), starts ``acs report --quick --only hw6 hw7`` over it, signals it
once its workers are busy, and prints the exit code, the time from the signal to the exit, the
workers still alive (orphans), whether the earlier report is byte-identical and what was left.
"""
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))
from test_report import _alive, _children, _tree  # noqa: E402

ACS = [sys.executable, "-m", "acs"]
root = REPO / "out" / "sigprobe"
shutil.rmtree(root, ignore_errors=True)
root.mkdir(parents=True)
out = root / "report"
subprocess.run([*ACS, "report", "--quick", "--only", "hw3", "--no-animate", "--out", str(out)], capture_output=True,
               cwd=REPO)
before = _tree(out)
cases = [("SIGINT", [signal.SIGINT], False), ("SIGTERM", [signal.SIGTERM], False),
         ("Ctrl-C to the group", [signal.SIGINT], True),
         ("2x Ctrl-C to the group", [signal.SIGINT, signal.SIGINT], True),
         ("SIGTERM then SIGINT", [signal.SIGTERM, signal.SIGINT], False), ("SIGKILL", [signal.SIGKILL], False)]
sent = orphans = 0
worst = {}
for label, sigs, group in cases:
    for rep in range(int(sys.argv[1]) if len(sys.argv) > 1 else 4):
        proc = subprocess.Popen([*ACS, "report", "--quick", "--only", "hw6", "hw7", "--out", str(out)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=group,
                                cwd=REPO)
        proc.stdout.readline()
        while len(_children(proc.pid)) < 2:
            time.sleep(0.02)
        time.sleep(0.3 + 0.4 * rep)
        kids = _children(proc.pid)
        t0 = time.monotonic()
        for s in sigs:
            os.killpg(proc.pid, s) if group else proc.send_signal(s)
            sent += 1
            time.sleep(0.05)
        try:
            proc.communicate(timeout=20)
            dt = time.monotonic() - t0
        except subprocess.TimeoutExpired:
            dt = float("inf")
            proc.kill()
            proc.communicate()
        time.sleep(0.3)
        left = [k for k in kids if _alive(k)]
        orphans += len(left)
        unchanged = _tree(out) == before
        for k in left:
            os.kill(k, signal.SIGKILL)
        stray = [p.name for p in root.iterdir() if p.name != "report"]
        if label == "SIGKILL":
            for p in root.iterdir():
                if p.name != "report":
                    shutil.rmtree(p)
        worst[label] = max(worst.get(label, 0), dt)
        print(f"{label:24} rc={proc.returncode:4} exit {dt:.2f} s workers left {len(left)} "
              f"earlier report unchanged {unchanged} stray {stray}", flush=True)
print(f"signals sent {sent}, orphans {orphans}; slowest exit per case: "
      + ", ".join(f"{k} {v:.2f} s" for k, v in worst.items()))
