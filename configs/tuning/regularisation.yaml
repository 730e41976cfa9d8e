# The thesis setting's search space: only the bench's regularisation of the laws (boundary-layer
# widths, fade-ins, the stability index's and the targets' filters), the least smoothing that keeps
# every command free of chatter and every judged figure converged at dt/2, every run passing. The
# gains are Appendix A's (the thesis's, not ours to change).
#   ivdc-bench tune configs/thesis_ideal.yaml --space configs/tuning/regularisation.yaml --trials 250 --seed 7
name: regularisation
description: >-
  The least regularisation of the thesis's laws (Appendix A gains, ideal steer-by-wire) under which no
  command chatters, halving the step moves no judged figure beyond the requirement and every run of
  the training set passes. The whole-window bound is not a requirement of the thesis's setting.
parameters:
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
  kind: least_regularisation
constraints:
  max_window_ratio: 10.0
  not_marginal: true
  # A margin under the requirement (below 5 % in every run, docs/model.md): searched at the limit
  # itself, the least smoothing put the training set's DYC-only chatter at 4.97 % and a lane change
  # the search never saw (the thesis's, 600 deg at 120 km/h) at 5.4-5.7 %.
  max_chatter_share: 0.04
