"""Golden traces: short reference runs of the default configs, compared within a tolerance band.

A change in the physics or the controller shows up here as a failing test with a plot-able diff
(written beside the test's tmp dir). When a change is meant to move them, regenerate with
``python scripts/make_golden_traces.py`` and say why in the commit.

The band bounds the RMS difference over the run, relative to each signal's range: tight for the
open-loop runs, looser for the controlled ones, whose sliding-mode laws turn last-bit
differences of the maths library (another CPU, another libm) into short spikes. Measured: a
last-bit change moved the DLC trace by at most 0.6 % of range (RMS; 5 % at the worst sample),
while a 5 % change of the yaw inertia moves it by 2.4 % and a roll-stiffness share of 0.55
instead of 0.45 by 4.7-17 %, so a physics change fails and machine noise does not.
"""

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("make_golden_traces", REPO / "scripts" / "make_golden_traces.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)

#: case -> band on the RMS difference, as a fraction of the signal's range over the run
BANDS = {"swd270_controlled": 0.015, "swd270_uncontrolled": 0.005, "swd45_uncontrolled": 0.005,
         "dlc600_afs_dyc": 0.015}


@pytest.fixture(scope="module")
def cases():
    return golden.golden_cases()


@pytest.mark.parametrize("case", sorted(BANDS))
def test_run_stays_within_the_golden_band(case, cases, tmp_path):
    ref = pd.read_csv(REPO / "tests" / "data" / f"golden_{case}.csv")
    now = golden.trace(cases[case])
    assert list(now.columns) == list(ref.columns)
    assert np.allclose(now["time_s"], ref["time_s"])
    worst = {}
    for name in golden.GOLDEN_SIGNALS:
        span = float(np.ptp(ref[name])) or 1.0
        diff = now[name].to_numpy() - ref[name].to_numpy()
        worst[name] = float(np.sqrt(np.mean(diff * diff))) / span
    bad = {k: v for k, v in worst.items() if v > BANDS[case]}
    if bad:
        diff = now.copy()
        for name in golden.GOLDEN_SIGNALS:
            diff[f"{name}_golden"] = ref[name]
        path = tmp_path / f"golden_diff_{case}.csv"
        diff.to_csv(path, index=False)
        pytest.fail(f"{case}: RMS difference outside the golden band of {BANDS[case]:.1%} of range: "
                    + ", ".join(f"{k} {v:.2%}" for k, v in bad.items()) + f"; diff written to {path}")
