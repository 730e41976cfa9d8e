"""One trial's judging: the score over plants (worst, quantile) on synthetic results with known
answers, the effort of synthetic signals, a real trial on a reduced series with plant variants."""

from pathlib import Path

import numpy as np
import pytest

from ivdc_bench.tuning.objective import (
    CONSTRAINTS,
    NO_SCORE,
    TrialJob,
    effort_score,
    effort_terms,
    evaluate,
    least_regularisation,
    normalisers_of,
    score,
)
from ivdc_bench.tuning.space import SearchSpace
from ivdc_bench.units import DEG, KPH
from tests.conftest import IDEAL_CHAIN  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
QUICK = str(REPO / "configs" / "quick.yaml")
#: The quick config on the ideal hardware chain, where the production setting was searched.
IDEAL = tuple(IDEAL_CHAIN)


def _space(**extra):
    return SearchSpace.model_validate({"name": "s", "parameters": {
        "controller.gains.afs_yaw.k2": {"low": 4.0, "high": 4.3},
        "controller.boundary_layer.yaw_surface_deg": {"low": 0.1, "high": 10.0, "scale": "log"}},
        "training": {"dyc_only": False, "dlc": None}, **extra})


def _plant(brake, afs, window):
    return {"effort": {"brake_energy_kj": brake, "afs_angle_deg_s": afs, "afs_rate_deg": 0.0, "speed_lost_kph": 0.0},
            "window_ratio": window}


def test_score_is_the_weighted_effort_over_the_start_worst_or_quantile():
    norm = {"brake_energy_kj": 10.0, "afs_angle_deg_s": 100.0, "afs_rate_deg": 1.0, "speed_lost_kph": 1.0}
    result = {"plants": [_plant(5.0, 50.0, 1.01), _plant(20.0, 100.0, 1.04), _plant(10.0, 0.0, 1.02)]}
    space = _space(objective={"weights": {"brake_energy_kj": 1.0, "afs_angle_deg_s": 0.5}})
    # per plant: 0.5 + 0.25, 2.0 + 0.5, 1.0 + 0 -> the worst is 2.5
    assert effort_score(result, space, norm) == pytest.approx(2.5)
    q = _space(objective={"weights": {"brake_energy_kj": 1.0, "afs_angle_deg_s": 0.5}},
               plants={"score": "quantile", "quantile": 0.5})
    assert effort_score(result, q, norm) == pytest.approx(1.0)     # the median of 0.75, 2.5, 1.0
    w = _space(objective={"weights": {"brake_energy_kj": 1.0}, "window_ratio": 2.0})
    assert score(result, w, norm) == pytest.approx(2.0 + 2.0 * 1.04)
    assert score({"plants": [_plant(1.0, 1.0, 1.0), {"effort": None}]}, space, norm) is None
    assert normalisers_of({"plants": [_plant(0.0, 4.0, 1.0)]})["brake_energy_kj"] == 1.0   # 0 scales by 1
    assert least_regularisation({"controller.gains.afs_yaw.k2": 4.15, "controller.boundary_layer.yaw_surface_deg": 1.0},
                                space) == pytest.approx(0.5)


class _Response:
    def __init__(self, runs):
        self.runs = runs

    def run(self, i):
        return self.runs[i]


def test_effort_terms_of_synthetic_signals():
    t = np.linspace(0.0, 2.0, 201)
    run = {"time_s": t, "vx_mps": np.full_like(t, 20.0) - 1.0 * t,
           "afs_correction_rad": np.where(t < 1.0, 2.0 * DEG, -2.0 * DEG),
           **{f"brake_{w}_nm": np.full_like(t, 100.0 if w == "lf" else 0.0) for w in ("lf", "rf", "lr", "rr")}}
    e = effort_terms(_Response([run, run]), [0, 1], wheel_radius_m=0.5)
    # brake: 100 N m at (20 - t) m/s over 0.5 m for 2 s = 200 * (40 - 2) J = 7.6 kJ per run
    assert e["brake_energy_kj"] == pytest.approx(2 * 7.6, rel=1e-9)
    assert e["afs_angle_deg_s"] == pytest.approx(2 * 4.0, rel=1e-6)
    assert e["afs_rate_deg"] == pytest.approx(2 * 4.0)             # one step from +2 to -2 deg
    assert e["speed_lost_kph"] == pytest.approx(2.0 / KPH)


