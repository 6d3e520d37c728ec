"""``acs linear EXPERIMENT --robot R``: the linear analysis of an experiment's closed loops.

Not a homework (it registers none): an experiment's registration gives its analysis
(``register(..., linear=FN)``, `ANALYSES` is a view of the registry); the analysis builds the
experiment's own loops ([`acs.experiments.scenarios`][acs.experiments.scenarios]: its gains, set points and plants),
linearizes each at its equilibrium ([`acs.linear`][acs.linear]) and this command prints the poles, ωn, ζ, the predicted
2 % settling time and the sampled loop's largest |λ|. For seed 002's independent-joint loops it
adds the per-joint transfer functions on the motor + link model, their gain and phase margins
(continuous and sampled), Bode plots and the spread of the poles over sampled configurations.

`analyse` is the library entry point (the report's hook `report_section` calls it);
`add_parser` / `main` are the command line.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, Callable, Mapping

from .. import linear as lin
from ..errors import InputValueError, unknown_name
from ..io import jsonable
from ..linear import Analysis
from ..loop import largest_stable
from ..robot import Robot, load
from ..user_law import add_controller_arguments, add_lock_argument
from . import RegistryView, default_out_dir, get
from . import scenarios as scn
from ._run import out_arg, robot_arg

#: every experiment with a linear analysis: the ``linear=`` of its registration
#: (`acs.experiments.register`), in the registry's order; a view of the registry, not a second table
ANALYSES: Mapping[str, Callable[[Robot, bool], Analysis]] = RegistryView("linear")


def analyse(experiment: str, robot_name: str | None = None, *, quick: bool = False,
            lock: dict[str, float] | None = None) -> Analysis:
    """The linear analysis of ``experiment``'s loops on ``robot_name`` (default the first robot of its
    registration, whose robots are the ones the report shows it for; ``lock``: joints of a URDF file
    locked at a value, as `acs.load`)."""
    if experiment not in ANALYSES:
        raise unknown_name("experiment for 'acs linear'", experiment, ANALYSES)
    return ANALYSES[experiment](load(robot_name or get(experiment).robots[0], lock=lock), quick)


# ------------------------------------------------------------------------------ figures


def _save_figures(an: Analysis, out_dir: Path) -> list[Path]:
    """Write ``linear_poles.png`` (and for seed002_ijc ``linear_bode.png``, ``linear_pole_spread.png``)."""
    from .. import plotting

    return [plotting.save(fig, Path(out_dir) / f"{stem}.png") for stem, fig in plotting.linear_analysis(an).items()]


# ------------------------------------------------------------------------------ report hook, checks, CLI


def report_section(experiment: str, robot_name: str, out: Any = None, out_dir: Path | None = None, *,
                   quick: bool = True) -> str:
    """The report's hook: the pole table (and margins) of ``experiment`` on ``robot_name``, or "".

    With ``out`` (an [`Output`][acs.experiments._run.Output]) the text is appended to ``out.text``, the
    numbers go to ``out.metrics["linear"]`` and, with ``out_dir``, the figures are written there and
    listed in ``out.files``. Never raises: a failure becomes one line of the section.
    """
    if experiment not in ANALYSES or Path(str(robot_name)).stem not in get(experiment).robots:
        return ""
    files: list[Path] = []
    try:
        an = analyse(experiment, robot_name, quick=quick)
        body, metrics = an.text(), an.metrics()
        files = _save_figures(an, out_dir) if out_dir is not None and out is not None else []
    except Exception as exc:  # noqa: BLE001 - the report shows the failure and goes on
        body, metrics = f"(linear analysis failed: {type(exc).__name__}: {exc})", {}
    section = "\n\nLinear analysis (acs linear " + experiment + f" --robot {robot_name})\n" + body
    if out is not None:
        out.text = (out.text or "") + section
        if isinstance(out.metrics, dict):
            out.metrics["linear"] = metrics
        out.files.extend(files)
    return section


def loop_boundary(loop: Any, param: str, *, tol: float = 1e-7) -> float:
    """The largest stable ``param`` of ``loop``'s sampled linearization, bisected in [1, 4/dt]
    (`acs.loop.largest_stable`)."""
    return largest_stable(loop, param, tol=tol)


def check(an: Analysis, *, steps: int = 150) -> dict[str, Any]:
    """Prediction against simulation for each loop of ``an``.

    Poles: [`acs.linear.fit_check`][acs.linear.fit_check] (least squares on simulated ±1e-5 responses against the
    linear sampled model; the largest |Δz| and |Δs| = |ln z_fit − ln z_lin| / dt). Boundary (hw7:
    exact inverse dynamics, hw6: PD + g(q), seed002_ijc: independent joint control at its sagged
    equilibrium for each ωn): the predicted largest stable ωn at dt against the simulation
    ([`acs.linear.boundary_check`][acs.linear.boundary_check]).
    """
    out: dict[str, Any] = an.fit_checks(steps=steps)
    lp = an.boundary_loop
    if lp is not None:
        out["boundary"] = lin.boundary_check(an.cases[0], lambda w: lp.controller(wn=w),
                                             equilibrium=lambda w: lp.rest(wn=w))
    return out


def add_parser(sub: Any) -> None:
    """Add the ``linear`` subcommand to the CLI's subparsers."""
    p = sub.add_parser("linear", help="poles, ωn, ζ, settling, margins of an experiment's closed loops",
                       description="Linearize an experiment's closed loops at their equilibria (acs.linear)",
                       epilog="examples:\n  acs linear hw6 --robot rrr            # the PD loops' poles, ωn, ζ\n"
                              "  acs linear hw7 --robot rpr --check    # and the poles fitted from simulated steps",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("experiment", metavar="EXPERIMENT", help=f"one of: {', '.join(ANALYSES)}")
    p.add_argument("--robot", type=robot_arg, default=None,
                   help="robot name or URDF path (default the experiment's first)")
    p.add_argument("--out", type=out_arg, default=None, help="folder of the plots (default out/linear/<exp>/<robot>)")
    p.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    p.add_argument("--quick", action="store_true", help="fewer sampled configurations for the pole spread")
    p.add_argument("--json", action="store_true", help="print the numbers as JSON")
    p.add_argument("--check", action="store_true",
                   help="also simulate: poles fitted from small-step responses (and, for hw6/hw7, the divergence "
                        "boundary on a 1 %% grid) against the linear model")
    add_lock_argument(p)
    add_controller_arguments(p)


#: the course's loop the user's law takes the place of, per experiment (``--controller``)
USER_LAW_LOOPS = {"hw6": "pd_gravity", "hw7": "nominal"}


def user_analysis(experiment: str, robot_name: str | None, controller: str, params: dict[str, str] | None = None,
                  *, lock: dict[str, float] | None = None) -> Analysis:
    """The user's law (`acs.user_law`) in the loop of ``experiment`` (hw6: PD + g(q), hw7: the exact
    inverse dynamics) linearized beside the course's law, at the set point (the law's Jacobians where it
    writes them, else central differences)."""
    from ..user_law import load_law, user_loop

    if experiment not in USER_LAW_LOOPS:
        raise InputValueError(f"--controller: acs linear takes your law on {', '.join(USER_LAW_LOOPS)}, "
                              f"not on {experiment}")
    robot = load(robot_name or get(experiment).robots[0], lock=lock)
    loops = scn.hw6_loops(robot) if experiment == "hw6" else scn.hw7_loops(robot)
    course = loops[USER_LAW_LOOPS[experiment]]
    law = load_law(controller)
    lp = user_loop(course, law, params)
    an = Analysis(experiment, robot.name)
    an.add_loop(lp, "at the set point (the residual says how far from rest that is)")
    an.add_loop(course)
    given = ", ".join(f"{k} = {v!r}" for k, v in lp.params.items()) or "no parameters"
    an.notes.append(f"your law {law.label} ({given}) in the loop {course.name!r}: {course.note}")
    return an


def main(args: Any) -> int:
    """Run ``acs linear``; returns the exit code."""
    from ..user_law import parse_lock, parse_pairs

    lock = parse_lock(getattr(args, "lock", None))
    params = parse_pairs(getattr(args, "param", None), "--param")
    if params and getattr(args, "controller", None) is None:
        raise InputValueError("--param: sets a parameter of --controller's law; give --controller FILE.py:NAME")
    if getattr(args, "controller", None) is not None:
        an = user_analysis(args.experiment, args.robot, args.controller, params, lock=lock)
    else:
        an = analyse(args.experiment, args.robot, quick=args.quick, lock=lock)
    checks = check(an) if getattr(args, "check", False) else {}
    files = [] if args.no_plots else _save_figures(an, args.out or default_out_dir(f"linear/{an.experiment}", an.robot))
    if args.json:
        print(json.dumps(jsonable({"experiment": an.experiment, "robot": an.robot, "metrics": an.metrics(),
                                   "check": checks, "files": files}), indent=2))
        return 0
    print(f"== linear {an.experiment} ({an.robot})")
    print(an.text())
    if checks:
        print("\n" + lin.check_text(checks))
    for f in files:
        print(f"wrote {f}")
    return 0
