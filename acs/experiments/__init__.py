"""Homeworks and studies: each is a function registered once, exposed by the CLI and the report.

An experiment module in this package defines functions decorated with :func:`register`::

    @register("hw3", "Dynamic model: B, C, g and the gravity table", robots=("rrr", "rpr", "irb1600"),
              group="dynamics")
    def hw3(robot_name: str, opts: Options) -> Output:
        ...

``Options`` carries the flags every command shares (``--q``, ``--json``, ``--symbolic``,
``--out``, ``--quick``, ``--animate``, ``--live``) plus ``extra`` for the experiment's own
flags (declared with ``arguments=[Arg(...)]``). The function returns an :class:`Output`:
text (the tables it prints), machine-readable ``metrics``, ``comparisons`` against the
reports' published values, matplotlib ``figures`` (never shown) and simulation ``results``.
Modules are discovered automatically: a new ``acs/experiments/<name>.py`` needs no edit here.
"""
from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

from ..errors import unknown_name


@dataclass(frozen=True)
class Arg:
    """An extra command-line flag of one experiment (``argparse.add_argument`` keywords)."""

    flags: tuple[str, ...]
    kwargs: dict[str, Any] = field(default_factory=dict)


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


@dataclass(frozen=True)
class Experiment:
    name: str
    title: str
    func: Callable[[str, Options], Output]
    robots: tuple[str, ...]
    group: str
    arguments: tuple[Arg, ...] = ()
    default_robot: str | None = None
    seed: str = "000"

    def run(self, robot_name: str | None, opts: Options | None = None) -> Output:
        if robot_name is not None and not str(robot_name).strip():
            from ..errors import InputValueError

            raise InputValueError(f"robot: an empty name; give one of {', '.join(self.robots)} or a URDF path "
                                  "(None runs the default arm)")
        robot_name = robot_name or self.default_robot or self.robots[0]
        out = self.func(robot_name, opts or Options())
        nan = [c.quantity for c in out.comparisons if c.not_a_number]
        if nan and isinstance(out.metrics, dict):  # a NaN never passes as a result (issue 9 §8)
            status = out.metrics.get("status", "ok")
            note = "not a number: " + ", ".join(nan)
            out.metrics["status"] = note if status in ("ok", None) else f"{status}; {note}"
        return out


REGISTRY: dict[str, Experiment] = {}


def register(name: str, title: str, *, robots: Sequence[str], group: str, arguments: Sequence[Arg] = (),
             default_robot: str | None = None, seed: str = "000") -> Callable:
    """Register ``func`` as experiment ``name`` (a CLI subcommand and a report page).

    ``robots`` are the arms the report runs it on; any other robot name or URDF path is
    accepted on the command line where the experiment supports it.
    """

    def deco(func: Callable[[str, Options], Output]) -> Callable[[str, Options], Output]:
        if name in REGISTRY:
            raise ValueError(f"experiment {name!r} registered twice")
        REGISTRY[name] = Experiment(name, title, func, tuple(robots), group, tuple(arguments),
                                    default_robot, seed)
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
        ordered = sorted(REGISTRY.items(), key=lambda kv: _order(kv[0]))
        REGISTRY.clear()
        REGISTRY.update(ordered)
        _LOADED = True
    return REGISTRY


def _order(name: str) -> tuple[int, int, str]:
    """Homeworks by number (hw1, hw2, …, hw14), then the other studies by name."""
    if name.startswith("hw") and name[2:].isdigit():
        return (0, int(name[2:]), "")
    return (1, 0, name)


def get(name: str) -> Experiment:
    reg = load_all()
    if name not in reg:
        raise unknown_name("homework", name, reg)
    return reg[name]


def jsonable(x: Any) -> Any:
    """``x`` with numpy scalars/arrays, paths and other objects made JSON-serialisable (non-finite → str)."""
    import numpy as np

    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        f = float(x)
        return f if np.isfinite(f) else str(f)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, (str, int, bool)) or x is None:
        return x
    return str(x)


def published() -> dict[str, Any]:
    """The numbers printed in the three reports (``acs/data/published.json``, a copy of the
    transcription ``shared/seeds/published.json`` shipped with the package)."""
    import json
    from importlib import resources

    return json.loads(resources.files("acs").joinpath("data/published.json").read_text(encoding="utf-8"))


def default_out_dir(name: str, robot: str) -> Path:
    return Path("out") / name / Path(robot).stem
