"""The report's model-validation section (``ivdc-bench validate-model``): ISO 19364 / ISO 19365.

What the section shows, from the results on disk (:mod:`ivdc_bench.measured.validate_model`):
the overall verdict and the tolerances it rests on (the bench's defaults said as such), a table
of the manoeuvres (runs, runs inside, the worst run's use of its tolerance, what is outside), a
table of every run's variables, and per manoeuvre a figure that overlays every measured run on
its corridor: the time histories of a SwD (yaw rate, lateral acceleration, handwheel angle) and
the cross plots of a SIS against lateral acceleration, the model's curve dashed, the corridor
shaded, the measured curve red where it leaves the corridor.

The figures are drawn in the browser with the report's inlined uPlot (as the run explorer's,
:mod:`~ivdc_bench.report.explorer`) by ``templates/model_validation.js`` from data embedded in the
page: per run its abscissa and, per variable, the measured and model curves and the corridor's
edges, each at most :data:`MAX_POINTS` points (a longer curve thinned by a stride) and quantized to
:data:`LEVELS` steps over its own range (:func:`encode_curves`; :func:`decode_curves` is the
page's decoder in Python, for the tests).
"""

from __future__ import annotations

import json
import math
from typing import Optional

import numpy as np

from .. import results
from ..errors import ResultsError
from ..measured.corridors import SIS_VARIABLES, SWD_VARIABLES
from .building import Cell, Page, field, fmt, make_table
from .explorer import embed_json

#: Most points of one curve in the page.
MAX_POINTS = 500
#: Quantization steps of a curve over its range (4 significant digits; a step far below a pixel).
LEVELS = 10000
#: The parts of a variable's curves: measured, model, corridor low and high.
PARTS = ("measured", "model", "low", "high")
_STATE_WORDS = {"validated": ("pass", "validated"), "not-validated": ("fail", "not validated"),
                "too-few-runs": ("warn", "too few runs")}


def encode_curves(curves: dict, x_key: str, variables) -> dict:
    """One run's curves as the page reads them: ``x`` (rounded), and per variable key the four
    parts (:data:`PARTS`) each ``[offset, step, codes]`` with ``value = offset + step * code``
    (a code of -1 is a gap). Thinned by a common stride to at most :data:`MAX_POINTS` points."""
    x = np.asarray(curves[x_key], dtype=float)
    stride = max(1, math.ceil(x.size / MAX_POINTS))
    out = {"x": [round(float(v), 4) for v in x[::stride]], "vars": {}}
    for key, *_ in variables:
        if f"{key}_measured" not in curves:
            continue
        parts = {}
        for part in PARTS:
            v = np.asarray(curves[f"{key}_{part}"], dtype=float)[::stride]
            ok = np.isfinite(v)
            lo = float(np.min(v[ok])) if ok.any() else 0.0
            span = float(np.max(v[ok]) - lo) if ok.any() else 0.0
            step = span / (LEVELS - 1) if span > 0.0 else 1.0
            codes = np.where(ok, np.rint((np.nan_to_num(v) - lo) / step), -1).astype(int)
            parts[part] = [lo, step, codes.tolist()]
        out["vars"][key] = parts
    return out


def decode_curves(rec: dict) -> dict:
    """The page's decoding of :func:`encode_curves`: variable -> part -> array (NaN for a gap)."""
    out = {}
    for key, parts in rec["vars"].items():
        out[key] = {}
        for part, (lo, step, codes) in parts.items():
            c = np.asarray(codes, dtype=float)
            out[key][part] = np.where(c < 0, np.nan, lo + step * c)
    return out


def _state_cell(state):
    cls, text = _STATE_WORDS.get(state, ("", state))
    return Cell(text, cls)


