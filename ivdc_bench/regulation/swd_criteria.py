"""The sine-with-dwell evaluator (49 CFR 571.126 S7.11, S5.2) and the series verdict.

``evaluate_swd`` works on any time series (simulated or measured); it never reads plant state.
Its steps:

1. Resample to a uniform time base if the stamps are irregular (``fs_hz``, default
   1/median interval; a uniform record keeps its own rate); refuse a rate below
   ``MIN_SAMPLE_RATE_HZ``. Roll-correct the lateral acceleration when ``roll_rad`` is given.
2. Filter: handwheel 10 Hz, yaw rate and lateral acceleration 6 Hz, 12-pole phaseless
   Butterworth (S7.11.1-S7.11.3).
3. Zeroing range (S7.11.4, S7.11.5): handwheel rate = derivative of the filtered angle,
   0.1 s centred running average; the first instant its magnitude exceeds 75 deg/s and stays
   above for 200 ms, accepted if it precedes the first handwheel peak; the range is the 1.0 s
   before it. Otherwise (small amplitudes) the static pre-steer window is used and a note
   says so (package docstring). Each channel's mean over the range is subtracted.
4. Initial steer direction: the sign of the first handwheel excursion beyond half the largest
   one (or ``direction``; a disagreement is noted).
5. BOS (S7.11.6): first time after the zeroing range the zeroed handwheel reaches 5 deg in the
   initial direction (interpolated). Reversal: the handwheel's sign change after the first
   lobe. COS (S7.11.7): the first return to zero after the handwheel has been beyond half
   the opposite lobe's amplitude (interpolated).
6. Peak (S7.11.8): first local peak of the yaw rate of the sign opposite to the initial steer
   after the reversal (prominence >= ``YAW_PEAK_MIN_PROMINENCE_RAD_S``); without one (a spin),
   the largest yaw-rate magnitude after the reversal, noted. Yaw rates at COS + 1.00 s and
   COS + 1.75 s interpolated; ratios r(T) / r_peak (signed). Beside them, not a criterion: the
   largest |yaw rate| from the peak to COS + 1.75 s (the whole-window overshoot).
7. Lateral displacement at BOS + 1.07 s (S7.11.9, S5.2.3): the double integral of the zeroed,
   filtered lateral acceleration from BOS (lateral velocity and displacement zero at BOS), or,
   when ``lateral_position_m`` is given, the position's change since BOS (filtered at 6 Hz as
   the lateral acceleration) less its lateral velocity before the steer, a straight line fitted
   over the zeroing range, times 1.07 s (:func:`position_displacement`: the integration zeroes
   that velocity, so must the position); positive in the initial steer direction;
   ``displacement_source`` says which. Judged only when
   ``amplitude_rad >= 5 a_rad`` (relative tolerance 1e-9): >= 1.83 m for
   ``vehicle_mass_kg <= 3500`` (or not given), else >= 1.52 m. The limits are those of
   ``regulation`` (``REGULATIONS``; FMVSS 126 and UN R13-H / GTR 8 share the numbers).

SI units: rad, rad/s, m/s^2, m, s.
"""

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ivdc_bench.errors import DataError
from ivdc_bench.regulation.signal_processing import (
    cumulative_trapezoid,
    double_integrate,
    first_prominent_peak,
    interp_at,
    is_uniform,
    sample_rate,
)
from ivdc_bench.units import DEG

from .processing import (
    check_sample_rate,
    filter_channels,
    first_peak_time,
    pre_steer,
    prepare_channels,
    roll_corrected,
    steer_events,
    swd_zeroing_range,
    validate_channels,
    window_mean,
)
from .rules import (
    LATERAL_ACCEL_CUTOFF_HZ,
    LATERAL_DISPLACEMENT_TIME_S,
    RESPONSIVENESS_AMPLITUDE_RTOL,
    RESPONSIVENESS_MIN_AMPLITUDE_FACTOR,
    SPINOUT_HEADING_CHANGE_RAD,
    YAW_PEAK_MIN_PROMINENCE_RAD_S,
    YAW_RATIO_1_DELAY_S,
    YAW_RATIO_175_DELAY_S,
    plain_dict,
    regulation_rules,
)


