"""The benchmark script runs (quick sizes), so it does not rot. It asserts no speed."""

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_benchmark_quick_runs_and_prints_its_sections():
    res = subprocess.run([sys.executable, "-m", "benchmarks.bench", "--quick"], cwd=REPO,
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    for section in ("Machine", "real-time factor", "throughput", "Halving the time step", "under test", "End to end",
                    "in a fresh process (wall s"):
        assert section in res.stdout, section


@pytest.mark.slow
def test_phases_alternate_two_trees_and_print_medians_and_the_pair_ratio():
    res = subprocess.run([sys.executable, "-m", "benchmarks.bench", "--phases", "--quick", "--tree", str(REPO),
                          "--pairs", "2"], cwd=REPO, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.count("median of 2 alternating repeats") == 2
    ratios = [line.split()[-2:] for line in res.stdout.splitlines() if line.startswith("total / first tree")]
    assert len(ratios) == 2
    for first, second in ratios:
        assert float(first) == 1.0 and 0.2 < float(second) < 5.0
