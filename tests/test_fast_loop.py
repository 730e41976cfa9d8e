"""The compiled loop (ivdc_bench.fast_loop) equals the numpy reference (ivdc_bench.simulation).

Every recorded signal over whole runs, the outcomes and the record lengths, for the cases that
exercise each branch of the step: SwD with and without the controller acting (one run spins),
a SIS ramp, the DLC cases with DYC braking hard enough to lock a wheel, per-run friction, a 5 ms
ECU period, per-run plant parameters, an aborting run, a handwheel profile that only takes a
scalar time, and the progress callback's chunked calls.

The controlled closed loop chatters (sliding modes with tanh(50 s)): a one-bit difference
grows to visible differences within a second, so whole-run equality needs the compiled loop to
reproduce numpy's floating-point results bit for bit. It does where numpy's float64 math is the
C library's (plus numpy's own SIMD tanh, which the kernel reproduces); ``fast_loop.math_probe``
tells. Where it is not (numpy built with SVML on AVX-512 CPUs), the chaotic cases are skipped
and a short, non-chaotic case checks agreement to rounding.
"""

import math

import numpy as np
import pytest

pytest.importorskip("numba")

from ivdc_bench import fast_loop, maneuvers  # noqa: E402
from ivdc_bench import simulation as sim  # noqa: E402
from ivdc_bench import tire  # noqa: E402
from ivdc_bench.units import DEG, KPH  # noqa: E402

RTOL = 1e-9
ATOL = 1e-9
BITWISE = fast_loop.math_probe()["bitwise"]
needs_bitwise_math = pytest.mark.skipif(
    not BITWISE, reason=f"numpy's float64 math differs from the C library's here ({fast_loop.math_probe()}); "
                        "the chattering closed loop amplifies rounding differences")


def _batch(handwheel, n, *, speed_kph=80.0, hold=False, mu=0.9, afs=True, dyc=True, t_end=2.5):
    speed = np.full(n, speed_kph * KPH)
    return sim.Batch(
        handwheel=handwheel, initial_speed_mps=speed, target_speed_mps=speed if hold else np.full(n, np.nan),
        mu=np.broadcast_to(np.asarray(mu, float), (n,)).copy(),
        actuate_afs=np.broadcast_to(np.asarray(afs, bool), (n,)).copy(),
        actuate_dyc=np.broadcast_to(np.asarray(dyc, bool), (n,)).copy(),
        t_end_s=t_end, labels=tuple(f"run{i}" for i in range(n)))


def _swd(amp_deg, direction, t_start=0.5):
    amp = np.asarray(amp_deg, float) * DEG
    return maneuvers.Profile(maneuvers.swd_handwheel, {"amplitude_rad": amp,
                                                       "direction": np.broadcast_to(direction, amp.shape)},
                             t_start_s=t_start)


def _both(vehicle, controller, batch, settings=sim.Settings(), progress=None):
    ref = sim.simulate(vehicle, controller, batch, settings._replace(engine="numpy"))
    fast = sim.simulate(vehicle, controller, batch, settings._replace(engine="numba"), progress=progress)
    return ref, fast


def _assert_same(ref, fast):
    assert fast.labels == ref.labels
    assert fast.outcome == ref.outcome
    np.testing.assert_array_equal(fast.n_valid, ref.n_valid)
    np.testing.assert_allclose(fast.event_time_s, ref.event_time_s, rtol=0, atol=1e-12, equal_nan=True)
    assert list(fast.signals) == list(sim.SIGNALS) == list(ref.signals)
    for name in sim.SIGNALS:
        a, b = ref.signals[name], fast.signals[name]
        assert a.shape == b.shape, name
        np.testing.assert_allclose(b, a, rtol=RTOL, atol=ATOL, equal_nan=True, err_msg=name)


