# The thesis's own controller setting, for the reproduction: Appendix A's gains (the setup file
# the thesis ran), the ideal steer-by-wire AFS authority of section 4.6, the steady-state side
# slip target (eq. 4.5), the DYC threshold of section 4.4.2, no desired-yaw-rate filter, and
# the reference of its own bicycle model (eq. 4.4: 0.73 deg/g, where the default plant
# understeers 1.95 deg/g; the run warns), as the thesis. The bench's corrections stay on: the
# brake lever and its guard, the wheel selection, the anti-windup, the understeer deadband and
# its fade-in (without which the AFS chatters at |r| = |r_des| and the runs depend on the step),
# and the bounded side-slip estimator (side_slip_estimator.method: integral is the thesis's).
extends: ivdc.yaml
name: "IVDC (thesis chapter 4), thesis setting: Appendix A gains, ideal steer-by-wire"
gains: gains/appendix_a.yaml
afs:
  extends: authority/thesis_ideal.yaml
target_side_slip: steady_state
dyc:
  yaw_rate_threshold_deg_s: 5.0   # section 4.4.2
yaw_rate_target_filter_s: 0.0
model:
  understeer_gradient_deg_per_g: bicycle   # the thesis's reference (eq. 4.4 of the bicycle model)
