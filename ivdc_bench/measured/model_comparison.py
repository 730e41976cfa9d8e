"""How one measured run and its replay on the model compare (ISO 19364 / 19365): the curves and
figures each manoeuvre is judged by, each against its corridor."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import DataError
from ..regulation.processing import filter_channels, processed_signals, window_mean
from ..regulation.sis_amplitude import sis_amplitude_regression
from ..regulation.swd_criteria import evaluate_swd
from ..units import DEG, G
from . import corridors
from .corridors import SIS_VARIABLES, SWD_VARIABLES

#: Width of the lateral-acceleration bins of a cross plot [g].
CROSS_BIN_G = 0.01


#: A cross plot's top is this far below the lower of the measured and modelled largest |a_y| [g].
CROSS_TOP_MARGIN_G = 0.02


# (key, what, measured row field / evaluation attribute, unit, scale)
SWD_METRICS = (
    ("peak_yaw_rate_deg_s", "first yaw-rate peak", "peak_yaw_rate_rad_s", "deg/s", 1.0 / DEG),
    ("ratio_1_pct", "yaw-rate ratio at COS + 1.00 s", "ratio_1", "%", 100.0),
    ("ratio_175_pct", "yaw-rate ratio at COS + 1.75 s", "ratio_175", "%", 100.0),
    ("lateral_displacement_m", "lateral displacement at BOS + 1.07 s", "lateral_displacement_m", "m", 1.0),
)


@dataclass(frozen=True)
class Compared:
    """One variable of one run judged: its key and what it is, "time history" / "cross plot" /
    "metric", the unit shown, inside or not, the corridor's use, the excursion (shown unit) and
    where (s or g), the measured and model figures (metrics), the tolerance and a note."""

    key: str
    what: str
    kind: str
    unit: str
    inside: bool
    use: float
    excursion: float = 0.0
    at: float | None = None
    measured: float | None = None
    model: float | None = None
    tolerance: float | None = None
    note: str = ""
    at_ref: str = ""

    def text(self) -> str:
        if self.inside:
            return f"{self.what}: inside ({100 * self.use:.0f} % of the tolerance used)"
        where = "" if self.at is None else (f" at {self.at:.2f} s{self.at_ref}" if self.kind == "time history"
                                            else f" at {self.at:.2f} g")
        if self.kind == "metric":
            return (f"{self.what}: outside, {self.measured:.3g} {self.unit} measured against {self.model:.3g} "
                    f"{self.unit} +/- {self.tolerance:.3g} {self.unit}")
        if self.note and not np.isfinite(self.use):
            return f"{self.what}: outside ({self.note})"
        return f"{self.what}: outside{where} by {abs(self.excursion):.3g} {self.unit}"


def _curve_checks(key, what, kind, unit, x, measured, model, tol, shift, rel_of_each):
    """A measured curve against the corridor of the model's (``tol`` the corridor's config, in the
    shown unit; ``shift`` in x's unit). Returns ``(Compared, (low, high))``."""
    scale = np.nanmax(np.abs(model)) if np.any(np.isfinite(model)) else np.nan
    width = tol.abs + tol.rel * (np.abs(model) if rel_of_each else scale)
    low, high, env_lo, env_hi = corridors.corridor(x, model, width, shift)
    try:
        c = corridors.judge_curve(x, measured, env_lo, env_hi, width)
    except ValueError:
        return Compared(key, what, kind, unit, False, float("inf"), note="the model's run has no sample there"), (
            low, high)
    return Compared(key, what, kind, unit, c.inside, c.use, c.excursion, c.x_excursion), (low, high)


def _window(t, start, end):
    return (t >= start - 1e-12) & (t <= end + 1e-12)


def _processed_model(sim, zeroing):
    """The model's run processed as the measured one: S7.11 filters, the measured zeroing range,
    the body-fixed accelerometer roll corrected; on the model's own (uniform) time base."""
    proc = processed_signals(sim["time_s"], sim["handwheel_rad"], sim["yaw_rate_rad_s"], sim["ay_sensor_mps2"],
                             zeroing_s=zeroing, roll_rad=sim["roll_rad"])
    fs = 1.0 / (proc["time_s"][1] - proc["time_s"][0])
    for name in ("roll_rad", "side_slip_rad"):
        proc[name] = _filtered_zeroed(proc["time_s"], np.interp(proc["time_s"], sim["time_s"], sim[name]), fs, zeroing)
    return proc


def _filtered_zeroed(t, x, fs, zeroing):
    """A roll or side-slip channel filtered at 6 Hz (as the lateral acceleration, S7.11.3: our
    choice, the regulation names no filter for them) and zeroed on ``zeroing``."""
    y = filter_channels(fs, None, None, x)[2]
    return y - window_mean(t, y, *zeroing)


def _measured_extra(ts, zeroing):
    """The measured run's roll and side slip (raw in the judged time series) filtered and zeroed."""
    t = np.asarray(ts["time_s"], float)
    fs = 1.0 / (t[1] - t[0])
    out = {}
    for name in ("roll_rad", "side_slip_rad"):
        if name in ts.columns:
            out[name] = _filtered_zeroed(t, ts[name].to_numpy(float), fs, zeroing)
    return out


