# Table 3.4: the bicycle reference (eq. 4.3) with four cornering-stiffness sets vs the plant's yaw
# rate, SIS at 2 deg/s and 120 km/h.
extends: ../fmvss126.yaml
name: "Study: cornering-stiffness sets (Table 3.4)"
procedures:
  sis: null
  swd: null
  dlc: null
  studies:
    cornering_stiffness: {}
