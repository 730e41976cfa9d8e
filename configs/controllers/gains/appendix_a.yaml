# Sliding-mode gains of the MATLAB setup file the thesis actually ran (Appendix A, Figure A.1).
# Appendix A and Table 4.1 disagree on the two gamma2 exponents; this is the set that ran and the
# bench's default (docs/model.md, thesis errata). gains/table_4_1.yaml is the published table.
name: "Appendix A (the setup file the thesis ran)"
afs_yaw:        {alpha: 2.1, beta: 0.009, gamma1: 1.305, gamma2: 1.285, k1: 0.001, k2: 1.5}    # eqs. 4.22-4.23
afs_side_slip:  {alpha: 1.5, beta: 0.045, gamma: 0.6, k: 0.05}                                 # eqs. 4.16-4.17 (0 < gamma < 1)
dyc_side_slip:  {alpha: 2.1, beta: 1.2, gamma1: 1.305, gamma2: 1.01, k1: 1.6, k2: 1.0}         # eqs. 4.28-4.29
