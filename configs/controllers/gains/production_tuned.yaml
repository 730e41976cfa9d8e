# A candidate production gain set, made by `ivdc-bench tune` (docs/tuning.md) from Appendix A's
# gains on the production actuator (authority/production.yaml: 10 deg at 300 deg/s):
#   ivdc-bench tune configs/fmvss126.yaml --space configs/tuning/production.yaml --trials 1000 --seed 7 \
#     --set controller.gains=configs/controllers/gains/appendix_a.yaml -o reports/tune/production
# (trial 973 of 1000, full precision: the trial's own values), on the training set only. Its
# controller keys are in ../ivdc_tuned.yaml, which names this file. Not the shipped default:
# gains/production.yaml stays until the lead decides.
name: "Production actuator, tuned by ivdc-bench tune (trial 973)"
afs_yaw: {alpha: 2.0500062488754462, beta: 0.02156044166718155, gamma1: 1.305, gamma2: 1.285, k1: 0.0006446187712931715,
  k2: 1.037610495334258}                                                                        # eqs. 4.22-4.23
afs_side_slip: {alpha: 1.5, beta: 0.045, gamma: 0.6, k: 0.05}                                   # eqs. 4.16-4.17 (Appendix A)
dyc_side_slip: {alpha: 2.1, beta: 1.2, gamma1: 1.305, gamma2: 1.01, k1: 4.191815721082574, k2: 2.351447266892131}  # eqs. 4.28-4.29
