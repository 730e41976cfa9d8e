# A local refinement of the production setting on the production hardware chain: the continuous keys
# of production_chain.yaml within a factor 1.5 of the shipped setting (configs/controllers/
# ivdc_production_chain.yaml, which the default config names, so the study starts from it), the
# DYC threshold within 0.5 deg/s and the rho knee within 0.1; the desired side slip and the brakes'
# residual stay the setting's. The same objective, constraints and training set.
#   ivdc-bench tune configs/fmvss126.yaml --space configs/tuning/production_chain_local.yaml --trials 300 --jobs 2 --seed 13
name: production_chain_local
description: >-
  Around the shipped production setting of the production hardware chain: the least intervention plus
  the whole-window overshoot among the settings that pass every FMVSS 126 run of the training set (both
  directions), free of chatter, converged at dt/2, with no marginal run and the training lane change
  settled with AFS+DYC. No thesis number is a target.
parameters:
  controller.gains.afs_yaw.alpha: {low: 0.3339, high: 0.7513, scale: log, description: "AFS yaw NFTSM alpha (eq. 4.22)"}
  controller.gains.afs_yaw.beta: {low: 0.07548, high: 0.1698, scale: log, description: "AFS yaw NFTSM beta (eq. 4.22)"}
  controller.gains.afs_yaw.k1: {low: 0.001428, high: 0.003214, scale: log, description: "AFS yaw reaching gain k1 (eq. 4.23)"}
  controller.gains.afs_yaw.k2: {low: 0.6742, high: 1.517, scale: log, description: "AFS yaw reaching gain k2 (eq. 4.23)"}
  controller.gains.dyc_side_slip.k1: {low: 0.3668, high: 0.8254, scale: log, description: "DYC NFTSM k1 (eq. 4.29)"}
  controller.gains.dyc_side_slip.k2: {low: 0.2274, high: 0.5116, scale: log, description: "DYC NFTSM k2 (eq. 4.29)"}
  controller.dyc.yaw_rate_threshold_deg_s: {low: 1.569, high: 2.569, description: "DYC yaw-rate deadband (section 4.4.2)"}
  controller.rho.chi[1]: {low: 0.2051, high: 0.4051, description: "rho(chi)'s knee (Fig. 4.5)"}
  controller.boundary_layer.yaw_rate_error_deg_s: {low: 1.445, high: 3.252, scale: log}
  controller.boundary_layer.yaw_surface_deg: {low: 0.3114, high: 0.7006, scale: log}
  controller.boundary_layer.side_slip_error_deg: {low: 0.09606, high: 0.2161, scale: log}
  controller.boundary_layer.side_slip_surface_deg: {low: 0.6102, high: 1.373, scale: log}
  controller.boundary_layer.dyc_side_slip_rate_error_deg_s: {low: 1.204, high: 2.709, scale: log}
  controller.boundary_layer.dyc_surface_deg: {low: 1.821, high: 4.097, scale: log}
  controller.afs.engagement_ramp_deg_s: {low: 0.5846, high: 1.315, scale: log}
  controller.dyc.engagement_ramp_deg_s: {low: 3.982, high: 8.96, scale: log}
  controller.stability_index_filter_s: {low: 0.02925, high: 0.06581, scale: log}
  controller.yaw_rate_target_filter_s: {low: 0.015, high: 0.03374, scale: log}
  controller.side_slip_target_filter_s: {low: 0.09458, high: 0.2128, scale: log}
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
