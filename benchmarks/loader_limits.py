"""What a hostile URDF costs ``acs.load``: the caps of the XML pre-scan, measured.

Not a test: run it as ``python benchmarks/loader_limits.py`` (``--repeat``). Each case is the
shipped RRR's URDF with padding inside its ``world`` link (an element urdfdom ignores); the figures
are CPU seconds (``time.process_time``: the machine is shared), the best of ``--repeat`` runs:

- ``N attributes on one element``: refused by the pre-scan (urdfdom's parser, which used to see the
  file, takes a time quadratic in N: 3 s at 20 000, 132 s at 100 000);
- ``nested N deep``: refused by the pre-scan (ElementTree's copy and serializer recursed);
- ``an entity expanded 1000 times``: refused by the pre-scan;
- ``one element at the caps``: an element with MAX_XML_ATTRIBUTES attributes at depth
  MAX_XML_DEPTH, loaded (what a file just inside the caps costs);
- ``10 MB at the caps``: the file filled to MAX_URDF_BYTES with elements of MAX_XML_ATTRIBUTES
  attributes, one chain nested MAX_XML_DEPTH deep, loaded (the worst a file inside every cap costs:
  linear in the size, dominated by ElementTree's serializer and urdfdom).
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import acs
from acs.errors import URDFError
from acs.model_source import MAX_URDF_BYTES, MAX_XML_ATTRIBUTES, MAX_XML_DEPTH
from acs.robots import URDF_DIR

BASE = (URDF_DIR / "rrr.urdf").read_text()
WORLD = '<link name="world"/>'


def _attrs(n: int) -> str:
    return "".join(f' a{i}="1"' for i in range(n))


def _cases() -> dict[str, str]:
    at_cap = "<n>" * (MAX_XML_DEPTH - 3) + f"<x{_attrs(MAX_XML_ATTRIBUTES)}/>" + "</n>" * (MAX_XML_DEPTH - 3)
    one = f"<x{_attrs(MAX_XML_ATTRIBUTES)}/>"
    room = MAX_URDF_BYTES - len(BASE) - len(at_cap) - 200
    cases = {
        "20000 attributes on one element (refused)": f'<link name="world"{_attrs(20_000)}/>',
        "100000 attributes on one element (refused)": f'<link name="world"{_attrs(100_000)}/>',
        "nested 1000 deep (refused)": '<link name="world">' + "<n>" * 1000 + "</n>" * 1000 + "</link>",
        "one element at the caps (loads)": f'<link name="world">{at_cap}</link>',
        "10 MB at the caps (loads)": f'<link name="world">{at_cap}{one * (room // len(one))}</link>',
    }
    out = {k: BASE.replace(WORLD, v) for k, v in cases.items()}
    out["an entity expanded 1000 times (refused)"] = BASE.replace(
        '<?xml version="1.0"?>', '<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY e "' + "x" * 7000 + '">]>'
    ).replace(WORLD, '<link name="world"><a>' + "&e;" * 1000 + "</a></link>")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    acs.load("rrr")  # imports and first-call costs out of the figures
    print(f"{'case':<45} {'size':>9} {'CPU s':>8}  result")
    with tempfile.TemporaryDirectory(prefix="acs_bench_") as tmp:
        for name, text in _cases().items():
            path = Path(tmp) / "arm.urdf"
            path.write_text(text)
            best, result = float("inf"), ""
            for _ in range(args.repeat):
                t0 = time.process_time()
                try:
                    robot = acs.load(path)
                    result = f"loaded, nq = {robot.nq}"
                except URDFError as exc:
                    result = str(exc).split(": ", 1)[1][:70]
                best = min(best, time.process_time() - t0)
            print(f"{name:<45} {len(text) / 1e6:>7.2f}MB {best:>8.3f}  {result}")


if __name__ == "__main__":
    main()
