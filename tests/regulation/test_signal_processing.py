"""Closed-form checks of ivdc_bench.regulation.signal_processing."""

import numpy as np
import pytest

from ivdc_bench.errors import DataError
from ivdc_bench.regulation.signal_processing import (
    butterworth_zero_phase,
    double_integrate,
    first_crossing,
    interp_at,
    is_uniform,
    resample_uniform,
    running_average,
    sample_rate,
)

FS = 200.0


def _sine(f_hz, duration_s=10.0, fs=FS):
    t = np.arange(0.0, duration_s, 1.0 / fs)
    return t, np.sin(2.0 * np.pi * f_hz * t)


def _amp_phase(t, y, f_hz):
    """Amplitude and phase of the f_hz component of y (least squares on sin/cos)."""
    w = 2.0 * np.pi * f_hz
    m = np.column_stack([np.sin(w * t), np.cos(w * t)])
    (s, c), *_ = np.linalg.lstsq(m, y, rcond=None)
    return np.hypot(s, c), np.arctan2(c, s)


def test_1hz_sine_passes_10hz_filter_unchanged_and_without_phase_shift():
    t, x = _sine(1.0)
    y = butterworth_zero_phase(x, FS, 10.0)
    inner = slice(200, -200)
    amp, phase = _amp_phase(t[inner], y[inner], 1.0)
    assert abs(amp - 1.0) < 0.005
    assert abs(phase) < 1e-4
    assert np.max(np.abs(y[inner] - x[inner])) < 0.005


def test_40hz_sine_is_attenuated_by_more_than_99_percent():
    t, x = _sine(40.0)
    y = butterworth_zero_phase(x, FS, 10.0)
    assert np.max(np.abs(y[200:-200])) < 0.01


def test_filter_gain_at_cutoff_is_half_for_the_phaseless_pass():
    # forward + backward: |H(fc)|^2 = 0.5 ** 2 ... of the single pass |H(fc)| = 1/sqrt(2)
    t, x = _sine(6.0)
    y = butterworth_zero_phase(x, FS, 6.0)
    amp, phase = _amp_phase(t[200:-200], y[200:-200], 6.0)
    assert amp == pytest.approx(0.5, abs=0.01)
    assert abs(phase) < 1e-3


def test_filter_keeps_a_constant_offset_and_works_along_last_axis():
    t, x = _sine(1.0, duration_s=3.0)
    both = np.stack([x + 3.0, 2.0 * x])
    y = butterworth_zero_phase(both, FS, 10.0)
    assert y.shape == both.shape
    np.testing.assert_allclose(y[1], butterworth_zero_phase(2.0 * x, FS, 10.0))
    const = butterworth_zero_phase(np.full(500, 4.2), FS, 6.0)
    np.testing.assert_allclose(const, 4.2, atol=1e-9)


def test_fewer_poles_attenuate_less():
    t, x = _sine(20.0)
    y12 = butterworth_zero_phase(x, FS, 10.0, poles=12)
    y4 = butterworth_zero_phase(x, FS, 10.0, poles=4)
    assert np.max(np.abs(y4[200:-200])) > 10 * np.max(np.abs(y12[200:-200]))


def test_filter_rejects_cutoff_at_or_above_nyquist():
    with pytest.raises(DataError, match="Nyquist"):
        butterworth_zero_phase(np.zeros(1000), 20.0, 10.0)


def test_filter_rejects_too_short_record():
    with pytest.raises(DataError, match="too short"):
        butterworth_zero_phase(np.zeros(15), FS, 10.0)


def test_filter_rejects_odd_pole_count():
    with pytest.raises(DataError, match="even"):
        butterworth_zero_phase(np.zeros(1000), FS, 10.0, poles=5)


def test_centered_running_average_window_and_no_delay():
    x = np.zeros(201)
    x[100] = 1.0
    y = running_average(x, FS, 0.1)
    # 0.1 s at 200 Hz: 2*10 + 1 = 21 samples centred on the impulse
    assert np.count_nonzero(y) == 21
    np.testing.assert_allclose(y[90:111], 1.0 / 21.0)
    ramp = np.arange(400, dtype=float)
    np.testing.assert_allclose(running_average(ramp, FS, 0.1)[20:-20], ramp[20:-20])


def test_trailing_running_average_delays_by_half_window():
    ramp = np.arange(400, dtype=float)
    y = running_average(ramp, FS, 0.1, centered=False)
    # mean of the last 20 samples of a unit ramp lags by 9.5 samples
    np.testing.assert_allclose(y[40:], ramp[40:] - 9.5)


def test_running_average_along_last_axis():
    x = np.vstack([np.ones(50), 2.0 * np.ones(50)])
    y = running_average(x, FS, 0.1)
    np.testing.assert_allclose(y, x)


