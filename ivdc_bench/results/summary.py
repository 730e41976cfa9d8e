"""The summary of a results directory, typed: what ``run`` (and ``evaluate``) write once as
``summary.json`` and the report reads by attribute.

:class:`Summary` has a field for each part every run has (name, regulation, controller, test
conditions, tables, notes, verdict, the runs that could not be completed, the calibration
checks, the run's times) and ``blocks``: each procedure's own block under its key (``sis``,
``swd``, ``dlc``, ``verification``, ``iso7401_step``, ... and ``evaluate``'s ``measured``,
``files``, ``model_validation``), the JSON mappings the procedures wrote. The blocks stay
mappings: their contents are each procedure's business (its module documents them), and a
procedure added to the registry (:mod:`ivdc_bench.procedures.registry`) adds its block without
a change here.

On disk the summary keeps the layout of the versions before this class (each block a top-level
key beside the fields), plus ``summary_format``. A directory written before the key existed is
format 1, the same layout, and is read as it is; a format newer than :data:`SUMMARY_FORMAT` is
refused with a message that says so (:func:`read_summary`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping, Optional

from ..errors import ResultsError
from . import store

#: The summary's layout version (``summary_format`` in ``summary.json``); 1: written before the key.
SUMMARY_FORMAT = 2
#: The layout versions this version reads (each older one is the same layout without the key).
READABLE_FORMATS = (1, 2)


@dataclass
class Summary:
    """A run's summary (``summary.json``), typed. ``blocks``: each procedure's block by its key."""

    name: str = ""
    description: str = ""
    regulation: Optional[str] = None
    controller: dict = field(default_factory=dict)
    test_conditions: dict = field(default_factory=dict)
    model_card: Optional[dict] = None
    tables: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    verdict: dict = field(default_factory=dict)
    incomplete_runs: list = field(default_factory=list)
    simulation_completed: Optional[bool] = None
    calibration: Optional[list] = None
    run: dict = field(default_factory=dict)
    blocks: dict = field(default_factory=dict)
    summary_format: int = SUMMARY_FORMAT

    def block(self, key: str) -> Any:
        """A procedure's block (None when it did not run)."""
        return self.blocks.get(key)

    def table(self, name: str) -> list:
        """A table's rows (empty when it was not written)."""
        return self.tables.get(name) or []

    def to_dict(self) -> dict:
        """The summary as ``summary.json`` holds it: the fields, then each block as a top-level key."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("blocks", "model_card")}
        if self.model_card is not None:
            out["model_card"] = self.model_card
        if self.calibration is None:
            del out["calibration"]
        if self.simulation_completed is None:
            del out["simulation_completed"]
        clash = set(self.blocks) & set(out)
        if clash:
            raise ValueError(f"a procedure's block has the key of a summary field: {sorted(clash)}")
        out.update(self.blocks)
        return out

    @classmethod
    def from_dict(cls, data: Mapping) -> "Summary":
        """A summary read back (every key not a field is a block, as written)."""
        known = {f.name for f in fields(cls)} - {"blocks"}
        kw = {k: v for k, v in data.items() if k in known and v is not None}
        kw.setdefault("summary_format", 1)
        return cls(**kw, blocks={k: v for k, v in data.items() if k not in known})


def format_problem(data: Mapping) -> Optional[str]:
    """Why a ``summary.json`` of another layout cannot be read (None: it can)."""
    fmt = data.get("summary_format", 1)
    if isinstance(fmt, bool) or not isinstance(fmt, int):
        return f"'summary_format' is {fmt!r}, not a layout number"
    if fmt not in READABLE_FORMATS:
        newer = "a newer ivdc-bench" if fmt > SUMMARY_FORMAT else "an unknown version"
        return (f"written by {newer} (summary format {fmt}; this version reads formats "
                f"{', '.join(map(str, READABLE_FORMATS))}): render it with the version that wrote it")
    return None


def read_summary(run_dir: Path) -> tuple[dict, Summary]:
    """``(manifest, Summary)`` of a complete results directory (:func:`ivdc_bench.results.store.load_summary`;
    a summary of a layout this version cannot read raises :class:`~ivdc_bench.errors.ResultsError`)."""
    manifest, data = store.load_summary(run_dir)
    problem = format_problem(data)
    if problem:
        raise ResultsError(f"{Path(run_dir) / store.SUMMARY}: {problem}")
    return manifest, Summary.from_dict(data)


def write_summary(run_dir: Path, manifest: dict, summary: Summary) -> None:
    """Close a run with its summary (:func:`ivdc_bench.results.store.finish`: ``summary.json``
    last of the results, then the manifest says ``complete``); ``summary.run`` is filled in."""
    data = summary.to_dict()
    store.finish(run_dir, manifest, data)
    summary.run = data["run"]
