# ISO 7401 lateral transient response (open loop): the step input and the frequency response by a
# triangular pulse, with the controller and without it, beside the plant's linear bicycle.
#   ivdc-bench run configs/iso7401.yaml
# The standard's numbers where it gives one (ivdc_bench/regulation/iso7401.py says which); the
# rest is ours (docs/iso7401.md). Paths are relative to this file.
extends: fmvss126.yaml
name: "ISO 7401 lateral transient response: step and pulse, controller on and off"
description: >-
  Open-loop step and triangular-pulse steer at 80 km/h held, both directions, with the IVDC and
  without it; response times, peak response times, overshoots, gain and phase at 1 Hz, bandwidth,
  each beside the linear bicycle's for the same handwheel.
procedures:
  sis: null
  swd: null
  dlc: null
  iso7401:
    enabled: true
    speed_kph: 80                   # ISO 7401: 80 km/h (100 km/h and more optional)
    lateral_acceleration_g: 0.4079  # ISO 7401: 4 m/s^2 steady state; sets the step's handwheel on the linear bicycle
    vehicles: [controlled, uncontrolled]
    directions: [ccw, cw]           # left and right
    step:
      enabled: true
      amplitude_deg: null           # null = sized for lateral_acceleration_g
      ramp_s: 0.2                   # our choice: a steering robot's fast step (0 to 100 % in 0.2 s)
      settle_s: 1.0                 # our choice: straight ahead before the step
      hold_s: 4.0                   # our choice: the response settles in about 1 s
      steady_s: 1.0                 # our choice: the steady state is the mean over the last 1 s
    frequency_response:
      enabled: true
      input: pulse                  # ISO 7401 clause 13 (pulse); random: clause 12
      amplitude_deg: null           # null = the step's handwheel as the pulse's peak
      pulse_s: 0.4                  # ISO 7401: a 0.3 s to 0.5 s triangular pulse
      settle_s: 1.0                 # our choice
      record_s: 8.0                 # our choice: the response has decayed well before
      max_frequency_hz: 3.0         # our choice (the standard asks for at least 2 Hz)
      frequency_step_hz: 0.05       # our choice
simulation:
  verify: true                      # every ISO 7401 run again at dt/2