@dataclass(frozen=True)
class SwdEvaluation:
    """S7.11 processing and S5.2 criteria of one SwD run. SI units: rad, rad/s, m, s.

    ``direction`` is the initial steer direction (+1 counter-clockwise). ``peak_yaw_rate_rad_s``
    is signed (opposite to ``direction`` for a normal run); ``ratio_1`` and ``ratio_175`` are the
    signed fractions r(COS+1.00)/r_peak and r(COS+1.75)/r_peak (positive while the car still
    turns in the peak's direction). ``lateral_displacement_m`` is positive in the initial steer
    direction. ``pass_responsiveness`` is None when the criterion does not apply (amplitude < 5A).
    ``t_reversal_s`` is the handwheel sign change between the lobes; ``zeroing_start_s`` /
    ``zeroing_end_s`` the zeroing range used, ``zeroing_fallback`` True when it is the static
    pre-steer window rather than the literal S7.11.5 range. ``displacement_source`` is
    "integrated" (S7.11.9: the double integral of the lateral acceleration) or "position" (the
    lateral-position channel, corrected for its lateral velocity at BOS).
    ``window_max_abs_yaw_rate_rad_s`` is the largest |yaw rate| (filtered, zeroed, as the peak)
    from the first peak to COS + 1.75 s, at ``t_window_max_s``: not a criterion of the regulation,
    whose ratios are taken to the first peak, but the overshoot a reviewer looks for after it.
    """

    amplitude_rad: float
    direction: int
    bos_s: float
    cos_s: float
    t_peak_s: float
    peak_yaw_rate_rad_s: float
    yaw_rate_cos_1_rad_s: float
    yaw_rate_cos_175_rad_s: float
    ratio_1: float
    ratio_175: float
    lateral_displacement_m: float
    responsiveness_applies: bool
    displacement_limit_m: float
    pass_ratio_1: bool
    pass_ratio_175: bool
    pass_responsiveness: object
    passed: bool
    t_reversal_s: float
    zeroing_start_s: float
    zeroing_end_s: float
    zeroing_fallback: bool
    notes: tuple = ()
    regulation: str = "fmvss126"
    displacement_source: str = "integrated"
    window_max_abs_yaw_rate_rad_s: float = float("nan")
    t_window_max_s: float = float("nan")

    def to_dict(self):
        """Plain python scalars (SI), None for a criterion that does not apply, list of notes."""
        return plain_dict(self)



def evaluate_swd(t_s, handwheel_rad, yaw_rate_rad_s, ay_mps2, *, a_rad, amplitude_rad,
                 lateral_position_m=None, vehicle_mass_kg=None, direction=None, fs_hz=None,
                 roll_rad=None, regulation="fmvss126"):
    """S7.11 processing and S5.2 criteria of one Sine-with-Dwell run, on plain signals.

    The steps are those of the module docstring (resample, filter, zero, BOS / COS, peak and
    ratios, displacement, criteria).

    Parameters
    ----------
    t_s : array_like, shape (n,)
        Time [s], strictly increasing.
    handwheel_rad : array_like, shape (n,)
        Handwheel angle [rad], positive counter-clockwise.
    yaw_rate_rad_s : array_like, shape (n,)
        Yaw rate [rad/s], positive left.
    ay_mps2 : array_like, shape (n,)
        CG lateral acceleration [m/s^2], positive left, roll corrected if measured.
    a_rad : float
        The SIS quantity A [rad].
    amplitude_rad : float
        Commanded amplitude of this run [rad].
    lateral_position_m : array_like, shape (n,), optional
        CG lateral position relative to the initial straight path [m], positive left.
    vehicle_mass_kg : float, optional
        The vehicle's GVWR (FMVSS 126) or maximum mass (UN R13-H / GTR 8) [kg], selecting the
        displacement limit.
    direction : {+1, -1}, optional
        Initial steer direction; detected from the handwheel when None.
    fs_hz : float, optional
        Resampling rate for irregular time stamps [Hz].
    roll_rad : array_like, shape (n,), optional
        Roll angle [rad] (ISO 8855); when given, ``ay_mps2`` is a body-fixed accelerometer's
        reading and is roll corrected (``roll_correct_ay``, S7.11.3) before filtering.
    regulation : str or Regulation
        ``"fmvss126"`` (default) or ``"unece-r13h"``: the thresholds judged against.

    Returns
    -------
    SwdEvaluation

    Raises
    ------
    DataError
        If the record is too short (for COS + 1.75 s or for the zeroing data), a channel is
        missing or malformed, or the handwheel trace has no recognisable sine with dwell.
    """
    notes = []
    rules = regulation_rules(regulation)
    a_rad = _checked_a(a_rad, direction)
    t, (hw, r, ay, y_pos, roll), fs = prepare_channels(
        t_s,
        [("handwheel_rad", handwheel_rad), ("yaw_rate_rad_s", yaw_rate_rad_s), ("ay_mps2", ay_mps2),
         ("lateral_position_m", lateral_position_m), ("roll_rad", roll_rad)],
        fs_hz,
        notes,
    )
    hw_f, r_f, ay_f = filter_channels(fs, hw, r, roll_corrected(ay, roll, notes))
    return _judge_filtered(t, fs, hw_f, r_f, ay_f, y_pos, notes, rules, a_rad, amplitude_rad, vehicle_mass_kg,
                           direction)


