"""Measured test data in: CSV and ASAM MDF 3/4 track logs, and the bench's own time series.

Every reader returns one :class:`LoggedRun` in SI units (s, rad, rad/s, m/s^2, m/s, m) and
the bench's sign convention (ISO 8855: positive handwheel angle, yaw rate and lateral
acceleration = left turn; positive roll = left side up, the body leaning right).

A mapping (YAML, validated by :class:`LogMapping`, unknown keys rejected) says which column or
MDF channel holds which signal and in what unit::

    name: "Track day 2024-05-14"         # optional, shown in the report
    vehicle_mass_kg: 1850                # optional: GVWR (FMVSS 126) / maximum mass (UN R13-H)
    channels:
      time:                 {column: "Time[ms]", unit: ms}       # s | ms | us (CSV only)
      handwheel:            {column: "SWA[deg]", unit: deg}      # deg | rad
      yaw_rate:             {column: "YawRate[deg/s]", unit: deg/s}   # deg/s | rad/s
      lateral_acceleration: {column: "AccY[g]", unit: g}         # g | m/s^2
      roll:                 {column: "Roll[deg]", unit: deg}     # optional: deg | rad
      speed:                {column: "Speed[km/h]", unit: km/h}  # optional: km/h | m/s
      lateral_position:     {column: "PosY[m]", unit: m}         # optional: m
    csv: {delimiter: ",", decimal: ".", skip_rows: 0, units_row: false}
    runs:                                # optional; by default kind, direction, amplitude are
      - {file: "sis_*.csv", kind: sis}   #   inferred from the handwheel signal
      - {file: "swd_cw_270.csv", kind: swd, direction: cw, amplitude_deg: 270}

``column`` may be a list of names (e.g. ``["SWA[deg]", "SWA"]``: the CSV header and the MDF
channel name); the first one the file has is used. ``unit`` may be left out when the column
header carries it in brackets (``"SWA[deg]"``), when
the CSV has a units row, or when the MDF channel has a unit. ``invert: true`` flips a channel's
sign (loggers on SAE J670 axes, y to the right). ``lateral_acceleration.roll_corrected: true``
says the logger already removed the gravity component of body roll (an inertial platform's
level-frame acceleration), so a roll channel is not applied again.

Every problem is reported with the file (and the mapping key or the column) it concerns:
mapping problems as :class:`ivdc_bench.errors.ConfigError`, data problems as
:class:`LogDataError` (a :class:`ivdc_bench.errors.DataError`).
"""

from __future__ import annotations

import csv
import fnmatch
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal, Optional, Union

import numpy as np
import pandas as pd
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator
from pydantic_core import PydanticCustomError

from . import units
from .errors import ConfigError, DataError

#: File suffixes read as CSV / as ASAM MDF (MDF 3 ``.mdf``/``.dat``, MDF 4 ``.mf4``).
CSV_SUFFIXES = (".csv", ".txt")
MDF_SUFFIXES = (".mf4", ".mdf", ".dat")
LOG_SUFFIXES = CSV_SUFFIXES + MDF_SUFFIXES

#: The bench's own time-series columns (``timeseries/<procedure>/<run_id>.csv``).
BENCH_COLUMNS = {"time": "time_s", "handwheel": "handwheel_rad", "yaw_rate": "yaw_rate_rad_s",
                 "lateral_acceleration": "ay_mps2", "roll": "roll_rad", "speed": "vx_mps",
                 "lateral_position": "y_m"}
#: Channels every run needs (time is also needed, from a column or the MDF master).
REQUIRED_CHANNELS = ("handwheel", "yaw_rate", "lateral_acceleration")
OPTIONAL_CHANNELS = ("roll", "speed", "lateral_position")

#: A gap in the time stamps longer than this many median sample intervals is missing data.
MAX_GAP_INTERVALS = 3.0

_IDENTITY = np.asarray


def _scale(k):
    return lambda x: np.asarray(x, dtype=float) * k


