"""The layers of acs, read from the imports (``ast``: nothing is imported or run).

1. An experiment module (``acs/experiments/*.py``) imports library modules, the package itself
   (``from . import Options, register, ...``: names defined in ``acs/experiments/__init__.py``) and the
   scaffold (``._run``) — never a sibling experiment module, and never ``acs.cli`` or ``acs.report``.
   Lazy imports inside functions count the same as the ones at the top.
2. A library module (``acs/*.py``, ``acs/control/``, ``acs/robots/``) imports neither ``acs.experiments``
   nor ``acs.cli`` nor ``acs.report``. Exempt: ``acs/cli.py`` and ``acs/report.py`` (the front ends over
   the registry) and ``acs/__main__.py`` (``python -m acs`` is the CLI). ``acs/sweep.py`` (``acs sweep``)
   may import the package ``acs.experiments`` itself (its own names: the registry, ``published``,
   ``jsonable``) and its scenario data (``acs.experiments.scenarios``: the same set-ups as the homeworks
   it sweeps) but no experiment module.

3. The library's layers (:data:`LAYERS`, lowest first; CONTRIBUTING.md's table): every module of ``acs``
   belongs to one, and imports only modules of its own layer or of a layer below.
4. The import graph of ``acs`` — built from every import statement, at the top of a module, inside a
   function or under ``TYPE_CHECKING`` — has no circle.
5. Below the commands, an import inside a function of a package from outside acs and the standard
   library is of an optional or slow dependency (:data:`LAZY_DEPENDENCIES`); the others go at the top.

Each failure lists every offending import statement as ``file:line: imports MODULE``.
"""
from __future__ import annotations

import ast
import sys
from pathlib import Path

import acs

ROOT = Path(acs.__file__).resolve().parent
#: modules of acs/experiments/ an experiment may import besides the package: the run scaffold, and
#: ``scenarios`` (issue 10 names ``experiments/scenarios.py`` as the home of shared scenario data)
SCAFFOLD = ("_run", "scenarios")
FRONT_ENDS = ("acs.cli", "acs.report")
#: library files that may import anything (the front ends themselves and ``python -m acs``)
EXEMPT = ("cli.py", "report.py", "__main__.py")
#: library files that may import the package acs.experiments (its names, not its modules)
MAY_USE_REGISTRY = ("sweep.py",)

#: the layers of acs, lowest first. A module may import modules of its own layer or of a layer below.
#: An entry names a module, or a package with all its submodules (``acs`` itself: the package file only).
#: ``plotting`` and ``viz`` draw robots and arrays and never simulate, so they sit below the simulator
#: (``Result.plot`` draws through ``plotting``); ``sweep`` is the ``acs sweep`` command over the registry.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("foundation", ("acs.errors", "acs.checks", "acs.io", "acs.tables", "acs.response")),
    ("models", ("acs", "acs.robots", "acs.model_source", "acs.robot", "acs.kinematics", "acs.task_space", "acs.ik",
                "acs.dynamics", "acs.lagrange", "acs.newton_euler", "acs.symbolic")),
    ("presentation", ("acs.plotting", "acs.viz")),
    ("control and simulation", ("acs.control", "acs.trajectory", "acs.environment", "acs.sim", "acs.batch",
                                "acs.linear", "acs.loop", "acs.identification", "acs.user_law")),
    ("experiments", ("acs.experiments",)),
    ("commands", ("acs.sweep", "acs.report", "acs.cli", "acs.__main__")),
)

