"""FMVSS 126 (49 CFR 571.126) / UN R13-H electronic stability control: the regulation, its judging.

The modules, each for one job:

- :mod:`.rules`: every number of the regulation with its paragraph (the only place they are
  stated), the criteria records :data:`~.rules.REGULATIONS`, the SwD amplitude series;
- :mod:`.processing`: the S7.11 data processing (validation and resampling, the 12-pole
  filters, roll correction, zeroing range, BOS, reversal, COS);
- :mod:`.sis`: A from the slowly increasing steer runs (S7.6.1), :class:`~.sis.SisResult`;
- :mod:`.swd`: the sine-with-dwell evaluator (S7.11.8, S7.11.9, S5.2),
  :class:`~.swd.SwdEvaluation` and the series verdict.

Generic signal tools (filters, crossings, integration) are in :mod:`ivdc_bench.regulation.signal_processing`.

GTR 8 and UN R13-H (Annex 9 / 21 of R13 for the ESC test) use the same numbers. The criteria
of both are in :data:`.rules.REGULATIONS` (``regulation="fmvss126"`` or ``"unece-r13h"``); they differ
only in the mass that selects the displacement limit: the GVWR in FMVSS 126 S5.2.3, the
vehicle's maximum mass in GTR 8 paragraph 5.2.3 / UN R13-H Annex 9.

The procedure in words
----------------------
1. Slowly Increasing Steer, SIS (S7.6): at 80 +/- 2 km/h the handwheel is turned at 13.5 deg/s
   until the lateral acceleration is about 0.5 g; three runs counter-clockwise, three clockwise.
   From each run the handwheel angle giving 0.3 g of steady-state lateral acceleration is found by
   linear regression and rounded to 0.1 deg (S7.6.1); the final quantity ``A`` is the mean of the
   six absolute values, rounded to 0.1 deg (``sis.sis_amplitude_regression``,
   ``sis.final_sis_amplitude``).
2. Sine with Dwell, SwD (S7.9): coasting from 80 +/- 2 km/h, a 0.7 Hz sine of handwheel angle
   with a 500 ms dwell at its second peak (``ivdc_bench.procedures.maneuvers.swd_handwheel``); two series,
   first steer counter-clockwise then clockwise (S7.9.2); amplitudes 1.5A, 2.0A, ... by 0.5A
   (S7.9.3) up to the greater of 6.5A and 270 deg, with the 300 deg cap (S7.9.4)
   (``rules.swd_amplitude_series``).
3. Data processing (S7.11): 12-pole phaseless Butterworth low-pass, 10 Hz on the handwheel angle
   (S7.11.1), 6 Hz on yaw rate (S7.11.2) and lateral acceleration (S7.11.3, which also asks for
   roll and sensor-position correction); the handwheel rate is the derivative of the filtered
   angle after a 0.1 s running average (S7.11.4); every channel is zeroed on the mean of its
   "zeroing range", the 1.0 s before the first instant the handwheel rate exceeds 75 deg/s and
   stays above it for at least 200 ms (S7.11.5); BOS is the first instant the zeroed handwheel
   reaches 5 deg in the initial steer direction after the zeroing range (S7.11.6); COS is the
   instant it returns to zero at the end of the steer (S7.11.7); the yaw-rate peak is the first
   local peak produced by the steering reversal, and the yaw rates at COS + 1.000 s and
   COS + 1.750 s are interpolated (S7.11.8); the lateral displacement is the double integral of
   the zeroed lateral acceleration, velocity and displacement zeroed at BOS, at BOS + 1.07 s
   (S7.11.9) (``swd.evaluate_swd``).
4. Criteria per SwD run (S5.2): yaw rate at COS + 1.00 s at most 35 % of the peak (S5.2.1), at
   COS + 1.75 s at most 20 % (S5.2.2); for runs of 5A or more, lateral displacement at BOS + 1.07 s
   at least 1.83 m for a GVWR of 3500 kg or less, 1.52 m above (S5.2.3). The vehicle passes when
   every run passes (``swd.series_verdict``).

Gaps in the regulation's words, and what we decided
----------------------------------------------------
- Zeroing at small amplitudes. The 0.1 s-averaged handwheel rate of a 0.7 Hz sine stays above
  75 deg/s for less than 200 ms when the amplitude is below about 28 deg, so the literal S7.11.5.1
  rule finds no instant at the start of the steer; read literally it then lands in the middle of
  the steer (the steeper second lobe), and its "zeroing range" would hold steering. We apply the
  rule to the rate magnitude (clockwise series steer with a negative rate) and accept the instant
  only if it falls before the first handwheel peak; otherwise we fall back to the rule's intent,
  the static pre-steer data: the 1.0 s ending ``ZEROING_GUARD_S`` before the handwheel first
  leaves a ``PRE_STEER_BAND_RAD`` band around its initial value (the median of the first
  ``PRE_STEER_REFERENCE_S`` of the record), clipped to the start of the record. The run's notes
  say so. A zeroing range cut by the start of the record is used if it holds at least
  ``MIN_ZEROING_DATA_S`` (noted), otherwise the run cannot be evaluated (DataError).
- SIS zeroing (S7.11 speaks of "static pretest data") uses the same static pre-steer window.
- SIS regression window: the regulation says "linear regression" without a range; we fit the
  handwheel angle against lateral acceleration over 0.1-0.375 g (NHTSA's test-procedure practice;
  configurable), on the part of the ramp before the lateral acceleration first exceeds the
  window, and evaluate the line at 0.3 g.
- COS on a noisy record: the zero crossing is searched only after the handwheel has been on the
  opposite side beyond half the opposite lobe's amplitude, so noise near zero before or between
  the lobes cannot be taken for COS; the crossing is interpolated.
- BOS and COS on the filtered trace: the 10 Hz filter rounds the kinks at the start and the end
  of the steer, so on an ideal profile the filtered handwheel is back at zero about 15 ms after
  the commanded COS, and at large amplitudes reaches 5 deg a few ms before the commanded BOS.
  That is the regulation's processing (S7.11.6, S7.11.7 act on filtered data); we do not undo it.
- Yaw-rate peak: the first local maximum of the yaw rate of the sign opposite to the initial
  steer after the handwheel changes sign between the lobes, ignoring noise wiggles of less than
  ``YAW_PEAK_MIN_PROMINENCE_RAD_S`` prominence. A spinning car may have no local peak: then the
  largest yaw-rate magnitude after the reversal is used and the notes say so.
- Roll correction (S7.11.3): applied only when a roll channel exists (``roll_rad`` of
  ``swd.evaluate_swd`` and ``sis.sis_amplitude_regression``; ``processing.roll_correct_ay``), on the raw samples
  before the 6 Hz filter; simulated runs are judged on the bench's body-fixed accelerometer
  (``ay_sensor_mps2``) with its roll angle, as a test car is. Sensor placement correction is
  the data source's job.
- Sampling rate: the regulation names the filters but no sampling rate. A record sampled below
  ``MIN_SAMPLE_RATE_HZ`` (five times the 10 Hz handwheel cutoff) is refused (DataError): the
  12-pole filter's transition band would reach the Nyquist frequency, and BOS, COS and the
  200 ms zeroing rule would rest on a handful of samples. Test-track loggers record at
  100-200 Hz.
- Lateral displacement: from a lateral-position channel when one is given (position relative to
  the initial straight path, difference from its value at BOS), else by the S7.11.9 double
  integration.
- Responsiveness applies to runs with amplitude >= 5A within a relative tolerance of
  ``RESPONSIVENESS_AMPLITUDE_RTOL`` (5A is on the 0.5A grid, and float arithmetic must not drop
  it). The regulation's GVWR is passed as ``vehicle_mass_kg``; when it is not given the light
  vehicle limit of 1.83 m is used and noted.
- Spin-out: a heading change of more than 90 deg after BOS (NHTSA's research definition, not a
  criterion of the standard) is only noted.
"""
