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

Each failure lists every offending import statement as ``file:line: imports MODULE``.
"""
from __future__ import annotations

import ast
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
