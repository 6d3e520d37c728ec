"""The floor every experiment stands on: a [`Run`][acs.experiments._run.Run], a typed
[`Status`][acs.experiments._run.Status] and typed configs
that become CLI flags; with the library's [`Table`][acs.tables.Table] (each number written once) and
[`acs.response`][acs.response] (one settling time, one second-order response) re-exported for the homeworks.

An experiment is a function of a [`Run`][acs.experiments._run.Run] and its config:

    @dataclass(frozen=True)
    class Hw6Config:
        wn: float | None = option(None, "closed-loop natural frequency ωn", unit="rad/s", positive=True)

    @register("hw6", "Joint-space PD", robots=("rrr", "rpr", "irb1600"), group="joint control",
              config=Hw6Config)
    def hw6(run: Run, cfg: Hw6Config) -> None:
        robot = run.robot
        res = run.sim("pd", plant, controller, q0=..., t_final=10.0)
        run.table(Table([Column("joint", names), Column("e", res.final_error(), unit="rad",
                                                        key="error_pd")], title="Steady-state error"))
        run.compare("e_J2", res.final_error()[1], published=0.154)

The scaffold ([`acs.experiments.Experiment.run`][acs.experiments._run.Experiment.run]) loads the robot, builds the
config from
``Options.extra`` (validated once, from the field metadata), captures every warning the run
raises, stops it at a diverged simulation, guards against NaN results, sets the status, writes
``metrics.json`` and returns the [`Output`][acs.experiments._run.Output].
"""
from __future__ import annotations

import argparse
import dataclasses
import enum
import json
import math
import types
import typing
import warnings
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..checks import within
from ..errors import InputValueError
from ..io import atomic_write_text, jsonable
from ..response import second_order_response, settling_text, settling_time
from ..robot import Robot, load
from ..sim import Plant, Result, simulate
from ..tables import Column, Table, fmt_matrix, fmt_vector


class Status(str, enum.Enum):
    """How a run ended. ``warning``: it finished, with warnings a user should read (a joint limit
    crossed, a rule of the report that could not apply); ``diverged``: a simulation blew up and the
    run stopped there; ``failed``: a check of acs failed (a cross-check beyond its tolerance, a NaN
    where a number should be)."""

    OK = "ok"
    WARNING = "warning"
    DIVERGED = "diverged"
    FAILED = "failed"

    def __str__(self) -> str:
        return self.value

    @property
    def passed(self) -> bool:
        """The run finished and every check held (``ok`` or ``warning``): the CLI exits 0."""
        return self in (Status.OK, Status.WARNING)


class Diverged(Exception):
    """Raised by [`Run.sim`][acs.experiments._run.Run.sim] when a simulation diverged; the scaffold ends the run
    there."""


# ------------------------------------------------------------------------------ configs


def option(default: Any = None, help: str = "", *, unit: str = "", positive: bool = False,  # noqa: A002
           nonnegative: bool = False, low: float | None = None, high: float | None = None,
           choices: Sequence[Any] | None = None, flag: str | None = None, metavar: str | None = None) -> Any:
    """A field of an experiment's config dataclass that is also a CLI flag (``--name``, dashes for
    underscores, or ``flag``). Its type comes from the annotation (``float``, ``int``, ``str``,
    ``bool``, ``tuple[float, ...]`` for several numbers, ``X | None`` for "not given"); ``unit`` goes
    into the help text; ``positive``/``nonnegative``/``low``/``high`` (inclusive bounds)/``choices`` are
    checked once, by the scaffold."""
    meta = {"help": help, "unit": unit, "positive": positive, "nonnegative": nonnegative, "low": low, "high": high,
            "choices": tuple(choices) if choices is not None else None, "flag": flag, "metavar": metavar}
    if isinstance(default, (list, dict, set)):
        raise TypeError("option(): use a tuple for a default sequence (a config is immutable)")
    return field(default=default, metadata={"acs": meta})


@dataclass(frozen=True)
class NoConfig:
    """The config of an experiment without flags of its own."""


