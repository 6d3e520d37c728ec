"""The floor every experiment stands on: a :class:`Run`, a typed :class:`Status`, a :class:`Table`
printed and recorded from one place, typed configs that become CLI flags, and the response
measures (:func:`settling_time`, :func:`second_order_response`) the homeworks share.

An experiment is a function of a :class:`Run` and its config::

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

The scaffold (:meth:`acs.experiments.Experiment.run`) loads the robot, builds the config from
``Options.extra`` (validated once, from the field metadata), captures every warning the run
raises, stops it at a diverged simulation, guards against NaN results, sets the status, writes
``metrics.json`` and returns the :class:`~acs.experiments.Output`.
"""
from __future__ import annotations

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
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import InputValueError

if TYPE_CHECKING:
    from ..robot import Robot
    from ..sim import Plant, Result
    from . import Experiment, Options, Output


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
    """Raised by :meth:`Run.sim` when a simulation diverged; the scaffold ends the run there."""


# ------------------------------------------------------------------------------ tables


@dataclass(frozen=True)
class Column:
    """One column of a :class:`Table`: a header, its values, a unit for the header, a metric
    ``key`` under which the values also go into the run's metrics, and a format for numbers."""

    header: str
    values: Any  # a sequence or an array
    unit: str = ""
    key: str | None = None
    fmt: str | None = None


def _cell(v: Any, fmt: str) -> str:
    if v is None:
        return "—"
    if isinstance(v, str):
        return v
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (list, tuple, np.ndarray)):
        return "(" + ", ".join(_cell(x, fmt) for x in np.asarray(v, dtype=object).reshape(-1)) + ")"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(f):
        return "—"
    if math.isinf(f):
        return "inf" if f > 0 else "-inf"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    s = fmt.format(f)
    if s.startswith("-") and not any(ch in "123456789" for ch in s.split("e")[0]):
        s = ("+" if "+" in fmt else "") + s[1:]  # a tiny negative rounded to zero: "0.0000", not "-0.0000"
    return "0" if s.lstrip("-") in ("0", "0.0", "0e+00") else s  # never "-0"


class Table:
    """A text table whose numbers are written once: :meth:`text` prints them, :meth:`records`
    gives them to the report, and every :class:`Column` with a ``key`` goes into the run's metrics.

    Build it from columns (``Table([Column(...), ...])``) or from rows
    (``Table.from_rows(headers, rows)``). Numbers print with ``fmt`` (``{:.6g}`` by default, or the
    column's own), NaN and None as ``—``, vectors as ``(a, b, c)``; the first column is left-aligned,
    columns of text left-aligned too, numbers right-aligned.
    """

    def __init__(self, columns: Sequence[Column], *, title: str = "", note: str = "", fmt: str = "{:.6g}") -> None:
        lengths = {len(c.values) for c in columns}
        if len(lengths) > 1:
            raise ValueError(f"table {title!r}: columns of different lengths {sorted(lengths)}")
        self.columns = list(columns)
        self.title = title
        self.note = note
        self.fmt = fmt

    @classmethod
    def from_rows(cls, headers: Sequence[str], rows: Sequence[Sequence[Any]], *, units: Sequence[str] | None = None,
                  title: str = "", note: str = "", fmt: str = "{:.6g}") -> Table:
        units = list(units) if units is not None else [""] * len(headers)
        cols = [Column(h, [r[i] for r in rows], unit=units[i]) for i, h in enumerate(headers)]
        return cls(cols, title=title, note=note, fmt=fmt)

    @property
    def headers(self) -> list[str]:
        return [f"{c.header} [{c.unit}]" if c.unit else c.header for c in self.columns]

    @property
    def rows(self) -> list[list[Any]]:
        n = len(self.columns[0].values) if self.columns else 0
        return [[c.values[i] for c in self.columns] for i in range(n)]

    def text(self) -> str:
        body = [[_cell(v, c.fmt or self.fmt) for v, c in zip(row, self.columns, strict=True)] for row in self.rows]
        heads = self.headers
        widths = [max([len(h)] + [len(r[i]) for r in body]) for i, h in enumerate(heads)]

        left = [i == 0 or all(isinstance(v, str) or v is None for v in c.values) for i, c in enumerate(self.columns)]

        def line(cells: Sequence[str]) -> str:
            return "  ".join(c.ljust(w) if left[i] else c.rjust(w)
                             for i, (c, w) in enumerate(zip(cells, widths))).rstrip()

        out = ([self.title] if self.title else []) + [line(heads), "  ".join("-" * w for w in widths)]
        out += [line(r) for r in body]
        if self.note:
            out.append(self.note)
        return "\n".join(out)

    def records(self) -> list[dict[str, Any]]:
        """One dict per row, keyed by header (with its unit)."""
        return [dict(zip(self.headers, row, strict=True)) for row in self.rows]

    def metrics(self) -> dict[str, Any]:
        """``{column.key: values}`` of the columns that have a key (arrays stay arrays)."""
        return {c.key: (c.values if isinstance(c.values, np.ndarray) else list(c.values))
                for c in self.columns if c.key is not None}

    def __str__(self) -> str:
        return self.text()