#: packages imported inside functions, on first use: optional extras, or slow to import
#: (matplotlib about 1 s, sympy, scipy's submodules, python-control, the meshcat viewer's stack)
LAZY_DEPENDENCIES = frozenset({
    "control", "matplotlib", "sympy", "scipy", "dask", "distributed", "meshcat", "umsgpack", "tornado", "zmq",
    "jinja2", "markupsafe", "PIL", "tqdm", "yourdfpy", "coal", "hppfcl", "mujoco",
})


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path: Path, *, package: str) -> list[tuple[int, str]]:
    """``(line, dotted name)`` of everything ``path`` imports, relative imports resolved against
    ``package`` (the package the file lies in), sorted by line.

    ``from X import a, b`` yields ``X`` and ``X.a``, ``X.b`` (each name may be a submodule; callers
    decide by the module list which it is). ``import X.Y`` yields ``X.Y``.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.extend((node.lineno, alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                parts = parts[: len(parts) - (node.level - 1)]
                base = ".".join(parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            out.append((node.lineno, base))
            out.extend((node.lineno, f"{base}.{alias.name}") for alias in node.names if alias.name != "*")
    return sorted(out, key=lambda item: item[0])  # ast.walk is breadth-first: lazy imports came last


def _imports_of(path: Path, root: Path) -> list[tuple[int, str]]:
    name = _module_name(path, root)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    return imports(path, package=package)


def experiment_modules(root: Path = ROOT) -> list[str]:
    """The homework modules of acs/experiments/ (not the package, not the scaffold)."""
    return sorted(p.stem for p in (root / "experiments").glob("*.py")
                  if p.name != "__init__.py" and p.stem not in SCAFFOLD)


def package_names(root: Path = ROOT) -> set[str]:
    """Top-level names bound in acs/experiments/__init__.py (defs, classes, assignments, imports)."""
    tree = ast.parse((root / "experiments" / "__init__.py").read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)):
            for t in node.targets if isinstance(node, ast.Assign) else [node.target]:
                names.update(n.id for n in ast.walk(t) if isinstance(n, ast.Name))
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names.update((a.asname or a.name).split(".")[0] for a in node.names)
    return names


def _under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def _sorted(bad: set[str]) -> list[str]:
    return sorted(bad, key=lambda s: (s.split(":")[0], int(s.split(":")[1])))


def experiment_violations(root: Path = ROOT) -> list[str]:
    """Every import of a sibling experiment module or of a front end by a module of acs/experiments/."""
    homework = experiment_modules(root)
    names = package_names(root)
    bad: set[str] = set()
    for path in sorted((root / "experiments").glob("*.py")):
        me = _module_name(path, root)
        others = [f"acs.experiments.{m}" for m in homework if f"acs.experiments.{m}" != me]
        for line, name in _imports_of(path, root):
            hit = [m for m in (*others, *FRONT_ENDS) if _under(name, m)]
            if hit:
                bad.add(f"acs/experiments/{path.name}:{line}: imports {hit[0]}")
            elif name.count(".") == 2 and name.startswith("acs.experiments."):
                short = name.rsplit(".", 1)[1]  # `from . import short`: a name of the package or the scaffold
                if short not in names and short not in SCAFFOLD and name != me:
                    bad.add(f"acs/experiments/{path.name}:{line}: imports {name} (not a name of the package)")
    return _sorted(bad)


def library_violations(root: Path = ROOT) -> list[str]:
    """Every import of acs.experiments, acs.cli or acs.report by a library module."""
    homework = experiment_modules(root)
    names = package_names(root)
    files = sorted([*root.glob("*.py"), *(root / "control").glob("*.py"), *(root / "robots").glob("*.py")])
    bad: set[str] = set()
    for path in files:
        rel = path.relative_to(root).as_posix()
        if rel in EXEMPT:
            continue
        for line, name in _imports_of(path, root):
            hit = [m for m in FRONT_ENDS if _under(name, m)]
            if not hit and _under(name, "acs.experiments"):
                short = name.split(".")[2] if name.count(".") >= 2 else ""
                allowed = short in ("", "scenarios") or (short in names and short not in homework)
                if rel in MAY_USE_REGISTRY and allowed:
                    continue  # the package, its own names (`from .experiments import published`), the scenarios
                hit = [f"acs.experiments.{short}" if short in homework or short in SCAFFOLD else "acs.experiments"]
            if hit:
                bad.add(f"acs/{rel}:{line}: imports {hit[0]}")
    return _sorted(bad)


def modules(root: Path = ROOT) -> dict[str, Path]:
    """Every module of the package at ``root``: dotted name → file (a package is its ``__init__.py``)."""
    return {_module_name(p, root): p for p in sorted(root.rglob("*.py"))}


def import_graph(root: Path = ROOT) -> dict[str, dict[str, int]]:
    """``module → {module of the package it imports: line of the first such statement}``, read from every
    import statement of the file (top, inside functions, under ``TYPE_CHECKING``).

    ``from P import a`` is an edge to ``P.a`` when that is a module, else to ``P``; ``import P.a`` is an
    edge to ``P.a``; a name below a module (``P.m.f``) is an edge to the module ``P.m``. A package's
    ``__init__`` runs before any of its submodules, but that implicit step is not an edge (as in grimp and
    import-linter): only what a file names counts. Imports made by ``importlib`` (the lazy attributes of
    ``acs`` and ``acs.control``, the registry's discovery) are not statements and are not read.
    """
    mods = modules(root)

    def owner(name: str) -> str | None:
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, dict[str, int]] = {m: {} for m in mods}
    for me, path in mods.items():
        package = me if path.name == "__init__.py" else me.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    parts = package.split(".")
                    parts = parts[: len(parts) - (node.level - 1)]
                    base = ".".join(parts + ([node.module] if node.module else []))
                else:
                    base = node.module or ""
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            else:
                continue
            for target in targets:
                dep = owner(target)
                if dep is not None and dep != me:
                    line = graph[me].get(dep, node.lineno)
                    graph[me][dep] = min(line, node.lineno)
    return graph


def _file(module: str, root: Path) -> str:
    return modules(root)[module].relative_to(root.parent).as_posix()


def import_circles(root: Path = ROOT) -> list[list[str]]:
    """Every circle of :func:`import_graph`: each strongly connected component of more than one module,
    as the import statements that join it (``file:line: imports MODULE``)."""
    graph = import_graph(root)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan's algorithm; the package has ~60 modules, recursion is shallow
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                components.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted([sorted(f"{_file(a, root)}:{line}: imports {b}" for a in comp for b, line in graph[a].items()
                          if b in comp) for comp in components])


def layer_of(module: str, layers: tuple[tuple[str, tuple[str, ...]], ...] = LAYERS) -> int | None:
    """Index in ``layers`` of the entry naming ``module`` (the longest one that covers it), or None."""
    best: tuple[int, int] | None = None
    for k, (_, entries) in enumerate(layers):
        for e in entries:
            if module == e or ("." in e and module.startswith(e + ".")):
                if best is None or len(e) > best[0]:
                    best = (len(e), k)
    return None if best is None else best[1]


def unplaced_modules(root: Path = ROOT, layers: tuple[tuple[str, tuple[str, ...]], ...] = LAYERS) -> list[str]:
    """Modules of the package that no layer names."""
    return sorted(m for m in modules(root) if layer_of(m, layers) is None)


def layer_violations(root: Path = ROOT, layers: tuple[tuple[str, tuple[str, ...]], ...] = LAYERS) -> list[str]:
    """Every import of a module of a higher layer: ``file:line: imports MODULE (layer A imports layer B)``."""
    bad = []
    for me, deps in import_graph(root).items():
        mine = layer_of(me, layers)
        for dep, line in deps.items():
            theirs = layer_of(dep, layers)
            if mine is not None and theirs is not None and theirs > mine:
                bad.append(f"{_file(me, root)}:{line}: imports {dep} "
                           f"({layers[mine][0]} imports {layers[theirs][0]})")
    return _sorted(set(bad))


def function_imports(path: Path) -> list[tuple[int, str]]:
    """``(line, top-level package)`` of every absolute import inside a function of ``path``."""
    out = set()
    for fn in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(fn):
                if isinstance(node, ast.Import):
                    out.update((node.lineno, a.name.split(".")[0]) for a in node.names)
                elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                    out.add((node.lineno, node.module.split(".")[0]))
    return sorted(out)


def lazy_violations(root: Path = ROOT, layers: tuple[tuple[str, tuple[str, ...]], ...] = LAYERS,
                    lazy: frozenset[str] = LAZY_DEPENDENCIES) -> list[str]:
    """Imports inside functions, below the commands (the last layer), of a package that is neither acs, nor
    the standard library, nor one of ``lazy``."""
    stdlib = set(sys.stdlib_module_names)
    bad = []
    for me, path in modules(root).items():
        k = layer_of(me, layers)
        if k is None or k == len(layers) - 1:
            continue
        for line, top in function_imports(path):
            if top != root.name and top not in stdlib and top not in lazy:
                bad.append(f"{_file(me, root)}:{line}: imports {top} inside a function")
    return _sorted(set(bad))


# ---------------------------------------------------------------------------------- the reader


def test_the_import_reader_resolves_relative_and_lazy_imports(tmp_path: Path) -> None:
    f = tmp_path / "m.py"
    f.write_text("from . import Options, register\nfrom .task_control import table\nfrom .. import plotting\n"
                 "from ..cli import _jsonable\nimport acs.report\n\n\ndef f():\n    from ._run import Run\n")
    assert imports(f, package="acs.experiments") == [
        (1, "acs.experiments"), (1, "acs.experiments.Options"), (1, "acs.experiments.register"),
        (2, "acs.experiments.task_control"), (2, "acs.experiments.task_control.table"),
        (3, "acs"), (3, "acs.plotting"), (4, "acs.cli"), (4, "acs.cli._jsonable"), (5, "acs.report"),
        (9, "acs.experiments._run"), (9, "acs.experiments._run.Run")]
    assert imports(f, package="acs")[3:5] == [(2, "acs.task_control"), (2, "acs.task_control.table")]


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    root = tmp_path / "acs"
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return root


def test_the_rules_flag_a_made_up_tree(tmp_path: Path) -> None:
    """Each kind of breach, and each allowed import, in a small fake package (the rules themselves)."""
    root = _tree(tmp_path, {
        "__init__.py": "",
        "experiments/__init__.py": "from ..errors import unknown_name\n\nREGISTRY = {}\n\n\n"
                                   "def register():\n    pass\n\n\nclass Options:\n    pass\n",
        "experiments/_run.py": "from .. import dynamics\n",
        "experiments/hw_a.py": "from . import Options, register\nfrom ._run import Run\nfrom .. import dynamics\n"
                               "from .hw_b import helper\n",
        "experiments/hw_b.py": "import acs.experiments.hw_a\n\n\ndef f():\n    from ..cli import _jsonable\n"
                               "    from . import hw_a\n    from . import nothing_there\n",
        "dynamics.py": "from .experiments import REGISTRY\n",
        "sweep.py": "from .experiments import REGISTRY, register\nfrom .experiments.hw_a import X\n",
        "cli.py": "from .experiments import hw_a\nfrom . import report\n",
        "control/joint.py": "from ..report import thing\n",
        "robots/rrr.py": "from .. import dynamics\n",
    })
    assert experiment_modules(root) == ["hw_a", "hw_b"]
    assert {"REGISTRY", "register", "Options", "unknown_name"} <= package_names(root)
    assert experiment_violations(root) == [
        "acs/experiments/hw_a.py:4: imports acs.experiments.hw_b",
        "acs/experiments/hw_b.py:1: imports acs.experiments.hw_a",
        "acs/experiments/hw_b.py:5: imports acs.cli",
        "acs/experiments/hw_b.py:6: imports acs.experiments.hw_a",
        "acs/experiments/hw_b.py:7: imports acs.experiments.nothing_there (not a name of the package)",
    ]
    assert library_violations(root) == [
        "acs/control/joint.py:1: imports acs.report",
        "acs/dynamics.py:1: imports acs.experiments",
        "acs/sweep.py:2: imports acs.experiments.hw_a",
    ]


def test_the_real_package_is_read() -> None:
    names = package_names()
    for n in ("Options", "Output", "Comparison", "register", "get", "jsonable", "published"):
        assert n in names, n
    mods = experiment_modules()
    assert "joint_control" in mods and "_run" not in mods and "__init__" not in mods


# ---------------------------------------------------------------------------------- the rules


def test_experiment_modules_import_no_sibling_and_no_front_end() -> None:
    bad = experiment_violations()
    assert not bad, "experiment modules import siblings or front ends:\n" + "\n".join(bad)


def test_library_modules_import_no_experiment_and_no_front_end() -> None:
    bad = library_violations()
    assert not bad, "library modules import acs.experiments / acs.cli / acs.report:\n" + "\n".join(bad)


# ---------------------------------------------------------------------------------- layers and circles


def test_the_graph_reader_and_the_circle_finder_on_a_made_up_tree(tmp_path: Path) -> None:
    """A circle closed by an import inside a function is found; ``from P import sub`` is an edge to the
    submodule, ``from P.m import f`` to the module; a package's ``__init__`` is no implicit edge."""
    root = _tree(tmp_path, {
        "__init__.py": "from .base import thing\n",
        "base.py": "import math\n",
        "low.py": "from .base import thing\nfrom . import base\n",
        "high/__init__.py": "",
        "high/a.py": "from ..low import thing\nfrom . import b\n",
        "high/b.py": "def f():\n    from .a import g\n",
        "high/c.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from . import d\n",
        "high/d.py": "import acs.high.c\n",
    })
    graph = import_graph(root)
    assert graph["acs"] == {"acs.base": 1}
    assert graph["acs.low"] == {"acs.base": 1}
    assert graph["acs.high.a"] == {"acs.low": 1, "acs.high.b": 2}
    assert graph["acs.high.b"] == {"acs.high.a": 2}
    assert graph["acs.high"] == {} and graph["acs.base"] == {}
    assert import_circles(root) == [
        ["acs/high/a.py:2: imports acs.high.b", "acs/high/b.py:2: imports acs.high.a"],
        ["acs/high/c.py:3: imports acs.high.d", "acs/high/d.py:1: imports acs.high.c"],
    ]


def test_the_layer_rule_on_a_made_up_tree(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "__init__.py": "from .low import x\n",
        "low.py": "def f():\n    from .up.mid import y\n",
        "up/__init__.py": "",
        "up/mid.py": "from ..low import x\nfrom . import top\n",
        "up/top.py": "from .. import low\nfrom .mid import y\n",
        "stray.py": "",
    })
    layers = (("bottom", ("acs", "acs.low")), ("middle", ("acs.up",)), ("top", ("acs.up.top",)))
    assert layer_of("acs", layers) == 0 and layer_of("acs.low", layers) == 0
    assert layer_of("acs.up.mid", layers) == 1 and layer_of("acs.up.top", layers) == 2
    assert unplaced_modules(root, layers) == ["acs.stray"]  # "acs" names the package file, not all of acs
    assert layer_violations(root, layers) == [
        "acs/low.py:2: imports acs.up.mid (bottom imports middle)",
        "acs/up/mid.py:2: imports acs.up.top (middle imports top)",
    ]


