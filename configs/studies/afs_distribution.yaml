# Table 5.2: DLC 200 deg at 120 km/h, DYC off; fixed AFS weights (0.9, 0.1) vs the stability-index
# blend (1 - chi, chi) of eq. 5.2.
extends: ../thesis_ideal.yaml   # the thesis's controller setting, as the table it reproduces
name: "Study: fixed vs variable AFS distribution (Table 5.2)"
procedures:
  sis: null
  swd: null
  dlc: null
  studies:
    afs_distribution: {}
