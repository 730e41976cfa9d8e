# The complete reproduction of the thesis in one command: FMVSS 126 (SIS, SwD sweep), the DLC
# cases of Table 5.3, and the five studies (Tables 3.3, 3.4, 4.2, 5.2, section 5.2), all with
# the thesis's controller setting (thesis_ideal.yaml: Appendix A gains, ideal steer-by-wire).
#   ivdc-bench run configs/thesis.yaml
extends: thesis_ideal.yaml
name: "Thesis reproduction (FMVSS 126, DLC, five studies)"
procedures:
  studies:
    steering_ratio: {}
    cornering_stiffness: {}
    afs_weights: {}
    target_side_slip: {}
    afs_distribution: {}
