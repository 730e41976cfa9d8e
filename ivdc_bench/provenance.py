"""Provenance of a results directory: the version list and the manifest, one builder each.

``run`` (:mod:`ivdc_bench.bench`) and ``evaluate`` (:mod:`ivdc_bench.procedures.measured`)
write the same ``manifest.json`` skeleton: status, versions, start and end time, wall time and
each procedure's timing; each adds its own fields (the resolved config, or the input files).
The manifest is written through :mod:`ivdc_bench.results` (atomically) at the start, after
every procedure and at the end. Times are UTC ISO 8601 to the second; wall times in s.
"""

from __future__ import annotations

import datetime as _dt
import importlib
import platform
import time
from pathlib import Path

from . import __version__, results

#: Packages whose versions every manifest lists (always installed with ivdc-bench).
CORE_PACKAGES = ("numpy", "scipy", "pandas")


def utc_now() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def versions(optional: tuple[str, ...] = ()) -> dict:
    """Versions of ivdc-bench, python, the core packages and the ``optional`` ones (None when
    not installed), and the platform string."""
    out = {"ivdc_bench": __version__, "python": platform.python_version()}
    for name in CORE_PACKAGES:
        out[name] = importlib.import_module(name).__version__
    out["platform"] = platform.platform()
    for name in optional:
        try:
            out[name] = importlib.import_module(name).__version__
        except ImportError:
            out[name] = None
    return out


class Manifest:
    """The ``manifest.json`` of one run, written at the start, after each procedure, at the end.

    ``fields`` are the caller's own entries (config or inputs, time step, executor ...);
    ``optional_packages`` are listed in the versions when installed (None otherwise).
    """

    def __init__(self, run_dir: Path, fields: dict, optional_packages: tuple[str, ...] = ()):
        self.path = Path(run_dir) / results.MANIFEST
        self._t_start = time.perf_counter()
        self.data = {"status": "running", **fields, "versions": versions(optional_packages),
                     "started": utc_now(), "finished": None, "procedures": {}, "wall_time_s": None}
        self.write()

    def write(self) -> None:
        results.write_json(self.path, self.data)

    def procedure_done(self, name: str, t0: float) -> None:
        """Record (and write) that procedure ``name``, started at ``time.perf_counter() == t0``, finished."""
        self.data["procedures"][name] = {"wall_time_s": round(time.perf_counter() - t0, 3), "finished": utc_now()}
        self.write()

    def close(self) -> dict:
        """Stamp the end time and the wall time since the start; return the manifest dict (the
        caller completes the run with :func:`ivdc_bench.results.finish`)."""
        self.data.update(finished=utc_now(), wall_time_s=round(time.perf_counter() - self._t_start, 3))
        return self.data