def evaluate_swd_batch(t_s, handwheel_rad, yaw_rate_rad_s, ay_mps2, *, a_rad, amplitudes_rad, directions,
                       vehicle_mass_kg=None, roll_rad=None, regulation="fmvss126"):
    """:func:`evaluate_swd` of every run of a batch on one time base, the S7.11 filters over all
    runs at once (one forward-backward pass per channel over a (runs, samples) array instead of
    one per run); the events and criteria then per run. The results are those of
    :func:`evaluate_swd` run by run, bit for bit (the filter treats every row alike; tested).

    ``handwheel_rad``, ``yaw_rate_rad_s``, ``ay_mps2`` and ``roll_rad`` are (n_runs, n) arrays on
    the time base ``t_s`` (n,); ``amplitudes_rad`` and ``directions`` one value per run. A run
    that cannot be judged in the batch (a non-finite sample, an irregular time base) goes
    through :func:`evaluate_swd` alone. Returns one entry per run: its :class:`SwdEvaluation`,
    or the :class:`~ivdc_bench.errors.DataError` that judging it raised.
    """
    rules = regulation_rules(regulation)
    hw, r, ay = (np.asarray(x, dtype=float) for x in (handwheel_rad, yaw_rate_rad_s, ay_mps2))
    roll = None if roll_rad is None else np.asarray(roll_rad, dtype=float)
    n_runs = hw.shape[0]
    out: list = [None] * n_runs
    t = np.asarray(t_s, dtype=float)
    stacked = [x for x in (hw, r, ay, roll) if x is not None]
    finite = np.all([np.isfinite(x).all(axis=1) for x in stacked], axis=0)
    batch = np.flatnonzero(finite)
    filtered = None
    try:
        t, _ = validate_channels(t, [])
        if batch.size and is_uniform(t):
            fs = sample_rate(t)
            check_sample_rate(fs)
            notes0 = []
            ay_b = roll_corrected(ay[batch], None if roll is None else roll[batch], notes0)
            filtered = filter_channels(fs, hw[batch], r[batch], ay_b)
    except DataError:
        filtered = None          # every run alone below, each with its own error
    if filtered is not None:
        hw_f, r_f, ay_f = filtered
        for j, i in enumerate(batch):
            try:
                out[i] = _judge_filtered(t, fs, hw_f[j], r_f[j], ay_f[j], None, list(notes0), rules,
                                         _checked_a(a_rad, directions[i]), amplitudes_rad[i], vehicle_mass_kg,
                                         directions[i])
            except DataError as exc:
                out[i] = exc
    for i in np.flatnonzero(np.array([o is None for o in out], dtype=bool)):
        try:
            out[i] = evaluate_swd(t_s, hw[i], r[i], ay[i], a_rad=a_rad, amplitude_rad=amplitudes_rad[i],
                                  vehicle_mass_kg=vehicle_mass_kg, direction=directions[i],
                                  roll_rad=None if roll is None else roll[i], regulation=regulation)
        except DataError as exc:
            out[i] = exc
    return out


