# Sliding-mode gains as printed in the thesis's Table 4.1. Table 4.1 and Appendix A disagree on
# afs_yaw.gamma2 and dyc_side_slip.gamma2 (swapped); see docs/model.md, thesis errata. The bench
# defaults to Appendix A (the setup file that ran); this set is shipped for comparison.
name: "Table 4.1"
afs_yaw:        {alpha: 2.1, beta: 0.009, gamma1: 1.305, gamma2: 1.01, k1: 0.001, k2: 1.5}     # eqs. 4.22-4.23
afs_side_slip:  {alpha: 1.5, beta: 0.045, gamma: 0.6, k: 0.05}                                 # eqs. 4.16-4.17 (0 < gamma < 1)
dyc_side_slip:  {alpha: 2.1, beta: 1.2, gamma1: 1.305, gamma2: 1.285, k1: 1.6, k2: 1.0}        # eqs. 4.28-4.29
