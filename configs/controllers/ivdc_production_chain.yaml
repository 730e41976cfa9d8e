# The production setting for the production hardware chain (hardware/production.yaml: 10 ms ECU,
# bus latency, sensor noise and offsets, brake hydraulics with ABS, the AFS motor, and the tire
# relaxation of the default vehicle): the default controller of configs/fmvss126.yaml. ivdc.yaml with
# the gains of gains/production_chain.yaml and the controller keys searched with them (full
# precision). ivdc.yaml itself is the setting searched on the ideal chain
# (configs/fmvss126_ideal_chain.yaml runs it). It sets no `hardware:`; the config that names it does.
extends: ivdc.yaml
name: "IVDC (thesis chapter 4), production actuator, tuned for the production hardware chain"
gains: gains/production_chain.yaml
dyc:
  yaw_rate_threshold_deg_s: 2.068917467606956   # tuned (section 4.4.2; the thesis: 5 deg/s)
  engagement_ramp_deg_s: 5.973035625219626      # tuned
  afs_residual: true                            # tuned
afs:
  engagement_ramp_deg_s: 0.8768970683054864     # tuned
target_side_slip: zero                          # tuned
rho:
  chi: [0.0, 0.30509823605498626, 1.0]          # tuned: the knee of rho(chi)
  rho: [1.0, 1.0, 0.0]
boundary_layer:                                 # tuned (docs/model.md, the boundary-layer law)
  yaw_rate_error_deg_s: 2.167954217753024
  yaw_surface_deg: 0.4670372532639805
  side_slip_error_deg: 0.14408797090051226
  side_slip_surface_deg: 0.9153722186011425
  dyc_side_slip_rate_error_deg_s: 1.805689337305474
  dyc_surface_deg: 2.7313346184596665
stability_index_filter_s: 0.04387158326233143   # tuned
yaw_rate_target_filter_s: 0.02249539230559617   # tuned
side_slip_target_filter_s: 0.1418707310409964   # tuned
tuning:
  summary: >-
    Searched by ivdc-bench tune on the production hardware chain (space
    configs/tuning/production_chain.yaml), on the training set only: the least intervention (the
    brake energy, then 0.25 times the AFS angle integral, each over the start's) plus the worst
    whole-window ratio, among the settings that pass every run of both SwD directions, do not chatter
    (below 5 %, at dt and dt/2, the DYC-only series and the training lane change too), converge at
    dt/2, have no marginal run and settle the training lane change with AFS+DYC. This set is trial 178
    of a first study (seed 11, 300 trials, the counter-clockwise series only), enqueued with two others
    into the second (seed 12, 800 trials, both directions, the lane change settled), where it was the
    only feasible set. No thesis number and no held-out case was a target.
  command: >-
    ivdc-bench tune configs/fmvss126.yaml --space configs/tuning/production_chain.yaml --trials 800
    --jobs 2 --seed 12 -o reports/tune/production_chain
  training_set:
    - "SIS with the controller on (A of each trial), the config's speed and road"
    - "FMVSS 126 SwD series of the controlled car, ccw and cw, the config's amplitudes, at dt and dt/2"
    - "the same series with the DYC alone (chatter and convergence)"
    - "a training double lane change, 400 deg at 100 km/h on mu 0.9 (dyc, afs_dyc; chatter and convergence; afs_dyc must settle)"
  conditions: {speed_kph: 80, mu: 0.9, mass_kg: 1300}
