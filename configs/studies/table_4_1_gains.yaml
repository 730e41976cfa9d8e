# The full FMVSS 126 run of the thesis's setting (../thesis_ideal.yaml) with the gains as
# printed in Table 4.1 instead of Appendix A (the two disagree on afs_yaw.gamma2 and
# dyc_side_slip.gamma2; docs/model.md, thesis errata). The path is relative to this file.
extends: ../thesis_ideal.yaml
name: "Study: Table 4.1 gains"
controller:
  gains: ../controllers/gains/table_4_1.yaml
