"""Typed rows of the SIS and SwD result tables, SI inside; the one place they take table units.

``run`` (:mod:`ivdc_bench.procedures.sis`, :mod:`ivdc_bench.procedures.swd`) and ``evaluate``
(:mod:`ivdc_bench.measured`) build the same :class:`SisRow` and :class:`SwdRow`
from the evaluators' results (:mod:`ivdc_bench.regulation`); ``table_row`` turns one into the
columns of ``tables/sis.csv`` / ``tables/swd.csv``, the summary and the report (units in the
column names: deg, deg/s, g, km/h, %), with :mod:`ivdc_bench.units`. Measured rows (``file``
given) carry three more columns each. Both build the summary of the SIS runs with
:func:`sis_summary` and of a SwD series with :func:`table_verdict`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..regulation.sis_amplitude import SisResult, final_sis_amplitude
from ..regulation.swd_criteria import SwdEvaluation, series_verdict
from ..units import DEG, G, mps2kph, mps22g, rad2deg

#: Decimals [deg] of a commanded amplitude in the table: far below any steering robot's
#: resolution, and a configured 60 deg reads 60 again after its trip through radians.
AMPLITUDE_DECIMALS_DEG = 9


def direction_name(direction: int) -> str:
    """"ccw" for +1 (counter-clockwise), "cw" for -1."""
    return "ccw" if direction > 0 else "cw"


def _f(x):
    """A numpy scalar or 0-d array as a python float; None stays None."""
    return None if x is None else float(x)


@dataclass(frozen=True)
class SisRow:
    """One SIS run: A by the regulation's regression and by the thesis's first crossing.

    ``direction`` +1 counter-clockwise / -1 clockwise; ``max_abs_ay_mps2`` the largest
    |lateral acceleration| [m/s^2] (None: a run that could not be completed); ``regression`` /
    ``threshold`` the evaluators' results (None when that method failed, ``error`` then says
    why); ``t_threshold_s`` the time of the first
    crossing after the steer start [s]. Measured runs only: ``steer_rate_rad_s`` the fitted
    handwheel rate of the ramp [rad/s], ``mean_speed_mps`` the mean speed during it [m/s] (None
    without a speed channel), ``file`` the log.
    """

    run_id: str | None
    direction: int
    outcome: str
    max_abs_ay_mps2: float
    regression: SisResult | None
    threshold: SisResult | None
    t_threshold_s: float | None
    notes: tuple = ()
    error: str | None = None
    steer_rate_rad_s: float | None = None
    mean_speed_mps: float | None = None
    file: str | None = None

    def table_row(self) -> dict:
        """The ``tables/sis.csv`` columns (deg, g, s)."""
        reg, thr = self.regression, self.threshold
        row = {"run_id": self.run_id, "direction": direction_name(self.direction), "outcome": self.outcome,
               "max_abs_ay_g": None if self.max_abs_ay_mps2 is None else _f(mps22g(self.max_abs_ay_mps2))}
        if reg is not None:
            row.update(a_regression_deg=_f(rad2deg(reg.a_abs_rad)),
                       slope_deg_per_g=_f(rad2deg(reg.slope_rad_per_mps2)) * G,
                       intercept_deg=_f(rad2deg(reg.intercept_rad)), fit_points=reg.n_points,
                       window_low_g=_f(mps22g(reg.window_low_mps2)), window_high_g=_f(mps22g(reg.window_high_mps2)),
                       zeroing_start_s=reg.zeroing_start_s, zeroing_end_s=reg.zeroing_end_s,
                       notes="; ".join(self.notes))
        else:
            row.update(a_regression_deg=None, error=self.error)
        if thr is not None:
            row.update(a_threshold_deg=_f(rad2deg(thr.a_abs_rad)), t_threshold_s=self.t_threshold_s)
        else:
            row.update(a_threshold_deg=None, error=self.error)
        if self.file is not None:
            row.update(steer_rate_deg_s=_f(rad2deg(self.steer_rate_rad_s)),
                       mean_speed_kph=_f(mps2kph(self.mean_speed_mps)) if self.mean_speed_mps is not None else None,
                       file=self.file)
        return row


@dataclass(frozen=True)
class SwdRow:
    """One SwD run of a series, judged by :func:`ivdc_bench.regulation.swd_criteria.evaluate_swd`.

    ``vehicle`` "controlled" / "uncontrolled" / "measured"; ``direction`` the series' initial
    steer (+1 ccw); ``run`` its 1-based index in the series; ``amplitude_rad`` the (series)
    amplitude and ``a_rad`` the A it is judged with [rad]; ``controller_actuates`` None for
    measured runs; ``outcome`` "ok" / "spin-out" / ...; ``event_time_s`` the simulation's event
    time [s] (None: measured); ``evaluation`` None when the run could not be evaluated (``error``
    says why; it then fails). ``displacement_position_m``: the lateral displacement at BOS + 1.07 s
    from the position channel [m] (simulated: the CG's ``y_m``; measured: the logged lateral
    position less its lateral velocity before the steer; None without one). ``rmse_yaw_rate_rad_s`` (vs the desired
    yaw rate) [rad/s], ``max_abs_side_slip_rad`` [rad] (simulated only), ``mean_speed_mps``
    [m/s], ``final_heading_rad`` [rad]. Simulated only: ``first_peak_ratio_to_bound`` and
    ``window_ratio_to_bound``, the first peak's and the whole window's largest |yaw rate|
    (:class:`~ivdc_bench.regulation.swd_criteria.SwdEvaluation`) over the controller's bound of eq. 4.6 at
    the speed of that instant [-]; ``chatter_afs_share`` and ``chatter_yaw_moment_share``
    (:func:`ivdc_bench.procedures.metrics.command_chatter`, None where the subsystem does not act).
    Measured only: ``file``, ``amplitude_measured_rad`` (the largest handwheel excursion) [rad],
    ``entry_speed_mps`` (speed at BOS) [m/s].
    """

    run_id: str | None
    vehicle: str
    direction: int
    run: int | None
    amplitude_rad: float
    a_rad: float | None
    controller_actuates: bool | None
    outcome: str
    event_time_s: float | None
    evaluation: SwdEvaluation | None
    displacement_position_m: float | None
    final_heading_rad: float
    notes: tuple = ()
    error: str | None = None
    rmse_yaw_rate_rad_s: float | None = None
    max_abs_side_slip_rad: float | None = None
    mean_speed_mps: float | None = None
    file: str | None = None
    amplitude_measured_rad: float | None = None
    entry_speed_mps: float | None = None
    first_peak_ratio_to_bound: float | None = None
    window_ratio_to_bound: float | None = None
    chatter_afs_share: float | None = None
    chatter_yaw_moment_share: float | None = None

    @property
    def passed(self) -> bool:
        return self.evaluation is not None and self.evaluation.passed

    def criteria(self) -> Mapping:
        """What :func:`series_verdict` reads: the evaluation, or a failed run without one."""
        if self.evaluation is not None:
            return self.evaluation.to_dict()
        return {"passed": False, "pass_ratio_1": False, "pass_ratio_175": False, "responsiveness_applies": False,
                "pass_responsiveness": None, "amplitude_rad": self.amplitude_rad, "direction": self.direction}

    def table_row(self) -> dict:
        """The ``tables/swd.csv`` columns (deg, deg/s, %, m, s, km/h)."""
        ev = self.evaluation
        row = {"run_id": self.run_id, "vehicle": self.vehicle, "series": direction_name(self.direction),
               "run": self.run, "amplitude_deg": round(_f(rad2deg(self.amplitude_rad)), AMPLITUDE_DECIMALS_DEG),
               "amplitude_over_a": self.amplitude_rad / self.a_rad if self.a_rad else None,
               "controller_actuates": self.controller_actuates, "outcome": self.outcome,
               "event_time_s": self.event_time_s}
        if ev is not None:
            row.update({
                "peak_yaw_rate_deg_s": _f(rad2deg(ev.peak_yaw_rate_rad_s)), "t_peak_s": ev.t_peak_s,
                "yaw_rate_cos_1_deg_s": _f(rad2deg(ev.yaw_rate_cos_1_rad_s)),
                "yaw_rate_cos_175_deg_s": _f(rad2deg(ev.yaw_rate_cos_175_rad_s)),
                "ratio_1_pct": 100 * ev.ratio_1, "ratio_175_pct": 100 * ev.ratio_175,
                "window_max_abs_yaw_rate_deg_s": _f(rad2deg(ev.window_max_abs_yaw_rate_rad_s)),
                "t_window_max_s": ev.t_window_max_s,
                "displacement_m": ev.lateral_displacement_m, "displacement_source": ev.displacement_source,
                "displacement_position_m": self.displacement_position_m,
                "displacement_limit_m": ev.displacement_limit_m, "responsiveness_applies": ev.responsiveness_applies,
                "pass_ratio_1": ev.pass_ratio_1, "pass_ratio_175": ev.pass_ratio_175,
                "pass_responsiveness": ev.pass_responsiveness, "passed": ev.passed,
                "bos_s": ev.bos_s, "cos_s": ev.cos_s, "zeroing_fallback": ev.zeroing_fallback,
            })
        else:
            row.update({"passed": False, "pass_ratio_1": False, "pass_ratio_175": False, "pass_responsiveness": None,
                        "responsiveness_applies": False, "error": self.error})
        row.update({"notes": "; ".join(self.notes), "rmse_yaw_rate_deg_s": _f(rad2deg(self.rmse_yaw_rate_rad_s))
                    if self.rmse_yaw_rate_rad_s is not None else None,
                    "max_abs_side_slip_deg": _f(rad2deg(self.max_abs_side_slip_rad))
                    if self.max_abs_side_slip_rad is not None else None,
                    "mean_speed_kph": _f(mps2kph(self.mean_speed_mps)) if self.mean_speed_mps is not None else None,
                    "final_heading_deg": _f(rad2deg(self.final_heading_rad))})
        row.update(first_peak_ratio_to_bound=self.first_peak_ratio_to_bound,
                   window_ratio_to_bound=self.window_ratio_to_bound, chatter_afs_share=self.chatter_afs_share,
                   chatter_yaw_moment_share=self.chatter_yaw_moment_share)
        if self.file is not None:
            row.update(file=self.file, amplitude_measured_deg=_f(rad2deg(self.amplitude_measured_rad)),
                       entry_speed_kph=_f(mps2kph(self.entry_speed_mps)) if self.entry_speed_mps is not None else None)
        return row


def table_verdict(rows: list[SwdRow]) -> dict:
    """:func:`ivdc_bench.regulation.swd_criteria.series_verdict` of SwD rows, with the first failing run's
    id and the number of spin-outs."""
    v = series_verdict([r.criteria() for r in rows])
    v["first_failing_run_id"] = None if v["first_failing_run"] is None else rows[v["first_failing_run"]].run_id
    v["spin_outs"] = sum(r.outcome == "spin-out" for r in rows)
    return v


def sis_summary(regression: list[SisResult], threshold: list[SisResult], method: str, **facts) -> dict:
    """The summary of the SIS runs [deg]: the final A by ``method`` ("regression" | "threshold"),
    the final A by the regression (S7.6.1), the mean |A| of the first crossings and the first
    run's, then ``facts`` as given (speed_kph, steer_rate_deg_s, controller, runs, ...)."""
    chosen = regression if method == "regression" else threshold
    return {
        "a_deg": final_sis_amplitude(chosen) / DEG,
        "method": method,
        "a_regression_deg": final_sis_amplitude(regression) / DEG if regression else None,
        "a_threshold_deg": (float(np.mean([r.a_abs_rad for r in threshold])) / DEG) if threshold else None,
        "a_threshold_first_run_deg": threshold[0].a_abs_rad / DEG if threshold else None,
        **facts,
    }
