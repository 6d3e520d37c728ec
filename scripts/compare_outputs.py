"""Snapshot what every command prints as JSON, and compare two snapshots (issue 10's "same outputs").

    python scripts/compare_outputs.py snapshot out/snap/before            # every experiment on every arm
    python scripts/compare_outputs.py snapshot out/snap/after --only hw6 hw7
    python scripts/compare_outputs.py compare out/snap/before out/snap/after

``snapshot`` runs, for each registered experiment and each arm the report runs it on,
``acs NAME --robot R --json --out <dir>/out/NAME/R`` (the full run, plots on), for each experiment
``acs linear`` knows ``acs linear NAME --robot R --json``, and ``acs report --no-animate`` (its
``summary.json``: every run's metrics, comparisons, status, warnings and text). ``compare`` says
which values differ: numbers bit for bit (``--rtol`` to allow a relative difference), strings
exactly. What legitimately differs is normalised away and listed: the snapshot folder in paths, the
report's timings and versions. With ``--typed-status`` (issue 10's deliberate change) the status
fields (``status``, ``message`` at the top and in ``metrics``, the report's run ``status`` and
``error``) are set aside and printed as an old → new table, and ``metrics.json`` in ``files`` (the
scaffold now writes it for every experiment) is ignored.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

ACS = [sys.executable, "-m", "acs.cli"]
#: keys of the report's summary.json that are measurements of the machine, not results
VOLATILE = {"seconds", "cpu_seconds", "wall_seconds", "elapsed", "generated", "version", "python", "pinocchio",
            "slowest", "started", "finished", "host", "platform", "duration", "cpu"}


def _jobs(only: list[str] | None) -> list[tuple[str, list[str]]]:
    from acs import experiments
    from acs.experiments import linear

    jobs = []
    for name, exp in experiments.load_all().items():
        if only and name not in only:
            continue
        for robot in exp.robots:
            jobs.append((f"{name}__{robot}", [name, "--robot", robot, "--json"]))
    for name in linear.ANALYSES:
        if only and name not in only:
            continue
        for robot in experiments.get(name).robots:
            jobs.append((f"linear__{name}__{robot}", ["linear", name, "--robot", robot, "--json"]))
    return jobs


def snapshot(folder: Path, only: list[str] | None, workers: int, report: bool) -> int:
    (folder / "json").mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, MPLBACKEND="Agg")

    def one(job: tuple[str, list[str]]) -> tuple[str, int]:
        key, argv = job
        out = ["--out", str(folder / "out" / key)]
        p = subprocess.run([*ACS, *argv, *out], capture_output=True, text=True, env=env)
        (folder / "json" / f"{key}.json").write_text(p.stdout)
        (folder / "json" / f"{key}.rc").write_text(f"{p.returncode}\n{p.stderr}")
        return key, p.returncode

    jobs = _jobs(only)
    with ThreadPoolExecutor(workers) as pool:
        for key, rc in pool.map(one, jobs):
            print(f"{key}: exit {rc}", flush=True)
    if report:
        argv = [*ACS, "report", "--out", str(folder / "report"), "--no-animate"] + (["--only", *only] if only else [])
        rc = subprocess.run(argv, env=env).returncode
        print(f"report: exit {rc}")
    return 0


def _normalise(x: Any, root: str) -> Any:
    if isinstance(x, dict):
        return {k: _normalise(v, root) for k, v in x.items() if k not in VOLATILE}
    if isinstance(x, list):
        return [_normalise(v, root) for v in x]
    if isinstance(x, str):
        return x.replace(root, "<snap>")
    return x


def _diff(a: Any, b: Any, where: str, rtol: float, out: list[str]) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in {'after' if k not in a else 'before'}")
            else:
                _diff(a[k], b[k], f"{where}.{k}", rtol, out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: length {len(a)} → {len(b)}")
        for i, (u, v) in enumerate(zip(a, b)):
            _diff(u, v, f"{where}[{i}]", rtol, out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if a != b and not (math.isnan(a) and math.isnan(b)):
            if not (rtol and abs(a - b) <= rtol * max(abs(a), abs(b))):
                out.append(f"{where}: {a!r} → {b!r}")
    elif a != b:
        out.append(f"{where}: {str(a)[:120]!r} → {str(b)[:120]!r}")


STATUS_KEYS = ("status", "message")
#: set by --no-text: the report's printed text (its table layout changed with the one Table formatter)
SKIP_TEXT = [False]


def _set_aside_status(d: Any, where: str, statuses: dict[str, Any]) -> Any:
    """Remove the status fields of a command's payload (or a report run) into ``statuses``."""
    if not isinstance(d, dict):
        return d
    got = {k: d.pop(k) for k in STATUS_KEYS if k in d}
    m = d.get("metrics")
    if isinstance(m, dict):
        got.update({f"metrics.{k}": m.pop(k) for k in STATUS_KEYS if k in m})
    if d.get("error") and d["error"] == got.get("metrics.message"):  # the report's copy of the status message
        got["error"] = d.pop("error")
    if SKIP_TEXT[0]:
        d.pop("text", None)
    if isinstance(d.get("files"), list):
        d["files"] = [f for f in d["files"] if not str(f).endswith("metrics.json")]
    statuses[where] = got
    return d