def fmt_vector(x: Any, fmt: str = "{:.4g}") -> str:
    """``(a, b, c)`` of a vector, each number with ``fmt``."""
    return _cell(np.asarray(x, dtype=float).reshape(-1), fmt)


# ------------------------------------------------------------------------------ responses


def settling_time(t: NDArray[np.float64], err: NDArray[np.float64], band: float | NDArray[np.float64], *,
                  t_start: float = 0.0) -> float | NDArray[np.float64]:
    """The time after ``t_start`` from which ``err`` stays within ``band`` (``|err| ≤ band``), measured
    from ``t_start``: 0 when it never leaves, ``inf`` when it is still outside at the end. A NaN
    error counts as outside. ``err`` is (N,) or (N, m) (one settling time per column; ``band`` a
    number or one per column)."""
    t = np.asarray(t, dtype=float)
    e = np.asarray(err, dtype=float)
    k0 = int(np.searchsorted(t, t_start - 1e-12))
    t, e = t[k0:], e[k0:]
    single = e.ndim == 1
    E = e[:, None] if single else e
    bands = np.broadcast_to(np.asarray(band, dtype=float), (E.shape[1],))
    out = np.zeros(E.shape[1])
    for i in range(E.shape[1]):
        outside = np.flatnonzero(~(np.abs(E[:, i]) <= bands[i]))
        if outside.size:
            k = outside[-1] + 1
            out[i] = (t[k] if k < t.size else math.inf) - t_start
    return float(out[0]) if single else out


def settling_text(ts: float, t_final: float) -> str:
    """A settling time for a table: ``"> t_final"`` when the run never settled (``ts`` is inf)."""
    return f"> {t_final:g}" if math.isinf(ts) else f"{ts:.4g}"


def second_order_response(e0: Any, ed0: Any, wn: float, zeta: float, t: Any) -> NDArray[np.float64]:
    """Solution of ``ë + 2ζω_n ė + ω_n² e = 0`` from ``(e0, ė0)`` at the times ``t``, (N, m)."""
    t = np.asarray(t, dtype=float)[:, None]
    e0 = np.asarray(e0, dtype=float).reshape(1, -1)
    ed0 = np.asarray(ed0, dtype=float).reshape(1, -1)
    if abs(zeta - 1.0) < 1e-12:
        return (e0 + (ed0 + wn * e0) * t) * np.exp(-wn * t)
    if zeta < 1.0:
        wd = wn * math.sqrt(1 - zeta**2)
        return np.exp(-zeta * wn * t) * (e0 * np.cos(wd * t) + (ed0 + zeta * wn * e0) / wd * np.sin(wd * t))
    s = wn * math.sqrt(zeta**2 - 1)
    r1, r2 = -zeta * wn + s, -zeta * wn - s
    c1 = (ed0 - r2 * e0) / (r1 - r2)
    return c1 * np.exp(r1 * t) + (e0 - c1) * np.exp(r2 * t)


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


