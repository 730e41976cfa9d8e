# The thesis's reproduction setting: the default bench with the thesis's controller setting
# (configs/controllers/ivdc_thesis.yaml: Appendix A gains, the AFS authority of the thesis's
# ideal steer-by-wire). The validation runs of docs/model.md (Table 5.1's controlled rows,
# Table 5.3) compare this to the thesis.
extends: fmvss126.yaml
name: thesis_ideal
description: "FMVSS 126 and the DLC cases with the thesis's controller setting: Appendix A gains, ideal steer-by-wire AFS (30 deg, 1000 deg/s)"
controller: controllers/ivdc_thesis.yaml
