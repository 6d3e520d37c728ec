"""The ``acs`` command: one subcommand per registered experiment, plus ``list`` and ``report``.

Every :class:`~acs.errors.AcsError` (and a few OS errors a user can cause) ends in one line
on stderr and exit code 2; warnings are printed as one line each.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .errors import AcsError, as_vector


def _jsonable(x: Any) -> Any:
    from .experiments import jsonable

    return jsonable(x)


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line (and exit code 2)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"acs: error: {message} (see '{self.prog} --help')\n")


def _add_common(p: argparse.ArgumentParser, exp) -> None:
    robots = ", ".join(exp.robots)
    p.add_argument("--robot", default=None, help=f"robot name or URDF path (report runs: {robots})")
    p.add_argument("--q", type=float, nargs="+", default=None, metavar="Q", help="a joint configuration [rad, m]")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON instead of tables")
    p.add_argument("--symbolic", action="store_true", help="print symbolic closed forms where available")
    p.add_argument("--out", type=Path, default=None, help="output folder (default out/<homework>/<robot>)")
    p.add_argument("--quick", action="store_true", help="a shortened run (smoke test)")
    p.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    p.add_argument("--animate", action="store_true", help="write a self-contained meshcat HTML animation")
    p.add_argument("--live", action="store_true", help="serve the animation with meshcat until Ctrl-C")
    for arg in exp.arguments:
        p.add_argument(*arg.flags, **arg.kwargs)


def build_parser() -> argparse.ArgumentParser:
    from . import experiments

    parser = _Parser(prog="acs", description="Dynamics and control of robot manipulators: "
                                     "the Advanced Control Systems homeworks, computed and verified.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.add_parser("list", help="list the homeworks and studies")
    rep = sub.add_parser("report", help="run everything and write the HTML report (the main job)")
    rep.add_argument("--out", type=Path, default=Path("out/report"), help="report folder")
    rep.add_argument("--docs", action="store_true", help="also refresh the figures and tables of docs/")
    rep.add_argument("--quick", action="store_true", help="shortened runs (smoke test)")
    rep.add_argument("--only", nargs="+", default=None, help="only these homeworks")
    rep.add_argument("--no-animate", action="store_true", help="skip the meshcat pages")
    from . import sweep as _sweep  # `acs sweep` (Dask is imported only when a sweep asks for it)

    _sweep.add_parser(sub)
    for name, exp in experiments.load_all().items():
        p = sub.add_parser(name, help=exp.title, description=exp.title)
        _add_common(p, exp)
    return parser


def _tracked_options_class() -> type:
    from . import experiments

    class Tracked(experiments.Options):
        """Options that remember whether the experiment looked at ``q`` (to warn about an ignored ``--q``)."""

        q_was_read: bool = False

        def __getattribute__(self, name: str) -> Any:
            if name == "q":
                object.__setattr__(self, "q_was_read", True)
            return super().__getattribute__(name)

    return Tracked


def _run_experiment(args: argparse.Namespace) -> int:
    from . import experiments

    exp = experiments.get(args.command)
    common = {"command", "robot", "q", "json", "symbolic", "out", "quick", "no_plots", "animate", "live"}
    extra = {k: v for k, v in vars(args).items() if k not in common}
    robot = args.robot or exp.default_robot or exp.robots[0]
    if args.q is not None:  # NaN or infinity is wrong for every experiment, whatever its robot
        as_vector(args.q, len(args.q), "--q")
    opts = _tracked_options_class()(q=args.q, symbolic=args.symbolic,
                                    out_dir=args.out or experiments.default_out_dir(exp.name, robot),
                                    quick=args.quick, animate=args.animate, live=args.live,
                                    plots=not args.no_plots, extra=extra)
    out = exp.run(robot, opts)
    if args.q is not None and not opts.q_was_read:
        warnings.warn(f"--q is not used by {exp.name} (it runs its own configurations); ignored")
    scenes = _animations(out, opts) if (args.animate or args.live) else {}
    if args.json:
        payload = {"experiment": out.name, "robot": out.robot, "metrics": out.metrics,
                   "comparisons": [{"quantity": c.quantity, "acs": c.acs, "published": c.published,
                                    "deviation": c.deviation, "reason": c.reason} for c in out.comparisons],
                   "files": out.files, "warnings": out.warnings}
        print(json.dumps(_jsonable(payload), indent=2))
    else:
        if out.title:
            print(f"== {out.name} ({out.robot}): {out.title}")
        if out.text:
            print(out.text.rstrip())
        for f in out.files:
            print(f"wrote {f}")
    status = out.metrics.get("status", "ok") if isinstance(out.metrics, dict) else "ok"
    if args.live and scenes:
        _serve_live(scenes)
    if status not in ("ok", None):
        message = out.metrics.get("message") if isinstance(out.metrics, dict) else None
        print(f"acs: {out.name}: {status}" + (f": {message}" if message else ""), file=sys.stderr)
        return 1
    return 0


#: most scenes ``--live`` serves (one local port each)
MAX_LIVE_SCENES = 12


def _animations(out: Any, opts: Any) -> dict:
    """Scenes of ``out.results``: a Result animates, a configuration ``q`` (``results["pose"] = q``) stands still.

    An experiment without either (hw1–hw5) shows the arm at ``--q`` (or its home pose). With
    ``--animate`` each scene is written to ``<out_dir>/<result>.html`` (a self-contained page)
    and listed in ``out.files``.
    """
    from . import viz

    from .robot import configuration_list, load

    prefix = f"{out.name} ({Path(str(out.robot)).stem}): "
    scenes = viz.scenes_from_results(out.results, out.robot, title_prefix=prefix)
    if not scenes:  # no run: show the configuration the command was given (--q) or the arm's home pose
        robot = load(out.robot)
        q = configuration_list(robot, opts.q)
        scenes = {"pose": viz.pose_scene(robot, q, title=f"{prefix}q = [{', '.join(f'{v:.4g}' for v in q)}]")}
    if opts.animate:
        out.files.extend(viz.write_pages(scenes, opts.out_dir))
    return scenes


def _serve_live(scenes: dict) -> None:
    """Serve the scenes with meshcat until Ctrl-C (never opens a browser)."""
    from . import viz

    if len(scenes) > MAX_LIVE_SCENES:
        print(f"warning: serving the first {MAX_LIVE_SCENES} of {len(scenes)} runs live "
              "(--animate writes a page for every run)", file=sys.stderr)
        scenes = dict(list(scenes.items())[:MAX_LIVE_SCENES])
    server = viz.serve(scenes)
    for note in server.notes:
        print(f"note: {note}", file=sys.stderr)
    for name, url in server.urls.items():
        print(f"live: {name}: {url}")
    print("serving until Ctrl-C", flush=True)
    server.serve_forever()


def _showwarning(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ANN001
    print(f"warning: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``acs`` console script; returns the exit code."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    warnings.showwarning = _showwarning
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 0
        if args.command == "list":
            from . import experiments

            for name, exp in experiments.load_all().items():
                print(f"{name:<24} {exp.title}  [{', '.join(exp.robots)}]")
            return 0
        if args.command == "report":
            from . import report

            return report.main(args)
        if args.command == "sweep":
            from . import sweep

            return sweep.main(args)
        return _run_experiment(args)
    except AcsError as exc:
        print(f"acs: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("acs: interrupted", file=sys.stderr)
        return 130
    except (PermissionError, IsADirectoryError, NotADirectoryError, FileNotFoundError) as exc:
        print(f"acs: error: {exc.strerror or exc}: {exc.filename}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `acs hw3 --json | head`: the reader left; say nothing more
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 0
    except Exception as exc:  # a bug of acs: one line, the traceback only on request
        if os.environ.get("ACS_DEBUG"):
            raise
        print(f"acs: internal error: {type(exc).__name__}: {exc} (set ACS_DEBUG=1 for the traceback; "
              "please report it)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
