"""Plain-text tables, written once: [`Table`][acs.tables.Table] prints them (`Table.text`), gives them as
JSON-ready rows ([`Table.records`][acs.tables.Table.records]) and hands its keyed columns to an experiment's metrics
([`Table.metrics`][acs.tables.Table.metrics]). Every command of acs prints its tables through this one formatter.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

#: significant digits a number shows in acs's tables (the terminal's and the report's)
DIGITS = 4
#: a number below this fraction of the largest magnitude beside it (its column) is round-off: printed as 0
ROUNDOFF = 1e-12
#: magnitudes printed in fixed point (``0.001234``, ``3069``); outside it, scientific (``1.234e-05``)
FIXED_RANGE = (1e-3, 1e4)
#: most significant digits the largest number of a fixed-point column shows beyond `DIGITS`
EXTRA_DIGITS = 3


def _flat_numbers(values: Any) -> list[float]:
    """Every real number in ``values`` (nested lists, tuples and arrays), bools and text left out."""
    out: list[float] = []
    for v in (values if isinstance(values, (list, tuple, np.ndarray)) else [values]):
        if isinstance(v, (list, tuple, np.ndarray)):
            out += _flat_numbers(list(np.asarray(v, dtype=object).reshape(-1)))
        elif isinstance(v, (bool, np.bool_, str)) or v is None:
            continue
        else:
            try:
                out.append(float(v))
            except (TypeError, ValueError):
                continue
    return out


def _is_integer_type(v: Any) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


def number_formatter(values: Any, digits: int = DIGITS) -> Callable[[Any], str]:
    """One number format for a set of numbers (a table column), chosen by their magnitudes.

    * a number below `ROUNDOFF` times the largest magnitude of ``values`` is round-off and
      prints as ``0`` (the theory's ``1.0e-33`` beside ``0.154``); so does ``-0.0``;
    * whole numbers (ints, or floats that are all whole) print as integers: ``4``, not ``4.0000``;
    * numbers in `FIXED_RANGE` print in fixed point with one number of decimals for all of
      them: the decimals that give the smallest one ``digits`` significant digits, at most
      ``digits`` + `EXTRA_DIGITS` significant digits for the largest (``3068.9``, ``598.7``);
    * the others print in scientific notation with ``digits`` significant digits (``-1.121e-14``);
    * NaN and None print as ``—``, infinities as ``inf``/``-inf``, text as it is, vectors as ``(a, b)``.
    """
    nums = [x for x in _flat_numbers(values) if math.isfinite(x)]
    scale = max((abs(x) for x in nums), default=0.0)
    tiny = ROUNDOFF * scale
    kept = [abs(x) for x in nums if abs(x) > tiny]
    whole = all(x.is_integer() and abs(x) < 1e15 for x in kept)
    lo, hi = FIXED_RANGE
    fixed = [x for x in kept if lo <= x < hi]
    decimals = 0
    if fixed:
        decimals = max(0, max(digits - 1 - math.floor(math.log10(x)) for x in fixed))
        decimals = min(decimals, max(0, digits + EXTRA_DIGITS - 1 - math.floor(math.log10(max(fixed)))))

    def fmt(v: Any) -> str:
        f = _text_or_float(v, fmt)
        if isinstance(f, str):
            return f
        if abs(f) <= tiny or f == 0.0:
            return "0"
        if whole or _is_integer_type(v):
            return str(int(f)) if abs(f) < 1e15 else f"{f:.{digits - 1}e}"
        if lo <= abs(f) < hi:
            s = f"{f:.{decimals}f}"
            return s[1:] if s.startswith("-") and not any(ch in "123456789" for ch in s) else s
        return f"{f:.{digits - 1}e}"

    return fmt


def format_number(x: Any, digits: int = DIGITS) -> str:
    """One number by its magnitude ([`number_formatter`][acs.tables.number_formatter] of the number alone): ``1.029``,
    ``0.0001234`` → ``1.234e-04``, ``4.0`` → ``4``, ``-0.0`` → ``0``."""
    return number_formatter([x], digits)(x)


def format_percent(x: Any, digits: int = 3) -> str:
    """A percentage to ``digits`` significant digits (``0.0412 %``, ``12.3 %``, ``100 %``); None → ``—``."""
    if x is None:
        return "—"
    try:
        f = float(x)
    except (TypeError, ValueError):
        return str(x)
    if not math.isfinite(f):
        return format_number(f)
    if f == 0.0:
        return "0 %"
    e = math.floor(math.log10(abs(f)))
    if -3 <= e < 4:
        s = f"{f:.{max(0, digits - 1 - e)}f}"
        if "." in s:
            s = s.rstrip("0").rstrip(".")
        return f"{s} %"
    return f"{f:.{digits - 1}e} %"


@dataclass(frozen=True)
class Column:
    """One column of a [`Table`][acs.tables.Table]: a header, its values, a unit for the header, a metric
    ``key`` under which the values also go into the run's metrics, and a format for numbers."""

    header: str
    values: Any  # a sequence or an array
    unit: str = ""
    key: str | None = None
    fmt: str | None = None


def _text_or_float(v: Any, each: Callable[[Any], str]) -> str | float:
    """The cell of what is not a finite number — ``—`` for None and NaN, text as it is, ``yes``/``no``,
    a vector as ``(a, b)`` with ``each`` entry formatted by ``each``, ``inf``/``-inf`` — else the number."""
    if v is None:
        return "—"
    if isinstance(v, str):
        return v
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (list, tuple, np.ndarray)):
        return "(" + ", ".join(each(x) for x in np.asarray(v, dtype=object).reshape(-1)) + ")"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(f):
        return "—"
    if math.isinf(f):
        return "inf" if f > 0 else "-inf"
    return f


