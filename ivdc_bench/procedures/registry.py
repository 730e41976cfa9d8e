"""The bench's procedures in the order a run does them: the regulation's (the SIS for A, the
plant's characterization, the sine-with-dwell series), the thesis's double lane changes, ISO
7401's step and frequency response, the numerical verification of the runs before it, then the
other procedures.

Each entry is a :class:`~ivdc_bench.procedures.base.Procedure`; adding one is adding its line
here (docs/developing.md, "Adding a procedure"). :func:`need_problems` checks that every need of
an enabled procedure is met by the config or by an enabled procedure before it.
"""

from __future__ import annotations

from ..thesis.calibration import CharacterizationProcedure
from .dlc import DlcProcedure
from .held_out import HeldOutProcedure
from .iso7401 import Iso7401FrequencyProcedure, Iso7401StepProcedure
from .lane_change import LaneChangeProcedure
from .replay import ReplayProcedure
from .robustness import RobustnessProcedure
from .sis import SisProcedure
from .studies import StudiesProcedure
from .swd import SwdProcedure
from .verification import VerificationProcedure

#: Every procedure, in the order a run does them.
REGISTRY = (
    SisProcedure(),
    CharacterizationProcedure(),
    SwdProcedure(),
    DlcProcedure(),
    Iso7401StepProcedure(),
    Iso7401FrequencyProcedure(),
    VerificationProcedure(),
    LaneChangeProcedure(),
    ReplayProcedure(),
    StudiesProcedure(),
    RobustnessProcedure(),
    HeldOutProcedure(),
)


def procedure(name: str):
    """The registry's procedure named ``name``."""
    return next(p for p in REGISTRY if p.name == name)


def need_problems(cfg) -> list[tuple[str, str]]:
    """``(key, message)`` for every need of an enabled procedure that neither its config nor an
    enabled procedure before it meets."""
    out, provided = [], set()
    for proc in REGISTRY:
        section = proc.config(cfg)
        if section is None:
            continue
        out += [(need.key, need.message) for need in proc.needs
                if need.name not in provided and need.from_config(section) is None]
        provided.update(proc.provides)
    return out
