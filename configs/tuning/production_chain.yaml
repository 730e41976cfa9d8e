# The production setting's search space on the production hardware chain (the default config's
# controller.hardware: hardware/production.yaml), from the shipped production setting:
#   ivdc-bench tune configs/fmvss126.yaml --space configs/tuning/production_chain.yaml --trials 800 --jobs 2 --seed 12
# The keys are production.yaml's (the DYC threshold's and the rho knee's ranges reach lower); the
# whole-window ratio moves from the constraints into the objective; both SwD directions are trained
# (the sensors' offsets make cw no mirror of ccw on this chain), and the training lane change's
# AFS+DYC case must settle. docs/tuning.md describes every key.
name: production_chain
description: >-
  On the production hardware chain (10 ms ECU, bus latency, brake hydraulics with ABS, the AFS motor):
  the least intervention plus the whole-window overshoot (no bound on it: on this chain no setting of
  the production space came within 1.05 of eq. 4.6, the best of 300 trials 1.434) among the settings
  that pass every FMVSS 126 run of the training set (both directions), free of chatter, converged at
  dt/2, with no marginal run and the training lane change settled with AFS+DYC. No thesis number is a
  target.
parameters:
  controller.gains.afs_yaw.alpha: {low: 0.5, high: 6.0, scale: log, description: "AFS yaw NFTSM alpha (eq. 4.22)"}
  controller.gains.afs_yaw.beta: {low: 0.002, high: 0.2, scale: log, description: "AFS yaw NFTSM beta (eq. 4.22)"}
  controller.gains.afs_yaw.k1: {low: 1.0e-4, high: 1.0e-2, scale: log, description: "AFS yaw reaching gain k1 (eq. 4.23)"}
  controller.gains.afs_yaw.k2: {low: 0.3, high: 5.0, scale: log, description: "AFS yaw reaching gain k2 (eq. 4.23)"}
  controller.gains.dyc_side_slip.k1: {low: 0.3, high: 5.0, scale: log, description: "DYC NFTSM k1 (eq. 4.29)"}
  controller.gains.dyc_side_slip.k2: {low: 0.3, high: 3.0, scale: log, description: "DYC NFTSM k2 (eq. 4.29)"}
  controller.dyc.yaw_rate_threshold_deg_s: {low: 1.0, high: 5.0, description: "DYC yaw-rate deadband (section 4.4.2)"}
  controller.target_side_slip: {choices: [steady_state, zero], description: "desired side slip (eq. 4.5 or zero)"}
  controller.dyc.afs_residual: {choices: [true, false], description: "brakes take what a saturated AFS cannot"}
  controller.rho.chi[1]: {low: 0.1, high: 0.9, description: "rho(chi)'s knee (Fig. 4.5)"}
  controller.boundary_layer.yaw_rate_error_deg_s: {low: 1.0, high: 60.0, scale: log}
  controller.boundary_layer.yaw_surface_deg: {low: 0.1, high: 10.0, scale: log}
  controller.boundary_layer.side_slip_error_deg: {low: 0.1, high: 5.0, scale: log}
  controller.boundary_layer.side_slip_surface_deg: {low: 0.1, high: 5.0, scale: log}
  controller.boundary_layer.dyc_side_slip_rate_error_deg_s: {low: 0.5, high: 30.0, scale: log}
  controller.boundary_layer.dyc_surface_deg: {low: 0.1, high: 10.0, scale: log}
  controller.afs.engagement_ramp_deg_s: {low: 0.5, high: 15.0, scale: log}
  controller.dyc.engagement_ramp_deg_s: {low: 0.5, high: 10.0, scale: log}
  controller.stability_index_filter_s: {low: 0.005, high: 0.1, scale: log}
  controller.yaw_rate_target_filter_s: {low: 0.0, high: 0.15}
  controller.side_slip_target_filter_s: {low: 0.0, high: 0.15}
objective:
  kind: effort
  weights: {brake_energy_kj: 1.0, afs_angle_deg_s: 0.25, afs_rate_deg: 0.0, speed_lost_kph: 0.0}
  window_ratio: 1.0
constraints:
  ratio_1_margin_pct: 0.0
  ratio_175_margin_pct: 0.0
  displacement_margin_m: 0.0
  max_window_ratio: null
  max_chatter_share: 0.05
  convergence: {peak_pct: 1.0, ratio_pct_points: 0.1, displacement_m: 0.005, dlc_pct: 1.0}
  not_marginal: true
training:
  directions: [ccw, cw]
  dyc_only: true
  dlc: {amplitude_deg: 400, speed_kph: 100, mu: null, cases: [dyc, afs_dyc], must_settle: [afs_dyc]}
