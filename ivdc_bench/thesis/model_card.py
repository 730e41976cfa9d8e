"""The model card: every plant parameter, its value and where it comes from.

Sources are "Table 3.1" (and other thesis places) or "our choice" with the reason, the same as
the comments of ``configs/vehicles/thesis_table31.yaml``. A value that differs from that file's
is marked as set by the run's configuration, so the card never claims a thesis source for a
value a study changed.
"""

from __future__ import annotations

from ..regulation.rules import GVWR_LIMIT_KG

#: key -> (shipped default value, source)
VEHICLE_SOURCES = {
    "mass_kg": (1300, "Table 3.1 / Appendix A: total vehicle mass"),
    "sprung_mass_kg": (1150, "our choice: Table 3.1 gives no sprung/unsprung split; 4 x 37.5 kg unsprung"),
    "lf_m": (1.2247, "Table 3.1"),
    "lr_m": (1.4373, "Table 3.1"),
    "track_m": (1.4376, "Appendix A (Table 3.1 rounds to 1.437)"),
    "cg_height_m": (0.445, "Table 3.1"),
    "roll_axis_height_m": (0.12, "our choice: roll axis under the CG (not in the thesis)"),
    "roll_inertia_kgm2": (346.7, "Table 3.1"),
    "yaw_inertia_kgm2": (1808.8, "Table 3.1"),
    "roll_yaw_product_kgm2": (0.0, "our choice: I_xz not given; symmetric sprung mass"),
    "roll_stiffness_nm_per_rad": (60000, "our choice: a mid-size car's, a roll gradient of 3.7 deg/g"),
    "roll_damping_nms_per_rad": (4000, "our choice: roll damping ratio about 0.4"),
    "roll_stiffness_front_fraction": (0.45, "our choice: rear-biased load transfer, the rear axle saturates first "
                                            "(docs/model.md, load transfer)"),
    "wheel_radius_m": (0.285, "Table 3.1"),
    "wheel_inertia_kgm2": (1.1, "our choice: wheel, tire and half shaft of a 16-inch wheel"),
    "steering_ratio": (18.4, "Table 3.3 (mean of four CarSim runs), the kinematic ratio"),
    "front_compliance_steer_deg_per_kn": (0.1775, "CALIBRATED on A = 30.18 deg, the thesis's SIS with the controller "
                                                  "off (scripts/calibrate_plant.py): CarSim's compliance"),
    "front_roll_steer_deg_per_deg": (0.0, "our choice: no roll steer (one parameter for one target)"),
    "rolling_resistance_coeff": (0.010, "our choice: passenger-car tire on asphalt"),
    "gvwr_kg": (1700, f"our choice: GVWR for the FMVSS 126 displacement limit (<= {GVWR_LIMIT_KG:g} kg)"),
    "tire.nominal_load_n": (3200, "our choice: Fz0, about the mean static wheel load"),
    "tire.cornering_stiffness_per_load": (15.6, "our choice: 40 kN/rad at Fz0, the controller's C_f = C_r (Table 3.1)"),
    "tire.cornering_stiffness_load_shape": (2.0, "our choice: K_y = p_Ky1 Fz0 sin(2 atan(Fz/(p_Ky2 Fz0)))"),
    "tire.lateral_shape_c": (1.3, "our choice: Pacejka's typical lateral C"),
    "tire.lateral_curvature_e": (-1.0, "our choice: lateral peak near 10 deg slip"),
    "tire.longitudinal_slip_stiffness_per_load": (16.0, "our choice: dFx/dkappa = 16 Fz"),
    "tire.longitudinal_shape_c": (1.65, "our choice: Pacejka's typical longitudinal C"),
    "tire.longitudinal_curvature_e": (0.0, "our choice"),
    "tire.load_sensitivity": (-0.10, "our choice: peak friction -10 % per Fz0 of extra load"),
    "tire.peak_friction_scale": (1.0, "our choice: tire peak friction = road mu"),
    "tire.axle_cornering_stiffness_n_per_rad": ([40000, 40000], "Table 3.1 C_f = C_r: each axle's tires give 40 kN/rad "
                                                                "at its static load (front, rear)"),
    "brake.time_constant_s": (0.05, "our choice: hydraulic brake actuator lag"),
    "brake.max_torque_nm": (2500, "our choice: actuator limit per wheel"),
    "powertrain.max_power_w": (150000, "thesis section 3.2: 150 kW engine"),
    "powertrain.max_wheel_torque_nm": (3000, "our choice: total wheel torque in low gear"),
    "powertrain.front_torque_fraction": (0.5, "our choice: AWD (the CarSim template has front and rear differentials)"),
    "powertrain.speed_gain_n_per_mps": (4000, "driver's speed-hold P gain [N/(m/s)], our choice: drive force per m/s "
                                              "of speed error while a procedure holds its speed (DLC, studies)"),
    "body.width_m": (1.75, "our choice: a mid-size car on the 1.4376 m track (sets the ISO 3888 lane widths)"),
    "body.length_m": (4.60, "our choice: a mid-size (D-class) car"),
    "body.front_overhang_m": (0.90, "our choice: bumper ahead of the front axle (rear overhang 1.04 m)"),
}

