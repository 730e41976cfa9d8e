"""Results on disk: the one format that ``run`` writes and ``report`` reads.

Layout of a results directory::

    manifest.json            status ("running" until the last file is in, then "complete"),
                             resolved config, versions, time step, start and end time, notes
    summary.json             verdict and every table (written last: its presence = complete)
    tables/<name>.csv        every table, one CSV each (units in the column names)
    timeseries/<procedure>/<run_id>.csv   every run's recorded signals, time first, SI names
    report.html              the report (rendered from the files above)

Every file is written atomically (temporary file in the same directory, then ``os.replace``),
so an interrupted run never leaves a file that looks complete; the procedures write their
tables and time series as each finishes, so a sweep interrupted later keeps what was done.
"""

from __future__ import annotations

import io
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import ResultsError

MANIFEST, SUMMARY = "manifest.json", "summary.json"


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
    """Write a table (list of row dicts) as ``tables/<name>.csv``."""
    return write_atomic(Path(run_dir) / "tables" / f"{name}.csv", pd.DataFrame(rows).to_csv(index=False))


def write_timeseries(run_dir: Path, procedure: str, run_id: str, frame: pd.DataFrame) -> Path:
    """Write one run's signals as ``timeseries/<procedure>/<run_id>.csv`` (7 significant digits).

    Formatted with ``numpy.savetxt`` (4x faster than ``DataFrame.to_csv`` with a float format;
    a default run writes about a hundred of these).
    """
    buf = io.StringIO()
    buf.write(",".join(frame.columns) + "\n")
    np.savetxt(buf, frame.to_numpy(dtype=float), fmt="%.7g", delimiter=",")
    return write_atomic(Path(run_dir) / "timeseries" / procedure / f"{run_id}.csv", buf.getvalue())


def read_timeseries(run_dir: Path, procedure: str, run_id: str) -> pd.DataFrame:
    path = Path(run_dir) / "timeseries" / procedure / f"{run_id}.csv"
    if not path.is_file():
        raise ResultsError(f"{path}: time series missing")
    return pd.read_csv(path)


def finish(run_dir: Path, manifest: dict, summary: dict) -> None:
    """Close a run: ``summary.json`` (last of the results), then the manifest says ``complete``.

    Files only: the caller (``bench.run_bench``, ``procedures.measured.evaluate_logs``) renders
    the report from them afterwards.
    """
    run_dir = Path(run_dir)
    manifest["status"] = "complete"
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
    manifest = read_json(m)
    if not s.is_file() or manifest.get("status") != "complete":
        raise ResultsError(f"{run_dir}: results are incomplete (status {manifest.get('status')!r}); "
                           "the run was interrupted or is still running")
    return manifest, read_json(s)
