# The bare car: no controller at all. The uncontrolled plant fails FMVSS 126 (it spins at the
# largest SwD amplitudes, docs/model.md, calibration checks); the DLC is not run.
extends: ../fmvss126.yaml
name: "Study: no controller (the uncontrolled car fails FMVSS 126)"
controller: {enabled: false}
procedures:
  dlc: {enabled: false}
