"""Held-out validation: the variants as samples, their runs, and the sets of the model card."""

import pytest

from ivdc_bench.config import load_config
from ivdc_bench.procedures.context import context_from_config
from ivdc_bench.procedures.held_out import run_held_out, variant_samples
from ivdc_bench.procedures.robustness import _at_speed
from ivdc_bench.results.summary import Summary
from ivdc_bench.thesis.calibration import SET_HELD_OUT, SET_TRAINING, on_training_conditions, validation_rows


def test_variants_become_samples_of_the_nominal_car():
    cfg = load_config("configs/fmvss126.yaml", ["procedures.held_out={}"]).config
    samples = variant_samples(cfg.procedures.held_out, cfg, 0.9)
    assert [s["sample"] for s in samples] == ["entry 78 km/h", "entry 82 km/h", "mu 0.8", "mu 1.0", "+150 kg"]
    by = {s["sample"]: s for s in samples}
    assert by["entry 78 km/h"]["speed_kph"] == 78.0 and by["entry 78 km/h"]["mu"] == 0.9
    assert by["mu 0.8"]["mu"] == 0.8 and by["mu 0.8"]["speed_kph"] is None
    assert by["+150 kg"]["payload_kg"] == 150.0
    for s in samples:          # nothing else of the car changes
        assert (s["cornering_stiffness_scale"], s["peak_friction_scale"], s["cg_height_offset_m"]) == (1.0, 1.0, 0.0)
    swd = cfg.procedures.swd
    assert _at_speed(swd, by["entry 82 km/h"]).speed_kph == 82.0
    assert _at_speed(swd, by["mu 1.0"]) is swd


@pytest.mark.slow
def test_a_held_out_variant_is_judged_as_the_regulation_judges_a_vehicle():
    cfg = load_config("configs/fmvss126.yaml", [
        "procedures.held_out={variants: [{name: slow, speed_kph: 78}, {name: slippery, mu: 0.8}], "
        "directions: [ccw]}"]).config
    rows, result = run_held_out(context_from_config(cfg), cfg.procedures.held_out, cfg)
    assert [r["variant"] for r in rows] == ["slow", "slippery"]
    assert result["variants"] == 2 and result["passed"] == sum(r["passed"] for r in rows)
    for r in rows:
        assert r["runs"] >= 15 and r["a_deg"] > 20                    # its own SIS, the whole series
        assert r["max_window_ratio_to_bound"] > 0.5 and 0.0 <= r["max_chatter_share"] <= 1.0
    # a slower entry needs more steer for 0.3 g: a larger A
    assert rows[0]["a_deg"] > 30.0


def _summary(speed=80.0, mu=0.9, mass=1300.0, conditions=True):
    tuning = {"summary": "s", "conditions": {"speed_kph": 80.0, "mu": 0.9, "mass_kg": 1300.0} if conditions else None}
    swd = [{"vehicle": "controlled", "series": "ccw", "run": 1, "amplitude_deg": 270.0, "ratio_175_pct": 0.0,
            "peak_yaw_rate_deg_s": -20.0, "ratio_1_pct": 0.1, "displacement_m": 2.4, "passed": True}]
    return Summary.from_dict({"model_card": {"tuning": tuning},
            "test_conditions": {"swd_speed_kph": speed, "road_mu": mu, "mass_kg": mass},
            "tables": {"swd": swd, "dlc": [{"case": "afs", "outcome": "spin-out", "rmse_yaw_rate_deg_s": 20.0}],
                       "held_out": [{"variant": "mu 0.8", "runs": 32, "runs_passed": 31, "passed": False,
                                     "max_window_ratio_to_bound": 1.2}]}})


def test_training_conditions_are_the_tuning_records():
    assert on_training_conditions(_summary())
    assert not on_training_conditions(_summary(speed=82.0))
    assert not on_training_conditions(_summary(mu=1.0))
    assert not on_training_conditions(_summary(mass=1450.0))
    assert not on_training_conditions(_summary(conditions=False))      # not tuned on this plant
    assert not on_training_conditions(Summary(test_conditions={"swd_speed_kph": 80.0}))


def test_claims_on_the_training_series_are_not_validation():
    rows = validation_rows(_summary())
    swd_claims = [r for r in rows if r["claim"].startswith("controlled")]
    assert swd_claims and {r["set"] for r in swd_claims} == {SET_TRAINING}
    others = [r for r in rows if not r["claim"].startswith("controlled")]
    assert others and {r["set"] for r in others} == {SET_HELD_OUT}
    spin = next(r for r in rows if r["claim"].startswith("DLC AFS only"))
    assert spin["met"] is False                                     # said plainly: the AFS alone spins
    held = next(r for r in rows if r["claim"].startswith("held-out mu 0.8"))
    assert held["met"] is False and "31 of 32" in held["claim"]
    # Off the training conditions the same SwD claims are held out.
    assert {r["set"] for r in validation_rows(_summary(speed=78.0))} == {SET_HELD_OUT}
