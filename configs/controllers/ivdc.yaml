# The thesis's integrated vehicle dynamics controller (chapter 4) with a production AFS
# actuator and the gain set tuned for it on the ideal hardware chain (the ECU reading the plant's
# truth every 1 ms): configs/fmvss126_ideal_chain.yaml runs it. The default config runs the
# production hardware chain and ivdc_production_chain.yaml, this file with the gains and keys
# searched on that chain. The gains live in gains/; the bicycle model below is the controller's
# belief about the car (Appendix A), not the plant. ivdc_thesis.yaml is the thesis's own setting
# (Appendix A gains, ideal steer-by-wire) for the reproduction.
name: "IVDC (thesis chapter 4), production actuator: AFS (ITSM side slip + NFTSM yaw) + DYC (NFTSM side slip)"
enabled: true
mode: actuate          # actuate | observe (compute everything, actuate nothing: the thesis's reference rows)
gains: gains/production.yaml   # tuned for the production actuator (scripts/tune_production_gains.py); gains/appendix_a.yaml is the setup file the thesis ran
model:                 # the controller's own bicycle model: what the ECU believes, not the plant
  mass_kg: 1300        # Appendix A m_u
  lf_m: 1.2247         # Appendix A
  lr_m: 1.4373         # Appendix A
  track_m: 1.4376      # Appendix A d
  yaw_inertia_kgm2: 1808.8  # Appendix A
  wheel_radius_m: 0.285     # Appendix A
  cornering_stiffness_front_n_per_rad: 40000  # Appendix A Cf_avg (each tire)
  cornering_stiffness_rear_n_per_rad: 40000   # Appendix A Cr_avg (each tire)
  steering_ratio: 18.4      # Table 3.3 / Appendix A (1/18.4)
  understeer_gradient_deg_per_g: vehicle   # the reference's (eqs. 4.3, 4.5): vehicle (the plant's, closed form; 1.95 deg/g for the default car) | bicycle (eq. 4.4 of this model: 0.73 deg/g, the thesis's) | a number
afs:
  extends: authority/production.yaml   # the AFS authority (angle, rate): production | thesis_ideal
  enabled: true
  distribution: fixed      # fixed (eq. 4.36 with the weights) | variable (eq. 5.2, w = (1 - chi, chi))
  weight_yaw: 0.9          # w1, section 4.7.3
  weight_side_slip: 0.1    # w2
  deadband_deg_s: 5.0      # our choice: understeer deadband, the DYC's threshold of section 4.4.2; keeps the AFS out of the SIS fit window (0.1-0.375 g) so A with the controller on is the car's (the thesis has none)
  engagement_ramp_deg_s: 0.847 # tuned with the gains: the AFS fades in over this much oversteer and past the deadband (no switch to chatter)
  oversteer_deadband_deg_s: 0.0  # every oversteer corrected: the ideal chain's sensors have no offsets (ivdc_production_chain.yaml: 0.5)
  anti_windup: true        # our choice: integrators hold while the AFS is saturated (angle, rate), the brakes at their cap, or the AFS idle (the thesis has none)
dyc:
  enabled: true
  yaw_rate_threshold_deg_s: 4.74  # tuned with the gains; section 4.4.2 (the thesis: 5 deg/s): DYC acts only when | |r| - |r_des| | exceeds it
  engagement_ramp_deg_s: 9.96     # tuned with the gains: the DYC's yaw moment fades in over this much past the threshold (no switch to chatter)
  afs_residual: true              # tuned with the gains: the brakes take the yaw moment a saturated AFS cannot make (not in the thesis)
  max_brake_torque_nm: 2000       # per wheel command limit
  wheel_selection: moment_sign    # moment_sign (corrected) | appendix_c (the thesis's dfbrk: side from the steer sign)
  front_lever: corrected          # corrected (each front wheel's own arm) | thesis (eqs. 4.32-4.33 for both)
