# The ESC's hardware chain against the ideal one, side by side: the same controlled sine with dwell
# at 270 deg (both directions) on the production chain of the default config (sensors, 10 ms ECU,
# bus latency, wheel-speed reference speed, brake hydraulics with ABS, AFS motor, tire relaxation)
# and on the ideal chain (the thesis's bench). The report's study section shows the runs' yaw rate,
# brake torques (delivered and commanded) and AFS correction per run; the explorer overlays any two.
#   ivdc-bench run configs/hardware_chains.yaml
extends: fmvss126.yaml
name: "Hardware chains: ideal vs production on the same sine with dwell"
description: "The controlled 270 deg SwD with the production hardware chain and with the ideal one (the thesis's bench)."
procedures:
  sis: {enabled: false}
  swd: {enabled: false}
  dlc: null
  studies:
    hardware_chains:
      amplitude_deg: 270
      directions: [ccw, cw]
      a_deg: 30.3            # A of the default car with the production chain (configs/fmvss126.yaml's SIS, ESC on)
      ideal_controller_period_s: 0.001
simulation:
  verify: false