def _load(path: Path, root: Path, typed: bool = False, statuses: dict[str, Any] | None = None) -> Any:
    text = path.read_text()
    try:
        d = _normalise(json.loads(text), str(root))
    except json.JSONDecodeError:
        return {"<not json>": text[:2000]}
    if typed and statuses is not None:
        if isinstance(d, dict) and isinstance(d.get("runs"), list):
            d["runs"] = [_set_aside_status(r, f"report {r.get('name')}/{r.get('robot')}", statuses) for r in d["runs"]]
        else:
            _set_aside_status(d, path.stem, statuses)
    return d


def compare(before: Path, after: Path, rtol: float, typed: bool = False, partial: bool = False) -> int:
    bad = 0
    s_before: dict[str, Any] = {}
    s_after: dict[str, Any] = {}
    names = sorted({p.name for p in (before / "json").glob("*.json")}
                   | {p.name for p in (after / "json").glob("*.json")})
    compared = 0
    for name in names:
        a, b = before / "json" / name, after / "json" / name
        if not a.exists() or not b.exists():
            if not partial:  # a command that vanished (or appeared) is a difference
                bad += 1
                print(f"{name}: only in {'before' if a.exists() else 'after'}")
            continue
        compared += 1
        diffs: list[str] = []
        _diff(_load(a, before, typed, s_before), _load(b, after, typed, s_after), name[:-5], rtol, diffs)
        ra, rb = (p.with_suffix(".rc").read_text().split("\n", 1)[0] for p in (a, b))
        if ra != rb:
            diffs.append(f"{name[:-5]}: exit {ra} → {rb}")
        bad += bool(diffs)
        print(f"{name[:-5]}: {'identical' if not diffs else f'{len(diffs)} differences'}")
        for d in diffs[:40]:
            print(f"    {d}")
    sa, sb = before / "report" / "summary.json", after / "report" / "summary.json"
    if sa.exists() and sb.exists():
        diffs = []
        _diff(_load(sa, before, typed, s_before), _load(sb, after, typed, s_after), "report", rtol, diffs)
        bad += bool(diffs)
        print(f"report summary.json: {'identical' if not diffs else f'{len(diffs)} differences'}")
        for d in diffs[:80]:
            print(f"    {d}")
    if typed:
        pairs: dict[str, list[str]] = {}
        for where in sorted(set(s_before) | set(s_after)):
            old = s_before.get(where, {})
            new = s_after.get(where, {})
            key = (f"{old.get('metrics.status', old.get('status', '—'))!s:.60} → "
                   f"{new.get('status', new.get('metrics.status', '—'))!s:.60}")
            pairs.setdefault(key, []).append(where)
        print("status, old → new (set aside by --typed-status):")
        for key, wheres in sorted(pairs.items()):
            print(f"    {key}: {len(wheres)} ({', '.join(wheres[:4])}{', …' if len(wheres) > 4 else ''})")
    skipped = (f" ({len(names) - compared} only on one side, not compared: --partial)"
               if partial and compared < len(names) else "")
    print(f"{compared if partial else len(names)} command outputs compared{skipped}; {bad} differ")
    return 1 if bad else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("snapshot")
    s.add_argument("folder", type=Path)
    s.add_argument("--only", nargs="+")
    s.add_argument("--jobs", type=int, default=2)
    s.add_argument("--no-report", action="store_true")
    c = sub.add_parser("compare")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    c.add_argument("--rtol", type=float, default=0.0)
    c.add_argument("--typed-status", action="store_true", help="set the status fields aside (issue 10's change)")
    c.add_argument("--partial", action="store_true", help="AFTER is a subset (--only): ignore commands missing there")
    c.add_argument("--no-text", action="store_true", help="with --typed-status: skip the report's printed text")
    args = ap.parse_args()
    if args.cmd == "snapshot":
        return snapshot(args.folder.resolve(), args.only, args.jobs, not args.no_report)
    SKIP_TEXT[0] = args.no_text
    for folder in (args.before, args.after):
        if not (folder / "json").is_dir():
            print(f"compare_outputs: error: {folder} holds no snapshot (no json/ folder); make one with "
                  "'snapshot FOLDER'", file=sys.stderr)
            return 2
    return compare(args.before.resolve(), args.after.resolve(), args.rtol, args.typed_status, args.partial)


if __name__ == "__main__":
    sys.exit(main())