def test_resample_uniform_is_exact_for_a_linear_signal_on_jittered_stamps():
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 5.0, 0.01) + rng.uniform(-0.002, 0.002, 500)
    x = np.vstack([3.0 * t - 1.0, -t])
    t_u, x_u = resample_uniform(t, x, 100.0)
    assert is_uniform(t_u)
    assert sample_rate(t_u) == pytest.approx(100.0)
    assert t_u[0] == t[0] and t_u[-1] <= t[-1]
    np.testing.assert_allclose(x_u[0], 3.0 * t_u - 1.0, atol=1e-12)
    np.testing.assert_allclose(x_u[1], -t_u, atol=1e-12)
    assert not is_uniform(t)


def test_resample_rejects_non_monotonic_time():
    with pytest.raises(DataError, match="strictly increasing"):
        resample_uniform([0.0, 0.2, 0.1], [1.0, 2.0, 3.0], 10.0)


def test_first_crossing_interpolates_and_respects_direction_and_start():
    t = np.arange(0.0, 2.0, 0.1)
    x = 2.0 * t  # reaches 1.0 at t = 0.5, 1.25 at 0.625
    assert first_crossing(t, x, 1.25) == pytest.approx(0.625)
    assert np.isnan(first_crossing(t, x, 10.0))
    assert first_crossing(t, -x, -1.25, direction=-1) == pytest.approx(0.625)
    tri = np.where(t < 1.0, t, 2.0 - t)  # up to 1 at t = 1, back down
    assert first_crossing(t, tri, 0.55) == pytest.approx(0.55)
    i_top = 10
    assert first_crossing(t, tri, 0.45, start_index=i_top, direction=-1) == pytest.approx(1.55)
    # already beyond the level at the start index
    assert first_crossing(t, x, 0.1, start_index=5) == pytest.approx(0.5)


def test_interp_at_is_nan_outside_and_float_for_scalars():
    t = np.linspace(0.0, 1.0, 11)
    x = 4.0 * t
    v = interp_at(t, x, 0.25)
    assert isinstance(v, float) and v == pytest.approx(1.0)
    assert np.isnan(interp_at(t, x, 1.5))
    two = interp_at(t, np.vstack([x, -x]), [0.5, 0.75])
    np.testing.assert_allclose(two, [[2.0, 3.0], [-2.0, -3.0]])


def test_double_integrate_constant_acceleration_is_exact_off_grid():
    t = np.arange(0.0, 3.0, 0.01)
    t0 = 0.503
    y = double_integrate(t, np.full_like(t, 2.0), t0)
    np.testing.assert_allclose(y, (t - t0) ** 2, atol=1e-12)


def test_double_integrate_sine_against_closed_form():
    w = 2.0 * np.pi * 0.7
    t = np.arange(0.0, 4.0, 0.005)
    t0 = 1.0
    y = double_integrate(t, np.sin(w * t), t0)
    exact = -(np.sin(w * t) - np.sin(w * t0)) / w**2 + np.cos(w * t0) / w * (t - t0)
    np.testing.assert_allclose(y, exact, atol=5e-5)  # trapezoid error ~ dt^2


def test_double_integrate_rejects_start_outside_record():
    with pytest.raises(DataError, match="outside the record"):
        double_integrate([0.0, 1.0, 2.0], [0.0, 0.0, 0.0], 3.0)


# --- The scipy-free filter, peak search and integral against scipy's (the references) ---------

@pytest.mark.parametrize("order", [1, 2, 3, 6, 8])
@pytest.mark.parametrize("cutoff_hz, fs_hz", [(6.0, 200.0), (2.0, 1000.0), (10.0, 200.0), (0.5, 100.0)])
def test_butterworth_design_has_the_frequency_response_of_scipys(order, cutoff_hz, fs_hz):
    signal = pytest.importorskip("scipy.signal")
    from ivdc_bench.regulation.signal_processing import butterworth_lowpass_sos

    ours = butterworth_lowpass_sos(order, cutoff_hz, fs_hz)
    ref = signal.butter(order, cutoff_hz, fs=fs_hz, output="sos")
    assert ours.shape == ref.shape
    _, h_ours = signal.sosfreqz(ours, worN=512, fs=fs_hz)
    _, h_ref = signal.sosfreqz(ref, worN=512, fs=fs_hz)
    np.testing.assert_allclose(h_ours, h_ref, rtol=1e-10, atol=1e-13)
    assert abs(h_ours[0]) == pytest.approx(1.0, abs=1e-12)        # unit gain at DC


@pytest.mark.parametrize("poles", [2, 4, 6, 12])
def test_phaseless_filter_matches_scipys_sosfiltfilt(poles):
    signal = pytest.importorskip("scipy.signal")
    rng = np.random.default_rng(poles)
    x = rng.normal(size=(3, 4, 700)).cumsum(axis=-1)       # leading channel axes, time last
    y = butterworth_zero_phase(x, FS, 6.0, poles=poles)
    ref = signal.sosfiltfilt(signal.butter(poles // 2, 6.0, fs=FS, output="sos"), x, axis=-1)
    assert y.shape == x.shape
    np.testing.assert_allclose(y, ref, rtol=0.0, atol=1e-12 * np.max(np.abs(ref)))


def test_cumulative_trapezoid_is_scipys_on_an_irregular_grid():
    integrate = pytest.importorskip("scipy.integrate")
    from ivdc_bench.regulation.signal_processing import cumulative_trapezoid

    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0.0, 5.0, 300))
    y = rng.normal(size=(2, 300))
    np.testing.assert_array_equal(cumulative_trapezoid(y, t), integrate.cumulative_trapezoid(y, t, initial=0.0))
    # closed form: the integral of 2 t from 0 is t^2 (the trapezoid rule is exact for a line)
    tt = np.linspace(0.0, 2.0, 41)
    np.testing.assert_allclose(cumulative_trapezoid(2.0 * tt, tt), tt ** 2, atol=1e-14)