def test_the_real_graph_holds_imports_inside_functions() -> None:
    graph = import_graph()
    assert "acs.task_space" in graph["acs.ik"] and "acs.task_space" in graph["acs.control.task"]
    assert "acs.ik" in graph["acs.control.task"]
    assert "acs.plotting" in graph["acs.sim"]           # inside Result.plot: matplotlib on first use
    assert "acs.experiments._run" in graph["acs.experiments"]


def test_every_module_has_one_layer() -> None:
    assert unplaced_modules() == [], "add the module to a layer of LAYERS (and CONTRIBUTING.md's table)"
    named = [e for _, entries in LAYERS for e in entries]
    assert len(named) == len(set(named))


def test_each_module_imports_only_its_layer_or_below() -> None:
    bad = layer_violations()
    assert not bad, "imports of a higher layer:\n" + "\n".join(bad)


def test_the_import_graph_has_no_circle() -> None:
    circles = import_circles()
    assert not circles, "import circles (each line an import statement of the circle):\n" + "\n\n".join(
        "\n".join(c) for c in circles)


def test_contributing_lists_the_same_layers() -> None:
    """CONTRIBUTING.md's table "layer (lowest first) | modules | may import" names the layers of
    :data:`LAYERS` in their order, each with its modules (``acs.x`` as `` `x` ``, a package as `` `x/` ``)."""
    text = (ROOT.parent / "CONTRIBUTING.md").read_text(encoding="utf-8")
    rows = text.split("| layer (lowest first) | modules | may import |\n|---|---|---|\n", 1)[1].split("\n\n", 1)[0]
    table = [(cells[0], cells[1]) for cells in ([c.strip() for c in row.strip("|").split("|")]
                                                 for row in rows.splitlines())]
    assert [name for name, _ in table] == [name for name, _ in LAYERS]
    packages = {m for m, p in modules().items() if p.name == "__init__.py"}
    for (name, cell), (_, entries) in zip(table, LAYERS):
        for e in entries:
            short = e if e == "acs" else e.removeprefix("acs.") + ("/" if e in packages else "")
            assert f"`{short}`" in cell, f"CONTRIBUTING.md: the {name} layer does not name `{short}`"


