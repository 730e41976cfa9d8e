"""Closed-loop lane changes: a driver steers through an ISO 3888-1 or ISO 3888-2 cone track,
and the result is the highest entry speed at which the car gets through.

For each controller case (the thesis DLC's :data:`ivdc_bench.procedures.dlc.CASES`: none =
observe only, AFS, DYC, AFS + DYC = the IVDC) and each road mu, an entry-speed ladder: from
``ladder.start_kph`` up by ``ladder.step_kph`` until ``ladder.stop_after_failures`` consecutive
runs fail; the result is the highest speed passed (None when none passed). A run starts on the
entry lane's centre line ``run_up_m`` before the entry gate at its entry speed, with the preview
driver (:mod:`ivdc_bench.plant.driver`) steering along the track's path
(:func:`ivdc_bench.procedures.tracks.centre_path`), the throttle held, or released at the entry gate
(``speed_mode: release``, ISO 3888-2); it ends ``run_out_m`` past the exit gate. Checks:
:func:`ivdc_bench.procedures.lane_checks.lane_change_checks` (passes: no cone struck, no spin, exit reached).

The ladder's speeds are simulated a few at a time, each speed one batch of every (case, mu) run;
every run is independent, so the results do not depend on how the speeds are grouped.
"""

from __future__ import annotations

import math

import numpy as np

from ..plant.driver import PathDriverParams
from ..sim.simulate import PathFollowing
from ..units import DEG, KPH, G
from . import lane_checks, tracks
from .base import ProcedureBase, ProcedureResult, Stage, incomplete_rows
from .context import BenchContext, make_batch, task
from .dlc import CASES
from .metrics import run_metrics

#: Entry speeds simulated per round of the ladder (the ladders stop between rounds).
SPEEDS_PER_ROUND = 4
#: Each run lasts this many times the time to cover run-up, track and run-out at the entry
#: speed (a released throttle slows the car).
DURATION_MARGIN = 1.3


def no_handwheel(t):
    """The open-loop handwheel a closed-loop batch does not read (zero; picklable)."""
    return 0.0 * np.asarray(t, float)


def driver_params(driver_cfg) -> PathDriverParams:
    """The preview driver's parameters, SI, from the config's ``driver`` section."""
    d = driver_cfg
    return PathDriverParams(preview_time_s=d.preview_time_s, min_preview_m=d.min_preview_m, gain=d.gain,
                            understeer_rad_per_mps2=d.understeer_gradient_deg_per_g * DEG / G, lag_s=d.lag_s,
                            max_rate_rad_s=d.max_rate_deg_s * DEG, max_angle_rad=d.max_angle_deg * DEG)


def _round_progress(progress, done: float, width: float):
    """The progress callback of one round: ``done`` of the ladder before it, ``width`` its share."""
    return lambda f: progress(min(1.0, done + f * width))


def ladder_speeds_kph(ladder_cfg) -> list:
    """The ladder's entry speeds [km/h], ``start`` to ``max`` by ``step``."""
    n = int(math.floor((ladder_cfg.max_kph - ladder_cfg.start_kph) / ladder_cfg.step_kph + 1e-9)) + 1
    return [round(ladder_cfg.start_kph + k * ladder_cfg.step_kph, 6) for k in range(n)]


def ladder_result(speeds_kph, passed, stop_after: int) -> dict:
    """The ladder's verdict from its runs in speed order: ``highest_passed_kph`` (the highest
    speed passed before ``stop_after`` consecutive failures; None if none), ``stopped_at_kph``
    (the speed of the last of those failures; None if the ladder ran out of speeds), and
    ``n_runs`` (the runs that count: up to the stop)."""
    best, fails = None, 0
    for k, (v, ok) in enumerate(zip(speeds_kph, passed)):
        if ok:
            best, fails = v, 0
        else:
            fails += 1
            if fails >= stop_after:
                return {"highest_passed_kph": best, "stopped_at_kph": v, "n_runs": k + 1}
    return {"highest_passed_kph": best, "stopped_at_kph": None, "n_runs": len(speeds_kph)}


def _label(case: str, mu: float, speed_kph: float) -> str:
    return f"{case}_mu{mu:g}_{speed_kph:g}kph"


