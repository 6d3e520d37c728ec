"""The arms acs ships: one definition each, and the DH → URDF writer.

``DEFINITIONS`` maps a name to its [`ArmDefinition`][acs.robots.dh.ArmDefinition];
``write_all(urdf_dir)`` regenerates ``acs/urdf/<name>.urdf`` from them.
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterable

from . import irb1600, link1, rpr, rrr
from .dh import ArmDefinition, DHRow, Inertial, JointLimits, Motor, dh_matrix, write_urdf

DEFINITIONS: dict[str, ArmDefinition] = {
    d.name: d for d in (rrr.DEFINITION, rpr.DEFINITION, irb1600.DEFINITION, link1.DEFINITION)
}

URDF_DIR = Path(__file__).resolve().parents[1] / "urdf"  # package data: acs/urdf/<name>.urdf


def canonical_name(name: str, names: Iterable[str] | None = None) -> str:
    """The robot name ``name`` spells, case ignored (``RRR`` → ``rrr``), among ``names`` (default: the
    shipped arms); ``name`` itself when it is one exactly, matches none, or is the path of a file."""
    names = list(DEFINITIONS) if names is None else list(names)
    if name in names:
        return name
    matches = [n for n in names if n.lower() == str(name).lower()]
    if len(matches) == 1 and not Path(name).exists():
        return matches[0]
    return name


def write_all(urdf_dir: Path = URDF_DIR) -> list[Path]:
    """Write ``<name>.urdf`` for every definition into ``urdf_dir``; returns the paths."""
    from ..io import atomic_write_text  # only here: `import acs` loads this package, and not acs.io

    paths = []
    for name, definition in DEFINITIONS.items():
        path = urdf_dir / f"{name}.urdf"
        atomic_write_text(path, write_urdf(definition))
        paths.append(path)
    return paths


__all__ = ["DEFINITIONS", "ArmDefinition", "canonical_name", "DHRow", "Inertial", "JointLimits", "Motor", "dh_matrix",
           "write_urdf", "write_all", "URDF_DIR"]


if __name__ == "__main__":  # python -m acs.robots
    for p in write_all():
        print(p)