def _base_type(tp: Any) -> tuple[Any, bool, bool]:
    """``(scalar type, is_sequence, optional)`` of a config annotation."""
    optional = False
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        optional = len(args) < len(typing.get_args(tp))
        tp = args[0]
        origin = typing.get_origin(tp)
    if origin in (tuple, list, Sequence):
        return typing.get_args(tp)[0], True, optional
    return tp, False, optional


def config_fields(cls: type) -> list[tuple[dataclasses.Field, Any, bool, bool, dict[str, Any]]]:
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        base, seq, optional = _base_type(hints[f.name])
        out.append((f, base, seq, optional, dict(f.metadata.get("acs", {}))))
    return out


def build_config(cls: type, values: dict[str, Any], experiment: str = "") -> Any:
    """An instance of config ``cls`` from ``values`` (CLI dest names; None = the default),
    validated: unknown names, wrong types, non-finite numbers and out-of-range values are an
    [`InputValueError`][acs.errors.InputValueError] naming the flag."""
    fields = {f.name: (f, base, seq, meta) for f, base, seq, _o, meta in config_fields(cls)}
    unknown = sorted(set(values) - set(fields))
    if unknown:
        known = ", ".join(sorted(fields)) or "none"
        raise InputValueError(f"{experiment or cls.__name__}: unknown option(s) {', '.join(unknown)} "
                              f"(its options: {known})")
    kwargs: dict[str, Any] = {}
    for name, v in values.items():
        if v is None:
            continue
        f, base, seq, meta = fields[name]
        flag = meta.get("flag") or "--" + name.replace("_", "-")
        items = list(v) if isinstance(v, (list, tuple, np.ndarray)) else [v]
        if not seq and len(items) != 1:
            raise InputValueError(f"{flag}: one value expected, got {len(items)}")
        checked = []
        for x in items:
            if base in (float, int) and not isinstance(x, (bool, np.bool_)):
                try:
                    xf = float(x)
                except (TypeError, ValueError):
                    raise InputValueError(f"{flag}: not a number: {x!r}") from None
                if not math.isfinite(xf):
                    raise InputValueError(f"{flag}: must be finite, got {x!r}")
                if base is int:
                    if xf != int(xf):
                        raise InputValueError(f"{flag}: must be a whole number, got {x!r}")
                    x = int(xf)
                else:
                    x = xf
                unit = f" [{meta['unit']}]" if meta.get("unit") else ""
                if meta.get("positive") and not x > 0:
                    raise InputValueError(f"{flag}: must be positive{unit}, got {x:g}")
                if meta.get("nonnegative") and not x >= 0:
                    raise InputValueError(f"{flag}: must be zero or positive{unit}, got {x:g}")
                if meta.get("low") is not None and not x >= meta["low"]:
                    raise InputValueError(f"{flag}: must be at least {meta['low']:g}{unit}, got {x:g}")
                if meta.get("high") is not None and not x <= meta["high"]:
                    raise InputValueError(f"{flag}: must be at most {meta['high']:g}{unit}, got {x:g}")
            elif base is bool:
                x = bool(x)
            elif base is str:
                x = str(x)
            if meta.get("choices") and x not in meta["choices"]:
                raise InputValueError(f"{flag}: {x!r} is not one of {', '.join(map(str, meta['choices']))}")
            checked.append(x)
        kwargs[name] = tuple(checked) if seq else checked[0]
    return cls(**kwargs)


# ------------------------------------------------------------------------------ command-line values


def robot_arg(text: str) -> str:
    """``--robot`` of every command (an argparse ``type``): a name or a URDF path, never empty or blank."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must not be empty: give a robot name or the path of a URDF file")
    return text


def out_arg(text: str) -> Path:
    """``--out`` of every command (an argparse ``type``): a folder, never empty or blank (an empty path
    would mean the current folder, and its files would be overwritten; '.' says so explicitly)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must not be empty: give an output folder ('.' for the current one)")
    return Path(text)


# ------------------------------------------------------------------------------ options and outputs


