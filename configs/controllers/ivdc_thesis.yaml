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
# thesis's): the least smoothing under which no command chatters and halving the step moves no
# judged quantity beyond the requirement, on the training set only. Found by
#   python scripts/tune_production_gains.py --space regularisation --config configs/thesis_ideal.yaml \
#     --objective least-regularisation --max-window-ratio 10 --trials 250 --seed 7 --set controller.sliding_law=boundary_layer
# (trial 248, three significant digits; docs/model.md, the boundary-layer law).
sliding_law: boundary_layer
boundary_layer:
  yaw_rate_error_deg_s: 17.4
  yaw_surface_deg: 7.48
  side_slip_error_deg: 0.838
  side_slip_surface_deg: 1.33
  dyc_side_slip_rate_error_deg_s: 0.582
  dyc_surface_deg: 4.42
afs:
  extends: authority/thesis_ideal.yaml
  engagement_ramp_deg_s: 1.03
dyc:
  yaw_rate_threshold_deg_s: 5.0   # section 4.4.2
  engagement_ramp_deg_s: 2.78
  afs_residual: false             # the thesis's DYC controls side slip only
rho:                              # our reading of Fig. 4.5 (set here, not inherited: the default setting's is its own)
  chi: [0.0, 0.6, 1.0]
  rho: [1.0, 1.0, 0.0]
stability_index_filter_s: 0.00591
yaw_rate_target_filter_s: 0.0971
side_slip_target_filter_s: 0.0335
tuning:
  summary: >-
    Appendix A's gains are the thesis's, tuned on its CarSim car, not on this plant. The bench's
    regularisation of the laws (boundary-layer widths, fade-ins, the stability index's and the
    targets' filters) was searched on this plant as the least smoothing that keeps every command
    free of chatter and every judged quantity converged at dt/2, every run passing.
  command: >-
    python scripts/tune_production_gains.py --space regularisation --config configs/thesis_ideal.yaml
    --objective least-regularisation --max-window-ratio 10 --trials 250 --seed 7 --set controller.sliding_law=boundary_layer
  training_set:
    - "SIS, controller on, at 80 km/h on mu 0.9 (A of each trial)"
    - "FMVSS 126 SwD series, counter-clockwise, controlled, 80 km/h, mu 0.9, 1300 kg, at dt and dt/2"
    - "the same series with the DYC alone (chatter and convergence)"
    - "a training double lane change, 400 deg at 100 km/h on mu 0.9, DYC-only and AFS+DYC (chatter and convergence)"
  conditions: {speed_kph: 80, mu: 0.9, mass_kg: 1300}
