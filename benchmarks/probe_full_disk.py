"""Issue 9 §7 probe: real full disks (needs root: it mounts a tmpfs of each size on /tmp/acs-full-disk).

``sudo python benchmarks/probe_full_disk.py``: runs hw6, hw12 (with --animate), ident and a small
report into a tmpfs of 16 KB … 4 MB (the report over an earlier one that fits) and checks that the
exit is 2 with one error line when the disk filled up, that every file left is complete (PNG
decodes, JSON parses, HTML ends with </html>, NPZ loads), that no temporary file is left and that
the earlier report is byte-identical.
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

ACS = str(Path(sys.executable).with_name("acs"))
MNT = Path("/tmp/acs-full-disk")
def complete(p: Path) -> bool:
    s = p.suffix
    try:
        if s == ".png":
            from PIL import Image
            with Image.open(p) as im:
                im.load()
            return True
        if s == ".json":
            json.loads(p.read_text())
            return True
        if s == ".html":
            return p.read_text().rstrip().endswith("</html>")
        if s == ".js":
            from acs import viz
            return p.stat().st_size == len(viz.meshcat_js().encode())
        if s == ".npz":
            np.load(p)
            return True
        return True
    except Exception:
        return False
def mount(size):
    subprocess.run(["umount", str(MNT)], capture_output=True)
    MNT.mkdir(exist_ok=True)
    subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(MNT)], check=True)
def tree(d):
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}
runs = truncated = strays = bad_exit = 0
lines = []
cmds = [["hw6", "--quick", "--animate", "--out", str(MNT / "hw6")],
        ["hw12", "--quick", "--animate", "--out", str(MNT / "hw12")],
        ["ident", "--quick", "--out", str(MNT / "ident")],
        ["report", "--quick", "--only", "hw3", "hw6", "--out", str(MNT / "rep")]]
for size in ["16k", "128k", "512k", "1m", "2m", "3m", "4m"]:
    for cmd in cmds:
        mount(size)
        earlier = None
        if cmd[0] == "report":  # an earlier small report that fits, when it does
            subprocess.run([ACS, "report", "--quick", "--only", "hw3", "--no-animate", "--out", str(MNT / "rep")],
                           capture_output=True, text=True)
            earlier = tree(MNT / "rep") if (MNT / "rep" / "index.html").is_file() else None
        proc = subprocess.run([ACS, *cmd], capture_output=True, text=True, timeout=600)
        runs += 1
        files = [p for p in MNT.rglob("*") if p.is_file()]
        bad = [str(p) for p in files if not complete(p)]
        tmp = [str(p) for p in MNT.rglob("*") if ".tmp-" in p.name or ".old-" in p.name]
        errs = [l for l in proc.stderr.splitlines() if l.startswith("acs: error")]
        full = "no space left on device" in proc.stderr
        ok_exit = (proc.returncode == 2 and len(errs) == 1) if full else proc.returncode in (0, 1)
        kept = ("" if earlier is None
                else f" earlier report kept: {tree(MNT / 'rep') == earlier if full else 'replaced'}")
        truncated += len(bad)
        strays += len(tmp)
        bad_exit += not ok_exit
        lines.append(f"{size:>5} acs {cmd[0]:7} rc={proc.returncode} full={full} files={len(files)} "
                     f"truncated={len(bad)} "
                     f"temp left={len(tmp)}{kept} | {(errs or [''])[0][:110]}")
        if "internal error" in proc.stderr or "Traceback" in proc.stderr:
            lines.append("   !! " + proc.stderr[-300:])
subprocess.run(["umount", str(MNT)], capture_output=True)
print("\n".join(lines))
print(f"disk-full probe: {runs} runs, {truncated} truncated files, {strays} temporary files left, "
      f"{bad_exit} wrong exits")