@needs_bitwise_math
def test_swd_with_and_without_the_controller_acting_including_a_spin(vehicle, controller_factory):
    amps = [120.0, 270.0, 300.0, 270.0, 300.0, 300.0]
    direction = np.array([1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
    acting = np.array([True, True, True, False, False, False])
    batch = _batch(_swd(amps, direction), 6, afs=acting, dyc=acting, t_end=3.2)
    ref, fast = _both(vehicle, controller_factory(6), batch, sim.Settings(spin_heading_rad=np.pi / 2))
    _assert_same(ref, fast)
    assert "spin-out" in ref.outcome                      # the uncontrolled car spins at 300 deg
    assert ref.outcome[:3] == ("ok", "ok", "ok")
    assert np.nanmax(np.abs(ref.signals["afs_correction_rad"][:3])) > 1 * DEG   # the AFS acted


@needs_bitwise_math
def test_sis_ramp_with_the_controller_on(vehicle, controller_factory):
    directions = np.array([1.0, -1.0])
    hw = maneuvers.Profile(maneuvers.sis_handwheel, {"direction": directions}, rate_rad_s=60 * DEG, t_start_s=0.3)
    batch = _batch(hw, 2, hold=True, t_end=2.5)
    ref, fast = _both(vehicle, controller_factory(2), batch)
    _assert_same(ref, fast)
    assert np.nanmax(np.abs(ref.signals["ay_mps2"])) > 4.0          # well into the nonlinear range


@needs_bitwise_math
def test_dlc_cases_with_dyc_braking_to_wheel_lock(vehicle, controller_factory):
    # none, AFS only (rho 1), DYC only (rho 0), both (rho from chi): section 5.4, Table 5.3.
    hw = maneuvers.Profile(maneuvers.dlc_handwheel, amplitude_rad=600 * DEG, t_start_s=0.2)
    afs = np.array([False, True, False, True])
    dyc = np.array([False, False, True, True])
    controller = controller_factory(4, mu=0.85, rho_override=np.array([np.nan, 1.0, 0.0, np.nan]))
    batch = _batch(hw, 4, speed_kph=120.0, hold=True, mu=0.85, afs=afs, dyc=dyc, t_end=3.0)
    ref, fast = _both(vehicle, controller, batch)
    _assert_same(ref, fast)
    # DYC brakes beyond what the road can return to the wheel (mu Fz R): the wheel locks.
    capacity = 0.85 * vehicle.tire.peak_friction_scale * vehicle.wheel_radius_m
    over = [np.nanmax(ref.signals[f"brake_{w}_nm"][2] / (capacity * ref.signals[f"fz_{w}_n"][2]))
            for w in ("lf", "rf", "lr", "rr")]
    assert max(over) > 1.5


@needs_bitwise_math
def test_per_run_friction_and_the_ecus_estimate(vehicle, controller_factory):
    mu = np.array([0.9, 0.5, 0.3])
    batch = _batch(_swd([200.0, 200.0, 200.0], 1.0), 3, mu=mu, t_end=3.0)
    ref, fast = _both(vehicle, controller_factory(3, mu=mu), batch, sim.Settings(spin_heading_rad=np.pi / 2))
    _assert_same(ref, fast)
    peaks = np.nanmax(np.abs(ref.signals["ay_mps2"]), axis=1)
    assert peaks[0] > peaks[1] > peaks[2]


@needs_bitwise_math
def test_controller_period_of_5_ms_zero_order_hold(vehicle, controller_factory):
    acting = np.array([True, True, False])
    batch = _batch(_swd([150.0, 270.0, 270.0], 1.0), 3, afs=acting, dyc=acting, t_end=3.0)
    settings = sim.Settings(controller_period_s=5e-3, output_rate_hz=300.0, spin_heading_rad=np.pi / 2)
    ref, fast = _both(vehicle, controller_factory(3), batch, settings)
    _assert_same(ref, fast)


@needs_bitwise_math
def test_per_run_vehicle_parameters(vehicle, controller_factory):
    mass = np.array([1700.0, 2000.0, 2300.0])
    varied = vehicle._replace(mass_kg=mass, sprung_mass_kg=mass - (vehicle.mass_kg - vehicle.sprung_mass_kg),
                              yaw_inertia_kgm2=np.array([2800.0, 3200.0, 3600.0]),
                              roll_stiffness_front_fraction=np.array([0.35, 0.45, 0.55]))
    batch = _batch(_swd([250.0, 250.0, 250.0], 1.0), 3, t_end=3.0)
    ref, fast = _both(varied, controller_factory(3), batch, sim.Settings(spin_heading_rad=np.pi / 2))
    _assert_same(ref, fast)
    assert not np.allclose(ref.signals["yaw_rate_rad_s"][0], ref.signals["yaw_rate_rad_s"][2], equal_nan=True)


@needs_bitwise_math
def test_aborting_run_ends_its_record_early(vehicle, controller_factory):
    batch = _batch(_swd([300.0, 300.0, 30.0], 1.0), 3, afs=False, dyc=False, t_end=4.0)
    settings = sim.Settings(abort_side_slip_rad=6 * DEG, spin_side_slip_rad=4 * DEG)
    ref, fast = _both(vehicle, controller_factory(3), batch, settings)
    _assert_same(ref, fast)
    n_out = ref.signals["time_s"].shape[0]
    assert ref.n_valid[0] < n_out and ref.n_valid[2] == n_out
    assert np.isnan(fast.signals["yaw_rate_rad_s"][0, ref.n_valid[0]:]).all()


@needs_bitwise_math
def test_scalar_only_handwheel_and_chunked_progress(vehicle, controller_factory):
    # A profile written for a scalar time (math.sin, min): the table falls back to a call per step.
    def handwheel(t):
        return np.array([1.0, -1.0]) * 150 * DEG * math.sin(2 * math.pi * 0.5 * min(t, 1.5))

    batch = _batch(handwheel, 2, t_end=2.0)
    fractions = []
    ref, fast = _both(vehicle, controller_factory(2), batch, progress=fractions.append)
    _assert_same(ref, fast)
    assert fractions and fractions[-1] == 1.0 and fractions == sorted(fractions)


def test_short_uncontrolled_run_agrees_to_rounding_on_any_cpu(vehicle, controller_factory):
    batch = _batch(_swd([60.0], 1.0), 1, afs=False, dyc=False, t_end=1.5)
    ref, fast = _both(vehicle, controller_factory(1), batch)
    assert fast.outcome == ref.outcome
    for name in ("yaw_rate_rad_s", "ay_mps2", "vy_mps", "side_slip_rad", "fz_lf_n", "y_m"):
        np.testing.assert_allclose(fast.signals[name], ref.signals[name], rtol=1e-6, atol=1e-9, err_msg=name)


def test_tire_kernel_equals_numpy_including_small_slip_and_lifted_wheels(vehicle):
    rng = np.random.default_rng(7)
    kappa = np.concatenate([rng.normal(size=60) * 0.2, [0.0, 1e-12, -1e-12, 0.5]])
    alpha = np.concatenate([rng.normal(size=60) * 0.15, [0.0, 0.0, 1e-13, -0.3]])
    fz = np.concatenate([rng.uniform(-500.0, 12000.0, size=60), [5000.0, 0.0, 4000.0, -10.0]])
    mu = 0.85
    want_fx, want_fy = tire.tire_forces(kappa, alpha, fz, mu, vehicle.tire)
    rows = fast_loop.vehicle_rows(vehicle, _batch(_swd([0.0], 1.0), 1), 1e-3)
    ws = np.zeros((fast_loop.N_WS, 4))
    ts = np.zeros((fast_loop.N_TS, 8))
    got_fx, got_fy = np.empty_like(kappa), np.empty_like(kappa)
    for start in range(0, kappa.size, 4):
        sl = slice(start, start + 4)
        ws[fast_loop.W_KAPPA], ws[fast_loop.W_ALPHA], ws[fast_loop.W_FZ] = kappa[sl], alpha[sl], fz[sl]
        fast_loop.tire_forces(ws, mu, rows[0], ts)
        got_fx[sl], got_fy[sl] = ws[fast_loop.W_FX], ws[fast_loop.W_FY]
    np.testing.assert_allclose(got_fx, want_fx, rtol=1e-13, atol=1e-9)
    np.testing.assert_allclose(got_fy, want_fy, rtol=1e-13, atol=1e-9)


def test_numpy_tanh_is_reproduced_bit_for_bit():
    probe = fast_loop.math_probe()
    assert probe["tanh"] in ("numpy-simd", "libm")
    assert probe["mismatches"]["tanh"] == 0


def test_engine_setting():
    assert sim.resolve_engine("auto") == "numba"
    assert sim.resolve_engine("numpy") == "numpy"
    with pytest.raises(ValueError, match="unknown simulation engine"):
        sim.resolve_engine("fortran")
