# The four double-lane-change cases of Table 5.3 only (thesis section 5.4): no SIS, no SwD.
extends: fmvss126.yaml
name: "Thesis DLC cases (Table 5.3): none, AFS, DYC, AFS+DYC"
description: "Open-loop DLC, 600 deg at 120 km/h held, mu 0.85 (thesis section 5.4)."
procedures:
  sis: {enabled: false}
  swd: {enabled: false}
