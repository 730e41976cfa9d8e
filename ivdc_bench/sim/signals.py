"""The one table of recorded signals: name, unit, description.

It drives the recorder of the loop (:mod:`ivdc_bench.sim.loop` writes row
:data:`INDEX` ``[name]`` of the record), the columns of every time series on disk (time
first, SI names with the unit as suffix), the labels of the report and the channels that
``evaluate`` reads from the bench's own time series. A new signal is a row here and a line in
the recorder.
"""

from __future__ import annotations

from typing import NamedTuple


class Signal(NamedTuple):
    name: str          #: column name (SI unit as suffix)
    unit: str          #: SI unit ("-" dimensionless)
    description: str   #: what it is, for tables, plots and docs


SIGNALS = (
    Signal("time_s", "s", "time"),
    Signal("handwheel_rad", "rad", "handwheel angle (driver input)"),
    Signal("road_wheel_rad", "rad",
           "front road-wheel angle of the steering: handwheel / steering ratio + AFS correction"),
    Signal("compliance_steer_rad", "rad", "front wheel angle added by compliance and roll steer"),
    Signal("afs_correction_rad", "rad", "AFS road-wheel correction applied (after the actuator's limits)"),
    Signal("afs_command_rad", "rad", "AFS road-wheel correction commanded by the ECU"),
    Signal("yaw_rate_rad_s", "rad/s", "yaw rate"),
    Signal("yaw_rate_des_rad_s", "rad/s", "desired yaw rate, bounded (eqs. 4.3, 4.6)"),
    Signal("ay_mps2", "m/s^2", "lateral acceleration of the CG: total lateral tire force over mass (on a banked "
           "road it also holds gravity's lateral component)"),
    Signal("ay_sensor_mps2", "m/s^2", "body-fixed lateral accelerometer at the sprung CG (roll-corrupted), "
           "what the ECU and the S7.11 evaluation read"),
    Signal("ax_mps2", "m/s^2", "longitudinal acceleration of the CG: total longitudinal tire force over mass"),
    Signal("vx_mps", "m/s", "longitudinal velocity (body axes)"),
    Signal("vy_mps", "m/s", "lateral velocity (body axes)"),
    Signal("side_slip_rad", "rad", "body side slip angle atan(v_y / v_x)"),
    Signal("side_slip_rate_rad_s", "rad/s", "body side slip rate"),
    Signal("side_slip_des_rad", "rad", "desired side slip, bounded (eqs. 4.5, 4.7)"),
    Signal("side_slip_est_rad", "rad", "side slip estimated by the ECU (complementary filter, or eq. 4.2)"),
    Signal("side_slip_rate_est_rad_s", "rad/s", "side slip rate estimated by the ECU (eq. 4.1, roll-compensated "
           "with the complementary filter)"),
    Signal("chi", "-", "stability index (eq. 4.8)"),
    Signal("rho", "-", "adaptation gain rho(chi) (Fig. 4.5)"),
    Signal("s_yaw", "rad", "sliding surface of the AFS yaw law (eq. 4.22)"),
    Signal("s_side_slip_afs", "rad", "sliding surface of the AFS side-slip law (eq. 4.16)"),
    Signal("s_side_slip_dyc", "rad", "sliding surface of the DYC side-slip law (eq. 4.28)"),
    Signal("m_afs_nm", "N m", "AFS corrective yaw moment rho M_AFS (eq. 4.34)"),
    Signal("m_dyc_nm", "N m", "DYC corrective yaw moment (1 - rho) M_DYC (eq. 4.34), plus a saturated AFS's "
           "shortfall when dyc.afs_residual is on"),
    Signal("delta_yaw_rad", "rad", "road-wheel angle of the yaw law (eq. 4.24)"),
    Signal("delta_side_slip_rad", "rad", "road-wheel angle of the side-slip law (eq. 4.18)"),
    Signal("dyc_active", "-", "DYC engagement in [0, 1]: 0 within the threshold of section 4.4.2, 1 beyond it "
           "(and its fade-in, dyc.engagement_ramp_deg_s)"),
    Signal("brake_reallocated", "-", "1 when the brake allocation's guard acted: the selected wheel would have made "
           "too little or the opposite yaw moment, so the rear wheel of its side got the moment or nothing was braked"),
    Signal("brake_lf_nm", "N m", "brake torque, left front"),
    Signal("brake_rf_nm", "N m", "brake torque, right front"),
    Signal("brake_lr_nm", "N m", "brake torque, left rear"),
    Signal("brake_rr_nm", "N m", "brake torque, right rear"),
    Signal("brake_cmd_lf_nm", "N m", "brake torque commanded by the ECU, left front (before the "
           "hydraulics and the ABS)"),
    Signal("brake_cmd_rf_nm", "N m", "brake torque commanded by the ECU, right front (before the "
           "hydraulics and the ABS)"),
    Signal("brake_cmd_lr_nm", "N m", "brake torque commanded by the ECU, left rear (before the "
           "hydraulics and the ABS)"),
    Signal("brake_cmd_rr_nm", "N m", "brake torque commanded by the ECU, right rear (before the "
           "hydraulics and the ABS)"),
    Signal("wheel_slip_lf", "-", "longitudinal wheel slip (omega R - v) / |v| (the plant's truth), left front"),
    Signal("wheel_slip_rf", "-", "longitudinal wheel slip (omega R - v) / |v| (the plant's truth), right front"),
    Signal("wheel_slip_lr", "-", "longitudinal wheel slip (omega R - v) / |v| (the plant's truth), left rear"),
    Signal("wheel_slip_rr", "-", "longitudinal wheel slip (omega R - v) / |v| (the plant's truth), right rear"),
    Signal("abs_mode_lf", "-", "ABS phase, left front: 0 build (or no ABS), 1 hold, 2 release"),
    Signal("abs_mode_rf", "-", "ABS phase, right front: 0 build (or no ABS), 1 hold, 2 release"),
    Signal("abs_mode_lr", "-", "ABS phase, left rear: 0 build (or no ABS), 1 hold, 2 release"),
    Signal("abs_mode_rr", "-", "ABS phase, right rear: 0 build (or no ABS), 1 hold, 2 release"),
    Signal("handwheel_meas_rad", "rad", "handwheel angle as the ECU reads it (steering-angle sensor, bus latency)"),
    Signal("yaw_rate_meas_rad_s", "rad/s", "yaw rate as the ECU reads it (gyro: filter, scale, bias, noise, "
           "quantisation, bus latency; the ideal chain: the truth)"),
    Signal("ay_meas_mps2", "m/s^2", "lateral acceleration as the ECU reads it (accelerometer at its mounting "
           "position; the ideal chain: ay_sensor_mps2, one ECU period old)"),
    Signal("ax_meas_mps2", "m/s^2", "longitudinal acceleration as the ECU reads it (the ideal chain: ax_mps2)"),
    Signal("vx_est_mps", "m/s", "the ECU's speed estimate: the wheel-speed reference speed (the ideal chain: vx_mps)"),
    Signal("mu_est", "-", "the road friction the ECU assumes (hardware.estimation.mu: the road's, or a stated "
           "constant)"),
    Signal("drive_torque_nm", "N m", "total drive torque"),
    Signal("x_m", "m", "CG position x (ground axes)"),
    Signal("y_m", "m", "CG position y (ground axes)"),
    Signal("heading_rad", "rad", "heading (yaw angle)"),
    Signal("roll_rad", "rad", "roll angle (positive: body leans right)"),
    Signal("fz_lf_n", "N", "vertical load, left front"),
    Signal("fz_rf_n", "N", "vertical load, right front"),
    Signal("fz_lr_n", "N", "vertical load, left rear"),
    Signal("fz_rr_n", "N", "vertical load, right rear"),
    Signal("slip_angle_lf_rad", "rad", "tire slip angle, left front"),
    Signal("slip_angle_rf_rad", "rad", "tire slip angle, right front"),
    Signal("slip_angle_lr_rad", "rad", "tire slip angle, left rear"),
    Signal("slip_angle_rr_rad", "rad", "tire slip angle, right rear"),
    Signal("fy_lf_n", "N", "lateral tire force (wheel frame), left front"),
    Signal("fy_rf_n", "N", "lateral tire force (wheel frame), right front"),
    Signal("fy_lr_n", "N", "lateral tire force (wheel frame), left rear"),
    Signal("fy_rr_n", "N", "lateral tire force (wheel frame), right rear"),
    Signal("fx_lf_n", "N", "longitudinal tire force (wheel frame), left front"),
    Signal("fx_rf_n", "N", "longitudinal tire force (wheel frame), right front"),
    Signal("fx_lr_n", "N", "longitudinal tire force (wheel frame), left rear"),
    Signal("fx_rr_n", "N", "longitudinal tire force (wheel frame), right rear"),
)

#: Column names, time first.
NAMES = tuple(s.name for s in SIGNALS)
#: Row of each recorded signal in the loop's record (time is not recorded: it is the grid).
INDEX = {s.name: k for k, s in enumerate(SIGNALS[1:])}
N_RECORDED = len(SIGNALS) - 1
UNITS = {s.name: s.unit for s in SIGNALS}
DESCRIPTIONS = {s.name: s.description for s in SIGNALS}
