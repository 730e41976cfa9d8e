# Table 4.2: SwD 600 deg at 120 km/h held, AFS weight w1 = 0.0 .. 1.0 (w2 = 1 - w1), plus the
# uncontrolled reference row.
extends: ../thesis_ideal.yaml   # the thesis's controller setting, as the table it reproduces
name: "Study: AFS weight sweep (Table 4.2)"
procedures:
  sis: null
  swd: null
  dlc: null
  studies:
    afs_weights: {}
