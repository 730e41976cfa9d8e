"""The result of a simulation: named signals of several runs side by side, and their outcomes."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .signals import NAMES

#: Outcomes of a run: it ran to the end, its car spun (side slip or heading beyond the
#: bounds), its state turned non-finite, its controller (an FMU, ivdc_bench.controller.interface)
#: or its plant FMU (ivdc_bench.sim.fmu_plant) failed at a step. An outcome is a result, never an exception.
OUTCOME_OK, OUTCOME_SPIN, OUTCOME_DIVERGED = "ok", "spin-out", "diverged"
OUTCOME_CONTROLLER_ERROR, OUTCOME_PLANT_ERROR = "controller-error", "plant-error"
OUTCOMES = (OUTCOME_OK, OUTCOME_SPIN, OUTCOME_DIVERGED, OUTCOME_CONTROLLER_ERROR, OUTCOME_PLANT_ERROR)


class Response(NamedTuple):
    """Result of :func:`ivdc_bench.sim.simulate.simulate`.

    signals : dict name -> (n, n_samples) array (``time_s`` is (n_samples,)), SI, names of
        :data:`ivdc_bench.sim.signals.SIGNALS`
    n_valid : (n,) number of valid samples of each run (a run that aborted ends early)
    outcome : tuple of :data:`OUTCOMES`
    event_time_s : (n,) time of the first spin/divergence event [s] (nan if none)
    labels : the batch's labels
    """

    signals: dict
    n_valid: np.ndarray
    outcome: tuple
    event_time_s: np.ndarray
    labels: tuple

    @property
    def n_runs(self):
        return len(self.labels)

    def run(self, i) -> dict:
        """The valid part of run ``i`` as a dict of 1-D arrays."""
        k = int(self.n_valid[i])
        return {name: (v[:k] if v.ndim == 1 else v[i, :k]) for name, v in self.signals.items()}

    def to_pandas(self, i):
        """Run ``i`` as a DataFrame, time first, SI column names."""
        import pandas as pd

        return pd.DataFrame(self.run(i), columns=list(NAMES))
