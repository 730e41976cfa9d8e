# Closed-loop double lane change, ISO 3888-1:2018: a preview driver steers the car through the
# cone track at a held speed; per controller case and road, the highest entry speed it gets through.
#   ivdc-bench run configs/iso3888_1.yaml
# The track is data (ISO 3888-1:2018, 4.1 and Figure 1: section lengths fixed, lane widths from the
# vehicle width W = vehicle.body.width_m); the driver and the ladder are our choices (the same as
# configs/iso3888_2.yaml).
extends: fmvss126.yaml
name: "ISO 3888-1 double lane change: highest entry speed, controller off / AFS / DYC / IVDC"
description: >-
  Closed-loop double lane change (ISO 3888-1:2018) with a preview driver holding the entry speed;
  entry-speed ladder per controller case on a dry and a mu 0.5 road.
procedures:
  sis: {enabled: false}
  swd: {enabled: false}
  dlc: {enabled: false}
  lane_change:
    enabled: true
    track:
      name: "ISO 3888-1:2018 double lane change"
      sections:              # ISO 3888-1:2018, 4.1, Figure 1 and its table (total length 110 m); lanes lie to the left of the entry lane
        - name: "1 entry lane"
          length_m: 15.0                      # section 1: 15 m
          lane_width_per_vehicle_width: 1.1   # section 1: 1.1 W + 0.25 m
          lane_width_plus_m: 0.25
        - name: "2 lane change"
          length_m: 30.0                      # section 2: 30 m, no lane
        - name: "3 side lane"
          length_m: 25.0                      # section 3: 25 m
          lane_width_per_vehicle_width: 1.2   # section 3: 1.2 W + 0.25 m
          lane_width_plus_m: 0.25
          right_edge_per_entry_width: 0.0     # Figure 1: lateral offset 3.5 m, our reading: right edge to right edge
          right_edge_plus_m: 3.5
        - name: "4 lane change back"
          length_m: 25.0                      # section 4: 25 m, no lane
        - name: "5 exit lane"
          length_m: 15.0                      # section 5: 15 m
          lane_width_per_vehicle_width: 1.3   # section 5: 1.3 W + 0.25 m
          lane_width_plus_m: 0.25
          right_edge_per_entry_width: 0.0     # Figure 1: the exit lane's right edge in line with the entry lane's
          right_edge_plus_m: 0.0
      cones_per_lane_edge: 3                  # drawn: start, middle, end of each lane edge (the edges are checked along their length)
    driver:                  # docs/lane_change.md, the driver; our choices, not tuned on any result
      preview_time_s: 0.6    # our choice: aim point 0.6 s ahead (12 m at 70 km/h); of 0.5-1.0 s it tracks the path best (uncontrolled car, 50 km/h, dry: RMS path error 0.16 m)
      min_preview_m: 5.0     # our choice: never closer than 5 m
      gain: 1.0              # our choice: steers exactly onto the arc his internal model predicts
      understeer_gradient_deg_per_g: 2.0   # our choice: a driver who knows the car: the default plant's circle test gives 2.01 deg/g (docs/model.md)
      lag_s: 0.1             # our choice: neuromuscular lag of the hands, about 0.1 s (MacAdam 1981)
      max_rate_deg_s: 800    # our choice: a test driver's peak handwheel rate in a severe lane change
      max_angle_deg: 540     # our choice: one and a half turns, about the steering's lock
      line_clearance_m: null # his line: the lanes' centres
    speed_mode: hold         # ISO 3888-1:2018: the test speed is held through the course
    ladder:
      start_kph: 40          # our choice: well below where any case fails
      step_kph: 2            # our choice: 2 km/h steps
      max_kph: 130           # our choice: no entry speed above
      stop_after_failures: 2 # two consecutive failures end a ladder
    cases: [none, afs, dyc, afs_dyc]   # controller off (observes only), AFS only, DYC only, AFS + DYC (the IVDC)
    mu: [0.9, 0.5]           # dry (road.mu of the FMVSS 126 runs) and a low-mu road
    run_up_m: 30             # our choice: straight on the entry lane before the entry gate
    run_out_m: 30            # our choice: judged for a spin 30 m past the exit gate
