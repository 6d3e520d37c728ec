"""Homeworks and studies: each is a function registered once, exposed by the CLI and the report.

An experiment module in this package defines functions decorated with :func:`register`::

    @dataclass(frozen=True)
    class Hw3Config:
        v: tuple[float, ...] | None = option(None, "joint velocities at the state", unit="rad/s | m/s")

    @register("hw3", "Dynamic model: B, C, g and the gravity table", robots=("rrr", "rpr", "irb1600"),
              group="dynamics", config=Hw3Config)
    def hw3(run: Run, cfg: Hw3Config) -> None:
        ...

The function fills a :class:`~acs.experiments._run.Run` (its robot, text, tables, metrics,
comparisons, simulations, figures) and returns nothing; the scaffold (:meth:`Experiment.run`) builds
the config from ``Options.extra`` (or the CLI flags the config declares), captures the warnings,
sets the typed :class:`~acs.experiments._run.Status` and returns an :class:`Output`. ``Options``
carries the flags every command shares (``--q``, ``--json``, ``--symbolic``, ``--out``,
``--quick``, ``--animate``, ``--live``). Modules are discovered automatically: a new
``acs/experiments/<name>.py`` needs no edit here (see CONTRIBUTING.md).
"""
from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

from ..errors import unknown_name
from ..io import jsonable  # noqa: F401  (acs.experiments.jsonable, as before)
from ._run import Column, Diverged, NoConfig, Run, Status, Table, build_config, option  # noqa: F401  (the scaffold)


@dataclass
class Options:
    """Flags common to every experiment.

    q : configuration given with ``--q`` (or None); symbolic : print closed forms;
    out_dir : where plots and pages go (``out/<name>/<robot>`` by default); quick : a shortened
    run (tests, the report's smoke mode); animate : write the meshcat HTML page; live : serve
    meshcat until Ctrl-C; plots : write PNGs; extra : the experiment's own flags by dest name.
    """

    q: list[float] | None = None
    symbolic: bool = False
    out_dir: Path | None = None
    quick: bool = False
    animate: bool = False
    live: bool = False
    plots: bool = True
    extra: dict[str, Any] = field(default_factory=dict)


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
        whenever acs's value or the deviation is NaN or infinite (:mod:`acs.checks`)."""
        from ..checks import within

        dev = self.deviation
        if dev is None:
            return None
        tol = float(self.tolerance) if self.tolerance is not None else 1e-9 + 5e-3 * abs(float(self.published))  # type: ignore[arg-type]
        return within(abs(dev), tol)

    @property
    def not_a_number(self) -> bool:
        """acs's value is a float NaN (a computation went wrong, never a result)."""
        import numpy as np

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
            from ..errors import InputValueError

            raise InputValueError(f"robot: an empty name; give one of {', '.join(self.robots)} or a URDF path "
                                  "(None runs the default arm)")
        robot_name = robot_name or self.default_robot or self.robots[0]
        opts = opts or Options()
        import warnings

        cfg = build_config(self.config, dict(opts.extra), self.name)
        run = Run(self, robot_name, opts)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                self.func(run, cfg)
            except Diverged:
                pass
        return run.finish(caught)


REGISTRY: dict[str, Experiment] = {}


def register(name: str, title: str, *, robots: Sequence[str], group: str, config: type = NoConfig,
             default_robot: str | None = None, seed: str = "000") -> Callable:
    """Register ``func(run, cfg)`` as experiment ``name`` (a CLI subcommand and a report page).

    ``robots`` are the arms the report runs it on; any other robot name or URDF path is
    accepted on the command line where the experiment supports it. ``config`` is a frozen
    dataclass whose fields (declared with :func:`~acs.experiments._run.option`) become the
    command's own flags (:class:`~acs.experiments._run.NoConfig` when it has none).
    """

    def deco(func: Callable[..., Any]) -> Callable[..., Any]:
        if name in REGISTRY:
            raise ValueError(f"experiment {name!r} registered twice")
        REGISTRY[name] = Experiment(name, title, func, tuple(robots), group, default_robot, seed, config)
        return func

    return deco


_LOADED = False


def load_all() -> dict[str, Experiment]:
    """Import every module of this package (each registers its experiments) and return the registry."""
    global _LOADED
    if not _LOADED:
        for mod in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
            if not mod.name.startswith("_"):
                importlib.import_module(f"{__name__}.{mod.name}")
        ordered = [(n, REGISTRY[n]) for n in order(REGISTRY)]
        REGISTRY.clear()
        REGISTRY.update(ordered)
        _LOADED = True
    return REGISTRY


def order(reg: dict[str, Experiment]) -> list[str]:
    """The one order of the experiments (``acs list``, the report, the docs): hw1 … hw14 by number,
    every other study right after the last homework of its group, by name."""
    import re

    def number(name: str) -> int | None:
        m = re.fullmatch(r"hw(\d+)", name)
        return int(m.group(1)) if m else None

    last_of_group: dict[str, int] = {}
    for name, exp in reg.items():
        k = number(name)
        if k is not None:
            last_of_group[exp.group] = max(last_of_group.get(exp.group, 0), k)

    def key(name: str) -> tuple[float, int, str]:
        k = number(name)
        if k is not None:
            return (float(k), 0, "")
        return (last_of_group.get(reg[name].group, 1000) + 0.5, 1, name)

    return sorted(reg, key=key)


def get(name: str) -> Experiment:
    reg = load_all()
    if name not in reg:
        raise unknown_name("homework", name, reg)
    return reg[name]


def published() -> dict[str, Any]:
    """The numbers printed in the three reports (``acs/data/published.json``, a copy of the
    transcription ``shared/seeds/published.json`` shipped with the package)."""
    import json
    from importlib import resources

    return json.loads(resources.files("acs").joinpath("data/published.json").read_text(encoding="utf-8"))


def default_out_dir(name: str, robot: str) -> Path:
    return Path("out") / name / Path(robot).stem
