"""Parameter records and the steering kernels."""

import numpy as np
import pytest

from ivdc_bench._kernels.records import memoised, per_run, record_array
from ivdc_bench.plant.steering import compliance_steer, road_wheel_angle


def test_record_array_broadcasts_floats_and_keeps_per_run_values():
    rec = record_array({"a_m": 1.5, "b_kg": np.array([1.0, 2.0, 3.0])}, 3)
    assert rec.a_m.tolist() == [1.5, 1.5, 1.5] and rec.b_kg.tolist() == [1.0, 2.0, 3.0]
    assert rec[1].b_kg == 2.0                         # a run's row, read by field name
    with pytest.raises(ValueError, match="b_kg"):
        record_array({"b_kg": np.ones(2)}, 3)
    assert per_run(2, 4).tolist() == [2.0] * 4


def test_memoised_builders_return_copies_and_build_unhashable_arguments_afresh():
    calls = []

    @memoised
    def build(x, n):
        calls.append(x)
        return record_array({"x": x}, n)

    a, b = build(1.0, 2), build(1.0, 2)
    assert len(calls) == 1 and a is not b
    a["x"] = 5.0
    assert build(1.0, 2).x.tolist() == [1.0, 1.0]     # the cached record is untouched
    build(np.array([1.0, 2.0]), 2)
    build(np.array([1.0, 2.0]), 2)
    assert len(calls) == 3                             # per-run arrays are not cached


def test_steering_kernels():
    assert road_wheel_angle(0.184, 18.4, 0.002) == pytest.approx(0.012)
    # a left turn's positive front force and roll turn the wheels back right (understeer)
    assert compliance_steer(2000.0, 0.02, 1e-6, 0.1) == pytest.approx(-(2e-3 + 2e-3))
    assert compliance_steer(0.0, 0.0, 1e-6, 0.1) == 0.0
