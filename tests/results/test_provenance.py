"""Provenance: the manifest records the command line, every --set override, the resolved config and
its SHA-256, the source revision, the versions that touch the numbers, the machine and the
integrator; the report shows the overrides."""

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from ivdc_bench.cli.commands import cli
from ivdc_bench.results import provenance

REPO = Path(__file__).resolve().parents[2]
QUICK = str(REPO / "configs" / "quick.yaml")
SWD_ONLY = ["--set", "procedures.sis=null", "--set", "procedures.dlc=null",
            "--set", "procedures.swd.amplitude_deg=30", "--set", "procedures.swd.fixed_amplitudes_deg=[270]",
            "--set", "procedures.swd.directions=[ccw]", "--set", "procedures.swd.vehicles=[controlled]"]


def test_versions_hash_and_fields():
    v = provenance.versions()
    assert set(v) >= {"ivdc_bench", "python", "numpy", "scipy", "pandas", "numba", "llvmlite", "matplotlib",
                      "pydantic", "platform"}
    assert provenance.config_sha256({"a": 1, "b": [1, 2]}) == provenance.config_sha256({"b": [1, 2], "a": 1})
    assert provenance.config_sha256({"a": 1}) != provenance.config_sha256({"a": 2})
    p = provenance.run_provenance({"road": {"mu": 0.9}})
    assert p["integrator"] == "Adams-Bashforth 2 body / linearly implicit Euler wheels"
    assert p["source_revision"] == "unknown" or len(p["source_revision"].split("+")[0]) == 40
    assert p["machine"]["cpu_count"] and "argv" in p["invocation"]


@pytest.mark.slow
def test_installed_version_is_importlib_metadata_version():
    import importlib.metadata

    names = (*provenance.CORE_PACKAGES, *provenance.NUMERIC_PACKAGES, "click", "pyyaml", "jinja2", "ivdc-bench")
    for name in names:
        assert provenance.installed_version(name) == importlib.metadata.version(name), name
    with pytest.raises(importlib.metadata.PackageNotFoundError):
        provenance.installed_version("no-such-package-ivdc")


def test_two_runs_with_different_overrides_record_them_and_differ_in_hash(tmp_path):
    manifests = {}
    for mu in ("0.9", "0.85"):
        out = tmp_path / mu
        res = CliRunner().invoke(cli, ["run", QUICK, "-o", str(out), "-q", "--no-report", *SWD_ONLY,
                                       "--set", f"road.mu={mu}"])
        assert res.exit_code == 4, res.output
        manifests[mu] = json.loads((out / "manifest.json").read_text())
        assert manifests[mu]["invocation"]["overrides"][-1] == f"road.mu={mu}"
        assert manifests[mu]["invocation"]["overrides"][:len(SWD_ONLY) // 2] == SWD_ONLY[1::2]
        assert manifests[mu]["config_resolved"]["road"]["mu"] == float(mu)
        res = CliRunner().invoke(cli, ["report", str(out)])
        assert res.exit_code == 0, res.output
        html = (out / "report.html").read_text()
        assert f"road.mu={mu}" in html and "table-test-conditions" in html and "verdict-scope" in html
    assert manifests["0.9"]["config_sha256"] != manifests["0.85"]["config_sha256"]
