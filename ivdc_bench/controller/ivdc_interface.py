"""The IVDC behind the controller interface: the compiled ECU step, called from Python.

:class:`IvdcController` steps :func:`ivdc_bench.controller.ivdc.controller_step` (the same
kernel the loop calls) once per run and ECU period from the interface's measurements
(:mod:`ivdc_bench.controller.interface`). It is the reference of the interface: as a Python
controller (``controller: {type: python, class: "ivdc_bench.controller.ivdc_interface:IvdcController"}``)
or wrapped in an FMU it must give the compiled path's commands, so the tests can show that the
interface, the Python path and the FMU path lose nothing. It always acts (``afs_acts`` and
``dyc_acts``): compare it with the compiled path on runs whose controller acts.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np

from . import ivdc
from .interface import Commands, Measurements
from .params import params_from_config, record

#: The shipped IVDC settings (the default ``config``), from the repository's configs/.
DEFAULT_CONFIG = Path(__file__).resolve().parents[2] / "configs" / "controllers" / "ivdc.yaml"
#: The shipped vehicle (the default ``vehicle``): the plant whose understeer gradient the
#: reference takes with ``model.understeer_gradient_deg_per_g: vehicle``.
DEFAULT_VEHICLE = Path(__file__).resolve().parents[2] / "configs" / "vehicles" / "thesis_table31.yaml"


class IvdcController:
    """The IVDC as a controller of the interface.

    config : a controller YAML file (default: the shipped ``configs/controllers/ivdc.yaml``, the setting
        searched on the ideal hardware chain, whose measurements this class gets as they come)
    mu_estimate : the road friction the ECU assumes (the bounds of eqs. 4.6-4.7) [-]
    vehicle : a vehicle YAML file whose linear-range understeer and roll gradients the reference and
        the side-slip estimator take where the config says ``vehicle`` (default: the shipped
        ``configs/vehicles/thesis_table31.yaml``, the bench's default plant)
    """

    def __init__(self, config: Optional[str] = None, mu_estimate: float = 0.9, vehicle: Optional[str] = None):
        from ..config import load_part
        from ..plant.vehicle import params_from_config, plant_roll_gradient, plant_understeer_gradient

        part = load_part(Path(config) if config else DEFAULT_CONFIG, "controller")
        self._cfg = part.config
        self.mu_estimate = float(mu_estimate)
        self._plant = (None, None)
        if "vehicle" in (self._cfg.model.understeer_gradient_deg_per_g,
                         self._cfg.side_slip_estimator.roll_gradient_deg_per_g):
            car = params_from_config(load_part(Path(vehicle) if vehicle else DEFAULT_VEHICLE, "vehicle").config)
            self._plant = (plant_understeer_gradient(car), plant_roll_gradient(car))
        self._n = 0

    def reset(self, n_runs: int, period_s: float) -> None:
        self._n = n_runs
        self.period_s = float(period_s)
        params = params_from_config(self._cfg, self.mu_estimate, np.nan, n_runs, *self._plant)
        self._rec = record(params, n_runs).view(np.ndarray)
        self._rho_chi = np.ascontiguousarray(params.rho_chi, dtype=float)
        self._rho_values = np.ascontiguousarray(params.rho_values, dtype=float)
        self._mem = np.zeros((n_runs, ivdc.N_MEMORY))
        self._out = np.zeros((n_runs, ivdc.N_OUTPUTS))

    def step(self, m: Measurements) -> Commands:
        for i in range(self._n):
            mem, out = self._mem[i], self._out[i]
            mem[ivdc.M_CORRECTION_PREV] = m.afs_angle_rad[i]
            ivdc.controller_step(mem, m.handwheel_rad[i], m.yaw_rate_rad_s[i], m.ay_mps2[i], m.vx_mps[i],
                                 self.period_s, self._rec[i], self._rho_chi, self._rho_values, out,
                                 True, True, True, True)
        return Commands(self._out[:, ivdc.O_AFS].copy(), self._out[:, ivdc.O_BRAKE:ivdc.O_BRAKE + 4].copy(),
                        self._out[:, ivdc.O_R_DES].copy())