def _judge_filtered(t, fs, hw_f, r_f, ay_f, y_pos, notes, rules, a_rad, amplitude_rad, vehicle_mass_kg, direction):
    """The steps of :func:`evaluate_swd` after the S7.11 filters: zeroing, BOS / COS, the yaw-rate
    peak and ratios, the displacement and the criteria."""
    direction, (z0, z1, fallback) = _direction_and_zeroing(t, hw_f, fs, direction, notes)
    hw_z, r_z, ay_z = (x - window_mean(t, x, z0, z1) for x in (hw_f, r_f, ay_f))
    ev = steer_events(t, direction * hw_z, z1)
    yaw = _yaw_rate_checks(t, r_z, direction, ev, notes)
    _note_spinout(t, r_z, ev, notes)
    disp, source = _lateral_displacement(t, ay_z, y_pos, direction, ev.bos_s, (z0, z1), notes)
    crit = _criteria(rules, yaw, disp, abs(float(amplitude_rad)), a_rad, vehicle_mass_kg, notes)
    return SwdEvaluation(
        amplitude_rad=abs(float(amplitude_rad)), direction=int(direction), bos_s=ev.bos_s, cos_s=ev.cos_s,
        **yaw, lateral_displacement_m=float(disp), **crit, t_reversal_s=ev.t_reversal_s,
        zeroing_start_s=float(z0), zeroing_end_s=float(z1), zeroing_fallback=bool(fallback),
        notes=tuple(notes), regulation=rules.key, displacement_source=source,
    )


def _checked_a(a_rad, direction):
    """A [rad] as a float; DataError unless it is a positive angle and ``direction`` is valid."""
    if direction is not None and direction not in (1, -1):
        raise DataError(f"direction must be +1, -1 or None, got {direction!r}")
    a_rad = float(a_rad)
    if not np.isfinite(a_rad) or a_rad <= 0.0:
        raise DataError(f"A must be a positive angle, got {a_rad!r} rad")
    return a_rad


def _direction_and_zeroing(t, hw_f, fs, direction, notes):
    """Initial steer direction (given or detected, a disagreement noted) and the zeroing range
    ``(start, end, fallback)`` [s], both from the filtered, not yet zeroed handwheel."""
    ref, i_dep, i_big, detected = pre_steer(t, hw_f)
    if direction is None:
        direction = detected
    elif direction != detected:
        notes.append(
            f"given initial steer direction {direction:+d} disagrees with the handwheel trace ({detected:+d}); "
            "the given one is used"
        )
    t_first_peak = first_peak_time(t, hw_f, ref, i_dep, i_big, direction)
    return direction, swd_zeroing_range(t, hw_f, fs, i_dep, t_first_peak, notes)


def _yaw_rate_checks(t, r_z, direction, ev, notes):
    """Yaw-rate peak (S7.11.8), the yaw rates at COS + 1.00 s and COS + 1.75 s and their ratios
    to the peak (S5.2.1, S5.2.2), as ``SwdEvaluation`` fields; DataError if the record ends early."""
    t1 = ev.cos_s + YAW_RATIO_1_DELAY_S
    t175 = ev.cos_s + YAW_RATIO_175_DELAY_S
    if t175 > t[-1] + 1e-9:
        raise DataError(
            f"record too short: it ends at {t[-1]:.3f} s, before COS + {YAW_RATIO_175_DELAY_S:g} s = "
            f"{t175:.3f} s (S5.2.2)"
        )
    i_rev = ev.i_reversal
    first = first_prominent_peak(-direction * r_z[i_rev:], 0.0, YAW_PEAK_MIN_PROMINENCE_RAD_S)
    if first >= 0:
        i_pk = i_rev + first
    else:
        i_pk = i_rev + int(np.argmax(np.abs(r_z[i_rev:])))
        notes.append(
            "the yaw rate has no local peak after the steering reversal (spinning?): its extreme "
            f"value after the reversal, at {t[i_pk]:.3f} s, is taken as the peak"
        )
    r_peak = float(r_z[i_pk])
    r1 = interp_at(t, r_z, t1)
    r175 = interp_at(t, r_z, t175)
    i_end = max(i_pk + 1, int(np.searchsorted(t, t175, side="right")))
    i_max = i_pk + int(np.argmax(np.abs(r_z[i_pk:i_end])))
    return {"t_peak_s": float(t[i_pk]), "peak_yaw_rate_rad_s": r_peak, "yaw_rate_cos_1_rad_s": float(r1),
            "yaw_rate_cos_175_rad_s": float(r175), "ratio_1": float(r1 / r_peak), "ratio_175": float(r175 / r_peak),
            "window_max_abs_yaw_rate_rad_s": float(abs(r_z[i_max])), "t_window_max_s": float(t[i_max])}


