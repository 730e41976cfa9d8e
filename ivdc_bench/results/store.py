"""Results on disk: the one format that ``run`` writes and ``report`` reads.

Layout of a results directory::

    manifest.json            status ("running" until the last file is in, then "complete"),
                             resolved config, versions, time step, start and end time, notes
    summary.json             verdict and every table (written last: its presence = complete)
    tables/<name>.csv        every table, one CSV each (units in the column names)
    timeseries/<procedure>.parquet   every run of a procedure, long form: a ``run`` column, then
                             time and the signals (SI names); units and each run's rows and
                             columns in the schema metadata (:func:`write_procedure_timeseries`)
    timeseries/<procedure>/<run_id>.csv   the same runs as CSV, only on request
                             (``output.timeseries_csv: true`` or ``ivdc-bench export RUN_DIR``)
    report.html              the report (rendered from the files above)

Every file is written atomically (temporary file in the same directory, then ``os.replace``).
A run writes into a staging directory beside its target, ``<target>.staging-<pid>``, under the
lock ``<target>.lock`` (:class:`StagedRun`), and the staging directory replaces the target only
when its manifest says ``complete``: the target is never half-written and never mixes two runs.
The procedures write their tables and time series as each finishes, so an interrupted or failed
run keeps what was done in its staging directory, whose manifest then says ``interrupted`` or
``failed`` with ``status_reason`` (a killed process's says ``interrupted`` once the next run into
the same target starts). ``report`` (:func:`load_summary`) reads only a ``complete`` directory.
"""

from __future__ import annotations

import functools
import io
import json
import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import Mapping

import numpy as np

from ..errors import ResultsError

#: The store's public names (also the ``ivdc_bench.results`` package's).
__all__ = [
    "MANIFEST",
    "SUMMARY",
    "MAX_RESULTS_JSON_BYTES",
    "write_atomic",
    "write_json",
    "read_json",
    "write_table",
    "table_csv",
    "TIMESERIES_DIR",
    "RUN_COLUMN",
    "METADATA_KEY",
    "TIMESERIES_FORMAT",
    "timeseries_path",
    "write_procedure_timeseries",
    "timeseries_run_ids",
    "timeseries_units",
    "timeseries_procedures",
    "read_procedure_timeseries",
    "read_timeseries_columns",
    "read_timeseries",
    "write_timeseries",
    "export_csv",
    "finish",
    "load_summary",
    "summary_shape_problem",
    "Interrupted",
    "lock_path",
    "staging_path",
    "set_status",
    "StagedRun",
]

MANIFEST, SUMMARY = "manifest.json", "summary.json"

#: Largest manifest or summary ``report`` reads [bytes].
MAX_RESULTS_JSON_BYTES = 256 * 2**20


def _json_default(o):
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _clean(o):
    """Replace non-finite floats by None so the JSON is standard."""
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, (float, np.floating)) and not math.isfinite(float(o)):
        return None
    return o