def add_config_arguments(parser: Any, cls: type) -> None:
    """Add one argparse flag per field of config dataclass ``cls``."""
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


def build_config(cls: type, values: dict[str, Any], experiment: str = "") -> Any:
    """An instance of config ``cls`` from ``values`` (CLI dest names; None = the default),
    validated: unknown names, wrong types, non-finite numbers and out-of-range values are an
    :class:`~acs.errors.InputValueError` naming the flag."""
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


# ------------------------------------------------------------------------------ the run


#: matplotlib figures a --quick run writes when an experiment limits them (the first ones)
QUICK_FIGURES = 2


class Run:
    """One experiment on one robot while it runs: its robot, options, text, tables, metrics,
    comparisons, simulations, figures and files. Created by the scaffold; the experiment function
    fills it and returns nothing."""

    def __init__(self, exp: Experiment, robot_name: str, opts: Options) -> None:
        from . import Output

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
        #: called as ``f(run, key, result)`` when :meth:`sim` meets a diverged run, before it stops
        self.on_diverged: Callable[[Run, str, Result], None] | None = None

    # -- inputs
    @cached_property
    def robot(self) -> Robot:
        """The robot of the run (``--robot``), loaded once."""
        from ..robot import load

        rob = load(self.robot_name)
        self.out.robot = rob.name
        return rob

    def use_robot(self, robot: Robot) -> Robot:
        """Run on ``robot`` instead (an experiment that picks its own arm, e.g. hw8's link1)."""
        self.__dict__["robot"] = robot
        self.out.robot = robot.name
        return robot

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
        from . import default_out_dir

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
        from . import Comparison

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
        """:func:`acs.sim.simulate` as run ``key`` (kept in the results, animated with ``--animate``;
        ``name``, default ``key``, names it in its warnings); a diverged run sets the status
        ``diverged`` and, with ``stop``, ends the experiment there."""
        from ..sim import simulate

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
        from .. import plotting

        self.out.figures[key] = fig
        path = plotting.save(fig, self.out_dir / f"{key}.png")
        self.out.files.append(path)
        return path

    def file(self, path: Path | str) -> Path:
        """A file the run wrote (listed in the output)."""
        p = Path(path)
        self.out.files.append(p)
        return p

    # -- the end (called by the scaffold)
    def finish(self, caught: Sequence[warnings.WarningMessage]) -> Output:
        out = self.out
        for msg in dict.fromkeys(str(w.message) for w in caught):
            if msg not in out.warnings:
                out.warnings.append(msg)
        from ..sim import Result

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
            from ..io import atomic_write_text
            from . import jsonable

            path = self.out_dir / "metrics.json"
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(path, json.dumps(jsonable(out.metrics), indent=2))
            out.files.append(path)
        return out


def finite_or_none(x: Any) -> float | None:
    """``float(x)``, or None when it is None or not finite (for a table cell or a metric)."""
    if x is None:
        return None
    f = float(x)
    return f if math.isfinite(f) else None


def fmt_matrix(M: Any, fmt: str = "{:.4f}", indent: str = "  ") -> str:
    """The rows of a matrix, one line each, its columns right-aligned, each number with ``fmt``."""
    rows = [[_cell(v, fmt) for v in row] for row in np.atleast_2d(np.asarray(M, dtype=float))]
    width = max((len(c) for row in rows for c in row), default=0)
    return "\n".join(indent + "  ".join(c.rjust(width) for c in row) for row in rows)


__all__ = ["Column", "Diverged", "NoConfig", "QUICK_FIGURES", "Run", "Status", "Table", "add_config_arguments",
           "build_config", "fmt_matrix", "fmt_vector", "option", "second_order_response", "settling_text",
           "settling_time"]
