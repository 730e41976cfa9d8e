"""The model card's defaults and sources stay in step with the shipped vehicle file."""

from pathlib import Path

import pytest

from ivdc_bench.config import load_config
from ivdc_bench.thesis.model_card import VEHICLE_SOURCES, _get, model_card

REPO = Path(__file__).resolve().parents[2]
VEHICLE_YAML = REPO / "configs" / "vehicles" / "thesis_table31.yaml"


def test_defaults_are_the_shipped_vehicle(default_config):
    for key, (default, _) in VEHICLE_SOURCES.items():
        assert _get(default_config.vehicle, key) == pytest.approx(default), key


def test_every_source_names_the_thesis_or_our_choice_like_the_yaml_comment():
    text = VEHICLE_YAML.read_text()
    for key, (_, source) in VEHICLE_SOURCES.items():
        leaf = key.split(".")[-1]
        line = next(ln for ln in text.splitlines() if ln.strip().startswith(f"{leaf}:"))
        comment = line.split("#", 1)[1].strip().lower()
        kind = next((k for k in ("our choice", "calibrated") if comment.startswith(k)), "thesis")
        assert next((k for k in ("our choice", "calibrated") if source.lower().startswith(k)), "thesis") == kind, (
            key, comment, source)


def test_a_changed_value_is_not_credited_to_the_thesis():
    cfg = load_config(REPO / "configs" / "fmvss126.yaml", ["vehicle.mass_kg=1500"]).config
    row = next(r for r in model_card(cfg)["parameters"] if r["parameter"] == "mass_kg")
    assert row["value"] == 1500 and row["source"].startswith("set by this run's configuration")