@dataclass
class Options:
    """Flags common to every experiment.

    q : configuration given with ``--q`` (or None); symbolic : print closed forms;
    out_dir : where plots and pages go (``out/<name>/<robot>`` by default); quick : a shortened
    run (tests, the report's smoke mode); animate : write the meshcat HTML page; live : serve
    meshcat until Ctrl-C; plots : write PNGs; extra : the experiment's own flags by dest name;
    lock : joints of a URDF file locked at a value (``--lock``, `acs.load`'s ``lock``);
    controller : the user's law ``FILE.py:NAME`` or ``module:NAME`` (``--controller``, read by the
    homeworks that run closed-loop records, `acs.user_law`); params : its ``--param`` texts.
    """

    q: list[float] | None = None
    symbolic: bool = False
    out_dir: Path | None = None
    quick: bool = False
    animate: bool = False
    live: bool = False
    plots: bool = True
    extra: dict[str, Any] = field(default_factory=dict)
    lock: dict[str, float] | None = None
    controller: str | None = None
    params: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Comparison:
    """One number of a report beside acs's value: the report table's row."""

    quantity: str
    acs: float | str
    published: float | str | None = None
    reason: str = ""
    tolerance: float | None = None

    @property
    def deviation(self) -> float | None:
        try:
            return float(self.acs) - float(self.published)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            return None

    @property
    def agrees(self) -> bool | None:
        """acs's value is within ``tolerance`` of the published one (0.5 % of it, the reports' 3–4 printed
        digits, when no tolerance is given); None when there is nothing numeric to compare; False
        whenever acs's value or the deviation is NaN or infinite (`acs.checks`)."""
        dev = self.deviation
        if dev is None:
            return None
        tol = float(self.tolerance) if self.tolerance is not None else 1e-9 + 5e-3 * abs(float(self.published))  # type: ignore[arg-type]
        return within(abs(dev), tol)

    @property
    def not_a_number(self) -> bool:
        """acs's value is a float NaN (a computation went wrong, never a result)."""
        try:
            return bool(np.isnan(np.asarray(self.acs, dtype=float)).any())
        except (TypeError, ValueError):
            return str(self.acs).strip().lower() == "nan"


@dataclass
class Output:
    """What an experiment produced."""

    name: str
    robot: str
    title: str = ""
    text: str = ""
    metrics: dict[str, Any] = field(default_factory=dict)
    comparisons: list[Comparison] = field(default_factory=list)
    figures: dict[str, Any] = field(default_factory=dict)
    results: dict[str, Any] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    #: how the run ended (``ok``, ``warning``, ``diverged``, ``failed``) and why
    status: Status = Status.OK
    message: str = ""
    #: the run read ``--q`` (the CLI warns about an ignored one)
    q_was_read: bool = False


def default_out_dir(name: str, robot: str) -> Path:
    return Path("out") / name / Path(robot).stem


# ------------------------------------------------------------------------------ the run


#: matplotlib figures a --quick run writes when an experiment limits them (the first ones)
QUICK_FIGURES = 2


