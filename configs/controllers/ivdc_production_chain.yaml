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
  yaw_rate_threshold_deg_s: 1.833967480806958   # tuned (section 4.4.2; the thesis: 5 deg/s)
  engagement_ramp_deg_s: 7.070815159620126      # tuned
  afs_residual: true                            # tuned
afs:
  engagement_ramp_deg_s: 0.8818719746841686     # tuned
  oversteer_deadband_deg_s: 0.5                 # our choice, not tuned: the sensors' residual offsets (the gyro's 0.3 deg/s, 0.14 deg/s from the steering-angle sensor's 0.5 deg at 80 km/h), rounded up
target_side_slip: zero                          # tuned
rho:
  chi: [0.0, 0.4030646686023488, 1.0]           # tuned: the knee of rho(chi)
  rho: [1.0, 1.0, 0.0]
boundary_layer:                                 # tuned (docs/model.md, the boundary-layer law)
  yaw_rate_error_deg_s: 2.421325922443934
  yaw_surface_deg: 0.6477521100480428
  side_slip_error_deg: 0.11952345546715387
  side_slip_surface_deg: 0.625219066881787
  dyc_side_slip_rate_error_deg_s: 2.2488366427538917
  dyc_surface_deg: 2.110257761968755
stability_index_filter_s: 0.04558301570729527   # tuned
yaw_rate_target_filter_s: 0.02945767498671688   # tuned
side_slip_target_filter_s: 0.11552060655461983  # tuned
tuning:
  summary: >-
    Searched by ivdc-bench tune on the production hardware chain, on the training set only: the
    least intervention (the brake energy, then 0.25 times the AFS angle integral, each over the
    start's) plus the worst whole-window ratio, among the settings that pass every run of both SwD
    directions, do not chatter (below 5 %, at dt and dt/2, the DYC-only series and the training lane
    change too), converge at dt/2, have no marginal run and settle the training lane change with
    AFS+DYC. In two steps: the space configs/tuning/production_chain.yaml (seed 12, 800 trials; its
    one feasible set was trial 178 of a first study, seed 11, 300 trials, the counter-clockwise
    series only, enqueued into it), then, with the AFS's oversteer deadband set to the sensors'
    offsets (0.5 deg/s, not searched), the space configs/tuning/production_chain_local.yaml around
    that set (seed 14, 300 trials, 19 feasible; this is trial 176). No thesis number and no held-out
    case was a target.
  command: >-
    ivdc-bench tune configs/fmvss126.yaml --space configs/tuning/production_chain_local.yaml --trials 300
    --jobs 2 --seed 14 --set controller.afs.oversteer_deadband_deg_s=0.5 -o reports/tune/production_chain_od
    (the default config at commit 897aaf9, whose controller was the first step's set)
  training_set:
    - "SIS with the controller on (A of each trial), the config's speed and road"
    - "FMVSS 126 SwD series of the controlled car, ccw and cw, the config's amplitudes, at dt and dt/2"
    - "the same series with the DYC alone (chatter and convergence)"
    - "a training double lane change, 400 deg at 100 km/h on mu 0.9 (dyc, afs_dyc; chatter and convergence; afs_dyc must settle)"
  conditions: {speed_kph: 80, mu: 0.9, mass_kg: 1300}
