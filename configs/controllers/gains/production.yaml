# Sliding-mode gains tuned for the production AFS actuator (authority/production.yaml: 10 deg
# at 300 deg/s), the bench's default. Found by `python scripts/tune_production_gains.py
# --samples 40 --seed 7` (candidate 17, values rounded to three digits): every run of the
# FMVSS 126 sine-with-dwell series passes, halving the step moves no verdict quantity by more
# than 1 %, and, smallest of the candidates, the worst peak yaw rate over the controller's own
# bound (eq. 4.6) plus a tenth of the intervention (brake torque time and AFS angle time
# relative to the Appendix A set's). No thesis number was a target. The exponents and the
# AFS side-slip law are Appendix A's; the controller keys tuned with these gains are in
# ../ivdc.yaml.
name: "Production actuator (tuned by scripts/tune_production_gains.py)"
afs_yaw:        {alpha: 4.95, beta: 0.0025, gamma1: 1.305, gamma2: 1.285, k1: 0.0007, k2: 1.29}   # eqs. 4.22-4.23
afs_side_slip:  {alpha: 1.5, beta: 0.045, gamma: 0.6, k: 0.05}                                 # eqs. 4.16-4.17 (Appendix A)
dyc_side_slip:  {alpha: 2.1, beta: 1.2, gamma1: 1.305, gamma2: 1.01, k1: 4.36, k2: 0.535}      # eqs. 4.28-4.29