def test_the_lazy_import_rule_on_a_made_up_tree(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "__init__.py": "",
        "low.py": "import numpy\n\n\ndef f():\n    import json\n    import matplotlib.pyplot\n"
                  "    from numpy import linalg\n    from . import top\n    import pinocchio as pin\n",
        "top.py": "def g():\n    import numpy\n",
    })
    layers = (("library", ("acs", "acs.low")), ("commands", ("acs.top",)))
    assert function_imports(root / "low.py") == [(5, "json"), (6, "matplotlib"), (7, "numpy"), (9, "pinocchio")]
    assert lazy_violations(root, layers, frozenset({"matplotlib"})) == [
        "acs/low.py:7: imports numpy inside a function",
        "acs/low.py:9: imports pinocchio inside a function",
    ]


def test_imports_inside_functions_are_of_optional_or_slow_dependencies() -> None:
    bad = lazy_violations()
    assert not bad, "import these at the top of the module (or name the dependency in LAZY_DEPENDENCIES " \
                    "with the reason):\n" + "\n".join(bad)


def test_moved_names_are_reached_where_they_were() -> None:
    """The task-space kinematics live in acs.task_space and the scaffold's records in acs.experiments._run;
    acs.control.task and acs.experiments still hand out the same objects."""
    task_space, task, experiments = acs.task_space, acs.control.task, acs.experiments
    for name in ("TASKS", "ROW_NAMES", "task_rows", "pose_error", "target_on_rows", "TaskState", "TaskKinematics"):
        assert getattr(task, name) is getattr(task_space, name), name
    for name in ("Options", "Output", "Comparison", "Experiment", "default_out_dir"):
        assert getattr(experiments, name) is getattr(experiments._run, name), name
