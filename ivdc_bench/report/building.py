"""The building blocks of the report's sections: values formatted for a table, cells and tables,
and a run's time series read from the results directory with any problem noted.

Each section of the report (the registry :data:`ivdc_bench.report.sections.SECTIONS`) is a
function of the :class:`Page` (the summary, the manifest, the results directory) that returns
what its template shows: plain values, :class:`Table` objects and inline SVG figures.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, Optional

from .. import results
from ..errors import ResultsError

if TYPE_CHECKING:   # the default report's process does not import pandas (its figures are drawn by workers)
    import pandas as pd

DASH = "\u2014"


class Page(NamedTuple):
    """What a section of the report is built from: the results directory, its manifest and its
    :class:`~ivdc_bench.results.summary.Summary`, the list the section adds what it had to leave
    out to (a time series missing or damaged), and the directory the report names as the
    results' (``shown_as``; None: ``run_dir``)."""

    run_dir: Path
    manifest: dict
    summary: Any
    notes: list
    shown_as: Any = None


def fmt(value: Any, digits: int = 4) -> str:
    """A number for a table: ``digits`` significant digits, None/NaN as an em dash.

    Integers print as integers, large numbers without an exponent, booleans as yes/no.
    """
    if value is None:
        return DASH
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return DASH
        if value == 0.0:
            return "0"
        if abs(value) >= 10 ** digits:
            return f"{value:.0f}"
        return f"{value:.{digits}g}"
    if isinstance(value, (list, tuple)):
        return ", ".join(fmt(v, digits) for v in value)
    text = str(value)
    return text if text else DASH


#: Decimals of a steering amplitude in the report [deg]: the series is 0.5A steps of an A rounded
#: to 0.1 deg, so 0.01 deg shows every amplitude exactly (4.5 x 22.5 = 101.25).
AMPLITUDE_DECIMALS = 2


def _number(value: Any, ints_as_text: bool = False):
    """``(float, None)`` for a finite number, else ``(None, text)``: :func:`fmt`'s text of a
    non-number (None, a boolean, a string; an int too with ``ints_as_text``), an em dash for NaN."""
    if value is None or isinstance(value, bool) or (ints_as_text and isinstance(value, int)):
        return None, fmt(value)
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None, fmt(value)
    return (x, None) if math.isfinite(x) else (None, DASH)


def fixed(value: Any, decimals: int) -> str:
    """A number with ``decimals`` decimals (None/NaN as an em dash); a minus sign, not a hyphen."""
    x, text = _number(value)
    if x is None:
        return text
    text = f"{x:.{decimals}f}"
    if float(text) == 0.0:
        text = text.lstrip("-")                    # no "-0.00"
    return text.replace("-", "\u2212")


def significant(value: Any, digits: int = 4) -> str:
    """A number with ``digits`` significant digits, trailing zeros kept (``1.570``, ``25.10``,
    ``1648``), so the values of a column all show the same precision; a whole number as it is
    (a set value: ``52`` km/h of a speed ladder), None/NaN as an em dash, a minus sign, not a
    hyphen, and no exponent from 10**digits up."""
    x, text = _number(value, ints_as_text=True)
    if x is None:
        return text
    if x == 0.0:
        return "0"
    if x.is_integer() and abs(x) < 1e15:
        return f"{x:.0f}".replace("-", "\u2212")
    text = f"{x:.0f}" if abs(x) >= 10 ** (digits - 1) else f"{x:#.{digits}g}".rstrip(".")
    return text.replace("-", "\u2212")


def with_uncertainty(value: Any, u: Any, decimals: int) -> str:
    """``value`` with ``decimals`` decimals and its numerical uncertainty ``u`` beside it
    (``−20.84 ± 0.02``; a ``u`` too small for those decimals keeps one significant digit,
    ``1.576 ± 0.0003``); without a ``u`` the value alone (:func:`fixed`)."""
    text = fixed(value, decimals)
    x, _ = _number(u)
    if x is None or _number(value)[0] is None:
        return text
    shown = decimals if x == 0.0 or x >= 10.0 ** -decimals else min(9, -math.floor(math.log10(x)))
    return f"{text} \u00b1 {fixed(x, shown)}"


def uncertainty_column(header: str, key: str, rows, digits: int = 4):
    """A table column ``(header, row -> Cell)`` of ``key`` with its uncertainty
    (:func:`ivdc_bench.procedures.uncertainty.unc_column`) beside it, every value of ``rows`` with the
    decimals that give the column's largest ``digits`` significant digits."""
    from ..procedures.uncertainty import unc_column

    decimals = column_decimals([r.get(key) for r in rows if isinstance(r.get(key), float)], digits)
    unc = unc_column(key)
    return header, lambda r: Cell(with_uncertainty(r.get(key), r.get(unc), decimals), "num")


def amplitude_text(value: Any) -> str:
    """A steering amplitude [deg] to 0.01 deg (``101.25``)."""
    return fixed(value, AMPLITUDE_DECIMALS)


def amplitude_cell(value: Any) -> "Cell":
    return Cell(amplitude_text(value), "num")


#: Units as a table header prints them (inside the header's brackets).
_UNIT_SYMBOLS = (("deg/s", "\u00b0/s"), ("deg/g", "\u00b0/g"), ("deg", "\u00b0"), ("m/s^2", "m/s\u00b2"),
                 ("N m", "N\u00b7m"))


def typeset(header: str) -> str:
    """A table header with its bracketed unit typeset: ``[deg/s]`` -> ``[°/s]``, ``[m/s^2]`` -> ``[m/s²]``."""
    def unit(m):
        u = m.group(1)
        for ascii_, symbol in _UNIT_SYMBOLS:
            u = re.sub(rf"(?<![A-Za-z]){re.escape(ascii_)}(?![A-Za-z])", symbol, u)
        return f"[{u}]"

    return re.sub(r"\[([^\]]+)\]", unit, header)