def compare_swd(item, sim, tol, regulation):
    """The SwD run ``item`` (``judge_set``'s record) against its replay ``sim``: the compared
    variables and the curves for the report."""
    ev = item["evaluation"]
    ts = item["ts"]
    t = ts["time_s"].to_numpy(float)
    zeroing = (ev.zeroing_start_s, ev.zeroing_end_s)
    model = _processed_model(sim, zeroing)
    win = _window(t, ev.bos_s - tol.window_before_bos_s, ev.cos_s + tol.window_after_cos_s)
    tw = t[win]
    out, curves = [], {"time_s": tw}
    for key, what, col, unit, k in SWD_VARIABLES:
        cfg = getattr(tol.time_histories, key)
        if cfg is None:
            continue
        m = ts[col].to_numpy(float)[win] * k
        y = np.interp(tw, model["time_s"], model[col], left=np.nan, right=np.nan) * k
        c, (low, high) = _curve_checks(key, what, "time history", unit, tw, m, y, cfg, cfg.shift_s, False)
        if c.at is not None:
            c = replace(c, at_ref=f" (COS {c.at - ev.cos_s:+.2f} s)")
        out.append(c)
        curves.update({f"{key}_measured": m, f"{key}_model": y, f"{key}_low": low, f"{key}_high": high})
    try:
        sim_ev = evaluate_swd(sim["time_s"], sim["handwheel_rad"], sim["yaw_rate_rad_s"], sim["ay_sensor_mps2"],
                              roll_rad=sim["roll_rad"], a_rad=item["a_judged_rad"], amplitude_rad=ev.amplitude_rad,
                              direction=ev.direction, vehicle_mass_kg=item.get("vehicle_mass_kg"),
                              regulation=regulation)
    except DataError as exc:
        sim_ev, why = None, f"the model's run cannot be evaluated by S7.11: {exc}"
    for key, what, attr, unit, k in SWD_METRICS:
        cfg = getattr(tol.metrics, key)
        if cfg is None:
            continue
        mval = getattr(ev, attr) * k
        if sim_ev is None:
            out.append(Compared(key, what, "metric", unit, False, float("inf"), measured=mval, note=why))
            continue
        c = corridors.judge_metric(mval, getattr(sim_ev, attr) * k, cfg.abs, cfg.rel)
        out.append(Compared(key, what, "metric", unit, c.inside, c.use, measured=c.measured, model=c.model,
                            tolerance=c.tolerance))
    return out, curves, sim_ev


def _ramp(t, s_ay, t_start):
    """The SIS ramp's samples: from the steer start to the first largest lateral acceleration."""
    i0 = int(np.searchsorted(t, t_start))
    i_top = i0 + int(np.argmax(s_ay[i0:]))
    sel = np.zeros(t.shape, bool)
    sel[i0:i_top + 1] = True
    return sel


def compare_sis(item, sim, tol, fit_window_g):
    """The SIS run ``item`` against its replay ``sim``: the cross plots and the run's A."""
    reg = item["evaluation"]
    ts, cls = item["ts"], item["cls"]
    d = reg.direction
    zeroing = (reg.zeroing_start_s, reg.zeroing_end_s)
    t = ts["time_s"].to_numpy(float)
    meas = {col: ts[col].to_numpy(float) for col in ("handwheel_rad", "yaw_rate_rad_s", "ay_mps2")}
    meas.update(_measured_extra(ts, zeroing))
    model = _processed_model(sim, zeroing)
    m_ay, s_ay = d * meas["ay_mps2"] / G, d * model["ay_mps2"] / G
    m_sel = _ramp(t, m_ay, cls.t_steer_start_s)
    s_sel = _ramp(model["time_s"], s_ay, cls.t_steer_start_s)
    top = min(tol.ay_max_g, min(np.max(m_ay[m_sel]), np.max(s_ay[s_sel])) - CROSS_TOP_MARGIN_G)
    out, curves = [], {}
    if top <= tol.ay_min_g + 2 * CROSS_BIN_G:
        out.append(Compared("cross_plots", "cross plots", "cross plot", "g", False, float("inf"),
                            note=f"the ramp reaches only {top + CROSS_TOP_MARGIN_G:.2f} g of lateral acceleration, "
                                 f"below the compared range's {tol.ay_min_g:g} g"))
    else:
        edges = np.arange(tol.ay_min_g, top + 1e-9, CROSS_BIN_G)
        x = 0.5 * (edges[:-1] + edges[1:])
        curves["ay_g"] = x
        has_meas = {"side_slip_rad": "side_slip_rad" in meas, "roll_rad": "roll_rad" in meas}
        for key, what, col, unit, k in SIS_VARIABLES:
            cfg = getattr(tol.cross_plots, key)
            if cfg is None or not has_meas.get(col, True):
                continue
            m = corridors.binned(m_ay[m_sel], d * meas[col][m_sel] * k, edges)
            y = corridors.binned(s_ay[s_sel], d * model[col][s_sel] * k, edges)
            c, (low, high) = _curve_checks(key, what, "cross plot", unit, x, m, y, cfg, cfg.shift_g, True)
            out.append(c)
            curves.update({f"{key}_measured": m, f"{key}_model": y, f"{key}_low": low, f"{key}_high": high})
    sim_reg = None
    cfg = tol.metrics.a_deg
    if cfg is not None:
        try:
            sim_reg = sis_amplitude_regression(sim["time_s"], sim["handwheel_rad"], sim["ay_sensor_mps2"],
                                               window_g=tuple(fit_window_g), roll_rad=sim["roll_rad"])
            c = corridors.judge_metric(reg.a_abs_rad / DEG, sim_reg.a_abs_rad / DEG, cfg.abs, cfg.rel)
            out.append(Compared("a_deg", "A (handwheel angle at 0.3 g)", "metric", "deg", c.inside, c.use,
                                measured=c.measured, model=c.model, tolerance=c.tolerance))
        except DataError as exc:
            out.append(Compared("a_deg", "A (handwheel angle at 0.3 g)", "metric", "deg", False, float("inf"),
                                measured=reg.a_abs_rad / DEG, note=f"the model's run gives no A: {exc}"))
    return out, curves, sim_reg
