"""Measured test data in: CSV and ASAM MDF 3/4 track logs, and the bench's own time series.

Every reader returns one :class:`LoggedRun` in SI units (s, rad, rad/s, m/s^2, m/s, m: the units
of the signal table, :data:`ivdc_bench.measured.mapping.SI_UNITS`) and the bench's sign
convention (ISO 8855: positive handwheel angle, yaw rate and lateral acceleration = left turn;
positive roll = left side up, the body leaning right). Logs are read through a
:class:`~ivdc_bench.measured.mapping.LogMapping`; the bench's own time series need none.

Every problem is reported with the file (and the mapping key or the column) it concerns, as
:class:`LogDataError` (a :class:`ivdc_bench.errors.DataError`).
"""

from __future__ import annotations

import codecs
import csv
import gc
import os
import re
import stat
import sys
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Optional

import numpy as np
import pandas as pd

from ..errors import DataError
from ..regulation.signal_processing import is_uniform
from .mapping import (
    CHANNEL_SIGNALS,
    MAX_GAP_S,
    OPTIONAL_CHANNELS,
    REQUIRED_CHANNELS,
    UNITS,
    CsvOptions,
    normalise_unit,
    unit_from_label,
)

#: File suffixes read as CSV / as ASAM MDF (MDF 3 ``.mdf``/``.dat``, MDF 4 ``.mf4``).
CSV_SUFFIXES = (".csv", ".txt")
MDF_SUFFIXES = (".mf4", ".mdf", ".dat")
LOG_SUFFIXES = CSV_SUFFIXES + MDF_SUFFIXES


class LogDataError(DataError):
    """A log file cannot be used; ``source`` is the file, ``problem`` what is wrong with it.

    ``missing_column`` is True when a mapped column or channel is not in the file (the layout does
    not fit the file), False when the layout fits and the data are wrong."""

    def __init__(self, source, problem, missing_column=False):
        self.source = str(source)
        self.problem = str(problem)
        self.missing_column = bool(missing_column)
        super().__init__(f"{self.source}: {self.problem}")


@dataclass(frozen=True)
class LoggedRun:
    """One run's signals in SI on one strictly increasing time base.

    ``ay_roll_corrected`` is True when ``ay_mps2`` needs no roll correction (the bench's
    simulated CG acceleration, or a logger that did it); otherwise a ``roll_rad`` channel is
    applied by the evaluator. ``notes`` say what the reader did (unit conversion, resampling
    of channel rasters, time shift).
    """

    source: str
    t_s: np.ndarray
    handwheel_rad: np.ndarray
    yaw_rate_rad_s: np.ndarray
    ay_mps2: np.ndarray
    roll_rad: Optional[np.ndarray] = None
    speed_mps: Optional[np.ndarray] = None
    lateral_position_m: Optional[np.ndarray] = None
    side_slip_rad: Optional[np.ndarray] = None
    notes: tuple = ()
    ay_roll_corrected: bool = False
    format: str = "csv"
    channel_labels: dict = field(default_factory=dict)

    @property
    def sample_rate_hz(self):
        return float(1.0 / np.median(np.diff(self.t_s)))

    def channels(self):
        """The logged channels (time first) and their SI arrays; a channel not logged is left out."""
        values = {"time": self.t_s, "handwheel": self.handwheel_rad, "yaw_rate": self.yaw_rate_rad_s,
                  "lateral_acceleration": self.ay_mps2, "roll": self.roll_rad, "speed": self.speed_mps,
                  "lateral_position": self.lateral_position_m, "side_slip": self.side_slip_rad}
        return {channel: x for channel, x in values.items() if x is not None}

    def frame(self):
        """The signals as a DataFrame with the bench's SI column names (time first)."""
        return pd.DataFrame({CHANNEL_SIGNALS[channel]: x for channel, x in self.channels().items()})


