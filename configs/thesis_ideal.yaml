# The thesis's reproduction setting: the default bench with the AFS authority of the thesis's
# ideal steer-by-wire (configs/controllers/authority/thesis_ideal.yaml). The validation runs of
# docs/model.md (Table 5.1's controlled rows, Table 5.3) compare this to the thesis.
extends: fmvss126.yaml
name: thesis_ideal
description: "FMVSS 126 and the DLC cases with the thesis's ideal steer-by-wire AFS authority (30 deg, 1000 deg/s)"
controller:
  afs:
    extends: controllers/authority/thesis_ideal.yaml