def write_atomic(path: Path, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` through a temporary file and an atomic rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mode = "wb" if isinstance(data, bytes) else "w"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode, **({} if mode == "wb" else {"encoding": "utf-8", "newline": ""})) as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)   # mkstemp makes 0600; results are for every reader
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_json(path: Path, obj) -> Path:
    return write_atomic(path, json.dumps(_clean(obj), indent=2, default=_json_default, allow_nan=False) + "\n")


def read_json(path: Path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def write_table(run_dir: Path, name: str, rows: list[dict]) -> Path:
    """Write a table (list of row dicts) as ``tables/<name>.csv`` (:func:`table_csv`)."""
    return write_atomic(Path(run_dir) / "tables" / f"{name}.csv", table_csv(rows))


def _is_int(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


def _is_float(v) -> bool:
    return isinstance(v, (float, np.floating))


def _column_cells(values: list) -> list[str]:
    """The CSV cells of one column, as ``pandas.DataFrame(rows).to_csv(index=False)`` writes them:
    pandas' dtype of the column decides (numbers with a gap or a float are float64: ``3.0``, the
    gap empty; booleans without a gap are ``True``/``False``; anything else as ``str``, a gap empty)."""
    present = [v for v in values if v is not None and not (_is_float(v) and math.isnan(v))]
    gap = len(present) < len(values)
    numeric = bool(present) and all(_is_int(v) or _is_float(v) for v in present)
    if numeric and (gap or any(_is_float(v) for v in present)) or (not present and values):
        return ["" if v is None or math.isnan(float(v)) else repr(float(v)) for v in values]
    return ["" if v is None or (_is_float(v) and math.isnan(v)) else str(v) for v in values]


def table_csv(rows: list[dict]) -> str:
    """A table (list of row dicts; columns in the order they first appear) as CSV text, the same
    text as ``pandas.DataFrame(rows).to_csv(index=False)`` (tests compare them), without
    importing pandas."""
    import csv

    columns: dict = {}
    for r in rows:
        for k in r:
            columns.setdefault(k, None)
    cells = [_column_cells([r.get(k) for r in rows]) for k in columns]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    if not columns:
        return "\n" if not rows else "\n" * (len(rows) + 1)
    writer.writerow([str(k) for k in columns])
    writer.writerows(zip(*cells))
    return buf.getvalue()


# --------------------------------------------------------------------------------------------
# Time series: one Parquet file per procedure (long form), CSV per run on request
# --------------------------------------------------------------------------------------------

TIMESERIES_DIR = "timeseries"
#: The column of a procedure's time-series file that names the run of each row.
RUN_COLUMN = "run"
#: Key of the bench's own entry in the Parquet schema metadata (JSON: units, runs).
METADATA_KEY = b"ivdc_bench"
TIMESERIES_FORMAT = "ivdc-bench timeseries 1"


def timeseries_path(run_dir: Path, procedure: str) -> Path:
    """The time-series file of ``procedure``: ``timeseries/<procedure>.parquet``."""
    return Path(run_dir) / TIMESERIES_DIR / f"{procedure}.parquet"


def _unit_of(name: str) -> str:
    from ..sim.signals import SIGNALS

    units = {s.name: s.unit for s in SIGNALS}
    return units.get(name, "")


def write_procedure_timeseries(run_dir: Path, procedure: str, runs: Mapping[str, Mapping],
                               units: Mapping[str, str] | None = None) -> Path:
    """Write every run of ``procedure`` once, as ``timeseries/<procedure>.parquet``.

    ``runs`` maps a run id to its signals (a DataFrame or a mapping of name -> 1-D array, time
    first), in the order they are to be stored. The file is long form: a ``run`` column
    (dictionary-encoded), then the union of the runs' columns as float64 (a column a run does not
    have is null in its rows). The schema metadata (key ``ivdc_bench``, JSON) holds each signal's
    unit (the signal table's, or ``units``) and, per run, its row range and its own columns, so
    :func:`read_timeseries` gives back each run exactly as written. Snappy-compressed; no
    dictionary encoding of the float columns (it costs more than it saves on signals).
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns: list[str] = []
    meta_runs, arrays = [], []
    start = 0
    for run_id, signals in runs.items():
        names = [str(c) for c in signals.keys()]
        data = {n: np.asarray(signals[n], dtype=np.float64).reshape(-1) for n in names}
        n_rows = len(data[names[0]]) if names else 0
        if any(len(v) != n_rows for v in data.values()):
            raise ValueError(f"{procedure}/{run_id}: signals of different lengths")
        for n in names:
            if n not in columns:
                columns.append(n)
        meta_runs.append({"id": str(run_id), "rows": [start, start + n_rows], "columns": names})
        arrays.append((n_rows, data))
        start += n_rows
    if RUN_COLUMN in columns:
        raise ValueError(f"{procedure}: a signal may not be called {RUN_COLUMN!r}")
    counts = np.array([n for n, _ in arrays], dtype=np.int64)
    run_index = _arrow(pa.int32(), np.repeat(np.arange(len(arrays), dtype=np.int32), counts))
    ids = [r["id"] for r in meta_runs]
    cols = [pa.DictionaryArray.from_arrays(run_index, _arrow_strings(ids))]
    for name in columns:
        parts = [d[name] if name in d else np.full(n, np.nan) for n, d in arrays]
        values = np.concatenate(parts) if parts else np.zeros(0)
        missing = None
        if any(name not in d for _, d in arrays):
            missing = np.concatenate([np.full(n, name not in d) for n, d in arrays])
        cols.append(_arrow(pa.float64(), values, missing))
    unit_map = {n: (units or {}).get(n) or _unit_of(n) for n in columns}
    meta = {"format": TIMESERIES_FORMAT, "procedure": procedure, "units": unit_map, "runs": meta_runs}
    table = pa.table(cols, names=[RUN_COLUMN] + columns)
    table = table.replace_schema_metadata({METADATA_KEY: json.dumps(meta).encode()})
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, compression="snappy", use_dictionary=[RUN_COLUMN], write_statistics=False)
    return write_atomic(timeseries_path(run_dir, procedure), sink.getvalue().to_pybytes())


def _arrow(kind, values: np.ndarray, missing: np.ndarray | None = None):
    """An Arrow array over ``values`` (null where ``missing``), built from its buffers: unlike
    ``pyarrow.array`` it does not import pandas to inspect a numpy array."""
    import pyarrow as pa

    values = np.ascontiguousarray(values)
    validity = None
    if missing is not None and missing.any():
        validity = pa.py_buffer(np.packbits(~missing, bitorder="little"))
    return pa.Array.from_buffers(kind, len(values), [validity, pa.py_buffer(values)])


def _arrow_strings(texts: list[str]):
    """An Arrow string array of ``texts`` from its buffers (offsets and UTF-8 bytes)."""
    import pyarrow as pa

    data = [t.encode() for t in texts]
    offsets = np.zeros(len(data) + 1, dtype=np.int32)
    offsets[1:] = np.cumsum([len(b) for b in data], dtype=np.int64)
    return pa.Array.from_buffers(pa.string(), len(data), [None, pa.py_buffer(offsets), pa.py_buffer(b"".join(data))])


def _float64_values(column) -> np.ndarray:
    """A float64 Arrow column as a numpy array (null as NaN), read from its buffers: Arrow's own
    ``to_numpy`` imports pandas (half a second of a fresh process), which nothing else of a
    report or an evaluation needs. A column of one chunk without nulls is a view of the file."""
    parts = []
    for chunk in column.chunks:
        n, offset = len(chunk), chunk.offset
        validity, data = chunk.buffers()[:2]
        values = np.frombuffer(data, dtype=np.float64, count=offset + n)[offset:] if n else np.zeros(0)
        if chunk.null_count:
            valid = np.unpackbits(np.frombuffer(validity, dtype=np.uint8), count=offset + n, bitorder="little")
            values = np.where(valid[offset:].astype(bool), values, np.nan)
        parts.append(values)
    if len(parts) == 1:
        return parts[0]
    return np.concatenate(parts) if parts else np.zeros(0)


class _TimeseriesFile:
    """A procedure's time-series file as read: its metadata when opened, each column when first
    asked for (kept while the file is unchanged). The report's explorer reads 33 of a SwD file's
    54 columns; decoding only those halves the read (0.03 s against 0.08 s of the default run's
    SwD file, the first read of a process, measured)."""

    def __init__(self, path: Path):
        import pyarrow.parquet as pq

        self.path = path
        try:
            self._file = pq.ParquetFile(path, memory_map=True)
            schema = self._file.schema_arrow
            raw = (schema.metadata or {}).get(METADATA_KEY)
            meta = json.loads(raw) if raw is not None else None
        except (OSError, ValueError) as exc:   # pyarrow's errors derive from these
            raise self._damaged(exc) from None
        if not isinstance(meta, dict) or not isinstance(meta.get("runs"), list):
            raise ResultsError(f"{path}: not a bench time-series file (no {METADATA_KEY.decode()} metadata)")
        self.names = set(schema.names)
        self.units = dict(meta.get("units") or {})
        self.runs = {r["id"]: r for r in meta["runs"]}
        self._columns: dict = {}
        self._table = None

    def _damaged(self, exc) -> ResultsError:
        return ResultsError(f"{self.path}: damaged time series: {' '.join(str(exc).split())[:160]}")

    @property
    def table(self):
        """The whole file as an Arrow table (read once; pandas converts from it)."""
        if self._table is None:
            try:
                # ParquetFile, not read_table: read_table goes through pyarrow.dataset, whose
                # import pulls in pandas (0.8 s of the first read in a fresh process, measured)
                self._table = self._file.read()
            except (OSError, ValueError) as exc:
                raise self._damaged(exc) from None
        return self._table

    def load(self, names) -> None:
        """Decode the columns ``names`` (those of the file not yet read) in one read."""
        missing = [n for n in dict.fromkeys(names) if n in self.names and n not in self._columns]
        if not missing:
            return
        if self._table is not None:
            part = self._table.select(missing)
        else:
            try:
                part = self._file.read(columns=missing)
            except (OSError, ValueError) as exc:
                raise self._damaged(exc) from None
        for name in missing:
            self._columns[name] = _float64_values(part.column(name))

    def column(self, name: str) -> np.ndarray:
        """The whole column ``name`` as a float array (null as NaN), converted once."""
        if name not in self._columns:
            self.load([name])
        return self._columns[name]

    def run_columns(self, entry: dict, names=None) -> dict:
        """One run's columns (only ``names``, in the run's order, when given) as a dict of float
        arrays (views of the file's columns)."""
        start, stop = entry["rows"]
        if names is None:
            wanted = entry["columns"]
        else:
            names = set(names)
            wanted = [c for c in entry["columns"] if c in names]
        self.load(wanted)
        return {c: self.column(c)[start:stop] for c in wanted}

    def run_frame(self, entry: dict):
        """One run's rows and columns as a DataFrame (numpy slices: no Arrow-to-pandas per run)."""
        import pandas as pd

        return pd.DataFrame(self.run_columns(entry), columns=entry["columns"])


@functools.lru_cache(maxsize=4)      # a report reads SIS, SwD, DLC and the studies' files in turn
def _open_timeseries(path: str, mtime_ns: int, size: int) -> _TimeseriesFile:
    return _TimeseriesFile(Path(path))


def _timeseries_file(run_dir: Path, procedure: str) -> _TimeseriesFile | None:
    path = timeseries_path(run_dir, procedure)
    try:
        st = path.stat()
    except OSError:
        return None
    return _open_timeseries(str(path), st.st_mtime_ns, st.st_size)


def timeseries_run_ids(run_dir: Path, procedure: str) -> list[str]:
    """The run ids of ``procedure``'s time series, in their stored order ([] when there are none)."""
    f = _timeseries_file(run_dir, procedure)
    if f is not None:
        return list(f.runs)
    d = Path(run_dir) / TIMESERIES_DIR / procedure
    return sorted(p.stem for p in d.glob("*.csv")) if d.is_dir() else []


def timeseries_units(run_dir: Path, procedure: str) -> dict:
    """Unit of each signal of ``procedure``'s time series (SI; "-" dimensionless)."""
    f = _timeseries_file(run_dir, procedure)
    return dict(f.units) if f is not None else {}


def timeseries_procedures(run_dir: Path) -> list[str]:
    """The procedures with time series in ``run_dir`` (Parquet files, or CSV folders of older results)."""
    d = Path(run_dir) / TIMESERIES_DIR
    if not d.is_dir():
        return []
    return sorted({p.stem for p in d.glob("*.parquet")} | {p.name for p in d.iterdir() if p.is_dir()})


def read_procedure_timeseries(run_dir: Path, procedure: str):
    """Every run of ``procedure`` as one long-form DataFrame (``run`` column first), as stored."""
    f = _timeseries_file(run_dir, procedure)
    if f is None:
        raise ResultsError(f"{timeseries_path(run_dir, procedure)}: time series missing")
    return f.table.to_pandas()


def read_timeseries_columns(run_dir: Path, procedure: str, run_id: str, names=None) -> dict:
    """One run's signals as a dict of float arrays (time first, SI names): what
    :func:`read_timeseries` gives, without building a DataFrame (the report's explorer reads
    every run, and a DataFrame of 50 columns costs more than the arrays it holds). With
    ``names``, only those of the run's signals (the others are not decoded)."""
    f = _timeseries_file(run_dir, procedure)
    if f is not None and run_id in f.runs:
        return f.run_columns(f.runs[run_id], names)
    ts = read_timeseries(run_dir, procedure, run_id)
    wanted = None if names is None else set(names)
    keep = [c for c in ts.columns if wanted is None or c in wanted]
    return {c: ts[c].to_numpy(float) for c in keep}


def read_timeseries(run_dir: Path, procedure: str, run_id: str):
    """One run's signals as a DataFrame (time first, SI names), exactly as written.

    From ``timeseries/<procedure>.parquet``; results written before that format (or exported)
    are read from ``timeseries/<procedure>/<run_id>.csv``. :class:`ResultsError` naming the file
    when the run is not there or the file is damaged.
    """
    f = _timeseries_file(run_dir, procedure)
    if f is not None:
        entry = f.runs.get(run_id)
        if entry is None:
            raise ResultsError(f"{timeseries_path(run_dir, procedure)}: time series of run {run_id!r} missing")
        return f.run_frame(entry)
    path = Path(run_dir) / TIMESERIES_DIR / procedure / f"{run_id}.csv"
    if not path.is_file():
        raise ResultsError(f"{timeseries_path(run_dir, procedure)}: time series missing")
    import pandas as pd

    return pd.read_csv(path)


def write_timeseries(run_dir: Path, procedure: str, run_id: str, frame) -> Path:
    """Write one run's signals as CSV, ``timeseries/<procedure>/<run_id>.csv`` (7 significant digits).

    The CSV form, on request (:func:`export_csv`); formatted with ``numpy.savetxt`` (4x faster
    than ``DataFrame.to_csv`` with a float format).
    """
    buf = io.StringIO()
    buf.write(",".join(frame.columns) + "\n")
    np.savetxt(buf, frame.to_numpy(dtype=float), fmt="%.7g", delimiter=",")
    return write_atomic(Path(run_dir) / TIMESERIES_DIR / procedure / f"{run_id}.csv", buf.getvalue())


def export_csv(run_dir: Path, procedures=None) -> list[Path]:
    """Write every run of the Parquet time series of ``run_dir`` (or of ``procedures``) as CSV,
    ``timeseries/<procedure>/<run_id>.csv``; returns the files written."""
    run_dir = Path(run_dir)
    chosen = [p for p in timeseries_procedures(run_dir) if timeseries_path(run_dir, p).is_file()]
    if procedures is not None:
        chosen = [p for p in chosen if p in set(procedures)]
    out = []
    for proc in chosen:
        for run_id in timeseries_run_ids(run_dir, proc):
            out.append(write_timeseries(run_dir, proc, run_id, read_timeseries(run_dir, proc, run_id)))
    return out


def finish(run_dir: Path, manifest: dict, summary: dict) -> None:
    """Close a run: ``summary.json`` (last of the results), then the manifest says ``complete``.

    Files only: the caller (``bench.run_bench``, ``procedures.measured.evaluate_logs``) renders
    the report from them afterwards.
    """
    run_dir = Path(run_dir)
    manifest["status"] = STATUS_COMPLETE
    summary["run"] = {k: manifest.get(k) for k in ("started", "finished", "wall_time_s", "dt_s", "versions")}
    write_json(run_dir / SUMMARY, summary)
    write_json(run_dir / MANIFEST, manifest)


def load_summary(run_dir: Path) -> tuple[dict, dict]:
    """Read ``manifest.json`` and ``summary.json`` of a complete results directory."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ResultsError(f"{run_dir}: no such results directory")
    m, s = run_dir / MANIFEST, run_dir / SUMMARY
    if not m.is_file():
        raise ResultsError(f"{run_dir}: not a results directory (no {MANIFEST})")
    manifest = _read_results_json(m, "the manifest")
    status = manifest.get("status")
    if status != STATUS_COMPLETE:
        why = f": {manifest['status_reason']}" if manifest.get("status_reason") else ""
        raise ResultsError(f"{run_dir}: results are incomplete (manifest status {status!r}{why}); "
                           "the run was interrupted, failed or is still running")
    if not s.is_file():
        raise ResultsError(f"{run_dir}: results are incomplete (no {SUMMARY})")
    summary = _read_results_json(s, "the summary")
    for key in ("verdict", "tables"):
        if not isinstance(summary.get(key), dict):
            raise ResultsError(f"{s}: damaged summary: {key!r} missing or not a mapping")
    problem = summary_shape_problem(summary)
    if problem:
        raise ResultsError(f"{s}: damaged summary: {problem}")
    return manifest, summary


#: Sections of a summary that are mappings when present (the report reads them as such).
_SUMMARY_MAPPINGS = ("sis", "swd", "dlc", "lane_change", "robustness", "characterization", "model_card",
                     "controller", "test_conditions", "run", "measured", "studies")
#: Sections that are lists of rows (mappings) when present.
_SUMMARY_ROW_LISTS = ("files", "incomplete_runs", "calibration")


def _rows_problem(rows, where: str):
    if not isinstance(rows, list):
        return f"{where} is {type(rows).__name__}, not a list of rows"
    for k, r in enumerate(rows):
        if not isinstance(r, dict):
            return f"{where}[{k}] is {type(r).__name__}, not a row (a mapping)"
    return None


def summary_shape_problem(summary: dict):
    """None when the summary's containers have the shapes ``run`` writes (every table a list of
    rows, every section a mapping, the notes strings), else what is wrong, with where."""
    for name, rows in summary["tables"].items():
        problem = _rows_problem(rows, f"tables.{name}")
        if problem:
            return problem
    for key in _SUMMARY_MAPPINGS:
        if summary.get(key) is not None and not isinstance(summary[key], dict):
            return f"{key!r} is {type(summary[key]).__name__}, not a mapping"
    for key in _SUMMARY_ROW_LISTS:
        if summary.get(key) is not None:
            problem = _rows_problem(summary[key], key)
            if problem:
                return problem
    notes = summary.get("notes")
    if notes is not None and (not isinstance(notes, list) or not all(isinstance(n, str) for n in notes)):
        return "'notes' is not a list of strings"
    for key, study in (summary.get("studies") or {}).items():
        if not isinstance(study, dict):
            return f"studies.{key} is {type(study).__name__}, not a mapping"
        for part in ("rows", "thesis", "checks"):
            if study.get(part) is not None:
                problem = _rows_problem(study[part], f"studies.{key}.{part}")
                if problem:
                    return problem
    verdicts = (summary.get("swd") or {}).get("verdicts")
    if verdicts is not None and (not isinstance(verdicts, dict) or not all(isinstance(v, dict)
                                                                           for v in verdicts.values())):
        return "swd.verdicts is not a mapping of vehicles to verdicts"
    return None


def _read_results_json(path: Path, what: str) -> dict:
    """A results JSON file that must hold a mapping; :class:`ResultsError` naming the file otherwise."""
    try:
        if path.stat().st_size > MAX_RESULTS_JSON_BYTES:
            raise ResultsError(f"{path}: {what} is larger than {MAX_RESULTS_JSON_BYTES // 2**20} MiB")
        data = read_json(path)
    except UnicodeDecodeError:
        raise ResultsError(f"{path}: damaged {what}: not UTF-8 text") from None
    except ValueError as exc:
        raise ResultsError(f"{path}: damaged {what}: not valid JSON ({' '.join(str(exc).split())[:120]})") from None
    except OSError as exc:
        raise ResultsError(f"{path}: cannot read {what}: {exc.strerror or exc}") from None
    if not isinstance(data, dict):
        raise ResultsError(f"{path}: damaged {what}: the top level is not a JSON object")
    return data


# --------------------------------------------------------------------------------------------
# Staging, the lock and the final status of a run
# --------------------------------------------------------------------------------------------

#: Final states of a manifest besides "complete": the run stopped early (a signal, Ctrl-C) or failed.
STATUS_RUNNING, STATUS_COMPLETE, STATUS_INTERRUPTED, STATUS_FAILED = "running", "complete", "interrupted", "failed"


class Interrupted(KeyboardInterrupt):
    """A run stopped by a signal (SIGTERM, SIGHUP); ``signum`` says which (Ctrl-C is SIGINT, 2)."""

    def __init__(self, signum: int = 2):
        super().__init__(f"signal {signum}")
        self.signum = signum


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def lock_path(target: Path) -> Path:
    """The lock file of results directory ``target``: ``<target>.lock`` beside it."""
    target = Path(target)
    return target.parent / f"{target.name}.lock"


def staging_path(target: Path, pid: int | None = None) -> Path:
    """The staging directory of this process for ``target``: ``<target>.staging-<pid>`` beside it."""
    target = Path(target)
    return target.parent / f"{target.name}.staging-{os.getpid() if pid is None else pid}"


def _acquire_lock(target: Path) -> Path:
    """Create ``<target>.lock`` (O_EXCL) holding this pid; a lock of a dead process is taken over.

    Raises :class:`ResultsError` naming the lock when another live process holds it.
    """
    lock = lock_path(target)
    lock.parent.mkdir(parents=True, exist_ok=True)
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                holder = int(lock.read_text(encoding="ascii").strip() or "0")
            except (OSError, ValueError, UnicodeDecodeError):
                holder = 0
            if holder > 0 and holder != os.getpid() and _pid_alive(holder):
                raise ResultsError(f"{target}: another run (pid {holder}) is writing it; "
                                   f"wait for it or remove the lock {lock} if that process is gone") from None
            lock.unlink(missing_ok=True)   # stale: its process is gone
            continue
        with os.fdopen(fd, "w", encoding="ascii") as f:
            f.write(f"{os.getpid()}\n")
        return lock
    raise ResultsError(f"{target}: cannot take the lock {lock}")


def _mark_orphans(target: Path) -> None:
    """Staging directories of ``target`` left by a killed process: their manifest says ``interrupted``."""
    for stage in Path(target).parent.glob(f"{Path(target).name}.staging-*"):
        try:
            pid = int(stage.name.rsplit("-", 1)[1])
        except ValueError:
            continue
        if pid == os.getpid() or _pid_alive(pid):
            continue
        set_status(stage, STATUS_INTERRUPTED, f"process {pid} ended without closing the run (killed)",
                   only_if=STATUS_RUNNING)


def set_status(run_dir: Path, status: str, reason: str | None = None, only_if: str | None = None) -> None:
    """Set the manifest status of ``run_dir`` (and ``status_reason``); nothing without a readable manifest."""
    path = Path(run_dir) / MANIFEST
    try:
        manifest = read_json(path)
    except (OSError, ValueError):
        return
    if not isinstance(manifest, dict) or (only_if is not None and manifest.get("status") != only_if):
        return
    manifest["status"] = status
    if reason is not None:
        manifest["status_reason"] = reason
    write_json(path, manifest)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return f"{type(exc).__name__}: {text}"[:500]


class StagedRun:
    """Write a results directory through a staging directory beside it; swap it in when complete.

    >>> with StagedRun(target) as stage:     # doctest: +SKIP
    ...     write everything into ``stage``; results.finish(stage, ...)

    On entry: the lock ``<target>.lock`` is taken (:class:`ResultsError` when another live run
    holds it), orphaned staging directories of killed runs are marked ``interrupted``, and a
    fresh ``<target>.staging-<pid>`` is created. On a normal exit the stage must hold a
    ``complete`` manifest; it then replaces ``target`` by renames (the old directory is removed
    afterwards), so ``target`` is never half-written and never mixes two runs. On an exception
    the stage stays, its manifest says ``interrupted`` (KeyboardInterrupt, a signal) or
    ``failed`` with the reason, and ``target`` is left as it was. The lock is released either way.
    """

    def __init__(self, target: Path):
        self.target = Path(target)
        self.stage = staging_path(self.target)
        self._lock = None

    def __enter__(self) -> Path:
        if self.target.exists() and not self.target.is_dir():
            raise ResultsError(f"{self.target}: exists and is not a directory")
        try:
            self._lock = _acquire_lock(self.target)
        except ResultsError:
            raise
        except OSError as exc:     # the folder the user named, not the lock file beside it
            why = exc.strerror or type(exc).__name__
            if exc.filename and Path(exc.filename) != lock_path(self.target):
                why += f": {exc.filename}"
            raise ResultsError(f"{self.target}: cannot write the results there ({why})") from None
        try:
            _mark_orphans(self.target)
            if self.stage.exists():
                shutil.rmtree(self.stage)
            self.stage.mkdir(parents=True)
        except BaseException:
            self._release()
            raise
        return self.stage

    def _release(self):
        if self._lock is not None:
            self._lock.unlink(missing_ok=True)
            self._lock = None

    def __exit__(self, kind, exc, tb):
        try:
            if exc is None:
                self._commit()
            elif isinstance(exc, (KeyboardInterrupt, SystemExit)):
                set_status(self.stage, STATUS_INTERRUPTED, _one_line(exc))
            else:
                set_status(self.stage, STATUS_FAILED, _one_line(exc))
        finally:
            self._release()
        return False

    def _commit(self):
        try:
            status = read_json(self.stage / MANIFEST).get("status")
        except (OSError, ValueError, AttributeError):
            status = None
        if status != STATUS_COMPLETE:
            set_status(self.stage, STATUS_FAILED, "the run ended without completing its results")
            raise ResultsError(f"{self.stage}: the run ended without completing its results")
        old = self.target.parent / f"{self.target.name}.old-{os.getpid()}"
        if self.target.exists():
            if old.exists():
                shutil.rmtree(old)
            os.replace(self.target, old)
        os.replace(self.stage, self.target)
        if old.exists():
            shutil.rmtree(old, ignore_errors=True)