def column_decimals(values, digits: int = 4) -> int:
    """Decimals that give the largest magnitude of ``values`` ``digits`` significant digits, for
    every value of a column alike (at most 6; 0 for an all-empty column)."""
    finite = [abs(float(v)) for v in values
              if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(float(v))]
    largest = max(finite, default=0.0)
    if largest == 0.0:
        return 0 if not finite else digits - 1
    return int(min(6, max(0, digits - 1 - math.floor(math.log10(largest)))))


class Cell(NamedTuple):
    text: str
    cls: str = ""
    link: str = ""        #: a link of the cell (a run's row to the run explorer: ``#run=<key>``)


class Table(NamedTuple):
    caption: str
    headers: list
    rows: list            # list of (row_class, [Cell, ...])
    cls: str = "data"
    id: str = ""


def cell(value, digits=4) -> Cell:
    return Cell(fmt(value, digits), "num" if isinstance(value, (int, float)) and not isinstance(value, bool) else "")


def pass_cell(value, applies=True) -> Cell:
    if not applies or value is None:
        return Cell("n/a", "na")
    return Cell("pass", "pass") if bool(value) else Cell("fail", "fail")


def holds_cell(value) -> Cell:
    if value is None:
        return Cell("not checked", "na")
    return Cell("holds", "pass") if bool(value) else Cell("does not hold", "fail")


def outcome_cell(value) -> Cell:
    if value is None:
        return Cell(DASH, "na")
    text = str(value)
    return Cell(text, "ok" if text == "ok" else "fail")


#: Significant digits of every number of a table's columns (:func:`significant`: trailing zeros
#: kept, so a column shows one precision); the SwD run tables, whose columns span little, give
#: a column one number of decimals instead (``column_digits``).
TABLE_DIGITS = 4


def make_table(caption, columns, rows, *, cls="data", id="", row_class=None, row_link=None,
               column_digits=None, significant_digits=None) -> Table:
    """``columns``: (header, function row -> Cell | value); ``row_link``: row -> the first
    cell's link (or ""). ``column_digits``: each column of plain floats gets one number of
    decimals, the one that gives its largest value that many significant digits
    (:func:`column_decimals`), so a column reads alike; ``significant_digits``: every plain float
    that many significant digits, trailing zeros kept (:func:`significant`); neither: each value
    its own 4 digits, trailing zeros dropped (key-value tables)."""
    rows = list(rows)
    raw = [[get(r) for _, get in columns] for r in rows]
    decimals = ([column_decimals([vals[j] for vals in raw if isinstance(vals[j], float)], column_digits)
                 for j in range(len(columns))] if column_digits else None)
    body = []
    for r, vals in zip(rows, raw):
        cells = []
        for j, v in enumerate(vals):
            if isinstance(v, Cell):
                cells.append(v)
            elif decimals is not None and isinstance(v, float):
                cells.append(Cell(fixed(v, decimals[j]), "num"))
            elif significant_digits and isinstance(v, float):
                cells.append(Cell(significant(v, significant_digits), "num"))
            else:
                cells.append(cell(v))
        if row_link is not None and cells and (link := row_link(r)):
            cells[0] = cells[0]._replace(link=link)
        body.append((row_class(r) if row_class else "", cells))
    return Table(caption, [typeset(h) for h, _ in columns], body, cls, id)


def explorer_link(procedure: str):
    """``row -> "#run=<procedure>/<run_id>"``: a table row's link to its run in the run explorer."""
    return lambda r: f"#run={procedure}/{r['run_id']}" if r.get("run_id") else ""


def field(key):
    """``row -> row[key]`` (None when missing); its ``key`` is kept, so :func:`with_uncertainties`
    can put the column's uncertainty beside it."""
    def get(r):
        return r.get(key)

    get.key = key
    return get


def with_uncertainties(columns, rows, digits: int = 4) -> list:
    """``columns`` with every :func:`field` column whose uncertainty some row carries shown as
    ``value ± u`` (:func:`uncertainty_column`); the others as they are."""
    from ..procedures.uncertainty import unc_column

    out = []
    for header, get in columns:
        key = getattr(get, "key", None)
        if key is not None and any(unc_column(key) in r for r in rows):
            out.append(uncertainty_column(header, key, rows, digits))
        else:
            out.append((header, get))
    return out


def fail_row(row) -> str:
    """The row class of a table row: ``row-fail`` when its run or sample failed."""
    return "row-fail" if row.get("passed") is False else ""


def _noted(read, notes: list, *args):
    """``read(*args)``, or None with its :class:`~ivdc_bench.errors.ResultsError` added to ``notes``."""
    try:
        return read(*args)
    except ResultsError as e:
        notes.append(str(e))
        return None


def read_columns(run_dir: Path, procedure: str, run_id: str, notes: list, names=None) -> Optional[dict]:
    """Run ``run_id`` of ``procedure``'s signals as a dict of arrays
    (:func:`ivdc_bench.results.store.read_timeseries_columns`; only ``names`` when given), or None with
    the problem added to ``notes``."""
    cols = _noted(results.read_timeseries_columns, notes, run_dir, procedure, run_id, names)
    if cols is None or names is None:
        return cols
    return {n: cols[n] for n in names if n in cols}


def read_series(run_dir: Path, procedure: str, run_id: str, notes: list) -> Optional[pd.DataFrame]:
    """Run ``run_id`` of ``procedure``'s time series (:func:`ivdc_bench.results.store.read_timeseries`), or None
    with the problem added to ``notes``."""
    return _noted(results.read_timeseries, notes, run_dir, procedure, run_id)
