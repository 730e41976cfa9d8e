# Section 5.2: DLC 200 deg at 120 km/h, AFS w = (0, 1), DYC on; desired side slip = steady state
# (eq. 4.5) vs zero.
extends: ../thesis_ideal.yaml   # the thesis's controller setting, as the table it reproduces
name: "Study: target side slip (section 5.2)"
procedures:
  sis: null
  swd: null
  dlc: null
  studies:
    target_side_slip: {}
