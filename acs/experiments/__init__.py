"""Homeworks and studies: each is a function registered once, exposed by the CLI and the report.

An experiment module in this package defines functions decorated with [`register`][acs.experiments.register]:

    @dataclass(frozen=True)
    class Hw3Config:
        v: tuple[float, ...] | None = option(None, "joint velocities at the state", unit="rad/s | m/s")

    @register("hw3", "Dynamic model: B, C, g and the gravity table", robots=("rrr", "rpr", "irb1600"),
              group="dynamics", config=Hw3Config)
    def hw3(run: Run, cfg: Hw3Config) -> None:
        ...

The function fills a [`Run`][acs.experiments._run.Run] (its robot, text, tables, metrics,
comparisons, simulations, figures) and returns nothing; the scaffold
([`Experiment.run`][acs.experiments._run.Experiment.run]) builds
the config from ``Options.extra`` (or the CLI flags the config declares), captures the warnings,
sets the typed [`Status`][acs.experiments._run.Status] and returns an [`Output`][acs.experiments._run.Output].
``Options``
carries the flags every command shares (``--q``, ``--json``, ``--symbolic``, ``--out``,
``--quick``, ``--animate``, ``--live``). Modules are discovered automatically: a new
``acs/experiments/<name>.py`` needs no edit here (see CONTRIBUTING.md).
"""
from __future__ import annotations

import importlib
import json
import pkgutil
import re
from importlib import resources
from typing import Any, Callable, Iterator, Mapping, Sequence

from ..errors import unknown_name
from ..io import jsonable  # noqa: F401  (acs.experiments.jsonable, as before)
from ._run import (  # noqa: F401  (the scaffold, reached as acs.experiments.Options, .Output, ...)
    Column,
    Comparison,
    Diverged,
    Experiment,
    NoConfig,
    Options,
    Output,
    Run,
    Status,
    Table,
    build_config,
    default_out_dir,
    option,
)

REGISTRY: dict[str, Experiment] = {}


def register(name: str, title: str, *, robots: Sequence[str], group: str, config: type = NoConfig,
             default_robot: str | None = None, seed: str = "000", loops: Callable[..., dict[str, Any]] | None = None,
             linear: Callable[[Any, bool], Any] | None = None, sweep: Any = None) -> Callable:
    """Register ``func(run, cfg)`` as experiment ``name`` (a CLI subcommand and a report page).

    ``robots`` are the arms the report runs it on; any other robot name or URDF path is
    accepted on the command line where the experiment supports it. ``config`` is a frozen
    dataclass whose fields (declared with [`option`][acs.experiments._run.option]) become the
    command's own flags ([`NoConfig`][acs.experiments._run.NoConfig] when it has none).

    The same registration names what the other commands read of the experiment (each optional):

    ``loops``
        ``loops(robot, **settings) -> {key: acs.loop.Loop}``: its closed loops, declared once
        (`acs.experiments.scenarios`); the homework, its linear analysis and its sweep read them.
    ``linear``
        ``linear(robot, quick) -> acs.linear.Analysis``: what ``acs linear NAME`` prints (and the
        report's pole section), built from those loops.
    ``sweep``
        an [`acs.loop.SweepSpec`][acs.loop.SweepSpec] named ``name``: what ``acs sweep NAME`` sweeps.

    ``acs linear`` and ``acs sweep`` list exactly the experiments whose registration gives them
    (`RegistryView`):

        @register("hw6", "Joint-space PD", robots=("rrr", "rpr", "irb1600"), group="joint control",
                  config=Hw6Config, loops=scenarios.hw6_loops, linear=hw6_linear, sweep=scenarios.HW6_SWEEP)
        def hw6(run: Run, cfg: Hw6Config) -> None:
            ...
    """

    def deco(func: Callable[..., Any]) -> Callable[..., Any]:
        if name in REGISTRY:
            raise ValueError(f"experiment {name!r} registered twice")
        if sweep is not None and getattr(sweep, "name", name) != name:
            raise ValueError(f"experiment {name!r}: its sweep is named {sweep.name!r}")
        REGISTRY[name] = Experiment(name, title, func, tuple(robots), group, default_robot, seed, config,
                                    loops=loops, linear=linear, sweep=sweep)
        return func

    return deco


class RegistryView(Mapping[str, Any]):
    """``{name: what its registration gives as attr}`` over the experiments that give it, in the
    registry's order: ``RegistryView("sweep")`` is ``acs sweep``'s subjects, ``RegistryView("linear")``
    ``acs linear``'s. A view, read when used (the registry is loaded then), never a copy."""

    def __init__(self, attr: str) -> None:
        self.attr = attr

    def _items(self) -> dict[str, Any]:
        return {n: v for n, e in load_all().items() if (v := getattr(e, self.attr)) is not None}

    def __getitem__(self, name: str) -> Any:
        return self._items()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._items())

    def __len__(self) -> int:
        return len(self._items())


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
    return json.loads(resources.files("acs").joinpath("data/published.json").read_text(encoding="utf-8"))