#: Accepted units per channel and their conversion to SI (through ivdc_bench.units).
UNITS = {
    "time": {"s": _IDENTITY, "ms": _scale(1e-3), "us": _scale(1e-6)},
    "handwheel": {"deg": units.deg2rad, "rad": _IDENTITY},
    "yaw_rate": {"deg/s": units.deg2rad, "rad/s": _IDENTITY},
    "lateral_acceleration": {"g": units.g2mps2, "m/s^2": _IDENTITY},
    "roll": {"deg": units.deg2rad, "rad": _IDENTITY},
    "speed": {"km/h": units.kph2mps, "m/s": _IDENTITY},
    "lateral_position": {"m": _IDENTITY},
}
#: Spellings of the units above that loggers write.
UNIT_ALIASES = {
    "sec": "s", "second": "s", "seconds": "s", "msec": "ms", "µs": "us", "μs": "us",
    "°": "deg", "degree": "deg", "degrees": "deg", "grad": "deg",
    "°/s": "deg/s", "deg/sec": "deg/s", "dps": "deg/s", "rad/sec": "rad/s",
    "m/s2": "m/s^2", "m/s²": "m/s^2", "m/s/s": "m/s^2", "mps2": "m/s^2", "m/sec^2": "m/s^2",
    "kph": "km/h", "kmh": "km/h", "km/hr": "km/h", "mps": "m/s",
}


def normalise_unit(text):
    """A unit as the mapping spells it (``UNITS`` keys), or None if not recognised."""
    if text is None:
        return None
    u = str(text).strip()
    u = UNIT_ALIASES.get(u, UNIT_ALIASES.get(u.lower(), u))
    for table in UNITS.values():
        for k in table:
            if u == k or u.lower() == k.lower():
                return k
    return None


def unit_from_label(label):
    """The unit written in brackets at the end of a column name (``"SWA[deg]"`` -> ``"deg"``)."""
    m = re.search(r"[\[(]([^\[\]()]+)[\])]\s*$", str(label))
    return normalise_unit(m.group(1)) if m else None


# --- the mapping schema ------------------------------------------------------------------------
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ChannelSpec(_Strict):
    """One signal: its column (CSV) or channel name (MDF), unit, and sign.

    ``column`` may list several names (e.g. the CSV header and the MDF channel name); the
    first one the file has is used.
    """

    column: Union[str, list[str]] = Field(description="Column header (CSV) or channel name (MDF), or a "
                                                      "list of candidate names.")
    unit: Optional[str] = Field(None, description="Unit of the logged values; see UNITS.")
    invert: bool = Field(False, description="Multiply by -1 (a logger on SAE axes).")

    @field_validator("column")
    @classmethod
    def _names(cls, value):
        names = [value] if isinstance(value, str) else list(value)
        if not names or any(not str(n).strip() for n in names):
            raise ValueError("column must be a non-empty name or a non-empty list of names")
        return value

    @property
    def names(self):
        return [self.column] if isinstance(self.column, str) else list(self.column)

    @property
    def label(self):
        return repr(self.column) if isinstance(self.column, str) else " / ".join(repr(n) for n in self.column)


class AccelChannelSpec(ChannelSpec):
    roll_corrected: bool = Field(
        False, description="The logger already removed the gravity part of body roll.")


class Channels(_Strict):
    time: Optional[ChannelSpec] = Field(None, description="Time column (CSV; MDF uses its master).")
    handwheel: ChannelSpec
    yaw_rate: ChannelSpec
    lateral_acceleration: AccelChannelSpec
    roll: Optional[ChannelSpec] = None
    speed: Optional[ChannelSpec] = None
    lateral_position: Optional[ChannelSpec] = None

    @field_validator("*")
    @classmethod
    def _known_unit(cls, value, info):
        if value is not None and value.unit is not None:
            unit = normalise_unit(value.unit)
            allowed = UNITS[info.field_name]
            if unit not in allowed:
                raise PydanticCustomError("unit", "{reason}", {
                    "reason": f"unit {value.unit!r} is not one of {' | '.join(allowed)}"})
            value = value.model_copy(update={"unit": unit})
        return value


class CsvOptions(_Strict):
    delimiter: Optional[str] = Field(None, description="Field separator; null = detect.")
    decimal: str = Field(".", min_length=1, max_length=1, description="Decimal mark.")
    skip_rows: int = Field(0, ge=0, description="Lines before the header line.")
    units_row: bool = Field(False, description="A line of units follows the header line.")
    encoding: str = Field("utf-8", description="Text encoding.")


