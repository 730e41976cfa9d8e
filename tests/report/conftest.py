"""Fixtures of the report tests: one quick end-to-end run of the bench, shared by the session."""

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
QUICK_CONFIG = REPO / "configs" / "quick.yaml"


@pytest.fixture(scope="session")
def quick_run_dir(tmp_path_factory):
    """A complete results directory of ``configs/quick.yaml`` (no report rendered; ~30 s)."""
    from ivdc_bench.bench import run_bench
    from ivdc_bench.config import load_config

    run_dir = tmp_path_factory.mktemp("quick_run")
    run_bench(load_config(QUICK_CONFIG), run_dir, render_report=False)
    return run_dir
