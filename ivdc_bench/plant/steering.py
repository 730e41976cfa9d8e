"""The steering system: handwheel to road wheel, the AFS correction, compliance and roll steer.

The steering column turns the front road wheels by the handwheel angle over the steering ratio
(Table 3.3: 18.4, the kinematic ratio); the active front steering adds its correction to that
road-wheel angle, both front wheels alike (thesis section 4.6). What the tires see differs
from it by the suspension's compliance and roll steer, which CarSim's full-vehicle model has
and the thesis's 8-DOF equations do not: the front lateral force turns the wheels out of the
turn (compliance steer, an angle per N of front lateral force), and so does the body's roll
(roll steer, an angle per rad of roll). Both are plant parameters, positive for understeer.
The rear wheels are not steered.
"""

from __future__ import annotations

from .._kernels.jit import kernel


@kernel
def road_wheel_angle(handwheel_rad, steering_ratio, afs_correction_rad):
    """Front road-wheel angle of the steering system [rad]: ``handwheel / ratio + AFS correction``."""
    return handwheel_rad / steering_ratio + afs_correction_rad


@kernel
def compliance_steer(front_lateral_force_n, roll_rad, compliance_rad_per_n, roll_steer_rad_per_rad):
    """Change of the front wheels' angle by compliance and roll steer [rad] (add it to the road-wheel
    angle): ``-(c F_y,front + e phi)``; a left turn (F_y > 0, phi > 0) turns the wheels back right."""
    return -(compliance_rad_per_n * front_lateral_force_n + roll_steer_rad_per_rad * roll_rad)
