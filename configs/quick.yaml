# A fast end-to-end config for the tests: one SIS run per direction, two SwD amplitudes in one
# direction, two DLC cases on a shorter record.
extends: fmvss126.yaml
name: "Quick end-to-end check"
description: "PASS/FAIL on a reduced procedure (one SIS run per direction, one SwD series of two amplitudes) for fast tests; its verdict is NOT COMPLIANT, never an FMVSS 126 verdict."
procedures:
  sis:
    runs_per_direction: 1
  swd:
    fixed_amplitudes_deg: [60, 270]
    directions: [ccw]
  dlc:
    cases: [none, afs_dyc]
    end_s: 8.0
simulation:
  verify: false            # fast: no dt/2 reruns (the tests that check the verification turn it on)
