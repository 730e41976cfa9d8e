"""The AFS motor (ivdc_bench.plant.steering_actuator) against the closed-form second-order step response."""

import math

import numpy as np
import pytest

from ivdc_bench.plant import steering_actuator as st


def _step_response(dt, bandwidth_hz=10.0, zeta=0.7, t_end=0.3, max_rate=1e9, max_angle=1e9, command=0.01):
    d = st.discretisation(dt, bandwidth_hz, zeta)
    angle, rate, out = 0.0, 0.0, []
    for _ in range(int(round(t_end / dt))):
        angle, rate = st.servo_step(angle, rate, command, *d, max_rate, max_angle, dt)
        out.append(angle)
    return np.arange(1, len(out) + 1) * dt, np.array(out)


@pytest.mark.parametrize("dt", [1e-3, 5e-4])
def test_the_servo_is_the_closed_form_second_order_step_response(dt):
    """Exact at any step: ``1 - exp(-zeta wn t) (cos wd t + zeta / sqrt(1 - zeta^2) sin wd t)``."""
    t, angle = _step_response(dt)
    wn, zeta = 2 * math.pi * 10.0, 0.7
    wd = wn * math.sqrt(1 - zeta * zeta)
    exact = 0.01 * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta * zeta) * np.sin(wd * t)))
    np.testing.assert_allclose(angle, exact, rtol=0, atol=1e-12)


def test_the_rate_and_angle_limits_bound_the_servo():
    t, angle = _step_response(1e-3, max_rate=0.5, max_angle=0.008, command=0.1)
    assert np.max(np.diff(np.concatenate([[0.0], angle]))) <= 0.5e-3 + 1e-15
    assert angle.max() == pytest.approx(0.008)
    np.testing.assert_allclose(np.diff(angle[1:16]), 0.5e-3, rtol=1e-9)   # a rate-limited ramp to the stop


def test_the_discretisation_is_memoised(monkeypatch):
    """Each matrix exponential is a BLAS call; every chunk of a batch asks for the same one."""
    import scipy.linalg

    calls = []
    expm = scipy.linalg.expm
    monkeypatch.setattr(scipy.linalg, "expm", lambda m: calls.append(1) or expm(m))
    st.discretisation.cache_clear()
    first = st.discretisation(1e-3, 10.0, 0.7)
    assert st.discretisation(1e-3, 10.0, 0.7) == first and len(calls) == 1
    assert st.discretisation(5e-4, 10.0, 0.7) != first and len(calls) == 2