def _cell(v: Any, fmt: str) -> str:
    f = _text_or_float(v, functools.partial(_cell, fmt=fmt))
    if isinstance(f, str):
        return f
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    s = fmt.format(f)
    if s.startswith("-") and not any(ch in "123456789" for ch in s.split("e")[0]):
        s = ("+" if "+" in fmt else "") + s[1:]  # a tiny negative rounded to zero: "0.0000", not "-0.0000"
    return "0" if s.lstrip("-") in ("0", "0.0", "0e+00") else s  # never "-0"


class Table:
    """A text table whose numbers are written once: `text` prints them, [`records`][acs.tables.Table.records]
    gives them as rows, and every [`Column`][acs.tables.Column] with a ``key`` goes into the run's metrics.

    Build it from columns (``Table([Column(...), ...])``) or from rows
    (``Table.from_rows(headers, rows)``). Numbers print by magnitude, one format per column
    ([`number_formatter`][acs.tables.number_formatter]: `DIGITS` significant digits, round-off as 0), or with the
    column's own ``fmt`` or the table's; NaN and None as ``—``, vectors as ``(a, b, c)``; the first
    column is left-aligned, columns of text left-aligned too, numbers right-aligned.
    """

    def __init__(self, columns: Sequence[Column], *, title: str = "", note: str = "", fmt: str | None = None) -> None:
        lengths = {len(c.values) for c in columns}
        if len(lengths) > 1:
            raise ValueError(f"table {title!r}: columns of different lengths {sorted(lengths)}")
        self.columns = list(columns)
        self.title = title
        self.note = note
        self.fmt = fmt

    @classmethod
    def from_rows(cls, headers: Sequence[str], rows: Sequence[Sequence[Any]], *, units: Sequence[str] | None = None,
                  title: str = "", note: str = "", fmt: str | None = None) -> Table:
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
        cells: list[Callable[[Any], str]] = []
        for c in self.columns:
            spec = c.fmt or self.fmt
            cells.append(number_formatter(list(c.values)) if spec is None else functools.partial(_cell, fmt=spec))
        body = [[cell(v) for v, cell in zip(row, cells, strict=True)] for row in self.rows]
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


__all__ = ["DIGITS", "Column", "Table", "fmt_matrix", "fmt_vector", "format_number", "format_percent",
           "number_formatter"]
