# The full FMVSS 126 job with the example yaw-rate PI controller (differential braking only) in
# place of the IVDC: run from the repository root,
#   ivdc-bench run examples/controllers/pi_yaw_rate.yaml
extends: ../../configs/fmvss126.yaml
name: "FMVSS 126 with a yaw-rate PI controller (differential braking)"
description: "The example Python controller of examples/controllers/pi_yaw_rate.py on the Table 3.1 plant: SIS, the full SwD sweep with and without it, the DLC cases."
controller:
  type: python
  name: "yaw-rate PI with differential braking (examples/controllers/pi_yaw_rate.py)"
  class: "examples/controllers/pi_yaw_rate.py:PiYawRateController"
  params:                               # the controller's own model of the car, and its gains
    kp_nms_per_rad: 20000               # yaw moment per yaw-rate error [N m s/rad]
    ki_nm_per_rad: 40000                # yaw moment per integrated error [N m/rad]
    deadband_deg_s: 3.0                 # acts only beyond this yaw-rate error [deg/s]
    wheelbase_m: 2.662                  # Appendix A l_f + l_r
    track_m: 1.4376                     # Appendix A d
    wheel_radius_m: 0.285               # Appendix A
    steering_ratio: 18.4                # Table 3.3
    understeer_gradient_rad_s2_per_m: 0.0035   # about 2 deg/g, the plant's characterization
    mu_estimate: 0.9
    max_brake_torque_nm: 2000
simulation:
  controller_period_s: 0.01             # a 100 Hz ECU
