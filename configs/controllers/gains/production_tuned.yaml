# A candidate production gain set, made by `ivdc-bench tune` (docs/tuning.md) from Appendix A's
# gains on the production actuator (authority/production.yaml: 10 deg at 300 deg/s):
#   ivdc-bench tune configs/fmvss126.yaml --space configs/tuning/production.yaml --trials 1000 --seed 7 \
#     --set controller.gains=configs/controllers/gains/appendix_a.yaml -o reports/tune/production
# (trial 987 of 1000, full precision: the trial's own values), on the training set only. Its
# controller keys are in ../ivdc_tuned.yaml, which names this file. Not shipped in a config:
# gains/production.yaml stays the ideal chain's until the lead decides.
name: "Production actuator, tuned by ivdc-bench tune (trial 987)"
afs_yaw: {alpha: 1.4805681307020893, beta: 0.023235677754030827, gamma1: 1.305, gamma2: 1.285,
          k1: 0.00010501948464610992, k2: 1.37961480671662}   # eqs. 4.22-4.23
afs_side_slip: {alpha: 1.5, beta: 0.045, gamma: 0.6, k: 0.05}                            # eqs. 4.16-4.17 (Appendix A)
dyc_side_slip: {alpha: 2.1, beta: 1.2, gamma1: 1.305, gamma2: 1.01, k1: 4.166678630113217,
                k2: 2.623692076025704}                                    # eqs. 4.28-4.29