def test_a_trial_on_plant_variants_judges_each_and_stops_at_an_unmet_requirement():
    space = _space(plants={"variants": [{"name": "mu 1.0", "mu": 1.0}, {"name": "+150 kg", "payload_kg": 150.0}]})
    r = evaluate(TrialJob(QUICK, IDEAL + ("controller.gains.afs_yaw.k2=4.2",), space))
    assert [p["plant"] for p in r["plants"]] == ["nominal", "mu 1.0", "+150 kg"]
    assert len(r["constraints"]) == len(CONSTRAINTS)
    assert r["violations"] == [] and all(c <= 0 for c in r["constraints"])
    assert all(p["passed"] and p["effort"]["brake_energy_kj"] > 0 for p in r["plants"])
    assert r["smallest_margin"] == min(p["smallest_margin"] for p in r["plants"])
    assert "marginal_runs" in r["nominal"] and "peak_change_pct" in r["nominal"]
    # an impossible bound: the first plant violates it, the others are not judged
    tight = _space(constraints={"max_window_ratio": 0.5},
                   plants={"variants": [{"name": "mu 1.0", "mu": 1.0}]})
    r = evaluate(TrialJob(QUICK, IDEAL, tight))
    assert len(r["plants"]) == 1 and r["violations"][0].startswith("nominal: whole-window ratio")
    assert r["constraints"][CONSTRAINTS.index("whole-window ratio")] > 0
    assert r["constraints"][CONSTRAINTS.index("dt/2 peak")] == 1.0        # not evaluated: unmet


def test_an_invalid_trial_config_is_infeasible_with_the_reason():
    r = evaluate(TrialJob(QUICK, IDEAL + ("controller.afs.weight_yaw=0.5",), _space()))
    assert r["violations"][0].startswith("invalid config: controller.afs.weight_yaw")
    assert all(c == 1.0 for c in r["constraints"]) and r["plants"] == []
    assert score(r, _space(), {}) is None and NO_SCORE > 1


def test_the_training_lane_change_cases_named_must_settle_are_a_constraint():
    dlc = {"amplitude_deg": 120.0, "speed_kph": 60.0, "cases": ["afs"], "must_settle": ["afs"]}
    mild = _space(training={"dyc_only": False, "dlc": dlc})
    ten = IDEAL + ("procedures.dlc.end_s=10",)             # the thesis's end: room to settle after COS 7.22 s
    r = evaluate(TrialJob(QUICK, ten, mild))
    assert r["violations"] == [] and r["nominal"]["dlc_outcomes"] == {"afs": "ok"}
    assert r["constraints"][CONSTRAINTS.index("DLC settles")] <= 0
    # the thesis's lane change (600 deg at 120 km/h on mu 0.85): the AFS alone cannot hold it, the car spins
    severe = _space(training={"dyc_only": False, "dlc": {**dlc, "amplitude_deg": 600.0, "speed_kph": 120.0,
                                                         "mu": 0.85}},
                    constraints={"convergence": None, "not_marginal": False})
    r = evaluate(TrialJob(QUICK, ten, severe))
    assert "DLC: afs spin-out, afs spin-out at dt/2" in r["violations"]
    assert r["constraints"][CONSTRAINTS.index("DLC settles")] > 0
    # not named: the same spin is a figure, not a violation
    judged_only = _space(training={"dyc_only": False, "dlc": {**severe.training.dlc.model_dump(), "must_settle": []}},
                         constraints={"convergence": None, "not_marginal": False})
    r = evaluate(TrialJob(QUICK, ten, judged_only))
    assert not any(v.startswith("DLC: afs") for v in r["violations"]) and r["nominal"]["dlc_outcomes"] == {
        "afs": "spin-out"}
    assert r["constraints"][CONSTRAINTS.index("DLC settles")] <= 0


def test_must_settle_names_only_cases_that_run():
    with pytest.raises(Exception, match="must_settle names dyc, not among the cases run"):
        _space(training={"dlc": {"cases": ["afs_dyc"], "must_settle": ["dyc"]}})
