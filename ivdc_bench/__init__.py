"""ivdc-bench: an open FMVSS 126 / UN R13-H test bench for integrated vehicle dynamics control.

Layers (data flows one way):

1. pure physics / control / metric functions on numpy arrays (``tire``, ``vehicle``,
   ``controller``, ``maneuvers``, ``metrics``, ``signal_processing``);
2. the fixed-step closed loop (``simulation``);
3. procedures that plan runs and judge them (``procedures``);
4. the edges: ``config`` (schema + loader), ``results`` (disk), ``report``, ``cli``.

Sign convention (ISO 8855, as CarSim): x forward, y left, z up. Positive handwheel and
road-wheel angle = counter-clockwise = left turn; positive yaw rate = left turn; positive
lateral acceleration points left. SI units everywhere inside the package.
"""

#: The one version source: pyproject.toml reads it ([tool.setuptools.dynamic]).
__version__ = "0.1.0"
