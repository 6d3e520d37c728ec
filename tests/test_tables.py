"""acs.tables: the one text-table formatter (layout, numbers, keyed columns)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from acs.tables import Column, Table, fmt_matrix, fmt_vector


def test_text_layout_units_and_cells() -> None:
    t = Table([Column("joint", ["J1", "J2", "J3"]),
               Column("e", np.array([1.23456789e-3, -4e-12, math.nan]), unit="rad", key="error"),
               Column("ok", [True, False, None]),
               Column("n", [1, 20, 300])],
              title="Steady-state error", note="* a note")
    lines = t.text().splitlines()
    assert lines[0] == "Steady-state error" and lines[-1] == "* a note"
    assert lines[1].split() == ["joint", "e", "[rad]", "ok", "n"]
    assert set(lines[2].replace(" ", "")) == {"-"}
    body = [ln.split() for ln in lines[3:6]]
    assert body[0] == ["J1", "0.001235", "yes", "1"]         # 4 significant digits, fixed point
    assert body[1] == ["J2", "-4.000e-12", "no", "20"]       # a small number keeps its sign and exponent
    assert body[2] == ["J3", "—", "—", "300"]                # NaN and None print as a dash
    assert all(ln == ln.rstrip() for ln in lines)  # no trailing spaces
    # numbers right-aligned, the first column left-aligned
    assert lines[3].startswith("J1 ") and lines[5].endswith("300")


def test_zero_is_never_negative_and_formats_are_per_column() -> None:
    t = Table([Column("x", [-1e-9, -0.0, 0.0], fmt="{:.4f}"), Column("y", [-1e-9, 2.0, math.inf])])
    rows = [r.split() for r in t.text().splitlines()[2:]]
    assert [r[0] for r in rows] == ["0.0000", "0.0000", "0.0000"]  # -1e-9 and -0.0 round to an unsigned zero
    assert [r[1] for r in rows] == ["-1.000e-09", "2.000", "inf"]
    assert fmt_vector([1.0, -0.0, 2.5e-7]) == "(1, 0, 2.5e-07)"
    assert fmt_matrix(np.array([[1.0, -2.5], [-1e-9, 10.0]])) == "   1.0000  -2.5000\n   0.0000  10.0000"


def test_keyed_columns_are_the_metrics_and_records_are_the_rows() -> None:
    e = np.array([0.1, 0.2])
    t = Table.from_rows(["joint", "Kp"], [["J1", 10.0], ["J2", 20.0]], units=["", "N m/rad"])
    assert t.records() == [{"joint": "J1", "Kp [N m/rad]": 10.0}, {"joint": "J2", "Kp [N m/rad]": 20.0}]
    assert t.metrics() == {}
    k = Table([Column("joint", ["J1", "J2"]), Column("e", e, key="error")])
    m = k.metrics()
    assert list(m) == ["error"] and m["error"] is e          # the same array, not a copy: written once
    with pytest.raises(ValueError, match="different lengths"):
        Table([Column("a", [1, 2]), Column("b", [1])])
