"""Provenance of a results directory: the version list and the manifest, one builder each.

``run`` (:mod:`ivdc_bench.bench`) and ``evaluate`` (:mod:`ivdc_bench.procedures.measured`)
write the same ``manifest.json`` skeleton: status, versions, start and end time, wall time and
each procedure's timing; each adds its own fields (the resolved config, or the input files).
The manifest is written through :mod:`ivdc_bench.results.store` (atomically) at the start, after
every procedure and at the end. Times are UTC ISO 8601 to the second; wall times in s.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import importlib.metadata
import json
import os
import platform
import shlex
import subprocess
import sys
import time
from pathlib import Path

from .. import __version__
from . import store as results

#: Packages whose versions every manifest lists (always installed with ivdc-bench).
CORE_PACKAGES = ("numpy", "scipy", "pandas", "pyarrow")
#: Further packages that touch the numbers (compiled kernels, figures, config validation): listed,
#: None when not installed.
NUMERIC_PACKAGES = ("numba", "llvmlite", "matplotlib", "pydantic")
#: The integrator of :mod:`ivdc_bench.sim.loop` (its docstring, item 6).
INTEGRATOR = "Adams-Bashforth 2 body / linearly implicit Euler wheels"


def utc_now() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def versions(optional: tuple[str, ...] = ()) -> dict:
    """Versions of ivdc-bench, python, the core packages and the ``optional`` ones (None when
    not installed), and the platform string.

    Read from the installed distributions' metadata, not by importing the packages: a manifest
    must not cost a second of imports (matplotlib, pandas) that the command does not use.
    """
    out = {"ivdc_bench": __version__, "python": platform.python_version()}
    for name in CORE_PACKAGES:
        out[name] = installed_version(name)
    out["platform"] = platform.platform()
    for name in (*NUMERIC_PACKAGES, *optional):
        try:
            out[name] = installed_version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def installed_version(name: str) -> str:
    """The version of the installed distribution ``name``: ``importlib.metadata.version(name)``,
    read from the ``Version`` header of its metadata without parsing the rest of it (the email
    parser ``version`` runs over the whole file, long descriptions included, took 44 ms for the
    eight packages of a manifest against 5 ms, measured). Raises ``PackageNotFoundError``."""
    dist = importlib.metadata.distribution(name)
    text = dist.read_text("METADATA") or dist.read_text("PKG-INFO") or ""
    for line in text.splitlines():
        if not line.strip():          # the headers end at the first blank line
            break
        key, _, value = line.partition(":")
        if key.strip().lower() == "version":
            return value.strip()
    return dist.version


def source_revision() -> str:
    """``git rev-parse HEAD`` of the repository the package was loaded from (``+dirty`` when its
    tracked files differ), else "unknown" (an installed wheel, no git)."""
    repo = Path(__file__).resolve().parents[2]
    if not (repo / ".git").exists():
        return "unknown"
    try:
        rev = subprocess.run(["git", "-C", str(repo), "rev-parse", "HEAD"], capture_output=True, text=True,
                             timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(repo), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return (rev + ("+dirty" if dirty else "")) if rev else "unknown"


def machine() -> dict:
    """The machine: architecture, processor, cores, OS."""
    return {"machine": platform.machine(), "processor": platform.processor() or None,
            "cpu_count": os.cpu_count(), "system": platform.system(), "release": platform.release()}


def config_sha256(config: dict) -> str:
    """SHA-256 of a resolved config as canonical JSON (sorted keys, no whitespace)."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def invocation() -> dict:
    """The command line of this process and, under the ``ivdc-bench`` click command, its command
    path, parameters and every ``--set`` override (as given, in order)."""
    out = {"argv": " ".join(shlex.quote(a) for a in sys.argv), "command": None, "overrides": [], "options": {}}
    try:
        import click

        ctx = click.get_current_context(silent=True)
    except ImportError:
        ctx = None
    if ctx is not None:
        out["command"] = ctx.command_path
        out["options"] = {k: (list(map(str, v)) if isinstance(v, (list, tuple)) else
                              (v if v is None or isinstance(v, (bool, int, float)) else str(v)))
                          for k, v in ctx.params.items()}
        out["overrides"] = [str(o) for o in ctx.params.get("overrides", ()) or ()]
    return out


def run_provenance(config_full: dict) -> dict:
    """The provenance fields of a manifest: the invocation, the resolved config (defaults filled
    in) and its SHA-256, the source revision, the machine and the integrator."""
    return {"invocation": invocation(), "config_resolved": config_full, "config_sha256": config_sha256(config_full),
            "source_revision": source_revision(), "machine": machine(), "integrator": INTEGRATOR}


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
        caller completes the run with :func:`ivdc_bench.results.store.finish`)."""
        self.data.update(finished=utc_now(), wall_time_s=round(time.perf_counter() - self._t_start, 3))
        return self.data