def _note_spinout(t, r_z, ev, notes):
    """Note a heading change after BOS beyond 90 deg (NHTSA's research definition, not a criterion)."""
    heading = cumulative_trapezoid(r_z, t)
    heading -= interp_at(t, heading, ev.bos_s)
    if np.max(np.abs(heading[ev.i_bos:])) > SPINOUT_HEADING_CHANGE_RAD:
        notes.append(
            f"heading change after BOS exceeds {SPINOUT_HEADING_CHANGE_RAD / DEG:g} deg "
            "(spin-out in NHTSA's research definition)"
        )


def _lateral_displacement(t, ay_z, y_pos, direction, bos, fit_window_s, notes):
    """Lateral displacement at BOS + 1.07 s [m] (S7.11.9), positive in the initial steer
    direction, and its source: the double integral of the zeroed lateral acceleration from BOS
    ("integrated"), or the lateral-position channel corrected for its lateral velocity at BOS,
    fitted over ``fit_window_s`` (the zeroing range) ("position", noted with that velocity)."""
    if y_pos is not None:
        disp, v0 = position_displacement(t, y_pos, bos, direction, fit_window_s)
        notes.append(f"lateral displacement from the lateral-position channel (filtered at "
                     f"{LATERAL_ACCEL_CUTOFF_HZ:g} Hz as the lateral acceleration), less its lateral velocity before "
                     f"the steer ({v0:+.3f} m/s, a straight line fitted over [{fit_window_s[0]:.3f}, "
                     f"{fit_window_s[1]:.3f}] s) times {LATERAL_DISPLACEMENT_TIME_S:g} s, as the integration zeroes it")
        return disp, "position"
    return direction * interp_at(t, double_integrate(t, ay_z, bos), bos + LATERAL_DISPLACEMENT_TIME_S), "integrated"


#: Length of the straight-line fit of a position's lateral velocity when no window is given: the
#: second before BOS [s] (the evaluator passes the zeroing range, S7.11.5).
POSITION_VELOCITY_WINDOW_S = 1.0
#: Fewest samples of that fit.
POSITION_VELOCITY_MIN_SAMPLES = 10


def position_displacement(t_s, y_m, bos_s, direction=1, fit_window_s=None):
    """Lateral displacement at BOS + 1.07 s from a lateral-position record [m], as the S7.11.9
    integration gives it: the position's change from BOS to BOS + 1.07 s less ``v0 * 1.07 s``,
    where ``v0`` is the lateral velocity the car had before the steer (the integration starts
    with zero lateral velocity at BOS).

    ``v0`` is the slope of a least-squares straight line through the raw position over
    ``fit_window_s = (start, end)`` [s], the zeroing range (default: the
    :data:`POSITION_VELOCITY_WINDOW_S` before BOS): the car drives straight there, and a line
    over a second averages a noisy channel's velocity over a hundred samples or more (a
    quadratic over the 0.2 s before BOS, as before, scattered the displacement by 5-15 cm on a
    1 cm RTK-GPS channel). The positions at BOS and BOS + 1.07 s are read from the channel
    filtered as the lateral acceleration is (12-pole phaseless Butterworth at 6 Hz, S7.11.3), on
    a uniform time base (irregular stamps resampled as the evaluator does).

    Returns ``(displacement_m, v0_mps)``; the displacement is positive in ``direction`` (+1 left).
    Raises :class:`~ivdc_bench.errors.DataError` when the fit window holds fewer than
    :data:`POSITION_VELOCITY_MIN_SAMPLES` samples.
    """
    notes = []
    t, (y,), fs = prepare_channels(t_s, [("lateral_position_m", y_m)], None, notes)
    start, end = ((bos_s - POSITION_VELOCITY_WINDOW_S, bos_s) if fit_window_s is None
                  else (float(fit_window_s[0]), float(fit_window_s[1])))
    fit = (t >= start - 1e-12) & (t <= end + 1e-12)
    if np.count_nonzero(fit) < POSITION_VELOCITY_MIN_SAMPLES:
        raise DataError(f"the lateral-position channel has {np.count_nonzero(fit)} samples in [{start:.3f}, "
                        f"{end:.3f}] s, fewer than {POSITION_VELOCITY_MIN_SAMPLES} for its lateral velocity before "
                        "the steer")
    tf = t[fit] - t[fit].mean()
    v0 = float(np.dot(tf, y[fit] - y[fit].mean()) / np.dot(tf, tf))
    y_f = filter_channels(fs, None, None, y)[2]
    change = interp_at(t, y_f, bos_s + LATERAL_DISPLACEMENT_TIME_S) - interp_at(t, y_f, bos_s)
    return float(direction * (change - v0 * LATERAL_DISPLACEMENT_TIME_S)), v0


