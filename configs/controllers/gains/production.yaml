# Sliding-mode gains tuned for the production AFS actuator (authority/production.yaml: 10 deg
# at 300 deg/s) on the ideal hardware chain, with the continuous (boundary-layer) laws
# (gains/production_chain.yaml: the default config's, on the production chain). Found by
#   python scripts/tune_production_gains.py --space production --trials 400 --seed 7 \
#     --set controller.sliding_law=boundary_layer
# (trial 216, three significant digits), on the training set only (the SIS and the
# counter-clockwise FMVSS 126 series of the nominal car, the same series DYC-only and a training
# double lane change; ../ivdc.yaml's `tuning` says which runs). Feasible: every run passes, the
# whole-window yaw rate within 1.05 of the controller's bound (eq. 4.6), no chatter, converged at
# dt/2; among those the smallest worst whole-window ratio plus 0.05 times the intervention (the
# AFS angle time and the brake torque time relative to the starting setting's, an absolute
# effort, not a share of it). No thesis number was a target. The exponents and the AFS side-slip
# law are Appendix A's; the controller keys tuned with these gains are in ../ivdc.yaml.
name: "Production actuator (tuned by scripts/tune_production_gains.py)"
afs_yaw:        {alpha: 1.63, beta: 0.0862, gamma1: 1.305, gamma2: 1.285, k1: 0.000267, k2: 4.16}  # eqs. 4.22-4.23
afs_side_slip:  {alpha: 1.5, beta: 0.045, gamma: 0.6, k: 0.05}                                   # eqs. 4.16-4.17 (Appendix A)
dyc_side_slip:  {alpha: 2.1, beta: 1.2, gamma1: 1.305, gamma2: 1.01, k1: 4.56, k2: 1.28}         # eqs. 4.28-4.29
