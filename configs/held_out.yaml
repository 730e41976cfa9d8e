# Held-out validation: what no tuning of the shipped controller settings saw.
#   ivdc-bench run configs/held_out.yaml
# The production gains and the bench's regularisation of the laws were searched on the training
# set only (`ivdc-bench tune`; each setting's `tuning` record lists its training set: the SIS and
# the SwD series of the nominal car at 80 km/h on mu 0.9 at dt and dt/2, the counter-clockwise one
# for the ideal chain's settings, both for the production chain's). This run judges the same controller where it
# was not tuned: the FMVSS 126 procedure at entry 78 and 82 km/h, on mu 0.8 and 1.0 and with
# 150 kg of payload (docs/model.md, validation), the thesis's double lane changes (Table 5.3) and
# the closed-loop ISO 3888-2 ladders. Its figures are the evidence the README quotes.
extends: iso3888_2.yaml
name: "Held-out validation: FMVSS 126 variants, thesis DLC cases, ISO 3888-2"
description: >-
  The shipped controller on conditions its tuning never saw: the FMVSS 126 procedure at other entry
  speeds, roads and loads, the thesis's double lane changes and the ISO 3888-2 obstacle avoidance.
procedures:
  dlc: {enabled: true}
  held_out:
    enabled: true          # variants: entry 78 / 82 km/h (S7.9's tolerance), mu 0.8 / 1.0, +150 kg (the defaults)