def run_lane_change(ctx: BenchContext, lc_cfg, body_cfg, progress=None):
    """Run the ladders of a ``procedures.lane_change`` config on the context's car.

    Returns ``(kept, rows, ladders, summary)``: ``(run_id, signals)`` of the runs worth keeping
    as time series (per ladder the highest passed speed and the first failure above it; only
    these are held in memory while the ladders climb), one row
    per run that counts (speed, case, mu, the checks and the RMSE columns), one row per ladder
    (its result and, at its highest passed speed, the Table 5.3 columns), and the track and
    procedure as plain data.
    """
    track = tracks.track_from_config(lc_cfg.track, body_cfg.width_m)
    veh = ctx.vehicle
    lf = float(np.mean(veh.lf_m))
    points = lane_checks.outline(body_cfg.length_m, body_cfg.width_m, body_cfg.front_overhang_m, lf)
    start_x = -lc_cfg.run_up_m
    until_x = track.length_m + lc_cfg.run_out_m
    path = tracks.centre_path(track, start_x, until_x, lc_cfg.driver.line_clearance_m)
    driver = driver_params(lc_cfg.driver)
    cases, mus = list(lc_cfg.cases), [float(m) for m in lc_cfg.mu]
    combos = [(c, m) for c in cases for m in mus]
    speeds = ladder_speeds_kph(lc_cfg.ladder)
    stop_after = lc_cfg.ladder.stop_after_failures
    release_x = 0.0 if lc_cfg.speed_mode == "release" else np.inf

    rows_of = {cm: [] for cm in combos}     # (case, mu) -> its rows up to its stop, in speed order
    kept = {cm: {} for cm in combos}        # (case, mu) -> {"best" | "failure": (row, signals)}
    fails = {cm: 0 for cm in combos}
    active = list(combos)
    k = 0
    while active and k < len(speeds):
        block = speeds[k:k + SPEEDS_PER_ROUND]
        tasks = []
        for v in block:
            labels = [_label(c, m, v) for c, m in active]
            t_end = DURATION_MARGIN * (lc_cfg.run_up_m + until_x) / (v * KPH)
            batch, params = make_batch(
                ctx, no_handwheel, labels, speed_mps=v * KPH, hold_speed=True, mu=[m for _, m in active],
                afs=[CASES[c][0] for c, _ in active], dyc=[CASES[c][1] for c, _ in active], t_end_s=t_end,
                rho_override=[CASES[c][2] for c, _ in active])
            batch = batch._replace(path_following=PathFollowing(
                path, tracks.PATH_SPACING_M, driver, np.full(len(active), release_x), start_x, 0.0))
            tasks.append(task(ctx, batch, params, spin_heading_rad=None))
        sub = None if progress is None else _round_progress(progress, k / len(speeds), len(block) / len(speeds))
        responses = ctx.executor.simulate_many(tasks, sub)
        planned = list(active)
        for v, resp in zip(block, responses):
            for i, cm in enumerate(planned):
                if fails[cm] >= stop_after:      # stopped earlier in this round: the run does not count
                    continue
                row = _row(resp, i, cm[0], cm[1], v, track, points, path, until_x)
                rows_of[cm].append(row)
                if row["passed"]:
                    fails[cm] = 0
                    kept[cm] = {"best": (row, resp.run(i))}
                else:
                    fails[cm] += 1
                    kept[cm].setdefault("failure", (row, resp.run(i)))
        active = [cm for cm in active if fails[cm] < stop_after]
        k += len(block)

    rows, ladders, keep = _ladders(combos, rows_of, kept, stop_after)
    summary = {"track": tracks.track_summary(track), "speed_mode": lc_cfg.speed_mode,
               "run_up_m": lc_cfg.run_up_m, "run_out_m": lc_cfg.run_out_m, "cases": cases, "mu": mus,
               "ladder": lc_cfg.ladder.model_dump(), "driver": lc_cfg.driver.model_dump(),
               "body": body_cfg.model_dump(), "outline": points.tolist(),
               "path": path[:, ::10].tolist()}
    return keep, rows, ladders, summary