class RunSpec(_Strict):
    """What a file (matched by a glob on its name or path) holds; None = infer."""

    file: str = Field(min_length=1, description="Glob on the file name or path, e.g. 'swd_*.csv'.")
    kind: Optional[Literal["sis", "swd"]] = None
    direction: Optional[Literal["ccw", "cw"]] = None
    amplitude_deg: Optional[float] = Field(None, gt=0, description="Commanded SwD amplitude [deg].")


class LogMapping(_Strict):
    name: Optional[str] = None
    description: Optional[str] = None
    vehicle_mass_kg: Optional[float] = Field(
        None, gt=0, description="GVWR (FMVSS 126) or maximum mass (UN R13-H) [kg].")
    channels: Channels
    csv: CsvOptions = CsvOptions()
    runs: list[RunSpec] = Field(default_factory=list)

    def run_spec(self, path):
        """The first ``runs`` entry whose glob matches ``path`` (its name or its path), or None."""
        p = Path(path)
        for spec in self.runs:
            if fnmatch.fnmatch(p.name, spec.file) or fnmatch.fnmatch(p.as_posix(), spec.file):
                return spec
        return None


def mapping_from_dict(data, source="<mapping>"):
    """Validate a mapping given as a dict; ConfigError lists every problem with its key path."""
    if not isinstance(data, dict):
        raise ConfigError([(str(source), "", f"a mapping must be a YAML mapping, got {type(data).__name__}")])
    try:
        return LogMapping.model_validate(data)
    except ValidationError as exc:
        problems = []
        for err in exc.errors():
            loc = ".".join(str(x) for x in err["loc"])
            msg = err["msg"]
            if err["type"] == "extra_forbidden":
                msg = "unknown key"
            elif err["type"] == "missing":
                msg = "required key missing"
            elif err["type"] == "unit":
                loc += ".unit"
            problems.append((str(source), loc, msg.removeprefix("Value error, ")))
        raise ConfigError(problems) from None


def load_mapping(path):
    """Read and validate a mapping YAML file (ConfigError on any problem)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError([(str(path), "", f"cannot read the mapping: {exc.strerror or exc}")]) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError([(str(path), "", f"not valid YAML: {exc}")]) from None
    return mapping_from_dict(data, path)


# --- the logged run ----------------------------------------------------------------------------
class LogDataError(DataError):
    """A log file cannot be used; ``source`` is the file, ``problem`` what is wrong with it."""

    def __init__(self, source, problem):
        self.source = str(source)
        self.problem = str(problem)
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
    notes: tuple = ()
    ay_roll_corrected: bool = False
    format: str = "csv"
    channel_labels: dict = field(default_factory=dict)

    @property
    def sample_rate_hz(self):
        return float(1.0 / np.median(np.diff(self.t_s)))

    def frame(self):
        """The signals as a DataFrame with the bench's SI column names (time first)."""
        cols = {"time_s": self.t_s, "handwheel_rad": self.handwheel_rad, "yaw_rate_rad_s": self.yaw_rate_rad_s,
                "ay_mps2": self.ay_mps2}
        for name, x in (("roll_rad", self.roll_rad), ("vx_mps", self.speed_mps), ("y_m", self.lateral_position_m)):
            if x is not None:
                cols[name] = x
        return pd.DataFrame(cols)