class Run:
    """One experiment on one robot while it runs: its robot, options, text, tables, metrics,
    comparisons, simulations, figures and files. Created by the scaffold; the experiment function
    fills it and returns nothing."""

    def __init__(self, exp: Experiment, robot_name: str, opts: Options) -> None:
        self.exp = exp
        self.name = exp.name
        self.robot_name = robot_name
        self.opts = opts
        self.out = Output(name=exp.name, robot=robot_name, title=exp.title)
        self.lines: list[str] = []
        self.status = Status.OK
        self.messages: list[str] = []
        self.q_was_read = False
        #: at most this many figures in a --quick run (None: no limit)
        self.quick_figures: int | None = None
        #: called as ``f(run, key, result)`` when [`sim`][acs.experiments._run.Run.sim] meets a diverged run, before
        #: it stops
        self.on_diverged: Callable[[Run, str, Result], None] | None = None

    # -- inputs
    @cached_property
    def robot(self) -> Robot:
        """The robot of the run (``--robot``, with the joints of ``--lock`` locked), loaded once."""
        rob = load(self.robot_name, lock=self.opts.lock)
        self.out.robot = rob.name
        return rob

    @property
    def q(self) -> list[float] | None:
        """``--q`` (None when not given); reading it tells the CLI the flag was used."""
        self.q_was_read = True
        return self.opts.q

    @property
    def quick(self) -> bool:
        return bool(self.opts.quick)

    @property
    def out_dir(self) -> Path:
        """The folder of the run's files (``--out``, else ``out/<experiment>/<robot>``)."""
        return Path(self.opts.out_dir) if self.opts.out_dir is not None else default_out_dir(self.name, self.robot_name)

    @property
    def metrics(self) -> dict[str, Any]:
        return self.out.metrics

    @property
    def results(self) -> dict[str, Any]:
        return self.out.results

    # -- outputs
    def print(self, *lines: str) -> None:
        """Lines of the printed text (each may hold several lines)."""
        self.lines.extend(lines)

    def table(self, table: Table, *, blank: bool = True) -> Table:
        """Print ``table`` and put its keyed columns into the metrics."""
        self.lines.append(table.text())
        if blank:
            self.lines.append("")
        self.out.metrics.update(table.metrics())
        return table

    def compare(self, quantity: str, acs: Any, published: Any = None, reason: str = "",
                tolerance: float | None = None) -> None:
        """A number of a report beside acs's value (the report's comparison table)."""
        self.out.comparisons.append(Comparison(quantity, acs, published, reason, tolerance))

    def warn(self, message: str) -> None:
        """A warning of the run: issued (the CLI prints it) and kept in the output."""
        warnings.warn(message, UserWarning, stacklevel=2)

    def fail(self, message: str) -> None:
        """A check of the run failed: status ``failed`` (the CLI exits 1), the message kept."""
        if self.status is not Status.DIVERGED:
            self.status = Status.FAILED
        self.messages.append(message)

    def sim(self, key: str, plant: Plant, controller: Any, *, stop: bool = True, name: str | None = None,
            **kw: Any) -> Result:
        """[`acs.sim.simulate`][acs.sim.simulate] as run ``key`` (kept in the results, animated with ``--animate``;
        ``name``, default ``key``, names it in its warnings); a diverged run sets the status
        ``diverged`` and, with ``stop``, ends the experiment there."""
        res = simulate(plant, controller, name=key if name is None else name, **kw)
        self.out.results[key] = res
        if res.status != "ok":
            self.status = Status.DIVERGED
            msg = f"{key}: {res.message}"
            self.messages.append(msg)
            warnings.warn(msg, UserWarning, stacklevel=2)
            if stop:
                if self.on_diverged is not None:
                    self.on_diverged(self, key, res)
                raise Diverged(msg)
        return res

    def figure(self, key: str, fig: Any) -> Path | None:
        """Save ``fig`` (a Figure, or a zero-argument callable building one) as ``<out_dir>/<key>.png``
        and close it; nothing is built when plots are off (or past the quick limit)."""
        if not self.opts.plots:
            return None
        if self.opts.quick and self.quick_figures is not None and len(self.out.figures) >= self.quick_figures:
            return None
        if callable(fig):
            fig = fig()
        from .. import plotting  # matplotlib: imported with the first figure

        self.out.figures[key] = fig
        path = plotting.save(fig, self.out_dir / f"{key}.png")
        self.out.files.append(path)
        return path

    # -- the end (called by the scaffold)
    def finish(self, caught: Sequence[warnings.WarningMessage]) -> Output:
        out = self.out
        for msg in dict.fromkeys(str(w.message) for w in caught):
            if msg not in out.warnings:
                out.warnings.append(msg)
        bad = [(k, r) for k, r in out.results.items() if isinstance(r, Result) and r.status != "ok"]
        if bad and self.status is not Status.FAILED:
            self.status = Status.DIVERGED
            for k, r in bad:
                msg = f"{k}: {r.message}"
                if msg not in self.messages:
                    self.messages.append(msg)
        nan = [c.quantity for c in out.comparisons if c.not_a_number]
        if nan:  # a NaN never passes as a result (issue 9 §8)
            self.status = Status.FAILED
            self.messages.append("not a number: " + ", ".join(nan))
        if self.status is Status.OK and out.warnings:
            self.status = Status.WARNING
        text = list(self.lines)
        while text and text[-1] == "":
            text.pop()
        if self.status is Status.DIVERGED:
            text += ["", "DIVERGED:"] + [f"  {m}" for m in self.messages]
        out.text = "\n".join(text)
        out.status = self.status
        out.message = "; ".join(self.messages)
        out.q_was_read = self.q_was_read
        out.metrics["status"] = self.status.value
        if out.message:
            out.metrics["message"] = out.message
        if bad:
            first = bad[0][1]
            out.metrics["fail_time"] = first.fail_time
            out.metrics["fail_joint"] = None if first.fail_joint is None else first.fail_joint + 1
        if self.opts.plots:
            path = self.out_dir / "metrics.json"
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(path, json.dumps(jsonable(out.metrics), indent=2))
            out.files.append(path)
        return out


