# Table 3.4: the bicycle reference (eq. 4.3) with four cornering-stiffness sets vs the plant's yaw
# rate, SIS at 2 deg/s and 120 km/h.
extends: ../thesis_ideal.yaml   # the thesis's controller setting, as the table it reproduces
name: "Study: cornering-stiffness sets (Table 3.4)"
procedures:
  sis: null
  swd: null
  dlc: null
  studies:
    cornering_stiffness: {}