def _spans(mask):
    """(start, end) index pairs of the True runs of a boolean array (end exclusive)."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))


def _check_time(source, t, label):
    """Validate a time base [s]: finite, enough samples, no duplicates, increasing, no gaps."""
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
    gaps = np.flatnonzero(dt > MAX_GAP_INTERVALS * med)
    if gaps.size:
        i = int(gaps[0])
        raise LogDataError(source, f"gap in the time stamps ({label}): {dt[i]:.4g} s without samples after "
                                   f"{t[i]:.6g} s (data row {i + 1}; median interval {med:.4g} s); "
                                   f"{gaps.size} gap(s) in all: samples are missing")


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
def _read_table(path, opts):
    path = Path(path)
    if not path.is_file():
        raise LogDataError(path, "no such file")
    engine = "python" if opts.delimiter is None else "c"
    header = None
    try:
        if opts.units_row:
            header = pd.read_csv(path, sep=opts.delimiter, engine=engine, skiprows=opts.skip_rows, nrows=1,
                                 dtype=str, encoding=opts.encoding, skipinitialspace=True)
        df = pd.read_csv(path, sep=opts.delimiter, engine=engine,
                         skiprows=list(range(opts.skip_rows)) + ([opts.skip_rows + 1] if opts.units_row else []),
                         decimal=opts.decimal, encoding=opts.encoding, skipinitialspace=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, ValueError, csv.Error) as exc:
        raise LogDataError(path, f"cannot be read as CSV: {str(exc).strip().splitlines()[0]}") from None
    df.columns = [str(c).strip() for c in df.columns]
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
    return all(BENCH_COLUMNS[k] in cols for k in ("time",) + REQUIRED_CHANNELS)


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
                                     f"are {_columns_list(df)}")
        if note:
            notes.append(note)
        unit = _resolve_unit(path, name, spec, file_units.get(col) or unit_from_label(col), notes)
        values = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
        raw[name] = _to_si(name, spec, unit, values)
        labels[name] = f"column {col!r}, {unit}" + (", inverted" if spec.invert else "")
    t = raw.pop("time")
    _check_time(path, t, labels["time"])
    for name, x in raw.items():
        _check_values(path, name, labels[name], x, t)
    return _finish(path, t, raw, labels, notes, "csv", ch.lateral_acceleration.roll_corrected)


def read_bench_timeseries(path):
    """Read one of the bench's own time series (``timeseries/<procedure>/<run_id>.csv``).

    Columns ``time_s, handwheel_rad, yaw_rate_rad_s, ay_mps2`` (SI) are required; ``roll_rad``,
    ``vx_mps`` and ``y_m`` are used when present (``y_m`` as the lateral position). The
    simulated ``ay_mps2`` is the CG's lateral acceleration, so no roll correction applies.
    """
    path = Path(path)
    df, _ = _read_table(path, CsvOptions(delimiter=","))
    return _bench_from_frame(path, df)


def _bench_from_frame(path, df):
    if not is_bench_timeseries(df.columns):
        need = [BENCH_COLUMNS[k] for k in ("time",) + REQUIRED_CHANNELS]
        missing = [c for c in need if c not in df.columns]
        raise LogDataError(path, f"not a bench time series and no mapping for its columns: missing "
                                 f"{', '.join(missing)} (columns are {_columns_list(df)}); give --mapping")
    t = pd.to_numeric(df["time_s"], errors="coerce").to_numpy(float)
    labels = {k: f"column {c!r}" for k, c in BENCH_COLUMNS.items() if c in df.columns}
    _check_time(path, t, labels["time"])
    signals = {}
    for name in REQUIRED_CHANNELS + OPTIONAL_CHANNELS:
        col = BENCH_COLUMNS[name]
        if col in df.columns:
            x = pd.to_numeric(df[col], errors="coerce").to_numpy(float)
            _check_values(path, name, labels[name], x, t)
            signals[name] = x
    notes = ["the bench's own time series (SI columns, no mapping)"]
    return _finish(path, t, signals, labels, notes, "bench", True)


# --- ASAM MDF -----------------------------------------------------------------------------------
def _mdf_signal(mdf, path, name, spec):
    found = next((n for n in spec.names if mdf.channels_db.get(n)), None)
    if found is None:
        names = sorted(n for n in mdf.channels_db if not n.startswith("$"))
        shown = ", ".join(repr(n) for n in names[:12]) + (f", ... ({len(names)} in all)" if len(names) > 12 else "")
        raise LogDataError(path, f"channel {spec.label} (channels.{name}) is not in the MDF file; its "
                                 f"channels are {shown}")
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
    try:
        mdf = MDF(str(path))
    except Exception as exc:  # noqa: BLE001 - asammdf raises many types for a bad file
        raise LogDataError(path, f"cannot be read as ASAM MDF: {exc}") from None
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
            _check_time(path, ts, f"master of {found!r}")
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
        return read_mdf_log(path, mapping)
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
        items = sorted(q for q in p.iterdir() if q.is_file() and q.suffix.lower() in LOG_SUFFIXES) if p.is_dir() else [p]
        for q in items:
            key = q.resolve()
            if key not in seen:
                seen.add(key)
                out.append(q)
    return out
