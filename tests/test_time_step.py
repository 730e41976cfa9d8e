"""Fidelity: the step is second order, and halving it barely moves the verdict quantities
of the whole sine-with-dwell sweep (docs/model.md, integrator)."""

import math

import numpy as np
import pytest

from ivdc_bench.plant.vehicle import D_AX, D_AY, D_FY_FRONT, N_DERIVED, N_STATES, W_FL, extrapolate_lagged
from ivdc_bench.procedures import maneuvers
from ivdc_bench.procedures.context import context_from_config, make_batch, simulate
from ivdc_bench.procedures.swd import run_swd
from ivdc_bench.sim.loop import integrate
from ivdc_bench.units import DEG, KPH


def _uncontrolled_swd(cfg, dt, amplitude_deg):
    """Yaw rate and lateral position of an uncontrolled SwD run at fixed instants, at step ``dt``."""
    ctx = context_from_config(cfg)
    ctx = ctx._replace(settings=ctx.settings._replace(dt_s=dt, output_rate_hz=200.0))
    amp, t0 = np.array([amplitude_deg * DEG]), 1.0

    def hw(t):
        return maneuvers.swd_handwheel(t, amp, 1.0, t_start_s=t0)

    batch, params = make_batch(ctx, hw, ["swd"], speed_mps=80 * KPH, hold_speed=False, mu=0.9,
                               afs=False, dyc=False, t_end_s=float(maneuvers.swd_cos_time(t0)) + 1.0)
    run = simulate(ctx, batch, params).run(0)
    t = run["time_s"]
    picks = [int(np.argmin(abs(t - tk))) for tk in (2.0, 2.5, 3.0, 3.5)]
    return np.array([run["yaw_rate_rad_s"][k] for k in picks] + [run["y_m"][k] for k in picks])


def test_the_step_converges_at_second_order(default_config):
    """Errors fall four-fold a halving: the body's Adams-Bashforth, the wheels' semi-implicit
    BDF2 and the extrapolated inputs of the algebraic loops are all second order (a plain
    one-step lag or an implicit Euler wheel made the whole step first order: two-fold)."""
    q = [_uncontrolled_swd(default_config, dt, 90.0) for dt in (2e-3, 1e-3, 5e-4)]
    e1, e2 = np.abs(q[0] - q[1]), np.abs(q[1] - q[2])
    order = np.log2(np.sum(e1) / np.sum(e2))
    assert order > 1.7, f"observed order {order:.2f}"


def test_wheel_step_is_stable_far_beyond_its_stiffness():
    """A wheel whose spin is 1000x stiffer than the step follows its equilibrium, no ringing."""
    x, x_new = np.zeros(N_STATES), np.zeros(N_STATES)
    dx, dx_prev, w_prev, jac = np.zeros(N_STATES), np.zeros(N_STATES), np.zeros(4), np.full(4, -1e6)
    target, dt = 50.0, 1e-3
    x[W_FL:W_FL + 4] = 60.0
    w_prev[:] = 61.0
    dx_prev[W_FL:W_FL + 4] = jac * (61.0 - target)
    for _ in range(20):
        dx[W_FL:W_FL + 4] = jac * (x[W_FL:W_FL + 4] - target)
        integrate(x, dx, dx_prev, w_prev, False, jac, dt, x_new)
        assert np.all(np.isfinite(x_new))
        w_prev[:] = x[W_FL:W_FL + 4]
        dx_prev[:] = dx
        x[:] = x_new
    assert np.allclose(x[W_FL:W_FL + 4], target, atol=1e-6)


def test_algebraic_loop_inputs_are_extrapolated_linearly():
    prev, prev2, lagged = np.zeros(N_DERIVED), np.zeros(N_DERIVED), np.full(N_DERIVED, math.nan)
    prev[[D_AX, D_AY, D_FY_FRONT]] = (1.0, 3.0, 5000.0)
    prev2[[D_AX, D_AY, D_FY_FRONT]] = (0.5, 2.0, 4000.0)
    extrapolate_lagged(prev, prev2, lagged)
    assert lagged[D_AX] == 1.5 and lagged[D_AY] == 4.0 and lagged[D_FY_FRONT] == 6000.0


