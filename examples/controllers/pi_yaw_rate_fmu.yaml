# The FMVSS 126 job with the yaw-rate PI controller as an FMU (FMI 2.0 co-simulation). Build the
# FMU first, from the repository root:
#   pythonfmu build -f examples/controllers/pi_yaw_rate_fmu.py examples/controllers/pi_yaw_rate.py -d build
#   ivdc-bench run examples/controllers/pi_yaw_rate_fmu.yaml
extends: ../../configs/fmvss126.yaml
name: "FMVSS 126 with a yaw-rate PI controller FMU (differential braking)"
description: "The example controller of examples/controllers/pi_yaw_rate.py, exported as an FMU with pythonfmu, on the Table 3.1 plant."
controller:
  type: fmu
  name: "yaw-rate PI with differential braking (build/PiYawRateFmu.fmu)"
  fmu:
    path: build/PiYawRateFmu.fmu          # relative to the working directory
    inputs:                               # the interface's signal: the FMU's variable, its unit
      handwheel_rad: {variable: steer_sw_deg, unit: deg}
      yaw_rate_rad_s: {variable: yaw_rate_deg_s, unit: deg/s}
      ay_mps2: {variable: ay_g, unit: g}
      vx_mps: {variable: speed_kph, unit: km/h}
    outputs:
      brake_lf_nm: {variable: brake_fl_nm, unit: N.m}
      brake_rf_nm: {variable: brake_fr_nm, unit: N.m}
      brake_lr_nm: {variable: brake_rl_nm, unit: N.m}
      brake_rr_nm: {variable: brake_rr_nm, unit: N.m}
      yaw_rate_des_rad_s: {variable: yaw_rate_ref_deg_s, unit: deg/s}
    parameters: {kp_nms_per_rad: 20000, ki_nm_per_rad: 40000, deadband_deg_s: 3.0}
simulation:
  controller_period_s: 0.01             # a 100 Hz ECU
