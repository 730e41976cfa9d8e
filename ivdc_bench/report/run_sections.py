"""The report's sections about the run itself: the model card (every plant parameter and its
source, the calibration targets, the validation claims, the construction check) and the
provenance (config, versions, times, files)."""

from __future__ import annotations

import os
from pathlib import Path

import yaml

from .building import DASH, Cell, Page, fail_row, field, fmt, holds_cell, make_table, pass_cell


def model_card_section(page: Page):
    summary = page.summary
    if summary.model_card is None:
        return None
    card = summary.model_card
    params = make_table(
        f"Vehicle parameters: {card.get('vehicle_name', DASH)}",
        [("parameter", field("parameter")), ("value", lambda r: Cell(fmt(r.get("value"), 6), "num")),
         ("source", field("source"))],
        card.get("parameters", []), id="table-model-card",
        row_class=lambda r: "row-changed" if str(r.get("source", "")).startswith("set by") else "")
    calib = make_table(
        "Construction check of the plant (docs/model.md): ours beside the thesis's",
        [("check", field("check")), ("ours", field("ours")), ("thesis", field("thesis")),
         ("result", lambda r: holds_cell(r.get("holds")))],
        summary.calibration or [], id="table-calibration")
    tables = summary.tables
    targets = _thesis_beside_ours(
        "Calibration: the targets the plant was fitted to (the thesis's characterization, controller off)", "target",
        tables.get("calibration"), "table-calibration-targets")
    claims = tables.get("validation") or []
    tuned = _thesis_beside_ours(
        "Judged on the training set: runs the controller setting was tuned on (constraints or objective; "
        "not evidence)", "claim", [r for r in claims if r.get("set") == "training"], "table-tuned")
    validation = _thesis_beside_ours(
        "Validation: held-out cases no tuning saw (this run's controller and AFS authority)", "claim",
        [r for r in claims if r.get("set") != "training"], "table-validation")
    held = tables.get("held_out")
    held_table = None if not held else make_table(
        "Held-out FMVSS 126 variants: each its own SIS and both controlled series", _HELD_OUT_COLUMNS, held,
        id="table-held-out", row_class=fail_row)
    return {"vehicle_name": card.get("vehicle_name"), "params": params, "notes": card.get("notes", []),
            "calibration": calib, "targets": targets, "tuned": tuned, "validation": validation,
            "held_out": held_table, "tuning": card.get("tuning"), "controller_name": card.get("controller_name"),
            "gain_set": card.get("gain_set")}


_HELD_OUT_COLUMNS = [
    ("variant", field("variant")), ("A [deg]", field("a_deg")),
    ("runs passed", lambda r: f"{fmt(r.get('runs_passed'))} of {fmt(r.get('runs'))}"),
    ("max ratio COS+1.00 [%]", field("max_ratio_1_pct")), ("max ratio COS+1.75 [%]", field("max_ratio_175_pct")),
    ("min Y(BOS+1.07) [m]", field("min_displacement_m")),
    ("max whole-window ratio to eq. 4.6", field("max_window_ratio_to_bound")),
    ("max chatter share", field("max_chatter_share")), ("verdict", lambda r: pass_cell(r.get("passed"))),
]


def _thesis_beside_ours(title: str, what: str, rows, table_id: str):
    """A table of ``rows`` (``what``, thesis, ours, tolerance, met), or None without rows."""
    if not rows:
        return None
    return make_table(
        title,
        [(what, field(what)), ("thesis", lambda r: Cell(fmt(r.get("thesis"), 4), "num")),
         ("ours", lambda r: Cell(fmt(r.get("ours"), 4), "num")), ("tolerance", field("tolerance")),
         ("result", lambda r: holds_cell(r.get("met")))],
        rows, id=table_id)


def _files(run_dir: Path, report_name: str) -> list:
    out = []
    for root, dirs, names in os.walk(run_dir):
        dirs.sort()
        for n in sorted(names):
            if n.startswith(".") or n == report_name:
                continue
            p = Path(root) / n
            out.append({"path": p.relative_to(run_dir).as_posix(), "size": _size(p.stat().st_size)})
    return out


def _size(n: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1024 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024.0
    return f"{n} B"


#: PyYAML's safe dumper on libyaml where it has it (ten times quicker; the same text), else its own.
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def config_text(config: dict) -> str:
    """The resolved config as the report shows it: block YAML in the config's key order."""
    return yaml.dump(config, Dumper=_DUMPER, sort_keys=False, allow_unicode=True, width=110)


def provenance_section(page: Page, report_name: str = "report.html") -> dict:
    """The run's facts, versions, resolved config and the files of ``run_dir`` but the report
    (``report_name``, :data:`ivdc_bench.report.render.REPORT_NAME`)."""
    run_dir, manifest, shown_as = page.run_dir, page.manifest, page.shown_as
    run = page.summary.run or {}
    versions = manifest.get("versions") or run.get("versions") or {}
    config_yaml = config_text(manifest.get("config_resolved") or manifest.get("config") or {})
    procs = manifest.get("procedures") or {}
    inv = manifest.get("invocation") or {}
    mach = manifest.get("machine") or {}
    info = [
        ("command line", inv.get("argv")), ("command", inv.get("command")),
        ("overrides (--set)", "; ".join(inv.get("overrides") or []) or "none"),
        ("config", manifest.get("config_source")), ("config files", ", ".join(manifest.get("config_files") or [])),
        ("config SHA-256", manifest.get("config_sha256")),
        ("source revision", manifest.get("source_revision")),
        ("machine", ", ".join(f"{k} {v}" for k, v in mach.items() if v is not None) or None),
        ("integrator", manifest.get("integrator")),
        ("time step [s]", manifest.get("dt_s", run.get("dt_s"))),
        ("controller period [s]", manifest.get("controller_period_s")),
        ("output rate [Hz]", manifest.get("output_rate_hz")),
        ("started", manifest.get("started", run.get("started"))),
        ("finished", manifest.get("finished", run.get("finished"))),
        ("wall time [s]", manifest.get("wall_time_s", run.get("wall_time_s"))),
    ] + [(f"wall time, {name} [s]", p.get("wall_time_s")) for name, p in procs.items()]
    run_table = make_table("Run", [("item", lambda r: r[0]), ("value", lambda r: r[1])], info, cls="data kv",
                       id="table-run")
    ver_table = make_table("Versions", [("component", lambda r: r[0]), ("version", lambda r: r[1])],
                       list(versions.items()), cls="data kv", id="table-versions")
    return {"config_yaml": config_yaml, "overrides": list(inv.get("overrides") or []), "run_table": run_table,
            "versions_table": ver_table,
            "files": _files(run_dir, report_name), "run_dir": str(run_dir if shown_as is None else shown_as)}
