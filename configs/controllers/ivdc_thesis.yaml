# The thesis's own controller setting, for the reproduction: Appendix A's gains (the setup file
# the thesis ran), the ideal steer-by-wire AFS authority of section 4.6, the steady-state side
# slip target (eq. 4.5), the DYC threshold of section 4.4.2, and the reference of its own
# bicycle model (eq. 4.4: 0.73 deg/g, where the default plant understeers 1.95 deg/g; the run
# warns), as the thesis. The bench's corrections stay on: the continuous (boundary-layer) laws
# and the fade-ins and filters below, the brake lever and its guard, the wheel selection, the
# anti-windup, the understeer deadband, and the bounded side-slip estimator
# (side_slip_estimator.method: integral is the thesis's). sliding_law: thesis gives the thesis's
# discontinuous laws: they chatter and move with the step (docs/model.md, docs/figures.md).
extends: ivdc.yaml
name: "IVDC (thesis chapter 4), thesis setting: Appendix A gains, ideal steer-by-wire"
gains: gains/appendix_a.yaml
target_side_slip: steady_state
model:
  understeer_gradient_deg_per_g: bicycle   # the thesis's reference (eq. 4.4 of the bicycle model)
# The bench's regularisation of the thesis's laws (numerics, not performance; the gains are the
# thesis's): the least smoothing under which no command chatters (below 4 %, a margin under the
# 5 % requirement) and halving the step moves no judged quantity beyond the requirement, on the
# training set only. Found by
#   ivdc-bench tune configs/thesis_ideal.yaml --space configs/tuning/regularisation.yaml --trials 250 --seed 7 \
#     --held-out-top 0 -o reports/tune/regularisation_margin
# (trial 246, its values as the study wrote them; docs/tuning.md, docs/model.md, the boundary-layer law).
sliding_law: boundary_layer
boundary_layer:
  yaw_rate_error_deg_s: 3.4858987015897402
  yaw_surface_deg: 1.473890344423964
  side_slip_error_deg: 0.103352491382703
  side_slip_surface_deg: 0.11075280618620525
  dyc_side_slip_rate_error_deg_s: 0.5598431823881318
  dyc_surface_deg: 6.011948557580556
afs:
  extends: authority/thesis_ideal.yaml
  engagement_ramp_deg_s: 1.5186879439016825
dyc:
  yaw_rate_threshold_deg_s: 5.0   # section 4.4.2
  engagement_ramp_deg_s: 4.293412714821021
  afs_residual: false             # the thesis's DYC controls side slip only
rho:                              # our reading of Fig. 4.5 (set here, not inherited: the default setting's is its own)
  chi: [0.0, 0.6, 1.0]
  rho: [1.0, 1.0, 0.0]
stability_index_filter_s: 0.005281223137271634
yaw_rate_target_filter_s: 0.08810369474540494
side_slip_target_filter_s: 0.06549171351455112
tuning:
  summary: >-
    Appendix A's gains are the thesis's, tuned on its CarSim car, not on this plant. The bench's
    regularisation of the laws (boundary-layer widths, fade-ins, the stability index's and the
    targets' filters) was searched on this plant as the least smoothing that keeps every command
    below 4 % of its energy above 10 Hz (a margin under the 5 % requirement), every judged
    quantity converged at dt/2, every run passing. Searched again when the loop's actuators moved
    to the step's end (the earlier set, searched at the 5 % limit with the actuators leading their
    command by a step, chattered at 5.4-5.7 % in the thesis's lane change, a case no search saw);
    this is trial 246 of 250. No thesis number and no held-out case was a target.
  command: >-
    ivdc-bench tune configs/thesis_ideal.yaml --space configs/tuning/regularisation.yaml --trials 250 --seed 7
    --held-out-top 0 -o reports/tune/regularisation_margin
  training_set:
    - "SIS, controller on, at 80 km/h on mu 0.9 (A of each trial)"
    - "FMVSS 126 SwD series, counter-clockwise, controlled, 80 km/h, mu 0.9, 1300 kg, at dt and dt/2"
    - "the same series with the DYC alone (chatter and convergence)"
    - "a training double lane change, 400 deg at 100 km/h on mu 0.9, DYC-only and AFS+DYC (chatter and convergence)"
  conditions: {speed_kph: 80, mu: 0.9, mass_kg: 1300}
