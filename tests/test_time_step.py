"""Fidelity: halving the time step barely moves the verdict quantities (docs/model.md, integrator)."""

import numpy as np
import pytest

from ivdc_bench import maneuvers
from ivdc_bench.procedures.context import context_from_config, make_batch, simulate
from ivdc_bench.regulation.swd import evaluate_swd
from ivdc_bench.units import DEG, KPH


def _swd_270(cfg, dt):
    ctx = context_from_config(cfg)
    ctx = ctx._replace(settings=ctx.settings._replace(dt_s=dt))
    amp, t0 = np.array([270 * DEG]), 1.0

    def hw(t):
        return maneuvers.swd_handwheel(t, amp, 1.0, t_start_s=t0)

    batch, params = make_batch(ctx, hw, ["swd"], speed_mps=80 * KPH, hold_speed=False, mu=0.9,
                               afs=True, dyc=True, t_end_s=float(maneuvers.swd_cos_time(t0)) + 2.0)
    run = simulate(ctx, batch, params, spin_heading_rad=np.pi / 2).run(0)
    return evaluate_swd(run["time_s"], run["handwheel_rad"], run["yaw_rate_rad_s"], run["ay_mps2"],
                                 a_rad=22.5 * DEG, amplitude_rad=270 * DEG, vehicle_mass_kg=1700, direction=1)


@pytest.mark.slow
def test_halving_dt_changes_controlled_270_deg_swd_by_under_1_percent(default_config):
    coarse = _swd_270(default_config, 1e-3)
    fine = _swd_270(default_config, 5e-4)
    assert coarse.passed and fine.passed
    assert abs(coarse.peak_yaw_rate_rad_s / fine.peak_yaw_rate_rad_s - 1) < 0.01
    assert abs(coarse.ratio_1 - fine.ratio_1) < 0.01   # under 1 percentage point
    assert abs(coarse.ratio_175 - fine.ratio_175) < 0.01
    assert abs(coarse.lateral_displacement_m / fine.lateral_displacement_m - 1) < 0.01