__all__ = ["Column", "Diverged", "NoConfig", "QUICK_FIGURES", "Run", "Status", "Table", "build_config",
           "config_fields", "fmt_matrix", "fmt_vector", "option", "out_arg", "robot_arg", "second_order_response",
           "settling_text", "settling_time"]


@dataclass(frozen=True)
class Experiment:
    """A registered homework or study: its function, the arms the report runs it on, its config."""

    name: str
    title: str
    func: Callable[..., Any]
    robots: tuple[str, ...]
    group: str
    default_robot: str | None = None
    seed: str = "000"
    config: type = NoConfig
    #: ``loops(robot, **settings) -> {key: Loop}``: the experiment's closed loops (None: it declares none)
    loops: Callable[..., dict[str, Any]] | None = None
    #: ``linear(robot, quick) -> Analysis``: its ``acs linear`` analysis (None: it has none)
    linear: Callable[[Robot, bool], Any] | None = None
    #: its ``acs sweep`` spec (an `acs.loop.SweepSpec`; None: not sweepable)
    sweep: Any = None

    def help_epilog(self) -> str:
        """The end of ``acs <name> --help``: the default robot, the arms of the report, and examples."""
        robot = self.default_robot or self.robots[0]
        others = [r for r in self.robots if r != robot]
        examples = [(f"acs {self.name}", f"on {robot}: tables on the terminal, plots in out/{self.name}/{robot}")]
        if others:
            examples.append((f"acs {self.name} --robot {others[0]} --quick", "another arm, a shortened run"))
        examples.append((f"acs {self.name} --json --no-plots", "the numbers as JSON, no file written"))
        width = max(len(c) for c, _ in examples)
        lines = [f"default robot: {robot} (the report runs it on {', '.join(self.robots)}; --robot also takes "
                 "the path of a URDF file)", "", "examples:"]
        lines += [f"  {c.ljust(width)}   # {why}" for c, why in examples]
        return "\n".join(lines)

    def run(self, robot_name: str | None, opts: Options | None = None) -> Output:
        """Run on ``robot_name`` (None: the default arm) with ``opts``; never raises for a diverged
        simulation or a failed check (they are the status), only for bad input (an AcsError)."""
        if robot_name is not None and not str(robot_name).strip():
            raise InputValueError(f"robot: an empty name; give one of {', '.join(self.robots)} or a URDF path "
                                  "(None runs the default arm)")
        robot_name = robot_name or self.default_robot or self.robots[0]
        opts = opts or Options()
        cfg = build_config(self.config, dict(opts.extra), self.name)
        run = Run(self, robot_name, opts)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                self.func(run, cfg)
            except Diverged:
                pass
        return run.finish(caught)


__all__ = ["Column", "Comparison", "Diverged", "Experiment", "NoConfig", "Options", "Output", "QUICK_FIGURES", "Run",
           "Status", "Table", "build_config", "config_fields", "default_out_dir", "fmt_matrix", "fmt_vector", "option",
           "second_order_response", "settling_text", "settling_time"]
