# Sliding-mode gains of the production setting on the production hardware chain
# (../ivdc_production_chain.yaml, which names this file and holds the controller keys searched with
# them and the searches' record), the bench's default since the default config runs that chain.
# Found by `ivdc-bench tune` on the training set only (docs/tuning.md, "The production setting on the
# production hardware chain"); full precision. The exponents and the AFS side-slip law are Appendix A's.
name: "Production actuator on the production hardware chain (tuned by ivdc-bench tune)"
afs_yaw:        {alpha: 0.4712990059447492, beta: 0.07560195725093646, gamma1: 1.305, gamma2: 1.285,
                 k1: 0.0016898848376186465, k2: 0.8165046800974534}                       # eqs. 4.22-4.23
afs_side_slip:  {alpha: 1.5, beta: 0.045, gamma: 0.6, k: 0.05}                             # eqs. 4.16-4.17 (Appendix A)
dyc_side_slip:  {alpha: 2.1, beta: 1.2, gamma1: 1.305, gamma2: 1.01,
                 k1: 0.7106055478728539, k2: 0.25192740681397197}                         # eqs. 4.28-4.29
