"""TEMPORARY (issue 10): the helpers ``interaction.py`` and ``linear.py`` still import from
``task_control`` (through its module ``__getattr__``) until their ports are merged. Every name here
is a thin adapter over its new home — delete this module and ``task_control.__getattr__`` then:

* ``scenario(robot, opts)`` → ``scenarios.task_overrides(robot, scenarios.task_scenario(robot), ...)``
* ``target_of(robot, sc, opts, rows, warn)`` / ``check_target`` → ``scenarios.task_target`` /
  ``acs.control.task.check_task_target``
* ``settling_time``, ``settling_text``, ``second_order_response``, ``table`` → ``_run`` (``Table``)
* ``collect_warnings``, ``status_of``, ``write_plots``, ``robot_of``, ``extra`` → the scaffold (``Run``)
* ``vec``, ``pose_of``, ``apparent_inertia``, ``irb_seed_start``, ``IRB_SEED_*``, ``SEED002_*`` → ``scenarios``
* ``joint_wrench`` → ``acs.plotting.joint_wrench_torques`` (``acs.dynamics.joint_wrench_torques`` after h1)
"""
from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any, Sequence

from numpy.typing import NDArray

from ..robot import Robot, load
from . import Options, Output
from ._run import Table, second_order_response, settling_text, settling_time  # noqa: F401
from .scenarios import (  # noqa: F401
    IRB_SEED_GOAL,
    IRB_SEED_START,
    SEED002_WN,
    SEED002_ZETA,
    Scenario,
    apparent_inertia,
    irb_seed_start,
    pose_of,
    task_overrides,
    task_scenario,
    task_target,
    vec,
)


def table(headers: Sequence[str], rows: Sequence[Sequence[Any]], *, fmt: str = "{:.6g}") -> str:
    return Table.from_rows(headers, rows, fmt=fmt).text()


def scenario(robot: Robot, opts: Options) -> Scenario:
    return task_overrides(robot, task_scenario(robot), q=opts.q, task=opts.extra.get("task"),
                          target=opts.extra.get("target"), quick=opts.quick, t_final=opts.extra.get("t_final"))


def target_of(robot: Robot, sc: Scenario, opts: Options, rows: Sequence[int], warn: list[str]) -> tuple[Any, Any]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        x_d, q_t = task_target(robot, sc, rows, opts.extra.get("target"))
    for w in caught:
        warn.append(str(w.message))
        warnings.warn(str(w.message), UserWarning, stacklevel=2)
    return x_d, q_t


def joint_wrench(robot: Robot, Q: NDArray, W: NDArray) -> NDArray:
    from .. import plotting

    return plotting.joint_wrench_torques(robot, Q, W)


def write_plots(out: Output, opts: Options, res: Any, robot: Robot, tag: str, title: str, rows: Sequence[int], *,
                wrench: bool = False) -> None:
    if not opts.plots or opts.out_dir is None:
        return
    from .. import plotting as _p

    d = Path(opts.out_dir)
    fig = _p.task_tracking(res, rows=rows, title=_p.run_title(out.name, robot.name, title))
    out.files.append(_p.save(fig, d / f"{tag}_task.png"))
    if wrench:
        wt = _p.run_title(out.name, robot.name, f"{title}: contact wrench")
        out.files.append(_p.save(_p.wrench(res, robot=robot, title=wt), d / f"{tag}_wrench.png"))


def collect_warnings(out: Output, caught: list) -> None:
    seen: set[str] = set()
    for w in caught:
        msg = str(w.message)
        if msg in seen:
            continue
        seen.add(msg)
        if msg not in out.warnings:
            out.warnings.append(msg)
        warnings.warn(msg, w.category if issubclass(w.category, UserWarning) else UserWarning, stacklevel=3)


def robot_of(robot_name: str) -> Robot:
    return load(robot_name)


def extra(opts: Options, key: str, default: Any = None) -> Any:
    v = opts.extra.get(key)
    return default if v is None else v


def status_of(results: dict[str, Any]) -> str:
    bad = [k for k, r in results.items() if getattr(r, "status", "ok") != "ok"]
    return "ok" if not bad else "diverged: " + ", ".join(f"{k} ({results[k].message})" for k in bad)


__all__ = ["IRB_SEED_GOAL", "IRB_SEED_START", "SEED002_WN", "SEED002_ZETA", "Scenario", "apparent_inertia",
           "collect_warnings", "extra", "irb_seed_start", "joint_wrench", "pose_of", "robot_of", "scenario",
           "second_order_response", "settling_text", "settling_time", "status_of", "table", "target_of", "vec",
           "write_plots"]
