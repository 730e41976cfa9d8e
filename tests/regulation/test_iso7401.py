"""ISO 7401's characteristic values on signals with known answers: a first- and a second-order
step response, the transfer function of a known linear system from a pulse and from a random
input, and the metrics of a transfer function given in closed form."""

import math

import numpy as np
import pytest
from scipy import signal

from ivdc_bench.regulation import iso7401 as iso

DT = 0.005


def test_the_time_origin_is_half_the_handwheel_step():
    t = np.arange(0.0, 3.0, DT)
    hw = np.clip((t - 1.0) / 0.2, 0.0, 1.0) * 0.1
    assert iso.time_origin(t, hw) == pytest.approx(1.1, abs=1e-12)
    assert iso.time_origin(t, -hw) == pytest.approx(1.1, abs=1e-12)          # a clockwise step


def test_a_first_order_step_reaches_90_percent_at_tau_ln10_without_a_peak():
    tau, t0 = 0.15, 1.0
    t = np.arange(0.0, 4.0, 0.001)
    y = np.where(t > t0, 2.0 * (1.0 - np.exp(-(t - t0) / tau)), 0.0)
    m = iso.step_metrics(t, y, t0, 3.0)
    assert m.steady == pytest.approx(2.0, rel=1e-6)
    assert m.response_time_s == pytest.approx(tau * math.log(10.0), abs=1e-5)
    assert math.isnan(m.peak_response_time_s) and m.overshoot == 0.0


@pytest.mark.parametrize("zeta", [0.3, 0.5, 0.7])
def test_a_second_order_step_has_its_closed_form_peak_time_and_overshoot(zeta):
    wn, t0 = 2.0 * math.pi * 1.2, 0.5
    sys = signal.lti([wn ** 2], [1.0, 2.0 * zeta * wn, wn ** 2])
    t = np.arange(0.0, 8.0, DT)
    _, y = signal.step(sys, T=t)
    t_shift = t + t0                                     # the step at t0
    m = iso.step_metrics(t_shift, -3.0 * y, t0, 7.0)    # a negative response is judged in its own sense
    wd = wn * math.sqrt(1.0 - zeta ** 2)
    assert m.steady == pytest.approx(-3.0, rel=1e-3)
    assert m.peak_response_time_s == pytest.approx(math.pi / wd, abs=2e-4)       # parabola between 5 ms samples
    assert m.overshoot == pytest.approx(math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta ** 2)), abs=2e-4)
    assert 0.0 < m.response_time_s < m.peak_response_time_s


def _first_order(tau):
    return signal.lti([1.0], [tau, 1.0])


def test_a_pulse_gives_the_transfer_function_of_a_first_order_system():
    tau = 0.08
    t = np.arange(0.0, 6.0, DT)
    tri = np.clip(1.0 - np.abs(2.0 * (t - 1.0) / 0.4 - 1.0), 0.0, None) * ((t >= 1.0) & (t <= 1.4))
    _, y, _ = signal.lsim(_first_order(tau), tri, t)
    f = np.arange(0.0, 3.0 + 1e-9, 0.05)
    fr = iso.pulse_response(t, tri, y, 2.0 * y, f, 1.0)
    exact = 1.0 / (1.0 + 2j * np.pi * f * tau)
    assert np.max(np.abs(fr.yaw_rate - exact)) < 2e-3
    assert np.max(np.abs(fr.lateral_acceleration - 2.0 * exact)) < 4e-3
    m = iso.frequency_metrics(f, fr.yaw_rate)
    assert m.gain_0hz == pytest.approx(1.0, abs=1e-3)
    assert m.gain_1hz == pytest.approx(abs(1.0 / (1.0 + 2j * np.pi * tau)), abs=2e-3)
    assert m.phase_1hz_rad == pytest.approx(-math.atan(2.0 * math.pi * tau), abs=2e-3)
    assert m.bandwidth_hz == pytest.approx(1.0 / (2.0 * math.pi * tau), abs=0.02)     # -3 dB of a first order
    assert m.resonance_hz == 0.0 and m.peak_ratio == pytest.approx(1.0)


def test_a_random_input_gives_the_transfer_function_and_a_coherence_of_one():
    tau = 0.1
    t = np.arange(0.0, 120.0, DT)
    b, a = signal.butter(4, 3.0, fs=1.0 / DT)
    x = signal.filtfilt(b, a, np.random.default_rng(3).standard_normal(t.size))
    _, y, _ = signal.lsim(_first_order(tau), x, t)
    fr = iso.random_response(t, x, y, -y, 8.0, 3.0)
    exact = 1.0 / (1.0 + 2j * np.pi * fr.frequency_hz * tau)
    assert fr.frequency_hz[0] == pytest.approx(0.125) and fr.frequency_hz[-1] <= 3.0
    # the lowest frequency (1 / segment) takes the Hann window's leakage from below it: a few per cent
    assert abs(fr.yaw_rate[0] - exact[0]) < 0.05
    assert np.max(np.abs(fr.yaw_rate - exact)[1:]) < 0.01
    assert np.max(np.abs(fr.lateral_acceleration + exact)[1:]) < 0.01
    assert fr.yaw_rate_coherence.min() > 0.99


def test_the_bandwidth_is_the_first_fall_below_the_0hz_gain_over_root_2_after_a_resonance():
    f = np.linspace(0.0, 4.0, 401)
    wn, zeta = 2.0 * np.pi * 1.5, 0.3
    s = 2j * np.pi * f
    h = wn ** 2 / (s ** 2 + 2.0 * zeta * wn * s + wn ** 2)
    m = iso.frequency_metrics(f, h)
    gain = np.abs(h)
    assert m.resonance_hz == pytest.approx(1.5 * math.sqrt(1.0 - 2.0 * zeta ** 2), abs=0.01)
    assert m.peak_ratio == pytest.approx(1.0 / (2.0 * zeta * math.sqrt(1.0 - zeta ** 2)), rel=1e-3)
    assert gain[f < m.bandwidth_hz].min() >= iso.BANDWIDTH_GAIN_FRACTION - 1e-9
    assert np.interp(m.bandwidth_hz, f, gain) == pytest.approx(iso.BANDWIDTH_GAIN_FRACTION, abs=1e-6)
    assert math.isnan(iso.frequency_metrics(f[f < 1.0], h[f < 1.0]).bandwidth_hz)    # not reached on the grid
