"""The outcomes of a run and their causes, as names and text (no kernels: the report, ``compare``
and the results read them without starting numba). The rules that decide them are
:mod:`ivdc_bench.sim.outcomes`'s."""

from __future__ import annotations

import math
from typing import NamedTuple, Optional

#: Outcome codes (the loops' integer outcome), in the order of :data:`OUTCOMES`.
(CODE_OK, CODE_SPIN, CODE_DIVERGED, CODE_CONTROLLER_ERROR, CODE_PLANT_ERROR, CODE_PLANT_CRASH, CODE_PLANT_TIMEOUT,
 CODE_CONTROLLER_CRASH, CODE_CONTROLLER_TIMEOUT, CODE_INVALID_SIGNAL) = range(10)
OUTCOME_OK, OUTCOME_SPIN, OUTCOME_DIVERGED = "ok", "spin-out", "diverged"
OUTCOME_CONTROLLER_ERROR, OUTCOME_PLANT_ERROR = "controller-error", "plant-error"
OUTCOME_PLANT_CRASH, OUTCOME_PLANT_TIMEOUT = "plant-crash", "plant-timeout"
OUTCOME_CONTROLLER_CRASH, OUTCOME_CONTROLLER_TIMEOUT = "controller-crash", "controller-timeout"
OUTCOME_INVALID_SIGNAL = "invalid-signal"
OUTCOMES = (OUTCOME_OK, OUTCOME_SPIN, OUTCOME_DIVERGED, OUTCOME_CONTROLLER_ERROR, OUTCOME_PLANT_ERROR,
            OUTCOME_PLANT_CRASH, OUTCOME_PLANT_TIMEOUT, OUTCOME_CONTROLLER_CRASH, OUTCOME_CONTROLLER_TIMEOUT,
            OUTCOME_INVALID_SIGNAL)
#: Outcomes that are a result of the car (a procedure judges the run).
VEHICLE_RESULTS = (OUTCOME_OK, OUTCOME_SPIN)
#: The cause of each outcome of a run that could not be completed, as the console and the report say it.
CAUSES = {
    OUTCOME_DIVERGED: "numerical divergence", OUTCOME_PLANT_ERROR: "plant error", OUTCOME_PLANT_CRASH: "plant crash",
    OUTCOME_PLANT_TIMEOUT: "plant timeout", OUTCOME_CONTROLLER_ERROR: "controller error",
    OUTCOME_CONTROLLER_CRASH: "controller crash", OUTCOME_CONTROLLER_TIMEOUT: "controller timeout",
    OUTCOME_INVALID_SIGNAL: "non-finite or out-of-envelope signal at the interface",
}


def completed(outcome) -> bool:
    """True when a run with ``outcome`` is a result of the car (``ok``, ``spin-out``), False when
    the simulation could not be completed (any other outcome of :data:`OUTCOMES`). Outcomes a
    procedure derives from a completed run ("not settled") count as completed."""
    return outcome not in CAUSES


class Failure(NamedTuple):
    """Why a run could not be completed (picklable): the ``component`` ("plant FMU X.fmu",
    "controller FMU Y.fmu", "built-in plant", "python pkg:Class") and the ``evidence``, one line."""

    component: str
    evidence: str


def incomplete_runs(response, procedure: str) -> list:
    """Every run of ``response`` that could not be completed, as plain data: ``procedure``,
    ``run_id``, ``outcome``, ``cause``, ``component``, ``time_s``, ``evidence`` and ``text`` (the
    one line of :func:`failure_line`)."""
    out = []
    for i, o in enumerate(response.outcome):
        if completed(o):
            continue
        f = response.failure(i)
        t = float(response.event_time_s[i])
        out.append({"procedure": procedure, "run_id": response.labels[i], "outcome": o, "cause": CAUSES[o],
                    "component": None if f is None else f.component, "time_s": t if math.isfinite(t) else None,
                    "evidence": None if f is None else f.evidence, "text": failure_line(o, t, f)})
    return out


def incomplete_text(what: str, runs: list, n_runs: int) -> str:
    """"the slowly increasing steer could not be completed: 2 of 6 runs (first: sis_ccw_1: ...)"."""
    first = runs[0]
    return (f"{what} could not be completed: {len(runs)} of {n_runs} run{'s' if n_runs != 1 else ''} "
            f"(first: {first['run_id']}: {first['text']})")


def failure_line(outcome: str, time_s: float, failure: Optional[Failure]) -> str:
    """The one line a user reads for a run that could not be completed."""
    cause = CAUSES.get(outcome, outcome)
    where = f" ({failure.component})" if failure is not None and failure.component else ""
    when = f" at t = {time_s:.3f} s" if time_s is not None and math.isfinite(time_s) else ""
    why = f": {failure.evidence}" if failure is not None and failure.evidence else ""
    return f"{cause}{where}{when}{why}"