def test_first_prominent_peak_is_the_first_peak_scipys_find_peaks_returns():
    signal = pytest.importorskip("scipy.signal")
    from ivdc_bench.regulation.signal_processing import first_prominent_peak

    rng = np.random.default_rng(11)
    for k in range(3000):
        n = int(rng.integers(3, 60))
        # small integers make plateaus and ties, the hard cases; normals the ordinary ones
        x = rng.normal(size=n) if k % 3 == 0 else rng.integers(-3, 4, size=n).astype(float)
        height = float(rng.choice([0.0, -1.0, 0.5]))
        prominence = float(rng.choice([0.0, 0.5, 1.0, 2.0]))
        peaks, _ = signal.find_peaks(x, height=height, prominence=prominence)
        assert first_prominent_peak(x, height, prominence) == (int(peaks[0]) if peaks.size else -1), (x, height,
                                                                                                      prominence)


def test_first_prominent_peak_known_answers():
    from ivdc_bench.regulation.signal_processing import first_prominent_peak

    x = np.array([0.0, 1.0, 0.9, 3.0, 3.0, 3.0, 0.0])   # a small bump, then a plateau of three
    assert first_prominent_peak(x, 0.0, 0.5) == 4          # the bump (prominence 0.1) is too small
    assert first_prominent_peak(x, 0.0, 0.05) == 1
    assert first_prominent_peak(x, 5.0, 0.0) == -1         # nothing that high
    assert first_prominent_peak(np.array([3.0, 2.0, 1.0]), 0.0, 0.0) == -1   # an end sample is no peak
    assert first_prominent_peak(np.array([0.0, 1.0, 1.0]), 0.0, 0.0) == -1   # nor a plateau at the end
    assert first_prominent_peak(np.array([1.0, 2.0]), 0.0, 0.0) == -1
    assert first_prominent_peak(np.array([1.0]), 0.0, 0.0) == -1


def test_first_prominent_peak_with_non_finite_samples():
    """An infinite plateau is a peak like any other; a nan neither rises nor falls, so a sample
    next to one is no peak (it lacks a lower neighbour)."""
    from ivdc_bench.regulation.signal_processing import first_prominent_peak

    assert first_prominent_peak(np.array([0.0, np.inf, np.inf, 0.0]), 0.0, 0.0) == 1
    assert first_prominent_peak(np.array([-np.inf, 0.0, -np.inf]), -1.0, 0.0) == 1
    assert first_prominent_peak(np.array([0.0, 1.0, np.nan, 0.0]), 0.0, 0.0) == -1
    assert first_prominent_peak(np.array([0.0, np.nan, 1.0, 0.0]), 0.0, 0.0) == -1


def test_run_judging_imports_no_scipy():
    """Judging a run needs no scipy: importing scipy.signal alone costs more than the default run
    judges (the filters, the peak search and the integrals are ours), and numba's start (its
    first compiled call, here the filter's) no longer pulls in scipy.linalg for a BLAS."""
    import subprocess
    import sys

    code = ("import sys, numpy as np\n"
            "from ivdc_bench.regulation import swd_criteria, sis_amplitude, processing\n"
            "from ivdc_bench.regulation.signal_processing import butterworth_zero_phase, double_integrate\n"
            "t = np.arange(0, 5, 0.005); butterworth_zero_phase(np.sin(t), 200.0, 6.0)\n"
            "double_integrate(t, np.sin(t), 1.0)\n"
            "heavy = ('scipy.signal', 'scipy.stats', 'scipy.integrate', 'scipy.linalg')\n"
            "print(sorted(m for m in sys.modules if m.startswith(heavy)))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out


def test_numba_code_beside_the_kernels_keeps_blas():
    """Hiding SciPy's BLAS while numba's array-math registry loads (``_jit``) leaves other numba
    code its linear algebra: ``np.dot`` and ``np.linalg.solve`` compile and agree with numpy."""
    import subprocess
    import sys

    code = ("import numpy as np, numba\n"
            "import ivdc_bench.plant.tire, ivdc_bench._kernels.jit as j\n"
            "f = numba.njit(lambda a, b: (np.dot(a, b), np.linalg.solve(a, b)))\n"
            "a = np.array([[2.0, 1.0], [1.0, 3.0]]); b = np.array([1.0, 2.0])\n"
            "d, x = f(a, b)\n"
            "assert np.allclose(d, a @ b) and np.allclose(x, np.linalg.solve(a, b))\n"
            "print('no-jit' if j.NO_JIT else 'ok')\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() in ("ok", "no-jit"), out
