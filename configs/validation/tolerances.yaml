# The bench's DEFAULT tolerances of `ivdc-bench validate-model` (ISO 19364 / ISO 19365 corridors).
#   ivdc-bench validate-model configs/fmvss126.yaml LOGS... --mapping MAP [--tolerances THIS_FILE]
# ISO 19364 and ISO 19365 leave the tolerance values to the parties (the manufacturer and the
# technical service). These are our defaults, not agreed values: a dossier uses the values the
# parties agree, in a copy of this file with `defaults: false` and its own name and description.
# They are the schema's defaults (ivdc_bench/config/schema_model_validation.py), so a file may set
# only what it changes. Units are in the keys; a variable set to null is not judged. How each is
# chosen, and what the generated sets give with them: docs/validate_model.md.
name: "the bench's default tolerances"
description: >-
  Defaults of ivdc-bench (our choice): a nominal model validates against a car a few per cent
  off in mass, inertia and cornering stiffness, logged with realistic sensor noise; a car with
  20 % softer rear cornering stiffness is rejected.
defaults: true
min_runs: 3                      # ISO 19364 / 19365: at least three runs per manoeuvre and direction
sis:                             # ISO 19364: cross plots against |lateral acceleration| on the SIS ramp
  ay_min_g: 0.1                  # compared from 0.1 g ...
  ay_max_g: 0.6                  # ... to 0.6 g, or to 0.02 g below the lower largest |a_y| of the two runs
  cross_plots:                   # corridor: model +/- shift_g along a_y, widened by abs + rel * |model|
    handwheel_deg:  {abs: 1.5, rel: 0.06, shift_g: 0.01}
    yaw_rate_deg_s: {abs: 0.5, rel: 0.06, shift_g: 0.01}
    side_slip_deg:  {abs: 0.25, rel: 0.15, shift_g: 0.01}   # where the log has a side-slip channel
    roll_deg:       {abs: 0.25, rel: 0.15, shift_g: 0.01}   # where the log has a roll channel
  metrics:
    a_deg: {abs: 1.0, rel: 0.05} # the run's A (S7.6.1 regression at 0.3 g)
swd:                             # ISO 19365: time histories from BOS to COS + 1.75 s, the S7.11 metrics
  window_before_bos_s: 0.0
  window_after_cos_s: 1.75
  time_histories:                # corridor: model +/- shift_s in time, widened by abs + rel * max |model|
    yaw_rate_deg_s:         {abs: 1.0, rel: 0.08, shift_s: 0.02}
    lateral_acceleration_g: {abs: 0.03, rel: 0.08, shift_s: 0.02}
    handwheel_deg:          {abs: 1.0, rel: 0.02, shift_s: 0.01}   # replayed: a check of the input
  metrics:                       # |measured - model| <= abs + rel * |model|
    peak_yaw_rate_deg_s:    {abs: 1.5, rel: 0.08}
    ratio_1_pct:            {abs: 5.0}
    ratio_175_pct:          {abs: 5.0}
    lateral_displacement_m: {abs: 0.10, rel: 0.05}