#: Modelling choices the report states beside the parameters.
MODEL_NOTES = (
    "8-DOF plant of thesis eqs. 3.4-3.8: longitudinal, lateral, yaw, roll, four wheel spins; "
    "global position and heading.",
    "Magic Formula tires (Pacejka) with load-dependent cornering stiffness and peak friction, "
    "combined slip by normalised slips.",
    "Lateral load transfer split by roll-stiffness distribution (elastic), roll-axis height (geometric) "
    "and unsprung masses; longitudinal transfer m h a_x / L.",
    "Steering: handwheel / 18.4 plus the AFS correction, applied to both front wheels (no Ackermann): "
    "the Table 3.3 ratio is the kinematic one; the tires see it changed by a front compliance steer "
    "(per kN of front lateral force) and roll steer, both understeer.",
    "Lateral acceleration: the CG's is the total lateral tire force over the mass; a body-fixed, "
    "roll-tilted accelerometer is what the controller and the S7.11 evaluation read (roll-corrected).",
    "Brake actuator: first-order lag and torque limit; drive: coast, or hold speed with a P driver "
    "limited by 150 kW; aero off (as the thesis).",
    "Integration: fixed step, second-order Adams-Bashforth for the body, linearly implicit Euler for "
    "the wheel spins.",
    "Differences from the thesis's CarSim D-class SUV: no suspension kinematics (compliance and roll "
    "steer stand in for CarSim's suspension compliance), no steering system dynamics, no engine braking "
    "or gearbox, different tire (the thesis's CarSim table is not published).",
)


def _get(obj, dotted):
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def model_card(cfg) -> dict:
    """Parameters of the run's vehicle with value, unit-bearing key and source."""
    rows = []
    for key, (default, source) in VEHICLE_SOURCES.items():
        value = _get(cfg.vehicle, key)
        if isinstance(default, list) or isinstance(value, list) or value is None:
            changed = value != default
        else:
            changed = abs(float(value) - float(default)) > 1e-12 * max(1.0, abs(float(default)))
        rows.append({"parameter": key, "value": value,
                     "source": f"set by this run's configuration (default {default}: {source})" if changed else source})
    c = cfg.controller
    tuning = c.tuning.model_dump(mode="json") if (c.enabled and c.type == "ivdc" and c.tuning is not None) else None
    return {"vehicle_name": cfg.vehicle.name, "parameters": rows, "notes": list(MODEL_NOTES),
            "controller_name": c.name, "gain_set": c.gains.name if c.type == "ivdc" else None, "tuning": tuning}