def _spans(mask):
    """(start, end) index pairs of the True runs of a boolean array (end exclusive)."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))


def _check_time(source, t, label, max_gap_s=None):
    """Validate a time base [s]: finite, enough samples, no duplicates, increasing, no interval
    longer than ``max_gap_s`` (default :data:`~ivdc_bench.measured.mapping.MAX_GAP_S`). Returns the
    note to keep when the stamps are irregular (jitter, a short dropout: the evaluator resamples
    them), else None."""
    max_gap_s = MAX_GAP_S if max_gap_s is None else float(max_gap_s)
    bad = ~np.isfinite(t)
    if bad.any():
        s, e = _spans(bad)[0]
        raise LogDataError(source, f"time ({label}) has {int(bad.sum())} missing or non-numeric values "
                                   f"(first at data row {s + 1})")
    if t.size < 2:
        raise LogDataError(source, f"the record holds {t.size} sample(s): no time history")
    dt = np.diff(t)
    dup = np.flatnonzero(dt == 0.0)
    if dup.size:
        i = int(dup[0])
        raise LogDataError(source, f"duplicated time stamp {t[i]:.6g} s at data rows {i + 1} and {i + 2} of time "
                                   f"({label}); {dup.size} duplicate(s) in all: time must be strictly increasing")
    back = np.flatnonzero(dt < 0.0)
    if back.size:
        i = int(back[0])
        raise LogDataError(source, f"time ({label}) is not monotonic: it goes back from {t[i]:.6g} s to "
                                   f"{t[i + 1]:.6g} s at data row {i + 2} ({back.size} place(s) in all)")
    med = float(np.median(dt))
    gaps = np.flatnonzero(dt > max_gap_s * (1.0 + 1e-9))
    if gaps.size:
        i = int(gaps[0])
        raise LogDataError(source, f"gap in the time stamps ({label}): {dt[i]:.4g} s without samples after "
                                   f"{t[i]:.6g} s (data row {i + 1}; median interval {med:.4g} s); "
                                   f"{gaps.size} gap(s) in all longer than {max_gap_s:g} s (max_gap_s of the "
                                   "mapping): samples are missing")
    if is_uniform(t):
        return None
    i = int(np.argmax(dt))
    return (f"time stamps ({label}) irregular: intervals {1e3 * dt.min():.3g}-{1e3 * dt.max():.3g} ms (median "
            f"{1e3 * med:.3g} ms; the longest {t[i] - t[0]:.4g} s into the record, within the {1e3 * max_gap_s:g} ms "
            "gap limit): "
            f"resampled to a uniform {1.0 / med:.4g} Hz by linear interpolation before the S7.11 filters")


def _note(notes, note):
    if note is not None and note not in notes:
        notes.append(note)


def _check_values(source, name, label, x, t):
    bad = ~np.isfinite(x)
    if bad.any():
        spans = _spans(bad)
        s, e = spans[0]
        where = f"data rows {s + 1}-{e}" if e - s > 1 else f"data row {s + 1}"
        raise LogDataError(
            source, f"channel {name} ({label}) has {int(bad.sum())} missing (NaN) or non-numeric value(s) in "
                    f"{len(spans)} gap(s), the first at {where} (t = {t[s]:.6g}-{t[e - 1]:.6g} s): "
                    "NaN gaps cannot be evaluated")


def _finish(source, t, signals, labels, notes, fmt, ay_roll_corrected):
    """Shift time to start at 0 and build the LoggedRun (signals: channel -> SI array or None)."""
    if t[0] != 0.0:
        notes.append(f"time shifted by {-t[0]:.6g} s to start at 0 (the log starts at {t[0]:.6g} s)")
        t = t - t[0]
    return LoggedRun(source=str(source), t_s=t, handwheel_rad=signals["handwheel"], yaw_rate_rad_s=signals["yaw_rate"],
                     ay_mps2=signals["lateral_acceleration"], roll_rad=signals.get("roll"),
                     speed_mps=signals.get("speed"), lateral_position_m=signals.get("lateral_position"),
                     side_slip_rad=signals.get("side_slip"),
                     notes=tuple(notes), ay_roll_corrected=bool(ay_roll_corrected), format=fmt,
                     channel_labels=dict(labels))


def _resolve_unit(source, name, spec, found_unit, notes):
    """The unit to use: the mapping's, else the one the file states; LogDataError if neither."""
    file_unit = normalise_unit(found_unit) if found_unit else None
    if spec.unit is not None:
        if file_unit is not None and file_unit != spec.unit and file_unit in UNITS[name]:
            notes.append(f"channel {name}: the mapping says {spec.unit}, the file says {file_unit}; "
                         f"the mapping's {spec.unit} is used")
        return spec.unit
    if file_unit is not None and file_unit in UNITS[name]:
        return file_unit
    stated = f" (the file says {found_unit!r})" if found_unit else ""
    raise LogDataError(source, f"no unit for channel {name} (column {spec.label}){stated}: give "
                               f"channels.{name}.unit, one of {' | '.join(UNITS[name])}")


