# The thesis's integrated vehicle dynamics controller (chapter 4). The gains live in gains/;
# the bicycle model below is the controller's belief about the car (Appendix A), not the plant.
name: "IVDC (thesis chapter 4): AFS (ITSM side slip + NFTSM yaw) + DYC (NFTSM side slip)"
enabled: true
mode: actuate          # actuate | observe (compute everything, actuate nothing: the thesis's reference rows)
gains: gains/appendix_a.yaml   # the setup file the thesis actually ran (Appendix A); gains/table_4_1.yaml is the other set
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
afs:
  enabled: true
  distribution: fixed      # fixed (eq. 4.36 with the weights) | variable (eq. 5.2, w = (1 - chi, chi))
  weight_yaw: 0.9          # w1, section 4.7.3
  weight_side_slip: 0.1    # w2
  max_angle_deg: 30.0      # AFS authority: largest corrective road-wheel angle (steer-by-wire assumption of the thesis; state it in the report)
  max_rate_deg_s: 300.0    # AFS authority: largest corrective road-wheel rate
dyc:
  enabled: true
  yaw_rate_threshold_deg_s: 5.0   # section 4.4.2: DYC acts only when | |r| - |r_des| | > 5 deg/s
  max_brake_torque_nm: 2000       # per wheel command limit
sign_function: exp      # sgn | sat | exp  (eq. 4.35)
sign_function_b: 100    # section 4.7.1
target_side_slip: steady_state   # steady_state (eq. 4.5) | zero (section 5.2 case 2)
rho:                    # adaptation gain rho(chi) of Fig. 4.5 (the thesis gives only the figure): piecewise linear
  chi: [0.0, 0.6, 1.0]  # our reading of Fig. 4.5: AFS only well inside the stable region, blend to DYC only at the boundary
  rho: [1.0, 1.0, 0.0]
rho_override: null      # null, or a constant in [0, 1] (section 5.4 sets rho = 1 for AFS-only and 0 for DYC-only)
