# Table 3.3: steady-state steering ratio, constant 160 deg and 2 deg/s ramp, at 120 and 40 km/h.
#   ivdc-bench run configs/studies/steering_ratio.yaml
extends: ../thesis_ideal.yaml   # the thesis's controller setting, as the table it reproduces
name: "Study: steering ratio (Table 3.3)"
procedures:
  sis: null
  swd: null
  dlc: null
  studies:
    steering_ratio: {}     # the four runs of Table 3.3 (defaults)
