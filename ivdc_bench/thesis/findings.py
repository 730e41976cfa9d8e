"""A thesis finding checked on our plant, judged by a stated tolerance that the report prints.

Every finding of the studies and of the DLC (``comparison.dlc_findings``) is one dict:
``finding`` (or ``thesis``, the thesis's statement), ``tolerance`` (how it is judged, in words),
``holds`` (True / False, None when it could not be checked) and ``ours`` (our numbers). The
tolerances:

* ``within N %`` -- a number of the thesis: ours within N % of it (:func:`within`);
* ``sign`` -- a comparison (a < b, a falls as w grows): the same direction as the thesis's,
  nothing about its size (:func:`less`);
* ``outcome`` -- a run's outcome class (spin-out, ok, not settled);
* any other stated rule (a rank, a factor, a count), written out.
"""

from __future__ import annotations

import math

#: The tolerance of a comparison: only its direction is judged.
SIGN = "sign"
#: The tolerance of an outcome class.
OUTCOME = "outcome"
#: The relative tolerance of a number of the thesis, unless a finding states its own [%].
DEFAULT_NUMBER_PCT = 10.0


def within_pct(pct: float = DEFAULT_NUMBER_PCT) -> str:
    """The words of a relative tolerance: ``"within 10 %"``."""
    return f"within {pct:g} %"


def within(ours, thesis, pct: float = DEFAULT_NUMBER_PCT) -> bool:
    """``|ours - thesis| <= pct % of |thesis|``; False for a missing or non-finite number."""
    try:
        a, b = float(ours), float(thesis)
    except (TypeError, ValueError):
        return False
    if not (math.isfinite(a) and math.isfinite(b)):
        return False
    return abs(a - b) <= pct / 100.0 * abs(b)


def less(a, b) -> bool:
    """``a < b`` for finite numbers (the ``sign`` tolerance); False when either is missing or nan."""
    try:
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        return False
    return math.isfinite(a) and math.isfinite(b) and a < b


def finding(text: str, tolerance: str, holds, ours: str, key: str = "finding") -> dict:
    """One finding: ``{key: text, "tolerance": ..., "holds": bool or None, "ours": ...}``."""
    return {key: text, "tolerance": tolerance, "holds": None if holds is None else bool(holds), "ours": ours}
