"""``acs linear EXPERIMENT --robot R``: the linear analysis of an experiment's closed loops.

Not a homework (it registers none): an experiment's registration gives its analysis
(``register(..., linear=FN)``, :data:`ANALYSES` is a view of the registry); the analysis builds the
experiment's own loops (:mod:`acs.experiments.scenarios`: its gains, set points and plants),
linearizes each at its equilibrium (:mod:`acs.linear`) and this command prints the poles, ωn, ζ, the predicted
2 % settling time and the sampled loop's largest |λ|. For seed 002's independent-joint loops it
adds the per-joint transfer functions on the motor + link model, their gain and phase margins
(continuous and sampled), Bode plots and the spread of the poles over sampled configurations.

:func:`analyse` is the library entry point (the report's hook :func:`report_section` calls it);
:func:`add_parser` / :func:`main` are the command line.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, Callable, Mapping

from .. import linear as lin
from ..errors import unknown_name
from ..io import jsonable
from ..linear import Analysis
from ..loop import largest_stable
from ..robot import Robot, load
from . import RegistryView, default_out_dir, get
from ._run import out_arg, robot_arg

#: every experiment with a linear analysis: the ``linear=`` of its registration
#: (:func:`acs.experiments.register`), in the registry's order; a view of the registry, not a second table
ANALYSES: Mapping[str, Callable[[Robot, bool], Analysis]] = RegistryView("linear")


def analyse(experiment: str, robot_name: str | None = None, *, quick: bool = False) -> Analysis:
    """The linear analysis of ``experiment``'s loops on ``robot_name`` (default the first robot of its
    registration, whose robots are the ones the report shows it for)."""
    if experiment not in ANALYSES:
        raise unknown_name("experiment for 'acs linear'", experiment, ANALYSES)
    return ANALYSES[experiment](load(robot_name or get(experiment).robots[0]), quick)


# ------------------------------------------------------------------------------ figures


def _save_figures(an: Analysis, out_dir: Path) -> list[Path]:
    """Write ``linear_poles.png`` (and for seed002_ijc ``linear_bode.png``, ``linear_pole_spread.png``)."""
    from .. import plotting

    return [plotting.save(fig, Path(out_dir) / f"{stem}.png") for stem, fig in plotting.linear_analysis(an).items()]


# ------------------------------------------------------------------------------ report hook, checks, CLI


def report_section(experiment: str, robot_name: str, out: Any = None, out_dir: Path | None = None, *,
                   quick: bool = True) -> str:
    """The report's hook: the pole table (and margins) of ``experiment`` on ``robot_name``, or "".

    With ``out`` (an :class:`~acs.experiments.Output`) the text is appended to ``out.text``, the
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
    (:func:`acs.loop.largest_stable`)."""
    return largest_stable(loop, param, tol=tol)


def check(an: Analysis, *, steps: int = 150) -> dict[str, Any]:
    """Prediction against simulation for each loop of ``an``.

    Poles: :func:`acs.linear.fit_check` (least squares on simulated ±1e-5 responses against the
    linear sampled model; the largest |Δz| and |Δs| = |ln z_fit − ln z_lin| / dt). Boundary (hw7:
    exact inverse dynamics, hw6: PD + g(q), seed002_ijc: independent joint control at its sagged
    equilibrium for each ωn): the predicted largest stable ωn at dt against the simulation
    (:func:`acs.linear.boundary_check`).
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


def main(args: Any) -> int:
    """Run ``acs linear``; returns the exit code."""
    an = analyse(args.experiment, args.robot, quick=args.quick)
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
