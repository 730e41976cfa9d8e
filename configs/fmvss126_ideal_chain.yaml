# The default bench on the ideal hardware chain: configs/fmvss126.yaml as it was before the ESC's
# hardware (issue 30): the production setting searched on this chain (controllers/ivdc.yaml), the
# ECU reading the plant's truth every 1 ms, the vehicle's brake lag, the AFS's rate and angle limits
# only, the instant tires. For the comparison with the production chain and for the tests of the
# plant and the loop.
#   ivdc-bench run configs/fmvss126_ideal_chain.yaml
extends: fmvss126.yaml
name: "FMVSS 126 homologation on the ideal hardware chain"
controller:
  extends: controllers/ivdc.yaml     # the setting searched on this chain (the default config's is searched on the production chain)
  hardware: hardware/ideal.yaml
vehicle:
  tire:
    relaxation_length_lateral_m: null
    relaxation_length_longitudinal_m: null
