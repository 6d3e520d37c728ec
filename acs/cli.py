"""The ``acs`` command: one subcommand per registered experiment, plus ``list`` and ``report``.

Every [`AcsError`][acs.errors.AcsError] (and a few OS errors a user can cause) ends in one line
on stderr and exit code 2; warnings are printed as one line each.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path
from typing import Any, NoReturn, Sequence

from .errors import AcsError, as_vector
from .experiments._run import out_arg as _out_arg
from .experiments._run import robot_arg as _robot_arg
from .io import jsonable
from .user_law import add_controller_arguments, add_lock_argument


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line (and exit code 2), with the closest names
    for an unknown command, choice or option ("did you mean", [`acs.errors.did_you_mean`][acs.errors.did_you_mean])."""

    def parse_known_args(self, args: Any = None, namespace: Any = None) -> Any:
        self._argv = list(sys.argv[1:] if args is None else args)
        return super().parse_known_args(args, namespace)

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"acs: error: {self._hint(message)} (see '{self._help_prog()} --help')\n")

    def _subparser(self) -> argparse.ArgumentParser | None:
        """The subcommand's parser of the command line being parsed (None: no subcommand in it)."""
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                for token in getattr(self, "_argv", []):
                    if token in action.choices:
                        return action.choices[token]
        return None

    def _help_prog(self) -> str:
        sub = self._subparser()
        return sub.prog if sub is not None else self.prog

    def _hint(self, message: str) -> str:
        import re

        from .errors import did_you_mean

        m = re.fullmatch(r"argument (\S+): invalid choice: '(.*)' \(choose from (.*)\)", message)
        if m:  # argparse's words kept, the closest choices added
            choices = re.findall(r"'([^']*)'", m[3])
            return f"argument {m[1]}: invalid choice: {m[2]!r}{did_you_mean(m[2], choices)} (choose from {m[3]})"
        m = re.fullmatch(r"unrecognized arguments: (.*)", message)
        if m:
            parser = self._subparser() or self
            flags = {o.lstrip("-"): o for a in parser._actions for o in a.option_strings if o.startswith("--")}
            hints = []
            for t in m[1].split():
                if t.startswith("--"):  # compared without the dashes, which every flag shares
                    close = did_you_mean(t.split("=", 1)[0].lstrip("-"), flags)
                    for bare, flag in flags.items():
                        close = close.replace(repr(bare), repr(flag))
                    hints.append(close)
            return message + "".join(hints)
        return message


def _add_common(p: argparse.ArgumentParser, exp) -> None:
    robots = ", ".join(exp.robots)
    p.add_argument("--robot", type=_robot_arg, default=None, help=f"robot name or URDF path (report runs: {robots})")
    p.add_argument("--q", type=float, nargs="+", default=None, metavar="Q", help="a joint configuration [rad, m]")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON instead of tables")
    p.add_argument("--symbolic", action="store_true", help="print symbolic closed forms where available")
    p.add_argument("--out", type=_out_arg, default=None, help="output folder (default out/<homework>/<robot>)")
    p.add_argument("--quick", action="store_true", help="a shortened run (smoke test)")
    p.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    p.add_argument("--animate", action="store_true", help="write a self-contained meshcat HTML animation")
    p.add_argument("--live", action="store_true", help="serve the animation with meshcat until Ctrl-C")
    p.add_argument("--host", default="127.0.0.1", metavar="ADDRESS",
                   help="address the --live server binds (default 127.0.0.1, this machine only; 0.0.0.0 exposes "
                        "it to the network, with a warning)")
    add_lock_argument(p)
    if exp.name in USER_LAW_COMMANDS:
        add_controller_arguments(p)
    _add_config_arguments(p, exp.config)


#: the homeworks whose closed-loop records take the user's law (``--controller``)
USER_LAW_COMMANDS = ("hw6", "hw7")


def _add_config_arguments(parser: argparse.ArgumentParser, cls: type) -> None:
    """One flag per field of an experiment's config dataclass (its type, unit, default and choices)."""
    import dataclasses

    from .experiments._run import config_fields

    for f, base, seq, _optional, meta in config_fields(cls):
        flag = meta.get("flag") or "--" + f.name.replace("_", "-")
        help_text = meta.get("help", "")
        if meta.get("unit"):
            help_text += f" [{meta['unit']}]"
        if base is bool:
            parser.add_argument(flag, dest=f.name, action="store_true", default=None, help=help_text)
            continue
        kw: dict[str, Any] = {"dest": f.name, "type": base, "default": None}
        if f.default is not None and f.default is not dataclasses.MISSING:
            d = f.default
            help_text += f" (default {' '.join(map(str, d)) if isinstance(d, tuple) else d})"
        kw["help"] = help_text
        if seq:
            kw["nargs"] = "+"
        if meta.get("choices"):
            kw["choices"] = list(meta["choices"])
        if meta.get("metavar"):
            kw["metavar"] = meta["metavar"]
        parser.add_argument(flag, **kw)