def _to_si(name, spec, unit, x):
    y = np.asarray(UNITS[name][unit](x), dtype=float)
    return -y if spec.invert else y


# --- CSV ----------------------------------------------------------------------------------------
#: Largest log file read [bytes] (a 30 s record of 100 channels at 1 kHz is about 30 MB).
MAX_LOG_BYTES = 512 * 2**20


def check_log_file(path):
    """Refuse what is not a regular file of at most :data:`MAX_LOG_BYTES` (a FIFO or a device is
    never opened)."""
    path = Path(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        raise LogDataError(path, "no such file" if isinstance(exc, FileNotFoundError)
                           else f"cannot be read: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        raise LogDataError(path, "not a regular file (a directory, device, FIFO or socket)")
    if st.st_size > MAX_LOG_BYTES:
        raise LogDataError(path, f"larger than {MAX_LOG_BYTES // 2**20} MiB")
    if st.st_size == 0:
        raise LogDataError(path, "cannot be read as CSV: the file is empty")


def _encoding(opts):
    """The text encoding: a UTF-8 byte-order mark is dropped (``utf-8-sig``); an unknown name refused."""
    name = opts.encoding.strip().lower().replace("_", "-")
    try:
        codecs.lookup(name)
    except LookupError:
        raise ValueError(f"unknown text encoding {opts.encoding!r} (csv.encoding)") from None
    return "utf-8-sig" if name in ("utf-8", "utf8") else opts.encoding


def _comment_lines(path, encoding, skip_rows):
    """How many lines starting with ``#`` (or empty) follow the ``skip_rows`` skipped lines, before
    the header. LogDataError when the file ends within the skipped lines (or holds only them and
    comments): read line by line, so ``skip_rows: 100000000`` costs one pass, not a list of skips."""
    n = 0
    i = -1
    with open(path, encoding=encoding, errors="replace", newline="") as f:
        for i, line in enumerate(f):
            if i < skip_rows:
                continue
            if line.lstrip().startswith("#") or not line.strip():
                n += 1
                continue
            return n
    lines = i + 1
    if skip_rows >= lines:
        raise LogDataError(path, f"csv.skip_rows ({skip_rows}) exceeds the file's {lines} line(s): no header line "
                                 "after the skipped lines")
    raise LogDataError(path, f"no header line after the {skip_rows} skipped line(s) (csv.skip_rows) and "
                             f"{n} comment or empty line(s)")


def _numeric(values):
    """True when every one of ``values`` (strings, None) reads as a number."""
    vals = [v for v in values if v is not None and not (isinstance(v, float) and np.isnan(v))]
    return bool(vals) and not pd.to_numeric(pd.Series(vals, dtype=object), errors="coerce").isna().any()


def _read_table(path, opts):
    path = Path(path)
    check_log_file(path)
    if opts.delimiter is not None and opts.delimiter == opts.decimal:
        raise LogDataError(path, f"the decimal mark {opts.decimal!r} is also the field separator: set csv.delimiter "
                                 "(e.g. ';' for decimal commas)")
    engine = "python" if opts.delimiter is None else "c"
    header = None
    try:
        encoding = _encoding(opts)
        skip = opts.skip_rows + _comment_lines(path, encoding, opts.skip_rows)
        if opts.units_row:
            header = pd.read_csv(path, sep=opts.delimiter, engine=engine, skiprows=skip, nrows=1,
                                 dtype=str, encoding=encoding, skipinitialspace=True)
            if len(header) and _numeric([str(v).replace(opts.decimal, ".") for v in header.iloc[0]]):
                raise LogDataError(path, "csv.units_row is true, but the line after the header is numeric (a data "
                                         "row, not units): set csv.units_row: false in the mapping")
        units_line = skip + 1
        df = pd.read_csv(path, sep=opts.delimiter, engine=engine,
                         skiprows=(lambda i: i < skip or i == units_line) if opts.units_row else skip,
                         decimal=opts.decimal, encoding=encoding, skipinitialspace=True)
    except LogDataError:
        raise
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, ValueError, csv.Error,
            OSError) as exc:
        text = str(exc).strip().splitlines()
        raise LogDataError(path, f"cannot be read as CSV: {text[0][:200] if text else type(exc).__name__}") from None
    df.columns = [str(c).strip() for c in df.columns]
    if len(df) and not opts.units_row:
        first = pd.to_numeric(df.iloc[0], errors="coerce")
        if first.isna().all() and len(df) > 1 and not pd.to_numeric(df.iloc[1], errors="coerce").isna().all():
            raise LogDataError(path, "the first line after the header is not numeric: a units row? "
                                     "(set csv.units_row: true in the mapping)")
    file_units = {}
    if header is not None and len(header):
        file_units = {str(c).strip(): (None if pd.isna(u) else str(u).strip()) for c, u in header.iloc[0].items()}
    return df, file_units


def _find_column(df, spec):
    """The first of ``spec.names`` among the columns (exact, else ignoring case), and a note."""
    for column in spec.names:
        if column in df.columns:
            return column, None
    for column in spec.names:
        folded = [c for c in df.columns if c.lower() == column.strip().lower()]
        if len(folded) == 1:
            return folded[0], f"column {column!r} matched {folded[0]!r} ignoring case"
    return None, None


def _columns_list(df, limit=12):
    cols = list(df.columns)
    shown = ", ".join(repr(c) for c in cols[:limit])
    return shown + (f", ... ({len(cols)} in all)" if len(cols) > limit else "")


def is_bench_timeseries(columns):
    """True if ``columns`` hold the bench's required SI time-series columns."""
    cols = set(columns)
    return all(CHANNEL_SIGNALS[k] in cols for k in ("time",) + REQUIRED_CHANNELS)


def read_csv_log(path, mapping):
    """Read a CSV track log through ``mapping`` (a :class:`LogMapping`) into a :class:`LoggedRun`.

    Raises
    ------
    LogDataError
        Unreadable file, a mapped column missing, no time column mapped, a unit unknown,
        missing or non-numeric values (NaN gaps), duplicated, non-monotonic or gapped time.
    """
    path = Path(path)
    df, file_units = _read_table(path, mapping.csv)
    return _from_frame(path, df, mapping, file_units)


def _from_frame(path, df, mapping, file_units):
    ch = mapping.channels
    if ch.time is None:
        raise LogDataError(path, "channels.time is not mapped: a CSV log needs a time column")
    notes, labels, raw = [], {}, {}
    for name in ("time",) + REQUIRED_CHANNELS + OPTIONAL_CHANNELS:
        spec = getattr(ch, name)
        if spec is None:
            continue
        col, note = _find_column(df, spec)
        if col is None:
            raise LogDataError(path, f"column {spec.label} (channels.{name}) is not in the file; its columns "
                                     f"are {_columns_list(df)}", missing_column=True)
        if note:
            notes.append(note)
        unit = _resolve_unit(path, name, spec, file_units.get(col) or unit_from_label(col), notes)
        values = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
        raw[name] = _to_si(name, spec, unit, values)
        labels[name] = f"column {col!r}, {unit}" + (", inverted" if spec.invert else "")
    t = raw.pop("time")
    _note(notes, _check_time(path, t, labels["time"], mapping.max_gap_s))
    for name, x in raw.items():
        _check_values(path, name, labels[name], x, t)
    return _finish(path, t, raw, labels, notes, "csv", ch.lateral_acceleration.roll_corrected)


def read_bench_timeseries(path):
    """Read one of the bench's own time series as CSV (``timeseries/<procedure>/<run_id>.csv``,
    written by ``ivdc-bench export`` or ``output.timeseries_csv``).

    The columns are the signals of :data:`~ivdc_bench.measured.mapping.CHANNEL_SIGNALS` (names and
    SI units of the signal table): time, handwheel, yaw rate and lateral acceleration are
    required; roll, speed and lateral position are used when present (the CG's ``y_m`` as the
    lateral position). The simulated lateral acceleration is the CG's, so no roll correction
    applies.
    """
    path = Path(path)
    df, _ = _read_table(path, CsvOptions(delimiter=","))
    return _bench_from_frame(path, df)


def _bench_from_frame(path, df):
    if not is_bench_timeseries(df.columns):
        need = [CHANNEL_SIGNALS[k] for k in ("time",) + REQUIRED_CHANNELS]
        missing = [c for c in need if c not in df.columns]
        raise LogDataError(path, f"not a bench time series and no mapping for its columns: missing "
                                 f"{', '.join(missing)} (columns are {_columns_list(df)}); give --mapping")
    t = pd.to_numeric(df[CHANNEL_SIGNALS["time"]], errors="coerce").to_numpy(float)
    labels = {k: f"column {c!r}" for k, c in CHANNEL_SIGNALS.items() if c in df.columns}
    time_note = _check_time(path, t, labels["time"])
    signals = {}
    for name in REQUIRED_CHANNELS + OPTIONAL_CHANNELS:
        col = CHANNEL_SIGNALS[name]
        if col in df.columns:
            x = pd.to_numeric(df[col], errors="coerce").to_numpy(float)
            _check_values(path, name, labels[name], x, t)
            signals[name] = x
    notes = ["the bench's own time series (SI columns, no mapping)"]
    _note(notes, time_note)
    return _finish(path, t, signals, labels, notes, "bench", True)


# --- ASAM MDF -----------------------------------------------------------------------------------
def _mdf_signal(mdf, path, name, spec):
    found = next((n for n in spec.names if mdf.channels_db.get(n)), None)
    if found is None:
        names = sorted(n for n in mdf.channels_db if not n.startswith("$"))
        shown = ", ".join(repr(n) for n in names[:12]) + (f", ... ({len(names)} in all)" if len(names) > 12 else "")
        raise LogDataError(path, f"channel {spec.label} (channels.{name}) is not in the MDF file; its "
                                 f"channels are {shown}", missing_column=True)
    occurrences = mdf.channels_db[found]
    group, index = occurrences[0]
    sig = mdf.get(found, group=group, index=index)
    samples = np.asarray(sig.samples)
    if samples.ndim != 1 or samples.dtype.kind not in "fiub":
        raise LogDataError(path, f"channel {found!r} (channels.{name}) is not a numeric scalar signal "
                                 f"(dtype {samples.dtype})")
    unit = sig.unit.decode("latin-1") if isinstance(sig.unit, bytes) else sig.unit
    return (found, np.asarray(sig.timestamps, dtype=float), samples.astype(float), unit or None,
            len(occurrences) > 1)


def _asammdf_teardown(unraisable) -> bool:
    """True for the AttributeError asammdf's ``MDF4.__del__`` / ``MDF3.__del__`` raises on an
    object whose ``__init__`` failed part-way (a truncated file: ``close`` reads an attribute the
    constructor never set)."""
    obj = unraisable.object
    return (isinstance(unraisable.exc_value, AttributeError)
            and getattr(obj, "__name__", "") == "__del__"
            and str(getattr(obj, "__module__", "")).startswith("asammdf"))


@contextmanager
def _quiet_asammdf_teardown():
    """Python's unraisable-exception hook without :func:`_asammdf_teardown`'s tracebacks (which it
    would print to stderr as "Exception ignored in: MDF4.__del__"); every other one still reaches
    the previous hook."""
    previous = sys.unraisablehook

    def hook(unraisable):
        if not _asammdf_teardown(unraisable):
            previous(unraisable)

    sys.unraisablehook = hook
    try:
        yield
    finally:
        sys.unraisablehook = previous


def _open_mdf(mdf_class, path):
    """``mdf_class(path)`` (asammdf's MDF), or LogDataError naming why the file cannot be read. The
    part-built object of a failed open is collected inside :func:`_quiet_asammdf_teardown`, so a
    truncated file gives the one line, not asammdf's teardown traceback too."""
    with _quiet_asammdf_teardown():
        try:
            return mdf_class(str(path))
        except Exception as exc:  # noqa: BLE001 - asammdf raises many types for a bad file
            why = re.sub(r"'?<mmap\.mmap[^>]*>'?", "the file", " ".join(str(exc).split()))[:200]
            problem = f"cannot be read as ASAM MDF (truncated, or not an MDF file): {why or type(exc).__name__}"
        gc.collect()                 # the traceback's frames held the object: its __del__ runs here
    raise LogDataError(path, problem)


def read_mdf_log(path, mapping):
    """Read an ASAM MDF 3/4 log (``asammdf``) through ``mapping`` into a :class:`LoggedRun`.

    Channels are found by name (``channels.<name>.column``); the time base is the handwheel
    channel's master (its timestamps, s); channels on other rasters are linearly interpolated
    onto it, and the record is cut to the span every channel covers (noted). A channel's unit
    comes from the mapping, else from the file.
    """
    path = Path(path)
    if not path.is_file():
        raise LogDataError(path, "no such file")
    try:
        from asammdf import MDF
    except ImportError:
        raise LogDataError(path, "reading MDF files needs the asammdf package (pip install asammdf)") from None
    ch = mapping.channels
    notes, labels, raw = [], {}, {}
    mdf = _open_mdf(MDF, path)
    try:
        for name in REQUIRED_CHANNELS + OPTIONAL_CHANNELS:
            spec = getattr(ch, name)
            if spec is None:
                continue
            found, ts, x, unit_in_file, several = _mdf_signal(mdf, path, name, spec)
            if several:
                notes.append(f"channel {found!r} occurs in several groups: the first is used")
            unit = _resolve_unit(path, name, spec, unit_in_file, notes)
            label = f"channel {found!r}, {unit}" + (", inverted" if spec.invert else "")
            _note(notes, _check_time(path, ts, f"master of {found!r}", mapping.max_gap_s))
            _check_values(path, name, label, x, ts)
            raw[name] = (ts, _to_si(name, spec, unit, x))
            labels[name] = label
    finally:
        mdf.close()
    t = raw["handwheel"][0]
    lo = max(ts[0] for ts, _ in raw.values())
    hi = min(ts[-1] for ts, _ in raw.values())
    keep = (t >= lo - 1e-12) & (t <= hi + 1e-12)
    if keep.sum() < 2:
        raise LogDataError(path, "the channels' time spans do not overlap")
    if keep.sum() < t.size:
        notes.append(f"record cut to [{t[keep][0]:.4g}, {t[keep][-1]:.4g}] s, the span every channel covers")
    t = t[keep]
    signals = {}
    for name, (ts, x) in raw.items():
        if ts.shape == raw["handwheel"][0].shape and np.array_equal(ts, raw["handwheel"][0]):
            signals[name] = x[keep]
        else:
            signals[name] = np.interp(t, ts, x)
            notes.append(f"channel {name} resampled from its own raster ({1.0 / np.median(np.diff(ts)):.4g} Hz) "
                         "onto the handwheel's by linear interpolation")
    return _finish(path, t, signals, labels, notes, "mdf", ch.lateral_acceleration.roll_corrected)


# --- any file -----------------------------------------------------------------------------------
def read_log(path, mapping=None):
    """Read any supported file: MDF through ``mapping``; CSV through ``mapping``, or as the
    bench's own time series when no mapping is given (or when the file has the bench's
    columns and not the mapped time column)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in MDF_SUFFIXES:
        if mapping is None:
            raise LogDataError(path, "an MDF file needs a mapping of its channel names (--mapping)")
        check_log_file(path)
        return read_mdf_log(path, mapping)
    if suffix == ".parquet":
        raise LogDataError(path, "a bench time-series file (every run of a procedure): write its runs as CSV "
                                 "with `ivdc-bench export RUN_DIR` and evaluate timeseries/<procedure>/")
    if suffix not in CSV_SUFFIXES:
        raise LogDataError(path, f"unknown file type {suffix or '(no suffix)'!r}: expected "
                                 f"{', '.join(LOG_SUFFIXES)}")
    if mapping is None:
        return read_bench_timeseries(path)
    df, file_units = _read_table(path, mapping.csv)
    time = mapping.channels.time
    if is_bench_timeseries(df.columns) and (time is None or _find_column(df, time)[0] is None):
        run = _bench_from_frame(path, df)
        return replace(run, notes=run.notes + ("the mapping's columns are absent: read with the bench's own "
                                               "column names",))
    return _from_frame(path, df, mapping, file_units)


def expand_inputs(paths):
    """The files to evaluate: directories expanded to their log files (sorted), files kept as
    given (a missing one too, so it is reported, not dropped). Duplicates removed."""
    out, seen = [], set()
    for p in paths:
        p = Path(p)
        items = ([p] if not p.is_dir() else
                 sorted(q for q in p.iterdir() if q.is_file() and q.suffix.lower() in LOG_SUFFIXES))
        for q in items:
            key = q.resolve()
            if key not in seen:
                seen.add(key)
                out.append(q)
    return out
