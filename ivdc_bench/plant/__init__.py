"""The built-in plant, the thesis's 8-DOF vehicle made complete: tire (Magic Formula), vehicle body
(equations of motion, accelerometer), load transfer, steering, actuators and the driver."""
