"""Many closed loops at once: acs.batch.simulate_batch against single runs, MuJoCo and the C++ floor.

Not a test: ``python benchmarks/batch_speed.py`` (``--quick``, ``--json``, ``--markdown``). Every case is
sim_speed.py's closed loop — 1 kHz control, classical RK4 at 1 ms, the torque held over each step,
tracking a 2 s quintic — PD + g(q) or joint-space inverse dynamics on the IRB1600 and the UR5, for
B ∈ {1, 16, 256, 4096} rollouts (initial states perturbed by 1 mrad per rollout) and 1 or 2 threads:

``acs batch``        :func:`acs.batch.simulate_batch` with :class:`~acs.control.batch.BatchPDGravity` /
                     :class:`~acs.control.batch.BatchInverseDynamics`, ``log=False`` (final state and the
                     online metrics: final error, settling time, peak torque, overshoot — what a sweep keeps).
``C++ floor``        the Pinocchio calls of those steps alone, on the same (n, B) arrays: four
                     ``pin.abaInParallel`` + the controller's ``pin.rneaInParallel`` per control period.
``MuJoCo batch``     MuJoCo's batch path: ``mujoco.rollout.rollout(nstep=1)`` over the B states each control
                     period (τ through ``qfrc_applied``, threads = its MjData count, a persistent pool), the
                     controller vectorized in numpy with MuJoCo's own dynamics: g(q) or ``M y + bias`` from
                     ``mj_inverse`` per rollout (MuJoCo has no batched inverse dynamics; the call is ≈ 3 µs).
``acs single``, ``bare loop``, ``MuJoCo + Py ctrl``   one rollout after the other (their cost per
                     rollout-step does not depend on B): :func:`acs.sim.simulate`, sim_speed.py's bare
                     Python loop on ``pin.aba``, and MuJoCo's ``mj_step`` with the Python controller.

Times are CPU µs per rollout-step (``time.process_time``: all threads of the process; the machine is
shared) and, for the thread scaling, wall-clock µs per rollout-step. The ``--json`` line carries the
target ratios; the load average (``os.getloadavg``) is printed: with load above the core count the
wall-clock ratios (threads, workers) are not fair measurements.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

# OpenMP threads that spin while waiting cost 10× on a shared machine (measured: 2 threads, B = 256,
# load 8 on 2 cores: 70 µs instead of 7.5 µs per rollout-step); set before Pinocchio loads libgomp
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sim_speed import DT, STARTS, gains, mujoco_model, run_acs, run_bare_matrix, run_mujoco  # noqa: E402

from acs import trajectory as tr  # noqa: E402
from acs.batch import simulate_batch  # noqa: E402
from acs.control.batch import BatchInverseDynamics, BatchPDGravity  # noqa: E402
from acs.robot import load  # noqa: E402
from acs.sim import Plant  # noqa: E402


def _timed(fn):
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn()
    return time.process_time() - c0, time.perf_counter() - w0, out


def _starts(robot_name: str, B: int):
    q0, qf = STARTS[robot_name]
    rng = np.random.default_rng(B)
    Q0 = q0[None, :] + 1e-3 * rng.standard_normal((B, q0.size))
    Q0[0] = q0
    return Q0, tr.quintic(q0, qf, 2.0)


def acs_batch(robot, law, B, threads, steps):
    Q0, traj = _starts(robot.name, B)
    kp, kd = gains(robot, law, STARTS[robot.name][0])
    ctl = BatchPDGravity(robot, kp, kd) if law == "pd_g" else BatchInverseDynamics(robot, kp, kd)
    plant = Plant(robot, joint_friction=False)
    cpu, wall, res = _timed(lambda: simulate_batch(plant, ctl, q0=Q0, reference=traj, t_final=steps * DT, dt=DT,
                                                   threads=threads, log=False))
    if not res.ok.all():
        raise RuntimeError("a benchmark rollout diverged")
    return cpu, wall, res.final_q


def floor(robot, law, B, threads, steps):
    """The step's Pinocchio calls alone: 4 abaInParallel + the controller's rneaInParallel."""
    n = robot.nv
    Q0, _ = _starts(robot.name, B)
    pool = pin.ModelPool(robot.model, threads)
    q = np.asfortranarray(Q0.T)
    v = np.zeros((n, B), order="F")
    tau = np.zeros((n, B), order="F")
    a = np.zeros((n, B), order="F")
    out = np.zeros((n, B), order="F")
    z = np.zeros((n, B), order="F")
    aba, rnea = pin.abaInParallel, pin.rneaInParallel

    def run():
        for _ in range(steps):
            rnea(threads, pool, q, z if law == "pd_g" else v, z, out)
            for _ in range(4):
                aba(threads, pool, q, v, tau, a)

    cpu, wall, _ = _timed(run)
    return cpu, wall


def mujoco_batch(robot, law, B, threads, steps, m):
    import mujoco
    from mujoco import rollout

    n = robot.nv
    Q0, traj = _starts(robot.name, B)
    kp, kd = gains(robot, law, STARTS[robot.name][0])
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    ns = mujoco.mj_stateSize(m, spec)
    state = np.zeros((B, ns))
    state[:, 1:1 + n] = Q0
    datas = [mujoco.MjData(m) for _ in range(threads)]
    d = mujoco.MjData(m)
    tau = np.zeros((B, 1, n))
    out = np.zeros((B, 1, ns))
    ctrl_spec = mujoco.mjtState.mjSTATE_QFRC_APPLIED
    inverse = mujoco.mj_inverse

    def run():
        st = state
        for k in range(steps):
            ref = traj(k * DT)
            qb = st[:, 1:1 + n]
            vb = st[:, 1 + n:1 + 2 * n]
            e, de = ref.q - qb, ref.v - vb
            if law == "pd_g":
                fb = kp * e + kd * de
                for b in range(B):  # g(q) from MuJoCo: inverse dynamics at q̇ = q̈ = 0
                    d.qpos[:] = qb[b]
                    d.qvel[:] = 0.0
                    d.qacc[:] = 0.0
                    inverse(m, d)
                    tau[b, 0] = fb[b] + d.qfrc_inverse
            else:
                y = ref.a + kd * de + kp * e
                for b in range(B):  # M(q) y + bias(q, q̇)
                    d.qpos[:] = qb[b]
                    d.qvel[:] = vb[b]
                    d.qacc[:] = y[b]
                    inverse(m, d)
                    tau[b, 0] = d.qfrc_inverse
            rollout.rollout(m, datas, st, tau, control_spec=ctrl_spec, nstep=1, state=out, persistent_pool=True)
            st = out[:, 0].copy()
        return st

    cpu, wall, st = _timed(run)
    return cpu, wall, st[:, 1:1 + n]


def single_rows(robot, law, T, m):
    """Per rollout-step costs of the one-at-a-time implementations (B-independent)."""
    q0, qf = STARTS[robot.name]
    traj = tr.quintic(q0, qf, 2.0)
    steps = int(round(T / DT))
    out = {}
    out["acs single"] = min(run_acs(robot, law, traj, q0, T, minimal=False)[0] for _ in range(2)) / steps
    out["bare loop"] = min(run_bare_matrix(robot, law, traj, q0, T)[0] for _ in range(2)) / steps
    if m is not None:
        out["MuJoCo + Py ctrl"] = min(run_mujoco(robot, law, traj, q0, T, m)[0] for _ in range(2)) / steps
    return {k: v * 1e6 for k, v in out.items()}


def sweep_scaling(samples: int, quick: bool) -> dict:
    """Wall time of one hw7 sweep of ``samples`` rollouts through a 1- and a 2-worker LocalCluster."""
    from acs.sweep import run_sweep

    side = int(round(math.sqrt(samples)))
    kw = dict(grids=[f"b_scale=0.3:1.5:{side}", f"n_scale=0:1.5:{side}"], quick=True, t_final=0.2 if quick else 0.5,
              chunk_size=250)
    out = {}
    for w in (1, 2):
        c0 = time.perf_counter()
        res = run_sweep("hw7", "rrr", workers=w, **kw)
        out[w] = {"wall_s": time.perf_counter() - c0, "inside_s": res.elapsed, "startup_s": res.startup_s,
                  "compute_s": res.elapsed - res.startup_s, "samples": len(res.rows)}
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="fewer steps, UR5 only, B up to 256 (a few minutes less)")
    p.add_argument("--robots", nargs="+", default=None)
    p.add_argument("--batches", type=int, nargs="+", default=None, help="B values (default 1 16 256 4096)")
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--rollout-steps", type=int, default=None,
                   help="rollout-steps per measurement (steps = this / B, at least 20)")
    p.add_argument("--sweep-samples", type=int, default=None, help="rollouts of the LocalCluster sweep (0: skip)")
    p.add_argument("--markdown", action="store_true")
    p.add_argument("--json", action="store_true", help="also print one JSON line with the target ratios")
    args = p.parse_args(argv)
    quick = args.quick
    robots = args.robots or (["ur5"] if quick else ["irb1600", "ur5"])
    batches = args.batches or ([1, 16, 256, 1024] if quick else [1, 16, 256, 4096])
    budget = args.rollout_steps or (20_000 if quick else 200_000)
    sweep_n = args.sweep_samples if args.sweep_samples is not None else (2500 if quick else 10_000)
    load0 = os.getloadavg()
    try:
        import mujoco  # noqa: F401

        have_mj = True
    except ImportError:
        have_mj = False
    rows, singles, ratios = [], {}, {}
    for robot_name in robots:
        robot = load(robot_name)
        m = mujoco_model(robot) if have_mj else None
        for law in ("pd_g", "inverse_dynamics"):
            label = f"{robot_name} {'PD+g' if law == 'pd_g' else 'inv. dyn.'}"
            singles[label] = single_rows(robot, law, 0.3 if quick else 1.0, m)
            for B in batches:
                steps = min(2000, max(20, budget // B))
                for th in args.threads:
                    rs = B * steps
                    c, w, qa = acs_batch(robot, law, B, th, steps)
                    fc, fw = floor(robot, law, B, th, steps)
                    row = {"case": label, "B": B, "threads": th, "acs_cpu": c / rs * 1e6, "acs_wall": w / rs * 1e6,
                           "floor_cpu": fc / rs * 1e6, "floor_wall": fw / rs * 1e6}
                    if m is not None:
                        mc, mw, qm = mujoco_batch(robot, law, B, th, steps, m)
                        row.update({"mj_cpu": mc / rs * 1e6, "mj_wall": mw / rs * 1e6,
                                    "dq_mj": float(np.abs(qm - qa).max())})
                    rows.append(row)
                    mj = f", MuJoCo batch {row['mj_cpu']:.2f}" if m is not None else ""
                    print(f"  {label:18} B={B:5d} threads={th}: acs {row['acs_cpu']:.2f} µs, "
                          f"floor {row['floor_cpu']:.2f}{mj}", file=sys.stderr, flush=True)
    sweep = sweep_scaling(sweep_n, quick) if sweep_n else None
    load1 = os.getloadavg()

    # the table
    hdr = ["case", "B", "thr", "acs batch", "wall", "C++ floor", "acs/floor", "MuJoCo batch", "acs/MJ batch",
           "acs single", "bare loop", "MuJoCo + Py ctrl", "acs/MJ+Py", "Δq MJ [rad]"]
    lines = []
    for r in rows:
        s = singles[r["case"]]
        mjpy = s.get("MuJoCo + Py ctrl")
        vals = [r["case"], str(r["B"]), str(r["threads"]), f"{r['acs_cpu']:.2f}", f"{r['acs_wall']:.2f}",
                f"{r['floor_cpu']:.2f}", f"{r['acs_cpu'] / r['floor_cpu']:.2f}",
                f"{r['mj_cpu']:.2f}" if "mj_cpu" in r else "—",
                f"{r['acs_cpu'] / r['mj_cpu']:.2f}" if "mj_cpu" in r else "—",
                f"{s['acs single']:.1f}", f"{s['bare loop']:.1f}", f"{mjpy:.1f}" if mjpy else "—",
                f"{r['acs_cpu'] / mjpy:.2f}" if mjpy else "—", f"{r['dq_mj']:.1e}" if "dq_mj" in r else "—"]
        lines.append(vals)
    if args.markdown:
        print("| " + " | ".join(hdr) + " |")
        print("|" + "---|" * len(hdr))
        for v in lines:
            print("| " + " | ".join(v) + " |")
    else:
        widths = [max(len(h), *(len(v[i]) for v in lines)) for i, h in enumerate(hdr)]
        print("  ".join(h.rjust(w) for h, w in zip(hdr, widths)))
        for v in lines:
            print("  ".join(x.rjust(w) for x, w in zip(v, widths)))
    print()
    print("CPU µs per rollout-step (process_time, all threads) unless 'wall'; 1 kHz RK4 closed loop, "
          f"{budget} rollout-steps per measurement (≥ 20 steps). acs single / bare loop / MuJoCo + Py ctrl: one "
          "rollout after the other (B-independent). Δq MJ: final q of MuJoCo's batch path minus acs batch.")

    # ratios
    def pick(B, th, key):
        vals = [r[key] for r in rows if r["B"] == B and r["threads"] == th and key in r]
        return vals

    at = 256 if 256 in batches else max(batches)
    acs1 = {r["case"]: r for r in rows if r["B"] == at and r["threads"] == 1}
    ratios["B"] = at
    ratios["acs_over_mujoco_python_ctrl"] = max(r["acs_cpu"] / singles[c]["MuJoCo + Py ctrl"] for c, r in acs1.items()
                                                if "MuJoCo + Py ctrl" in singles[c]) if have_mj else None
    ratios["acs_over_floor"] = max(r["acs_cpu"] / r["floor_cpu"] for r in acs1.values())
    ratios["acs_over_mujoco_batch"] = max(r["acs_cpu"] / r["mj_cpu"] for r in acs1.values()) if have_mj else None
    big = max(batches)
    if 1 in args.threads and 2 in args.threads:
        sp = []
        for c in {r["case"] for r in rows}:
            r1 = [r for r in rows if r["case"] == c and r["B"] == big and r["threads"] == 1]
            r2 = [r for r in rows if r["case"] == c and r["B"] == big and r["threads"] == 2]
            if r1 and r2:
                sp.append(r1[0]["acs_wall"] / r2[0]["acs_wall"])
        ratios[f"threads2_speedup_wall_B{big}"] = min(sp) if sp else None
    if sweep:
        ratios["sweep_samples"] = sweep[1]["samples"]
        ratios["sweep_workers2_speedup_wall"] = sweep[1]["inside_s"] / sweep[2]["inside_s"]
        ratios["sweep_workers2_speedup_compute"] = sweep[1]["compute_s"] / sweep[2]["compute_s"]
        ratios["sweep_wall_s"] = {str(k): round(v["inside_s"], 2) for k, v in sweep.items()}
        ratios["sweep_startup_s"] = {str(k): round(v["startup_s"], 2) for k, v in sweep.items()}
    ratios["loadavg_start"] = [round(x, 2) for x in load0]
    ratios["loadavg_end"] = [round(x, 2) for x in load1]
    ratios["cores"] = os.cpu_count()
    print()
    targets = [("acs ≤ 0.5× MuJoCo + Python controller (B = %d, 1 thread)" % at,
                ratios["acs_over_mujoco_python_ctrl"], 0.5, "le"),
               ("acs ≤ 1.5× the C++ floor", ratios["acs_over_floor"], 1.5, "le"),
               ("acs ahead of MuJoCo's batch path", ratios["acs_over_mujoco_batch"], 1.0, "lt"),
               (f"2 threads ≥ 1.7× 1 thread (wall, B = {big})", ratios.get(f"threads2_speedup_wall_B{big}"), 1.7, "ge"),
               (f"{ratios.get('sweep_samples', 0)}-rollout sweep, 2 workers ≥ 1.6× 1 worker (wall)",
                ratios.get("sweep_workers2_speedup_wall"), 1.6, "ge")]
    for label, val, lim, op in targets:
        if val is None:
            print(f"  {label}: not measured")
            continue
        ok = val <= lim if op == "le" else (val < lim if op == "lt" else val >= lim)
        print(f"  {label}: {val:.2f} — {'met' if ok else 'NOT met'}")
    print(f"load average {load0[0]:.2f} / {load0[1]:.2f} / {load0[2]:.2f} at the start, {load1[0]:.2f} at the end, "
          f"{os.cpu_count()} cores: wall-clock ratios (threads, workers) are fair only on an idle machine")
    if sweep:
        print(f"sweep: hw7 rrr, {sweep[1]['samples']} rollouts: 1 worker {sweep[1]['inside_s']:.2f} s, "
              f"2 workers {sweep[2]['inside_s']:.2f} s (LocalCluster start included: {sweep[1]['startup_s']:.2f} s / "
              f"{sweep[2]['startup_s']:.2f} s; without it {sweep[1]['compute_s']:.2f} s / "
              f"{sweep[2]['compute_s']:.2f} s, "
              f"{sweep[1]['compute_s'] / sweep[2]['compute_s']:.2f}×)")
    import platform

    print(f"python {platform.python_version()}, pinocchio {pin.__version__}, numpy {np.__version__}"
          + (f", mujoco {__import__('mujoco').__version__}" if have_mj else ""))
    if args.json:
        print(json.dumps({k: (round(v, 4) if isinstance(v, float) else v) for k, v in ratios.items()}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