def _sweep_rows(cfg, dt):
    """Both vehicles' counter-clockwise series of the default config at step ``dt``."""
    ctx = context_from_config(cfg)
    ctx = ctx._replace(settings=ctx.settings._replace(dt_s=dt))
    swd = cfg.procedures.swd.model_copy(update={"directions": ["ccw"]})
    _, rows, _ = run_swd(ctx, swd, 30.18, cfg.simulation.spin_heading_deg)
    return rows


@pytest.mark.slow
def test_halving_dt_moves_every_verdict_quantity_of_the_sweep_by_under_1_percent(default_config):
    """Every run of the sweep, controlled and uncontrolled, that keeps its outcome class: peak yaw
    rate and lateral displacement within 1 %, both ratios within 1 percentage point (the ECU
    period stays 1 ms: only the integration changes)."""
    coarse = _sweep_rows(default_config, 1e-3)
    fine = _sweep_rows(default_config, 5e-4)
    compared = 0
    for a, b in zip(coarse, fine):
        if a["outcome"] != b["outcome"]:
            continue
        compared += 1
        where = f"{a['run_id']} ({a['amplitude_deg']} deg)"
        assert abs(a["peak_yaw_rate_deg_s"] / b["peak_yaw_rate_deg_s"] - 1) < 0.01, where
        assert abs(a["ratio_1_pct"] - b["ratio_1_pct"]) < 1.0, where
        assert abs(a["ratio_175_pct"] - b["ratio_175_pct"]) < 1.0, where
        assert abs(a["displacement_m"] / b["displacement_m"] - 1) < 0.01, where
    assert compared >= len(coarse) - 2


def _braked_dlc(dt):
    """Yaw rate and lateral position of the thesis's DYC-only lane change (differential braking
    alone, the ideal chain's 1 ms ECU whatever the step) at fixed instants, at step ``dt``."""
    from ivdc_bench.config import load_config
    from ivdc_bench.procedures.dlc import run_dlc

    cfg = load_config("configs/fmvss126_ideal_chain.yaml",
                      ["procedures.sis.enabled=false", "procedures.dlc.cases=[dyc]", f"simulation.dt_s={dt!r}",
                       "simulation.controller_period_s=0.001"]).config
    response, rows = run_dlc(context_from_config(cfg), cfg.procedures.dlc)
    assert rows[0]["outcome"] == "ok"
    run = response.run(0)
    t = run["time_s"]
    picks = [int(np.argmin(abs(t - tk))) for tk in (2.0, 3.0, 4.0, 5.0, 6.0, 7.0)]
    assert np.nanmax(run["brake_lf_nm"]) + np.nanmax(run["brake_rf_nm"]) > 500.0     # the brakes act
    return np.array([run["yaw_rate_rad_s"][k] for k in picks] + [run["y_m"][k] for k in picks])


def test_a_braked_run_converges_at_second_order_with_the_ecu_period_fixed():
    """The actuators act with their values at the step's start and move to its end afterwards (the
    command held over the step, :mod:`ivdc_bench.sim.loop`): the ECU's 1 ms commands are then the
    same at every step, and the braked lane change's errors fall four-fold a halving. Moved before
    the right-hand side, an actuator led its command by one step: two-fold (first order: 0.077 then
    0.041 deg/s of the RMSE)."""
    q = [_braked_dlc(dt) for dt in (1e-3, 5e-4, 2.5e-4)]
    e1, e2 = np.abs(q[0] - q[1]), np.abs(q[1] - q[2])
    assert np.log2(np.sum(e1) / np.sum(e2)) > 1.7