def _ladders(combos, rows_of, kept, stop_after: int):
    """``(rows, ladders, keep)`` of the climbed ladders: every run that counts, one row per ladder
    (its result and its highest passed run's columns), the runs to keep as time series."""
    rows, ladders, keep = [], [], []
    for c, m in combos:
        seq = rows_of[(c, m)]
        res = ladder_result([r["speed_kph"] for r in seq], [r["passed"] for r in seq], stop_after)
        rows += seq
        best, first_fail = (kept[(c, m)].get(kind, (None, None)) for kind in ("best", "failure"))
        keep += [(r["run_id"], signals) for r, signals in (best, first_fail) if r is not None]
        best, first_fail = best[0], first_fail[0]
        ladders.append({
            "case": c, "afs_dyc": CASES[c][3], "mu": m, **res,
            "first_failure_kph": None if first_fail is None else first_fail["speed_kph"],
            "first_failure": "" if first_fail is None else _why(first_fail),
            "best_run_id": None if best is None else best["run_id"],
            "failure_run_id": None if first_fail is None else first_fail["run_id"],
            **{key: (None if best is None else best[key]) for key in TABLE_COLUMNS},
        })
    return rows, ladders, keep


#: The columns of a ladder's row taken from its highest passed run (Table 5.3's RMSEs and more).
TABLE_COLUMNS = ("rmse_yaw_rate_deg_s", "rmse_side_slip_deg", "rmse_side_slip_estimator_deg",
                 "max_side_slip_estimator_error_deg", "rmse_side_slip_rate_estimator_deg_s", "mean_speed_kph",
                 "max_abs_ay_g", "peak_side_slip_deg",
                 "peak_yaw_rate_deg_s", "rms_path_error_m", "max_path_error_m", "exit_speed_kph")


def _why(row) -> str:
    """Why a run failed, in words."""
    parts = []
    if row["spin"]:
        parts.append(f"spin ({row['outcome']})")
    if row["cone_strikes"]:
        parts.append(f"cone struck in {row['struck_lanes']} ({row['max_excursion_m'] * 100:.1f} cm out)")
    if not row["reached_exit"] and not row["spin"]:
        parts.append("exit gate not reached")
    return "; ".join(parts)


def _row(resp, i, case, mu, speed_kph, track, points, path, until_x) -> dict:
    run = resp.run(i)
    outcome = resp.outcome[i]
    checks = lane_checks.lane_change_checks(run, track, points, path, until_x, outcome)
    x = np.asarray(run["x_m"], float)
    on = (x >= 0.0) & (x <= until_x)
    if not on.any():   # never reached the entry gate: judge what there is
        on = np.ones(x.shape, bool)
    judged = {name: (v[on] if np.ndim(v) and len(v) == len(x) else v) for name, v in run.items()}
    event = float(resp.event_time_s[i])
    return {"run_id": resp.labels[i], "case": case, "afs_dyc": CASES[case][3], "mu": mu,
            "speed_kph": float(speed_kph), "outcome": outcome, "event_time_s": event,
            **checks, **{k: v for k, v in run_metrics(judged, until_s=event).items()
                         if k not in ("judged_until_s", "max_abs_side_slip_deg")}}


class LaneChangeProcedure(ProcedureBase):
    """The closed-loop ISO 3888 lane changes as a procedure of the registry."""

    name = "lane_change"
    title = "the closed-loop lane change"

    def work(self, cfg) -> dict:
        lc = self.config(cfg)
        if lc is None:
            return {}
        lad = lc.ladder
        length = lc.run_up_m + sum(sec.length_m for sec in lc.track.sections) + 2.0 * lc.run_out_m
        # every speed of every ladder at most, each run as long as the slowest's (an upper bound)
        return {"lane_change": (len(ladder_speeds_kph(lad)) * len(lc.cases) * len(lc.mu),
                                DURATION_MARGIN * length / (lad.start_kph * KPH))}

    def run(self, stage: Stage, section) -> ProcedureResult:
        keep, rows, ladders, block = run_lane_change(stage.ctx, section, stage.cfg.vehicle.body, stage.progress)
        return ProcedureResult("lane_change", block=block, tables={"lane_change_runs": rows, "lane_change": ladders},
                               series={"lane_change": dict(keep)}, incomplete_runs=incomplete_rows(rows, "lane_change"))

    def line(self, result: ProcedureResult) -> str:
        return "; ".join(f"{r['case']} mu {r['mu']:g}: " + (f"{r['highest_passed_kph']:g} km/h" if r[
            "highest_passed_kph"] is not None else "none passed") for r in result.tables["lane_change"])
