"""Plain-text tables, written once: :class:`Table` prints them (:meth:`Table.text`), gives them as
JSON-ready rows (:meth:`Table.records`) and hands its keyed columns to an experiment's metrics
(:meth:`Table.metrics`). Every command of acs prints its tables through this one formatter.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np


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
    gives them as rows, and every :class:`Column` with a ``key`` goes into the run's metrics.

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


def fmt_matrix(M: Any, fmt: str = "{:.4f}", indent: str = "  ") -> str:
    """The rows of a matrix, one line each, its columns right-aligned, each number with ``fmt``."""
    rows = [[_cell(v, fmt) for v in row] for row in np.atleast_2d(np.asarray(M, dtype=float))]
    width = max((len(c) for row in rows for c in row), default=0)
    return "\n".join(indent + "  ".join(c.rjust(width) for c in row) for row in rows)


__all__ = ["Column", "Table", "fmt_matrix", "fmt_vector"]
