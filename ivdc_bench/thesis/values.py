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
    ("afs_dyc_beats_none_on_side_slip",
     "AFS+DYC keeps the side slip far closer to its target than no control (5.47 vs 63.76 deg)."),
)

#: Table 3.3: steady-state steering ratio of the modified CarSim vehicle.
TABLE_3_3 = [
    {"test": 1, "setting": "constant 160 deg", "speed_kph": 120, "steering_ratio": 18.1},
    {"test": 2, "setting": "constant 160 deg", "speed_kph": 40, "steering_ratio": 18.3},
    {"test": 3, "setting": "ramp 2 deg/s", "speed_kph": 120, "steering_ratio": 18.6},
    {"test": 4, "setting": "ramp 2 deg/s", "speed_kph": 40, "steering_ratio": 18.7},
]

#: Table 3.4: yaw-rate RMSE of the bicycle reference with four cornering-stiffness sets
#: (SIS 2 deg/s at 120 km/h). The thesis's order: static, directly calculated, literature, mean.
TABLE_3_4 = [
    {"test": 1, "set": "static", "cf_n_per_rad": 54030, "cr_n_per_rad": 38411, "rmse_yaw_rate_deg_s": 4.2726},
    {"test": 2, "set": "live", "cf_n_per_rad": None, "cr_n_per_rad": None, "rmse_yaw_rate_deg_s": None,
     "note": "simulation failed (singularity)"},
    {"test": 3, "set": "literature", "cf_n_per_rad": 40000, "cr_n_per_rad": 40000, "rmse_yaw_rate_deg_s": 0.675},
    {"test": 4, "set": "mean", "cf_n_per_rad": 30697, "cr_n_per_rad": 30436, "rmse_yaw_rate_deg_s": 0.9048},
]

_T42_COLS = ("rmse_yaw_rate_deg_s", "rmse_side_slip_deg", "rmse_side_slip_estimator_deg",
             "rmse_side_slip_rate_estimator_deg_s", "mean_speed_kph", "max_abs_ay_g")
_T42 = [
    (None, 12.0982, 7.458, 0.2361, 0.2076, 118.709, 0.8171),
    (0.0, 4.4304, 5.1617, 0.0379, 0.1208, 119.9053, 0.7551),
    (0.1, 3.3174, 5.1670, 0.0386, 0.4281, 119.9113, 0.7625),
    (0.2, 2.3405, 5.3615, 0.0179, 0.0789, 119.9156, 0.754),
    (0.3, 1.7814, 5.5109, 0.0127, 0.1644, 119.9173, 0.7451),
    (0.4, 1.5937, 5.5941, 0.0096, 0.4415, 119.9183, 0.7403),
    (0.5, 1.4562, 5.6291, 0.0083, 0.3121, 119.9187, 0.7359),
    (0.6, 1.3937, 5.6525, 0.0092, 0.5124, 119.919, 0.7334),
    (0.7, 1.2860, 5.6612, 0.0085, 0.4245, 119.9192, 0.7227),
    (0.8, 1.2272, 5.6698, 0.0098, 0.4219, 119.9193, 0.7142),
    (0.9, 1.1752, 5.6784, 0.0090, 0.3970, 119.9194, 0.7061),
    (1.0, 1.1296, 5.6962, 0.01100, 0.4887, 119.9195, 0.6944),
]
#: Table 4.2: SwD 600 deg at 120 km/h held, AFS weights (w1 yaw, w2 = 1 - w1 side slip).
TABLE_4_2 = [{"weight_yaw": w,
              "afs_coefficients": "Reference (no controller)" if w is None else f"{w:.1f}, {1 - w:.1f}",
              **dict(zip(_T42_COLS, vals))} for w, *vals in _T42]

#: Table 5.2: DLC 200 deg at 120 km/h, DYC off: fixed (0.9, 0.1) vs variable (1 - chi, chi).
TABLE_5_2 = [
    {"case": "fixed", "afs_setting": "0.9, 0.1", "rmse_yaw_rate_deg_s": 0.3550, "rmse_side_slip_deg": 5.0024,
     "rmse_side_slip_estimator_deg": 0.7604, "rmse_side_slip_rate_estimator_deg_s": 0.5415,
     "mean_speed_kph": 119.9425, "max_abs_ay_g": 0.6891},
    {"case": "variable", "afs_setting": "1-chi, chi", "rmse_yaw_rate_deg_s": 2.9177, "rmse_side_slip_deg": 5.3493,
     "rmse_side_slip_estimator_deg": 0.9352, "rmse_side_slip_rate_estimator_deg_s": 5.9368,
     "mean_speed_kph": 119.9425, "max_abs_ay_g": 0.7814},
]

#: Section 5.2: DLC 200 deg, AFS w = (0, 1), DYC on; desired side slip steady state vs zero.
#: The thesis gives no table, only the peak lateral displacements in the text.
SECTION_5_2 = [
    {"case": "reference", "outcome": "spin-out", "peak_lateral_position_m": None},
    {"case": "steady_state", "outcome": "ok", "peak_lateral_position_m": 20.0, "note": "almost 20 m"},
    {"case": "zero", "outcome": "ok", "peak_lateral_position_m": 0.4},
]
