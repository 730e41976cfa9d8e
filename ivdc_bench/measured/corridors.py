"""Tolerance corridors around a model's curve, and a measured curve judged against one.

ISO 19364 and ISO 19365 compare a simulation with physical runs through corridors: the
simulation's curve (a time history, or a cross plot against lateral acceleration) widened by
tolerances the parties agree. Here, on a uniform abscissa ``x`` (time [s], or lateral
acceleration):

* the **envelope** of the model's curve ``y``: at each ``x`` the smallest and the largest model
  value within ``x +/- shift`` (a timing or a lateral-acceleration tolerance: a curve a little
  early or late stays inside where it is steep);
* the **corridor**: the envelope widened by ``width`` either side (an absolute tolerance plus a
  relative one, :func:`corridor`);
* a measured curve is **inside** when every one of its samples lies in the corridor
  (:func:`judge_curve`); how far it is from the envelope, as a fraction of ``width``, is the
  corridor's **use** (0: on the model's envelope, 1: on the corridor's edge, above 1: outside).
  An excursion is reported where it is largest: at which ``x``, by how much beyond the edge.

Pure functions on arrays, SI or whatever unit the caller uses consistently.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from ..units import DEG, G

# The compared variables: key (tolerance file), what, the SI column, the unit shown and its scale.
SWD_VARIABLES = (
    ("yaw_rate_deg_s", "yaw rate", "yaw_rate_rad_s", "deg/s", 1.0 / DEG),
    ("lateral_acceleration_g", "lateral acceleration", "ay_mps2", "g", 1.0 / G),
    ("handwheel_deg", "handwheel angle", "handwheel_rad", "deg", 1.0 / DEG),
)
SIS_VARIABLES = (
    ("handwheel_deg", "handwheel angle", "handwheel_rad", "deg", 1.0 / DEG),
    ("yaw_rate_deg_s", "yaw rate", "yaw_rate_rad_s", "deg/s", 1.0 / DEG),
    ("side_slip_deg", "side-slip angle", "side_slip_rad", "deg", 1.0 / DEG),
    ("roll_deg", "roll angle", "roll_rad", "deg", 1.0 / DEG),
)


def envelope(x, y, shift):
    """``(low, high)``: at each sample the smallest and largest ``y`` within ``x +/- shift``.

    ``x`` uniform and increasing; a window is cut by the ends of the record; ``shift`` below half
    a sample is no widening. NaN in ``y`` is ignored (a window of NaN stays NaN).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if y.size < 2 or shift <= 0.0:
        return y.copy(), y.copy()
    k = int(round(shift / ((x[-1] - x[0]) / (x.size - 1))))
    if k < 1:
        return y.copy(), y.copy()
    pad = np.concatenate([np.full(k, np.nan), y, np.full(k, np.nan)])
    win = sliding_window_view(pad, 2 * k + 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)           # an all-NaN window stays NaN
        return np.nanmin(win, axis=1), np.nanmax(win, axis=1)


def corridor(x, y, width, shift):
    """``(low, high, env_low, env_high)``: the corridor around the model's curve ``y`` (the
    envelope of :func:`envelope` widened by ``width``, a scalar or one value per sample)."""
    lo, hi = envelope(x, y, shift)
    return lo - width, hi + width, lo, hi


@dataclass(frozen=True)
class CurveCheck:
    """A measured curve against a corridor.

    ``inside`` every compared sample is in the corridor; ``use`` the largest distance from the
    model's envelope as a fraction of the corridor's half-width (<= 1 inside); ``x_worst`` where
    that is; ``excursion`` the largest distance beyond the corridor's edge (0 inside), signed
    (+ above, - below), at ``x_excursion`` (None inside); ``outside_fraction`` the share of the
    compared samples outside; ``n`` the samples compared.
    """

    inside: bool
    use: float
    x_worst: float
    excursion: float
    x_excursion: float | None
    outside_fraction: float
    n: int


def judge_curve(x, measured, env_low, env_high, width) -> CurveCheck:
    """Judge ``measured`` against the corridor ``env +/- width`` on the samples where both are
    finite (:class:`CurveCheck`). Raises ValueError when there is none."""
    x = np.asarray(x, dtype=float)
    m = np.asarray(measured, dtype=float)
    w = np.broadcast_to(np.asarray(width, dtype=float), m.shape)
    ok = np.isfinite(m) & np.isfinite(env_low) & np.isfinite(env_high) & np.isfinite(w)
    if not ok.any():
        raise ValueError("no sample to compare")
    above = np.where(ok, m - env_high, 0.0)
    below = np.where(ok, env_low - m, 0.0)
    dist = np.maximum(np.maximum(above, below), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        use = np.where(ok, np.where(w > 0.0, dist / w, np.where(dist > 0.0, np.inf, 0.0)), 0.0)
    i = int(np.argmax(use))
    beyond = np.where(ok, dist - w, 0.0)
    out = beyond > 0.0
    excursion, x_exc = 0.0, None
    if out.any():
        j = int(np.argmax(np.where(out, beyond, -np.inf)))
        excursion = float(beyond[j] if above[j] > 0.0 else -beyond[j])
        x_exc = float(x[j])
    return CurveCheck(inside=not out.any(), use=float(use[i]), x_worst=float(x[i]), excursion=excursion,
                      x_excursion=x_exc, outside_fraction=float(np.count_nonzero(out) / np.count_nonzero(ok)),
                      n=int(np.count_nonzero(ok)))


@dataclass(frozen=True)
class MetricCheck:
    """A scalar against the model's: ``inside`` when |measured - model| <= ``tolerance``; ``use``
    that difference as a fraction of the tolerance."""

    measured: float
    model: float
    tolerance: float
    inside: bool
    use: float


def judge_metric(measured, model, abs_tol, rel_tol=0.0) -> MetricCheck:
    """|measured - model| against ``abs_tol + rel_tol |model|`` (:class:`MetricCheck`)."""
    measured, model = float(measured), float(model)
    tol = float(abs_tol) + float(rel_tol) * abs(model)
    diff = abs(measured - model)
    if not (np.isfinite(measured) and np.isfinite(model)):
        return MetricCheck(measured, model, tol, False, float("inf"))
    use = diff / tol if tol > 0.0 else (0.0 if diff == 0.0 else float("inf"))
    return MetricCheck(measured, model, tol, bool(diff <= tol), float(use))


def binned(x, y, edges):
    """The mean of ``y`` in each bin of ``x`` between consecutive ``edges`` (NaN for an empty
    bin): a cross plot's curve on a uniform lateral-acceleration grid."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    edges = np.asarray(edges, dtype=float)
    idx = np.digitize(x, edges) - 1
    ok = (idx >= 0) & (idx < edges.size - 1) & np.isfinite(y)
    total = np.bincount(idx[ok], weights=y[ok], minlength=edges.size - 1)
    count = np.bincount(idx[ok], minlength=edges.size - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)