#: the examples of ``acs --help``
MAIN_EPILOG = """examples:
  acs list                      # every homework and study, with the arms it runs on
  acs hw6 --robot rrr           # one homework; 'acs hw6 --help' gives its flags and default robot
  acs report --quick            # every homework, shortened runs, into out/report
  acs linear hw6 --robot rrr    # the closed loops' poles

exit codes: 0 done, 1 a check failed or a simulation diverged, 2 bad input (one line on stderr)."""

#: the examples of ``acs report --help``
REPORT_EPILOG = """examples:
  acs report                          # everything, into out/report (open out/report/index.html)
  acs report --quick --only hw6 hw7   # two homeworks, shortened runs
  acs report --docs                   # also refresh docs/figures and docs/results.md

exit codes: 0 every run finished and its checks held, 1 a run failed, 2 bad input;
130 / 143 stopped by Ctrl-C / SIGTERM (the earlier report is kept)."""


def build_parser() -> argparse.ArgumentParser:
    from . import experiments

    parser = _Parser(prog="acs", description="Dynamics and control of robot manipulators: "
                                     "the Advanced Control Systems homeworks, computed and verified.",
                     epilog=MAIN_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    from . import __version__

    parser.add_argument("--version", action="version", version=f"acs {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.add_parser("list", help="list the homeworks and studies", description="List every homework and study "
                   "with its title and the arms the report runs it on.",
                   epilog="example:\n  acs list | grep seed002          # the studies of seed 002",
                   formatter_class=argparse.RawDescriptionHelpFormatter)
    rep = sub.add_parser("report", help="run everything and write the HTML report (the main job)",
                         description="Run every homework and study on every arm it applies to and write one "
                                     "browsable HTML report: each number beside the one a course report prints, "
                                     "with its tolerance and status, the plots and the animations.",
                         epilog=REPORT_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    rep.add_argument("--out", type=_out_arg, default=Path("out/report"), metavar="DIR",
                     help="report folder, replaced whole when the report is complete (default out/report)")
    rep.add_argument("--docs", action="store_true",
                     help="also refresh the figures and the tables of docs/ (docs/results.md)")
    rep.add_argument("--quick", action="store_true", help="shortened runs, a smoke test (default: full runs)")
    rep.add_argument("--only", nargs="+", default=None, metavar="HOMEWORK",
                     help="only these homeworks and studies (default: all of them, see 'acs list')")
    rep.add_argument("--no-animate", action="store_true", help="skip the meshcat pages (default: one per run)")
    from . import sweep as _sweep  # `acs sweep` (Dask is imported only when a sweep asks for it)

    _sweep.add_parser(sub)
    from .experiments import linear as _linear  # `acs linear EXPERIMENT`: acs.linear's pole tables

    _linear.add_parser(sub)
    for name, exp in experiments.load_all().items():
        p = sub.add_parser(name, help=exp.title, description=exp.title, epilog=exp.help_epilog(),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        _add_common(p, exp)
    return parser


def _run_experiment(args: argparse.Namespace) -> int:
    from . import experiments

    exp = experiments.get(args.command)
    common = {"command", "robot", "q", "json", "symbolic", "out", "quick", "no_plots", "animate", "live", "host",
              "lock", "controller", "param"}
    extra = {k: v for k, v in vars(args).items() if k not in common}
    from .robot import known_robots
    from .robots import canonical_name

    robot = canonical_name(args.robot or exp.default_robot or exp.robots[0], known_robots())
    if args.out is not None:  # a file (/dev/full, README.md) where the output folder should be
        from .io import check_out_dir

        check_out_dir(args.out)
    if args.q is not None:  # NaN or infinity is wrong for every experiment, whatever its robot
        as_vector(args.q, len(args.q), "--q")
    if args.live:
        from .viz import check_live_host

        args.host = check_live_host(args.host)  # refused before the run, not after it
    elif args.host != "127.0.0.1":
        warnings.warn("--host is used only with --live; ignored", stacklevel=1)
    from .user_law import parse_lock, parse_pairs

    lock = parse_lock(args.lock)
    controller = getattr(args, "controller", None)
    params = parse_pairs(getattr(args, "param", None), "--param")
    if params and controller is None:
        from .errors import InputValueError

        raise InputValueError("--param: sets a parameter of --controller's law; give --controller FILE.py:NAME")
    opts = experiments.Options(q=args.q, symbolic=args.symbolic,
                               out_dir=args.out or experiments.default_out_dir(exp.name, robot),
                               quick=args.quick, animate=args.animate, live=args.live,
                               plots=not args.no_plots, extra=extra, lock=lock, controller=controller,
                               params=params)
    shown = robot
    if robot not in known_robots() or lock:
        from .robot import load

        shown = load(robot, lock=lock).name  # its own name; an unknown name or a bad file: its error before the header
    if not args.json:  # the header at once: a run takes seconds to minutes
        print(f"== {exp.name} ({shown}): {exp.title}", flush=True)
    with _Spinner(f"{exp.name} on {shown}"):
        out = exp.run(robot, opts)  # the scaffold keeps every warning of the run in out.warnings, once each
    for msg in out.warnings:
        print(f"warning: {msg}", file=sys.stderr)
    if args.q is not None and not out.q_was_read:
        warnings.warn(f"--q is not used by {exp.name} (it runs its own configurations); ignored", stacklevel=1)
    scenes = _animations(out, opts, robot) if (args.animate or args.live) else {}
    if args.json:
        payload = {"experiment": out.name, "robot": out.robot, "status": out.status.value, "message": out.message,
                   "metrics": out.metrics,
                   "comparisons": [{"quantity": c.quantity, "acs": c.acs, "published": c.published,
                                    "deviation": c.deviation, "reason": c.reason} for c in out.comparisons],
                   "files": out.files, "warnings": out.warnings}
        print(json.dumps(jsonable(payload), indent=2))
    else:
        if out.text:
            print(out.text.rstrip())
        for f in out.files:
            print(f"wrote {f}")
    if args.live and scenes:
        _serve_live(scenes, args.host)
    if not out.status.passed:
        print(f"acs: {out.name}: {out.status}" + (f": {out.message}" if out.message else ""), file=sys.stderr)
        return 1
    return 0


class _Spinner:
    """While a run lasts, a spinner with the elapsed time on ``stream`` (stderr) — only on a terminal;
    the line is cleared when the run ends."""

    FRAMES = "⠋⠙⠹⠸⠼⠴⠦⠧⠇⠏"

    def __init__(self, label: str, stream: Any = None, interval: float = 0.1) -> None:
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.interval = interval
        self._stop: Any = None
        self._thread: Any = None

    def _on_terminal(self) -> bool:
        try:
            return bool(self.stream.isatty())
        except (AttributeError, ValueError):
            return False

    def _spin(self) -> None:
        import time

        t0 = time.monotonic()
        i = 0
        while not self._stop.wait(self.interval if i else 0.0):
            self._write(f"\r{self.FRAMES[i % len(self.FRAMES)]} {self.label} · {time.monotonic() - t0:.0f} s")
            i += 1

    def _write(self, text: str) -> None:
        try:
            self.stream.write(text)
            self.stream.flush()
        except (OSError, ValueError):
            pass

    def __enter__(self) -> _Spinner:
        if self._on_terminal():
            import threading

            self._stop = threading.Event()
            self._thread = threading.Thread(target=self._spin, name="acs-spinner", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._write("\r\033[K")


#: the docs' CLI reference (docs/cli.md): everything after this line is `reference_markdown`
REFERENCE_MARKER = "<!-- generated by acs.cli.reference_markdown: do not edit below -->"
#: the width the reference's help texts are wrapped at (whatever the terminal)
REFERENCE_WIDTH = 100


def reference_markdown() -> str:
    """Every command's ``--help`` as Markdown (``acs``, ``list``, ``report``, ``sweep``, ``linear`` and
    each homework, in ``acs list``'s order), wrapped at `REFERENCE_WIDTH` columns."""
    parser = build_parser()

    def help_of(p: argparse.ArgumentParser) -> str:
        saved = os.environ.get("COLUMNS")
        os.environ["COLUMNS"] = str(REFERENCE_WIDTH + 2)  # argparse wraps at the terminal's width − 2
        try:
            return p.format_help().rstrip()
        finally:
            if saved is None:
                del os.environ["COLUMNS"]
            else:
                os.environ["COLUMNS"] = saved

    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    parts = ["", "## acs", "", "```text", help_of(parser), "```"]
    for name, p in sub.choices.items():
        parts += ["", f"## acs {name}", "", "```text", help_of(p), "```"]
    return "\n".join(parts) + "\n"


def write_reference(page: Path) -> None:
    """Rewrite the generated part of ``page`` (after `REFERENCE_MARKER`) with `reference_markdown`."""
    from .io import atomic_write_text

    head = page.read_text(encoding="utf-8").split(REFERENCE_MARKER, 1)[0]
    atomic_write_text(page, head + REFERENCE_MARKER + "\n" + reference_markdown())


#: most scenes ``--live`` serves (one local port each)
MAX_LIVE_SCENES = 12


def _animations(out: Any, opts: Any, robot_arg: str) -> dict:
    """Scenes of ``out.results``: a Result animates, a configuration ``q`` (``results["pose"] = q``) stands still.

    hw1–hw5 put the configuration they print there; an experiment without either shows the arm
    at ``--q`` (or its home pose). With
    ``--animate`` each scene is written to ``<out_dir>/<result>.html`` (a self-contained page)
    and listed in ``out.files``. The arm is the one the command was given (``robot_arg``, the
    ``--robot`` name or URDF path), never re-loaded from the name inside a URDF.
    """
    from . import viz
    from .robot import configuration_list, load

    robot = load(robot_arg, lock=getattr(opts, "lock", None))
    if out.robot != robot.name:  # the experiment ran another arm than asked (one of its own)
        robot = viz.robot_by_name(str(out.robot))
    prefix = f"{out.name} ({Path(str(out.robot)).stem}): "
    scenes = viz.scenes_from_results(out.results, robot, title_prefix=prefix)
    if not scenes:  # no run: show the configuration the command was given (--q) or the arm's home pose
        q = configuration_list(robot, opts.q)
        scenes = {"pose": viz.pose_scene(robot, q, title=f"{prefix}q = [{', '.join(f'{v:.4g}' for v in q)}]")}
    if opts.animate:
        out.files.extend(viz.write_pages(scenes, opts.out_dir))
    return scenes


def _serve_live(scenes: dict, host: str = "127.0.0.1") -> None:
    """Serve the scenes with meshcat until Ctrl-C (never opens a browser); print every port it opens."""
    from . import viz

    if len(scenes) > MAX_LIVE_SCENES:
        print(f"warning: serving the first {MAX_LIVE_SCENES} of {len(scenes)} runs live "
              "(--animate writes a page for every run)", file=sys.stderr)
        scenes = dict(list(scenes.items())[:MAX_LIVE_SCENES])
    server = viz.serve(scenes, host=host)
    for note in server.notes:
        print(f"note: {note}", file=sys.stderr)
    for name, url in server.urls.items():
        print(f"live: {name}: {url}")
        print(f"zmq: {name}: {server.zmq_urls[name]} (meshcat's command socket)")
    print("serving until Ctrl-C", flush=True)
    server.serve_forever()


def _showwarning(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ARG001 (warnings' signature)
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
        if args.command == "linear":
            from .experiments import linear as _linear

            return _linear.main(args)
        return _run_experiment(args)
    except AcsError as exc:
        print(f"acs: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # Ctrl-C (130); acs report also turns SIGTERM into this (143)
        print(f"acs: interrupted{f' ({exc})' if str(exc) else ''}", file=sys.stderr)
        code = int(getattr(exc, "exit_code", 130))
        if hasattr(exc, "exit_code"):  # acs report, stopped by a signal, its workers and temporary folder gone:
            for stream in (sys.stdout, sys.stderr):  # skip the interpreter's teardown (~1.5 s of module
                try:                                   # clean-up) so that the exit follows the signal at once
                    stream.flush()
                except (OSError, ValueError):
                    pass
            os._exit(code)
        return code
    except BrokenPipeError:  # `acs hw3 --json | head`: the reader left; say nothing more
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 0
    except OSError as exc:  # an unwritable --out, a full disk, a file where a folder should be
        from .io import describe_os_error

        where = f"{exc.filename}: " if exc.filename else ""  # reading or writing: acs.io names writes itself
        print(f"acs: error: {where}{describe_os_error(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug of acs: one line, the traceback only on request
        if os.environ.get("ACS_DEBUG"):
            raise
        print(f"acs: internal error: {type(exc).__name__}: {exc} (set ACS_DEBUG=1 for the traceback; "
              "please report it)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    if sys.argv[1:2] == ["--reference"]:  # python -m acs.cli --reference docs/cli.md: the docs' CLI page
        write_reference(Path(sys.argv[2] if len(sys.argv) > 2 else "docs/cli.md"))
        sys.exit(0)
    sys.exit(main())
