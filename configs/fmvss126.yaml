# The main job: FMVSS 126 homologation of the thesis's IVDC on the default plant.
#   ivdc-bench run configs/fmvss126.yaml
# SIS -> A (ESC on), the full sine-with-dwell sweep in both directions with and without the
# controller, then the thesis's double-lane-change cases (Table 5.3). Paths are relative to this
# file. Studies extend this file and change one key (configs/studies/).
name: "FMVSS 126 homologation (SIS, full SwD sweep, thesis DLC cases)"
description: >-
  The thesis's IVDC (AFS + DYC, the production setting for the production hardware chain) on the Table 3.1 plant: slowly increasing steer
  for A, sine with dwell from 1.5A to max(6.5A, 270 deg) capped at 300 deg, and the four DLC cases.
vehicle: vehicles/thesis_table31.yaml
controller:
  extends: controllers/ivdc_production_chain.yaml   # the production setting searched on this hardware chain (controllers/ivdc.yaml: on the ideal chain)
  hardware: hardware/production.yaml   # the ESC's sensors, ECU timing, brake hydraulics with ABS, AFS motor (docs/model.md); hardware/ideal.yaml is the thesis's bench
road:
  mu: 0.9                  # Appendix A (mu = 0.90), dry asphalt of the thesis's SIS/SwD runs
regulation: fmvss126       # fmvss126 | unece-r13h (same numbers; GTR 8)
simulation:
  dt_s: 0.001              # fixed integration step
  controller_period_s: 0.001  # the ideal chain's ECU period (1 kHz, zero-order hold between); the production hardware's ecu.period_s (10 ms) wins; halving dt_s leaves either so
  output_rate_hz: 200      # recorded time series (S7.11 filters run on these)
  spin_side_slip_deg: 30   # docs/model.md, run outcomes: body side slip beyond this = the car skids (spun out)
  spin_heading_deg: 90     # docs/model.md, run outcomes: SwD heading change beyond 90 deg = spin (NHTSA spin-out studies)
  max_side_slip_abort_deg: null  # null = never stop a spinning run early (the plant stays finite through a spin); a number stops integrating beyond it
  verify: true             # numerical verification: every SIS, SwD and DLC run again at dt/2 (the moved ones at dt/4), each judged value with its uncertainty; run --no-verify skips it
  fmu_call_timeout_s: 30   # docs/under_test.md: one call into a user's FMU longer than this ends its run as a timeout
procedures:
  sis:                     # 49 CFR 571.126 S7.6, slowly increasing steer; thesis section 5.1.1
    enabled: true
    speed_kph: 80          # S7.6: 80 +/- 2 km/h
    steer_rate_deg_s: 13.5 # S7.6: handwheel ramp 13.5 deg/s
    runs_per_direction: 3  # S7.6: three runs to the left and three to the right
    ramp_duration_s: 8.0   # our choice: 13.5 deg/s x 8 s = 108 deg of handwheel, well past 0.5 g for an A near 30 deg
    settle_s: 1.5          # our choice: straight-ahead data before the ramp (zeroing range, S7.11)
    target_g: 0.3          # S7.6: A is the handwheel angle at 0.3 g
    fit_window_g: [0.1, 0.375]   # S7.6: A by linear regression of handwheel angle on lateral acceleration; window: our choice (docs/regulation.md)
    method: regression     # regression (the regulation) | threshold (first crossing of 0.3 g, thesis section 5.1.1)
    controller: "on"       # A comes from the vehicle as tested, ESC on (the regulation runs every test so)
  swd:                     # 49 CFR 571.126 S7.9, sine with dwell; criteria S5.2; thesis section 5.1.2
    enabled: true
    speed_kph: 80          # S7.9: 80 +/- 2 km/h, then coast
    frequency_hz: 0.7      # S7.9: 0.7 Hz sine
    dwell_s: 0.5           # S7.9: 500 ms dwell at the second peak
    settle_s: 1.5          # our choice: straight-ahead data before the steer, room for the full 1.0 s zeroing range (S7.11)
    post_steer_s: 2.5      # our choice: past COS + 1.75 s, the last evaluation time of S5.2.2
    directions: [ccw, cw]  # S7.9: two series, first steer counter-clockwise, then clockwise
    vehicles: [controlled, uncontrolled]   # the uncontrolled baseline at the same amplitudes, row for row
    amplitude_deg: null    # null = A from the SIS above
    fixed_amplitudes_deg: null   # null = the regulation series 1.5A, 2.0A, ... max(6.5A, 270 deg), cap 300 deg
    longitudinal: coast    # S7.9: coasting (no throttle)
    gate: true             # the FMVSS 126 verdict of the controlled vehicle sets the exit code (false = report only)
  dlc:                     # thesis section 5.4, Table 5.3: open-loop double lane change
    enabled: true
    speed_kph: 120         # section 5.4: constant 120 km/h
    amplitude_deg: 600     # section 5.4: handwheel amplitude 600 deg
    mu: 0.85               # section 5.4: dry asphalt, mu = 0.85 (overrides road.mu for these runs)
    t_start_s: 1.0         # our reading of Fig. 5.23 (only its caption is in the text): steering starts at 1 s
    lane_change_s: 2.5     # our reading of Fig. 5.23: each lane change lasts 2.5 s
    hold_s: 1.22           # section 5.4: steering done (COS) at 7.22 s = 1.0 + 2.5 + 1.22 + 2.5
    end_s: 10.0            # section 5.4: run ends at 10 s
    cases: [none, afs, dyc, afs_dyc]   # section 5.4 / Table 5.3: reference car, AFS only, DYC only, AFS + DYC
output:
  directory: null          # null = the CLI decides (reports/<config name>/)
