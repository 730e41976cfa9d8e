# Table 4.2: SwD 600 deg at 120 km/h held, AFS weight w1 = 0.0 .. 1.0 (w2 = 1 - w1), plus the
# uncontrolled reference row.
extends: ../fmvss126.yaml
name: "Study: AFS weight sweep (Table 4.2)"
procedures:
  sis: null
  swd: null
  dlc: null
  studies:
    afs_weights: {}