def _criteria(rules, yaw, disp, amplitude, a_rad, vehicle_mass_kg, notes):
    """The S5.2 criteria of one run as ``SwdEvaluation`` fields (responsiveness for >= 5A only)."""
    applies = bool(amplitude >= RESPONSIVENESS_MIN_AMPLITUDE_FACTOR * a_rad * (1.0 - RESPONSIVENESS_AMPLITUDE_RTOL))
    limit = rules.displacement_limit_m(vehicle_mass_kg)
    if vehicle_mass_kg is None and applies:
        notes.append(
            f"{rules.mass_basis} not given: the {limit:g} m displacement limit ({rules.mass_basis} <= "
            f"{rules.mass_limit_kg:g} kg) is used"
        )
    pass_1 = bool(yaw["ratio_1"] <= rules.yaw_ratio_1_limit)
    pass_175 = bool(yaw["ratio_175"] <= rules.yaw_ratio_175_limit)
    pass_resp = bool(disp >= limit) if applies else None
    return {"responsiveness_applies": applies, "displacement_limit_m": float(limit), "pass_ratio_1": pass_1,
            "pass_ratio_175": pass_175, "pass_responsiveness": pass_resp,
            "passed": bool(pass_1 and pass_175 and pass_resp is not False)}


def series_verdict(evaluations):
    """Verdict over SwD runs (S5.2): passed when every run passes.

    Parameters
    ----------
    evaluations : iterable of SwdEvaluation or mapping
        The runs in test order (both series); mappings as written by ``SwdEvaluation.to_dict``
        are accepted, so a verdict can be rebuilt from results on disk.

    Returns
    -------
    dict
        ``passed`` (bool), ``n_runs``, ``n_passed``, ``n_failed``, ``n_failed_ratio_1``,
        ``n_failed_ratio_175``, ``n_responsiveness_applied``, ``n_failed_responsiveness`` (ints),
        ``first_failing_run`` (index into ``evaluations`` or None), and that run's
        ``first_failing_amplitude_rad`` and ``first_failing_direction`` (None when all pass).
    """
    runs = list(evaluations)
    if not runs:
        raise DataError("no SwD runs to judge: a series without runs has no verdict")

    def get(e, k):
        return e[k] if isinstance(e, Mapping) else getattr(e, k)

    first = next((i for i, e in enumerate(runs) if not get(e, "passed")), None)
    n_pass = sum(bool(get(e, "passed")) for e in runs)
    return {
        "passed": first is None,
        "n_runs": len(runs),
        "n_passed": n_pass,
        "n_failed": len(runs) - n_pass,
        "n_failed_ratio_1": sum(not get(e, "pass_ratio_1") for e in runs),
        "n_failed_ratio_175": sum(not get(e, "pass_ratio_175") for e in runs),
        "n_responsiveness_applied": sum(bool(get(e, "responsiveness_applies")) for e in runs),
        "n_failed_responsiveness": sum(get(e, "pass_responsiveness") is False for e in runs),
        "first_failing_run": first,
        "first_failing_amplitude_rad": None if first is None else float(get(runs[first], "amplitude_rad")),
        "first_failing_direction": None if first is None else int(get(runs[first], "direction")),
    }