def _tolerance_rows(values: dict) -> list:
    """The tolerance file's values as (where, variable, corridor) rows."""
    rows = []
    for proc, part, what in (("swd", "time_histories", "SwD time history"), ("swd", "metrics", "SwD metric"),
                             ("sis", "cross_plots", "SIS cross plot"), ("sis", "metrics", "SIS metric")):
        for key, tol in ((values.get(proc) or {}).get(part) or {}).items():
            if tol is None:
                rows.append({"what": what, "variable": key, "tolerance": "not judged"})
                continue
            shift = (f", shifted +/- {fmt(tol['shift_s'])} s" if "shift_s" in tol else
                     f", shifted +/- {fmt(tol['shift_g'])} g" if "shift_g" in tol else "")
            rel = f" + {fmt(100 * tol['rel'])} % of the model's" + (" largest |value|" if "shift_s" in tol else
                                                                    " |value|") if tol.get("rel") else ""
            rows.append({"what": what, "variable": key, "tolerance": f"{fmt(tol['abs'])}{rel}{shift}"})
    return rows


def model_validation_section(page: Page) -> Optional[dict]:
    """The section's context (None when the results are not a model validation)."""
    run_dir, summary, notes = page.run_dir, page.summary, page.notes
    mv = summary.block("model_validation")
    if not mv:
        return None
    tables = summary.tables
    groups = tables.get("validation_manoeuvres") or []
    runs = tables.get("validation_runs") or []
    manoeuvres = make_table(
        "Manoeuvres: every run inside its corridors, and at least the standards' runs per direction",
        [("manoeuvre", field("manoeuvre")), ("runs", field("runs")), ("inside", field("runs_inside")),
         ("verdict", lambda r: _state_cell(r.get("state"))),
         ("worst run", field("worst_run")), ("its use of a tolerance [%]", field("worst_use_pct")),
         ("outside", field("outside"))],
        groups, id="table-validation-manoeuvres",
        row_class=lambda r: "" if r.get("state") == "validated" else "row-fail")
    run_table = make_table(
        "Runs: each compared variable inside its corridor or tolerance",
        [("run", field("run_id")), ("manoeuvre", field("manoeuvre")), ("inside", field("inside")),
         ("variables", field("n_variables")), ("outside", field("n_outside")), ("worst", field("worst")),
         ("its use [%]", field("worst_use_pct")), ("what is outside", field("outside"))],
        runs, id="table-validation-runs", row_class=lambda r: "" if r.get("inside") else "row-fail")
    tol = mv.get("tolerances") or {}
    tol_table = make_table("Tolerances (" + ("the bench's defaults" if tol.get("defaults") else
                                             str(tol.get("source") or tol.get("name"))) + ")",
                           [("comparison", field("what")), ("variable", field("variable")),
                            ("corridor half-width", field("tolerance"))],
                           _tolerance_rows(tol.get("values") or {}), id="table-validation-tolerances")
    data, figures = {}, []
    by_group = {}
    for r in runs:
        by_group.setdefault(r["manoeuvre"], []).append(r)
    for g in groups:
        kind = g["kind"]
        procedure, x_key, variables = (("validation_swd", "time_s", SWD_VARIABLES) if kind == "swd" else
                                       ("validation_sis", "ay_g", SIS_VARIABLES))
        ids = []
        for r in by_group.get(g["manoeuvre"], []):
            try:
                curves = results.read_timeseries_columns(run_dir, procedure, r["run_id"])
            except ResultsError as e:
                notes.append(f"model validation: {e}")
                continue
            if x_key not in curves:
                continue
            data[r["run_id"]] = {**encode_curves(curves, x_key, variables), "inside": bool(r.get("inside")),
                                 "title": f"{r['run_id']}: " + ("inside" if r.get("inside") else "outside")}
            ids.append(r["run_id"])
        if not ids:
            continue
        names = {key: (what, unit) for key, what, _col, unit, _k in variables}
        figures.append({"id": f"mv-{len(figures)}", "manoeuvre": g["manoeuvre"], "state": _state_cell(g["state"]),
                        "runs": ",".join(ids), "x_label": "time [s]" if kind == "swd" else
                        "lateral acceleration, steer direction [g]",
                        # a plain string: the template escapes it into the attribute
                        "variables": json.dumps({k: {"what": w, "unit": u} for k, (w, u) in names.items()})})
    return {"state": mv["state"], "text": (summary.verdict or {}).get("text", ""),
            "defaults": bool(tol.get("defaults")), "tolerance_name": tol.get("name"),
            "tolerance_source": tol.get("source"), "min_runs": mv.get("min_runs"),
            "manoeuvres": manoeuvres, "runs": run_table, "tolerances": tol_table, "figures": figures,
            "data": embed_json(data) if data else None}
