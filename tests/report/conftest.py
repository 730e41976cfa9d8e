"""Fixtures of the report tests: end-to-end runs of the bench, shared by the session.

``quick_run_dir``: the quick FMVSS 126 run (SIS, SwD, DLC); ``studies_run_dir``: the five
studies of ``configs/thesis.yaml`` on reduced records; ``robustness_run_dir``: the
robustness study with three samples; ``lane_change_run_dir``: a short ISO 3888-2 ladder. None
renders a report.
"""

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
QUICK_CONFIG = REPO / "configs" / "quick.yaml"
THESIS_CONFIG = REPO / "configs" / "thesis.yaml"
ROBUSTNESS_CONFIG = REPO / "configs" / "studies" / "robustness.yaml"
LANE_CHANGE_CONFIG = REPO / "configs" / "iso3888_2.yaml"

#: configs/thesis.yaml with only its studies, on shorter records (~10 s).
STUDIES_OVERRIDES = [
    "procedures.sis=null", "procedures.swd=null", "procedures.dlc=null",
    "procedures.studies.afs_weights.weights_yaw=[0.0,1.0]",
    "procedures.studies.cornering_stiffness.duration_s=6",
    "procedures.studies.steering_ratio.duration_s=3",
    "procedures.studies.target_side_slip.end_s=8",
    "procedures.studies.afs_distribution.end_s=8",
]
#: configs/iso3888_2.yaml with a short ladder: two cases, both roads, 40 km/h up by 6 km/h (~10 s).
LANE_CHANGE_OVERRIDES = ["procedures.lane_change.cases=[none,afs_dyc]", "procedures.lane_change.ladder.start_kph=40",
                         "procedures.lane_change.ladder.step_kph=6"]
#: configs/studies/robustness.yaml with three samples (~10 s).
ROBUSTNESS_OVERRIDES = ["procedures.robustness.samples=3"]


def _run(config, overrides, run_dir):
    from ivdc_bench.bench import run_bench
    from ivdc_bench.config import load_config

    run_bench(load_config(config, overrides or ()), run_dir, render_report=False)
    return run_dir


@pytest.fixture(scope="session")
def quick_run_dir(tmp_path_factory):
    """A complete results directory of ``configs/quick.yaml`` (no report rendered; ~30 s)."""
    return _run(QUICK_CONFIG, None, tmp_path_factory.mktemp("quick_run"))


@pytest.fixture(scope="session")
def studies_run_dir(tmp_path_factory):
    """The five studies of ``configs/thesis.yaml`` on reduced records (no report rendered)."""
    return _run(THESIS_CONFIG, STUDIES_OVERRIDES, tmp_path_factory.mktemp("studies_run"))


@pytest.fixture(scope="session")
def robustness_run_dir(tmp_path_factory):
    """The robustness study with three plant samples (no report rendered)."""
    return _run(ROBUSTNESS_CONFIG, ROBUSTNESS_OVERRIDES, tmp_path_factory.mktemp("robustness_run"))


@pytest.fixture(scope="session")
def lane_change_run_dir(tmp_path_factory):
    """A short ISO 3888-2 entry-speed ladder (no report rendered)."""
    return _run(LANE_CHANGE_CONFIG, LANE_CHANGE_OVERRIDES, tmp_path_factory.mktemp("lane_change_run"))
