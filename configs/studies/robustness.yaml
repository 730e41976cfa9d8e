# Monte-Carlo robustness of the FMVSS 126 verdict: plant variants (road mu, payload, tire
# cornering stiffness and peak friction, CG height), the controller at its nominal parameters.
# Each sample: its own SIS -> A, then the whole controlled SwD series both ways. Seeded.
#   ivdc-bench run configs/studies/robustness.yaml
extends: ../fmvss126.yaml
name: "Study: robustness of the FMVSS 126 verdict (Monte Carlo)"
procedures:
  sis: {enabled: false}    # settings (speed, ramp) used per sample; not run on the nominal car
  swd: {enabled: false}
  dlc: null
  robustness:
    samples: 40
    seed: 2026
    mu: [0.7, 1.0]                     # dry asphalt range around the regulation's high-mu surface
    payload_kg: [0, 250]               # S6.3: up to 168 kg of driver and instruments; beyond it too
    cornering_stiffness_scale: [0.8, 1.2]
    peak_friction_scale: [0.8, 1.2]
    cg_height_offset_m: [-0.05, 0.05]
    directions: [ccw, cw]
    sis_runs_per_direction: 1
    confidence: 0.95
