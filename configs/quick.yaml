# A fast end-to-end config for the tests: one SIS run per direction, two SwD amplitudes in one
# direction, two DLC cases on a shorter record.
extends: fmvss126.yaml
name: "Quick end-to-end check"
description: "Reduced FMVSS 126 run for fast tests; not a homologation verdict."
procedures:
  sis:
    runs_per_direction: 1
  swd:
    fixed_amplitudes_deg: [60, 270]
    directions: [ccw]
  dlc:
    cases: [none, afs_dyc]
    end_s: 8.0
