"""Time-history figures of the report's sections, drawn in the browser from the run explorer's data.

A section's time histories (the selected SwD runs, the DLC cases) are not drawn in Python: the
run explorer (:mod:`~ivdc_bench.report.explorer`) embeds every run's channels anyway, and the
page's script (``templates/explorer.js``) draws each view from them with uPlot, in place in its
section, one chart per run (the trajectory: every run in one chart). The Python side only names
what to draw (a matplotlib figure per view was most of the report's rendering; docs/developing.md,
"Report timings").

A view is the element ``<figure class="run-view" data-view=KIND data-runs=KEYS>``: ``KIND`` one
of :data:`KINDS`, ``KEYS`` the explorer's names of the runs (:func:`~ivdc_bench.report.explorer.run_key`).
The page marks what it drew on the element (``data-state``, ``data-series``) as the explorer does.
"""

from __future__ import annotations

from typing import Iterable, NamedTuple

from .explorer import run_key


class Kind(NamedTuple):
    key: str            #: ``data-view`` of the figure
    what: str           #: what one chart of it shows


#: The kinds of view: an explorer panel per run, a SwD run's three panels, the phase plane per
#: run, or every run's trajectory in one chart.
KINDS = {k.key: k for k in (
    Kind("swd-run", "handwheel angle; yaw rate with the desired yaw rate, its bound and the S5.2 criteria "
                    "(first peak after the reversal, yaw rate and limit at COS + 1.00 s and COS + 1.75 s); "
                    "lateral acceleration; BOS, COS and the evaluation instants marked"),
    Kind("yaw-rate", "yaw rate with the desired yaw rate and its bound (eq. 4.6)"),
    Kind("side-slip", "side slip with the desired side slip, the ECU's estimate and the bound of eq. 4.7"),
    Kind("phase-plane", "side slip vs side-slip rate with the stable region of eq. 4.8"),
    Kind("trajectory", "the CG's path y vs x in ground axes, each run's end marked"),
    Kind("brakes", "the four brake torques"),
    Kind("road-wheel", "road-wheel angle: the driver's part, the AFS correction applied and commanded, "
                       "and the AFS authority"),
)}


def run_view(kind: str, procedure: str, run_ids: Iterable[str], caption: str) -> dict:
    """The template's description of one view: ``kind`` (a key of :data:`KINDS`), the runs of
    ``procedure`` it draws, and its caption (what it shows is appended)."""
    if kind not in KINDS:
        raise ValueError(f"unknown run view {kind!r} (one of {', '.join(KINDS)})")
    keys = [run_key(procedure, rid) for rid in run_ids]
    return {"kind": kind, "runs": ",".join(keys), "caption": f"{caption}: {KINDS[kind].what}."}
