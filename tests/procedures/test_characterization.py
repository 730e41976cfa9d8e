"""The constant-radius circle test (ISO 4138) against the bicycle model's closed-form gradient."""

import pytest

from ivdc_bench.config import load_config
from ivdc_bench.controller.references import understeer_coefficient
from ivdc_bench.procedures.characterization import circle_test
from ivdc_bench.procedures.context import context_from_config
from ivdc_bench.units import DEG, G

CONFIG = "configs/fmvss126.yaml"
LINEAR = ["vehicle.front_compliance_steer_deg_per_kn=0.0", "vehicle.tire.load_sensitivity=0.0"]


def _gradient(overrides):
    cfg = load_config(CONFIG, overrides).config
    return circle_test(context_from_config(cfg), ay_g=(0.05, 0.1, 0.15, 0.2)), cfg


def test_without_compliance_the_gradient_is_the_bicycle_models():
    """Both axles at 40 kN/rad per tire at their static loads: K = m (l_r C_r - l_f C_f) / (2 L C_f C_r)
    (eq. 4.4), 0.73 deg/g, up to the load transfer's curvature of the tires' load curve."""
    res, cfg = _gradient(LINEAR)
    v = cfg.vehicle
    bicycle = understeer_coefficient(v.mass_kg, v.lf_m, v.lr_m, 40000.0, 40000.0) * G / DEG
    assert res["understeer_gradient_deg_per_g"] == pytest.approx(bicycle, abs=0.15)
    assert res["points"][0]["road_wheel_deg"] == pytest.approx(res["ackermann_deg"], abs=0.1)


def test_compliance_steer_adds_its_closed_form_gradient():
    """A front compliance steer c [deg/N] adds c * m g l_r / L [deg/g] (the front axle carries
    m a_y l_r / L of the lateral force)."""
    c = 0.2
    base, cfg = _gradient(LINEAR)
    with_c = [o for o in LINEAR if "compliance" not in o] + [f"vehicle.front_compliance_steer_deg_per_kn={c}"]
    more, _ = _gradient(with_c)
    v = cfg.vehicle
    added = c / 1000.0 * v.mass_kg * G * v.lr_m / (v.lf_m + v.lr_m)
    got = more["understeer_gradient_deg_per_g"] - base["understeer_gradient_deg_per_g"]
    assert got == pytest.approx(added, rel=0.05)


def test_each_point_turns_on_the_circle_and_a_point_past_the_limit_has_no_angle():
    """The solved handwheel angles give a steady yaw rate of v / R (to the solver's tolerance);
    at mu = 0.3 the 0.35 g point is past the car's limit: no angle (not the end of a grid)."""
    import numpy as np

    from ivdc_bench.procedures import characterization as ch

    ctx = context_from_config(load_config(CONFIG, ["road.mu=0.3"]).config)
    res = ch.circle_test(ctx, ay_g=(0.1, 0.2, 0.35))
    hw = np.array([p["handwheel_deg"] for p in res["points"]]) * DEG
    speeds = np.array([p["speed_kph"] for p in res["points"]]) / 3.6
    assert np.isfinite(hw[:2]).all() and np.isnan(hw[2])
    r, _ = ch._steady_yaw_rates(ctx, speeds[:2], hw[:2])
    assert r == pytest.approx(speeds[:2] / res["radius_m"], rel=2 * ch.TOLERANCE)
