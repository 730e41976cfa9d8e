"""The thesis's published numbers, shown beside ours in the report (never used to tune).

W. Jung, *Development of an Electronic Stability Control for Improved Vehicle Handling using
Co-Simulation*, MASc thesis, University of Windsor, 2020. CarSim D-class SUV modified to
Table 3.1, co-simulated with Simulink. Units as the thesis prints them (deg, deg/s, m, %,
km/h, g).
"""

#: Section 5.1.1 / Fig. 5.1: A from a single SIS run, first crossing of 0.3 g at t = 2.236 s.
SIS_A_DEG = 30.18
SIS_METHOD = "single run, handwheel angle at the first crossing of 0.3 g (80 km/h, mu 0.9)"

#: Table 5.1: SwD results (the thesis ran 1.5A = 45.27 deg and 270 deg only).
TABLE_5_1 = [
    {"test": 1, "amplitude_deg": 45.27, "ivdc": "Not equipped", "peak_yaw_rate_deg_s": -14.1288,
     "yaw_rate_cos_1_deg_s": -0.0536, "yaw_rate_cos_175_deg_s": -0.0257, "displacement_m": 1.092,
     "ratio_1_pct": 0.3794, "ratio_175_pct": 0.1819},
    {"test": 2, "amplitude_deg": 45.27, "ivdc": "Equipped", "peak_yaw_rate_deg_s": -16.2166,
     "yaw_rate_cos_1_deg_s": 0.0051, "yaw_rate_cos_175_deg_s": 0.0045, "displacement_m": 1.533,
     "ratio_1_pct": 0.0314, "ratio_175_pct": 0.0277},
    {"test": 3, "amplitude_deg": 270.0, "ivdc": "Not equipped", "peak_yaw_rate_deg_s": -64.6661,
     "yaw_rate_cos_1_deg_s": -63.597, "yaw_rate_cos_175_deg_s": -46.1061, "displacement_m": 3.072,
     "ratio_1_pct": 98.35, "ratio_175_pct": 71.30},
    {"test": 4, "amplitude_deg": 270.0, "ivdc": "Equipped", "peak_yaw_rate_deg_s": -19.4040,
     "yaw_rate_cos_1_deg_s": -0.019, "yaw_rate_cos_175_deg_s": -0.0188, "displacement_m": 2.313,
     "ratio_1_pct": 0.0979, "ratio_175_pct": 0.09689},
]

#: Table 5.3: DLC 600 deg, 120 km/h held, mu 0.85.
TABLE_5_3 = [
    {"case": "none", "afs_dyc": "None", "rmse_yaw_rate_deg_s": 1648.5, "rmse_side_slip_deg": 63.7609,
     "rmse_side_slip_estimator_deg": 36.8698, "rmse_side_slip_rate_estimator_deg_s": 94.8323,
     "mean_speed_kph": 73.1863, "max_abs_ay_g": 0.7663},
    {"case": "afs", "afs_dyc": "AFS", "rmse_yaw_rate_deg_s": 1.5655, "rmse_side_slip_deg": 5.4757,
     "rmse_side_slip_estimator_deg": 0.8065, "rmse_side_slip_rate_estimator_deg_s": 5.5219,
     "mean_speed_kph": 119.9489, "max_abs_ay_g": 0.7454},
    {"case": "dyc", "afs_dyc": "DYC", "rmse_yaw_rate_deg_s": 10.6688, "rmse_side_slip_deg": 6.2157,
     "rmse_side_slip_estimator_deg": 21.0674, "rmse_side_slip_rate_estimator_deg_s": 3.0025,
     "mean_speed_kph": 111.5858, "max_abs_ay_g": 0.7908},
    {"case": "afs_dyc", "afs_dyc": "AFS, DYC", "rmse_yaw_rate_deg_s": 1.5609, "rmse_side_slip_deg": 5.4740,
     "rmse_side_slip_estimator_deg": 1.0067, "rmse_side_slip_rate_estimator_deg_s": 6.2456,
     "mean_speed_kph": 119.9489, "max_abs_ay_g": 0.7491},
]

#: The thesis's findings on the DLC cases (section 5.4), checked on our plant by the report.
DLC_FINDINGS = (
    ("none_spins", "Without a controller the car spins out (section 5.4, Table 5.3 row 0)."),
    ("all_stabilize", "AFS, DYC and AFS+DYC each keep the car out of a spin."),
    ("afs_beats_dyc_on_yaw", "AFS tracks the desired yaw rate better than DYC alone (1.57 vs 10.67 deg/s)."),
    ("afs_dyc_beats_dyc_on_yaw", "AFS+DYC tracks the desired yaw rate better than DYC alone (1.56 vs 10.67 deg/s)."),
    ("dyc_costs_speed", "DYC alone costs speed: the lowest mean speed of the controlled cases (111.6 vs 119.9 km/h)."),
    ("afs_dyc_beats_none_on_side_slip", "AFS+DYC keeps the side slip far closer to its target than no control (5.47 vs 63.76 deg)."),
)