sliding_law: boundary_layer   # boundary_layer (continuous laws, widths below) | thesis (eq. 4.35's sign substitute below; chatters)
boundary_layer:         # tuned with the gains (docs/model.md, the boundary-layer law): sgn -> sat(x / width), odd powers below one linear inside their width
  yaw_rate_error_deg_s: 2.42           # AFS yaw NFTSM, the rate term's |psi_err_dot| (eq. 4.23)
  yaw_surface_deg: 1.07                # AFS yaw NFTSM, f(s_psi)
  side_slip_error_deg: 0.731           # AFS ITSM, sig(beta_err, gamma) (eqs. 4.16-4.17)
  side_slip_surface_deg: 3.98          # AFS ITSM, f(s_beta1)
  dyc_side_slip_rate_error_deg_s: 2.47 # DYC NFTSM, the rate term's |beta_err_dot| (eq. 4.29)
  dyc_surface_deg: 0.718               # DYC NFTSM, f(s_beta2)
sign_function: exp      # sgn | sat | exp  (eq. 4.35)
sign_function_b: 100    # section 4.7.1
target_side_slip: zero   # tuned with the gains: zero (section 5.2 case 2) | steady_state (eq. 4.5, the thesis's default)
rho:                    # adaptation gain rho(chi) of Fig. 4.5 (the thesis gives only the figure): piecewise linear
  chi: [0.0, 0.615, 1.0]  # tuned with the gains (the knee; our reading of Fig. 4.5's shape): AFS only well inside the stable region, blend to DYC only at the boundary
  rho: [1.0, 1.0, 0.0]
rho_override: null      # null, or a constant in [0, 1] (section 5.4 sets rho = 1 for AFS-only and 0 for DYC-only)
side_slip_estimator:    # our choice (docs/model.md, estimator): the thesis's pure integral (eqs. 4.1-4.2) drifts without bound in a long turn
  method: complementary # complementary (bounded: roll-compensated kinematic integral + steady-state bicycle) | integral (eqs. 4.1-4.2, the thesis's)
  time_constant_s: 0.4  # tau of the blend in steady driving: a 5 % bank at 80 km/h leaves about 0.6 deg
  transient_rate_deg_s: 3.0   # tau lengthens while the side slip moves faster (1 + (beta_dot / 3 deg/s)^2, at most 20x): the kinematics carry the SwD and a spin
  roll_gradient_deg_per_g: vehicle   # the roll compensation's: vehicle (closed form, 3.73 deg/g for the default car) | a number
yaw_rate_target_filter_s: 0.094  # tuned with the gains: first-order filter on the desired yaw rate [s] (the reference's lag); 0 = none, as the thesis
side_slip_target_filter_s: 0.121 # tuned with the gains: first-order filter on the desired side slip [s]; 0 = none, as the thesis
stability_index_filter_s: 0.00606  # tuned with the gains: first-order filter on chi before it schedules rho [s]; 0 = none, as the thesis
tuning:
  summary: >-
    The sliding-mode gains, the regularisation of the laws (boundary-layer widths, fade-ins, the
    filters) and the keys tuned with them were searched for the production AFS actuator on the
    regulation and the intervention only: the smallest worst whole-window yaw rate over the eq. 4.6
    bound plus 0.05 times the intervention, among the settings that pass every run, stay within 1.05
    of the bound over the whole window, do not chatter (below 5 %) and converge at dt/2. No thesis
    number was a target.
  command: >-
    python scripts/tune_production_gains.py --space production --trials 400 --seed 7
    --set controller.sliding_law=boundary_layer
  training_set:
    - "SIS, controller on, at 80 km/h on mu 0.9 (A of each trial)"
    - "FMVSS 126 SwD series, counter-clockwise, controlled, 80 km/h, mu 0.9, 1300 kg, at dt and dt/2"
    - "the same series with the DYC alone (chatter and convergence)"
    - "a training double lane change, 400 deg at 100 km/h on mu 0.9, DYC-only and AFS+DYC (chatter and convergence)"
  conditions: {speed_kph: 80, mu: 0.9, mass_kg: 1300}
