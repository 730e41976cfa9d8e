"""Config schema and loader: the shipped configs, composition, overrides, and every bad input."""

import dataclasses
import json
import os
import re
import shutil
from pathlib import Path

import pytest
import yaml
from pydantic import ValidationError

from ivdc_bench.config import (
    BenchConfig,
    DlcConfig,
    LoadedConfig,
    SimulationConfig,
    SisConfig,
    SwdConfig,
    load_config,
)
from ivdc_bench.errors import ConfigError

REPO = Path(__file__).resolve().parents[2]
CONFIGS = REPO / "configs"

# Every bench config shipped (vehicles/ and controllers/ hold parts, not bench configs).
BENCH_CONFIGS = sorted(CONFIGS.glob("*.yaml")) + sorted((CONFIGS / "studies").rglob("*.yaml"))


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


@pytest.fixture
def configs(tmp_path):
    """A private copy of configs/ so tests can add studies next to the shipped files."""
    target = tmp_path / "configs"
    shutil.copytree(CONFIGS, target)
    return target


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def study(configs: Path, text: str, name: str = "study.yaml") -> Path:
    """A study in configs/studies/ extending the shipped fmvss126.yaml."""
    return write(configs / "studies" / name, "extends: ../fmvss126.yaml\n" + text)


def problems(path, overrides=()):
    """The (file, key_path, message) problems of a config that must fail to load."""
    with pytest.raises(ConfigError) as info:
        load_config(path, overrides)
    return info.value.problems


def the_problem(path, overrides=()):
    found = problems(path, overrides)
    assert len(found) == 1, found
    return found[0]


def has_problem(found, file, key, *words):
    """Whether some problem names ``file`` (by its name) and ``key`` and contains ``words``."""
    for f, k, m in found:
        if Path(f).name == Path(file).name and k == key and all(w in m for w in words):
            return True
    return False


# --------------------------------------------------------------------------------------------
# the shipped configs
# --------------------------------------------------------------------------------------------


def test_the_bench_configs_are_found():
    names = {p.relative_to(CONFIGS).as_posix() for p in BENCH_CONFIGS}
    assert {
        "fmvss126.yaml",
        "dlc.yaml",
        "quick.yaml",
        "studies/no_controller.yaml",
        "studies/table_4_1_gains.yaml",
    } <= names


@pytest.mark.parametrize("path", BENCH_CONFIGS, ids=lambda p: p.relative_to(CONFIGS).as_posix())
def test_shipped_config_loads_and_validates(path):
    loaded = load_config(path)
    assert isinstance(loaded, LoadedConfig)
    assert isinstance(loaded.config, BenchConfig)
    assert loaded.source == Path(os.path.normpath(path))
    assert loaded.files[0] == loaded.source
    assert all(f.is_file() for f in loaded.files)
    assert len(set(loaded.files)) == len(loaded.files)
    text = json.dumps(loaded.resolved)  # JSON-serialisable
    assert '"extends"' not in text
    assert BenchConfig.model_validate(loaded.resolved) == loaded.config
    json.dumps(loaded.config.model_dump(mode="json"))


def test_fmvss126_is_the_thesis_setup():
    loaded = load_config(CONFIGS / "fmvss126.yaml")
    c = loaded.config
    assert c.regulation == "fmvss126"
    assert c.road.mu == 0.9
    v = c.vehicle
    assert (v.mass_kg, v.lf_m, v.lr_m, v.track_m) == (1300, 1.2247, 1.4373, 1.4376)
    assert v.cg_height_m == 0.445
    assert (v.roll_inertia_kgm2, v.yaw_inertia_kgm2, v.wheel_radius_m) == (346.7, 1808.8, 0.285)
    assert v.steering_ratio == 18.4 and v.gvwr_kg == 1700
    assert v.tire.cornering_stiffness_per_load == 15.6
    assert v.powertrain.max_power_w == 150000
    k = c.controller
    assert k.enabled and k.mode == "actuate"
    assert k.gains.afs_yaw.gamma2 == 1.285 and k.gains.dyc_side_slip.gamma2 == 1.01  # Appendix A's exponents
    # tuned for the production AFS on the production hardware chain (gains/production_chain.yaml)
    assert (k.gains.afs_yaw.alpha, k.gains.dyc_side_slip.k1) == (0.4712990059447492, 0.7106055478728539)
    assert (k.dyc.yaw_rate_threshold_deg_s, k.yaw_rate_target_filter_s, k.target_side_slip) == (
        1.833967480806958, 0.02945767498671688, "zero")
    assert (k.afs.deadband_deg_s, k.afs.engagement_ramp_deg_s) == (5.0, 0.8818719746841686)
    assert k.afs.oversteer_deadband_deg_s == 0.5                  # the production sensors' residual offsets
    assert k.sliding_law == "boundary_layer" and k.boundary_layer.yaw_rate_error_deg_s == 2.421325922443934
    assert k.tuning is not None and "production hardware chain" in k.tuning.summary
    assert k.tuning is not None and k.tuning.conditions.speed_kph == 80
    assert c.simulation.controller_period_s == 0.001
    assert k.hardware.name == "production" and k.hardware.ecu.period_s == 0.01      # the ESC's hardware (issue 30)
    assert (v.tire.relaxation_length_lateral_m, v.tire.relaxation_length_longitudinal_m) == (0.3, 0.15)
    assert k.model.cornering_stiffness_front_n_per_rad == 40000
    assert (k.afs.weight_yaw, k.afs.weight_side_slip) == (0.9, 0.1)
    assert k.sign_function == "exp" and k.sign_function_b == 100
    assert (k.rho.chi, k.rho.rho) == ([0.0, 0.4030646686023488, 1.0], [1.0, 1.0, 0.0])
    assert k.rho_override is None
    # the corrected controller and the production AFS authority by default
    assert (k.dyc.wheel_selection, k.dyc.front_lever, k.afs.anti_windup) == ("moment_sign", "corrected", True)
    assert (k.afs.max_angle_deg, k.afs.max_rate_deg_s) == (10.0, 300.0)
    assert v.tire.axle_cornering_stiffness_n_per_rad == [40000, 40000]
    names = {p.relative_to(CONFIGS).as_posix() for p in loaded.files}
    assert names == {
        "fmvss126.yaml",
        "vehicles/thesis_table31.yaml",
        "controllers/ivdc_production_chain.yaml",
        "controllers/gains/production_chain.yaml",
        "controllers/ivdc.yaml",
        "controllers/gains/production.yaml",
        "controllers/authority/production.yaml",
        "hardware/production.yaml",
    }


def test_thesis_ideal_is_the_thesis_controller_setting():
    k = load_config(CONFIGS / "thesis_ideal.yaml").config.controller
    assert (k.afs.max_angle_deg, k.afs.max_rate_deg_s) == (30.0, 1000.0)
    assert (k.gains.afs_yaw.alpha, k.gains.afs_yaw.k2, k.gains.dyc_side_slip.k1) == (2.1, 1.5, 1.6)   # Appendix A
    assert (k.dyc.yaw_rate_threshold_deg_s, k.target_side_slip) == (5.0, "steady_state")     # section 4.4.2, eq. 4.5
    assert k.sliding_law == "boundary_layer"     # the bench's regularisation (its searched values)
    assert k.yaw_rate_target_filter_s == pytest.approx(0.0881, abs=1e-4)
    assert (k.rho.chi, k.dyc.afs_residual) == ([0.0, 0.6, 1.0], False)    # its own, not the default setting's
    assert k.model.understeer_gradient_deg_per_g == "bicycle"      # the thesis's reference (eq. 4.4)
    assert load_config(CONFIGS / "fmvss126.yaml").config.controller.model.understeer_gradient_deg_per_g == "vehicle"


def test_fmvss126_writes_out_the_schema_defaults():
    loaded = load_config(CONFIGS / "fmvss126.yaml")
    c = loaded.config
    # the shipped config lets a spinning run go on (null) where the schema's default stops at 120,
    # fixes the ECU's period at 1 ms (the schema's null: every step, whatever dt_s) and verifies
    # its numerics (the schema's default: off)
    assert c.simulation.max_side_slip_abort_deg is None and c.simulation.controller_period_s == 0.001
    assert c.simulation.verify.enabled is True and SimulationConfig().verify.enabled is False
    assert c.simulation.model_copy(update={"max_side_slip_abort_deg": 120.0, "controller_period_s": None,
                                           "verify": SimulationConfig().verify}) == SimulationConfig()
    assert c.procedures.sis == SisConfig()
    assert c.procedures.swd == SwdConfig()
    assert c.procedures.dlc == DlcConfig()
    for section in ("simulation",):
        assert set(loaded.resolved[section]) == set(SimulationConfig.model_fields)
    for name, model in (("sis", SisConfig), ("swd", SwdConfig), ("dlc", DlcConfig)):
        assert set(loaded.resolved["procedures"][name]) == set(model.model_fields), name


SOURCE = re.compile(r"Table \d\.\d|Appendix A|our choice|section \d|CALIBRATED", re.IGNORECASE)


def _parameter_lines(text: str):
    """(key, comment) of every ``key: number`` line of a YAML text."""
    for line in text.splitlines():
        match = re.match(r"\s*(\w+):\s*(-?[\d.]+)\s*(#.*)?$", line)
        if match:
            yield match.group(1), match.group(3) or ""


def test_every_plant_parameter_says_where_it_comes_from():
    text = (CONFIGS / "vehicles" / "thesis_table31.yaml").read_text(encoding="utf-8")
    lines = list(_parameter_lines(text))
    assert len(lines) == 41            # 39 and the two relaxation lengths (issue 30)
    for key, comment in lines:
        assert SOURCE.search(comment), f"{key}: {comment!r}"


def test_every_controller_model_parameter_cites_the_thesis():
    text = (CONFIGS / "controllers" / "ivdc.yaml").read_text(encoding="utf-8")
    block = text.split("\nmodel:", 1)[1].split("\nafs:", 1)[0]
    lines = list(_parameter_lines(block))
    assert len(lines) == 9
    for key, comment in lines:
        assert re.search(r"Appendix A|Table 3\.3", comment), f"{key}: {comment!r}"


def test_the_two_gain_sets_differ_only_in_the_errata_exponents():
    a = yaml.safe_load((CONFIGS / "controllers/gains/appendix_a.yaml").read_text())
    t = yaml.safe_load((CONFIGS / "controllers/gains/table_4_1.yaml").read_text())
    assert a["name"] != t["name"]
    diffs = {
        (section, key)
        for section in ("afs_yaw", "afs_side_slip", "dyc_side_slip")
        for key in a[section]
        if a[section][key] != t[section][key]
    }
    assert diffs == {("afs_yaw", "gamma2"), ("dyc_side_slip", "gamma2")}
    assert (t["afs_yaw"]["gamma2"], t["dyc_side_slip"]["gamma2"]) == (1.01, 1.285)


def _leaves(tree, prefix=()):
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _leaves(v, prefix + (k,))
    else:
        yield prefix, tree


def _differences(a: BenchConfig, b: BenchConfig):
    left = dict(_leaves(a.model_dump(mode="json")))
    right = dict(_leaves(b.model_dump(mode="json")))
    return {".".join(k) for k in left.keys() | right.keys() if left.get(k) != right.get(k)}


def test_studies_change_only_their_keys():
    base = load_config(CONFIGS / "fmvss126.yaml").config
    no_ctrl = load_config(CONFIGS / "studies/no_controller.yaml").config
    assert _differences(base, no_ctrl) == {"name", "controller.enabled", "procedures.dlc.enabled"}
    assert no_ctrl.controller.enabled is False
    # Table 4.1 against Appendix A: both on the thesis's setting
    base = load_config(CONFIGS / "thesis_ideal.yaml").config
    table = load_config(CONFIGS / "studies/table_4_1_gains.yaml")
    assert _differences(base, table.config) == {
        "name",
        "controller.gains.name",
        "controller.gains.afs_yaw.gamma2",
        "controller.gains.dyc_side_slip.gamma2",
    }
    assert table.config.controller.gains.name == "Table 4.1"
    assert CONFIGS / "controllers/gains/table_4_1.yaml" in [f.resolve() for f in table.files]


def test_dlc_config_runs_only_the_dlc_cases():
    c = load_config(CONFIGS / "dlc.yaml").config
    assert not c.procedures.sis.enabled and not c.procedures.swd.enabled
    assert c.procedures.dlc.enabled
    assert c.procedures.dlc.cases == ["none", "afs", "dyc", "afs_dyc"]
    assert (c.procedures.dlc.mu, c.procedures.dlc.amplitude_deg) == (0.85, 600)


def test_quick_config():
    c = load_config(CONFIGS / "quick.yaml").config
    assert c.procedures.sis.runs_per_direction == 1
    assert c.procedures.swd.fixed_amplitudes_deg == [60, 270]
    assert c.procedures.swd.directions == ["ccw"]
    assert c.procedures.dlc.cases == ["none", "afs_dyc"]
    assert c.procedures.dlc.end_s == 8.0
    assert c.vehicle == load_config(CONFIGS / "fmvss126.yaml").config.vehicle


def test_loaded_config_and_models_are_frozen():
    loaded = load_config(CONFIGS / "fmvss126.yaml")
    with pytest.raises(dataclasses.FrozenInstanceError):
        loaded.config = None
    with pytest.raises(ValidationError):
        loaded.config.road.mu = 0.5
    loaded.resolved["road"]["mu"] = 0.1  # the resolved dict is a copy, not the model's input
    assert loaded.config.road.mu == 0.9


# --------------------------------------------------------------------------------------------
# composition
# --------------------------------------------------------------------------------------------


def test_a_study_changes_one_key(configs):
    path = study(configs, "road: {mu: 0.5}\n")
    loaded = load_config(path)
    base = load_config(configs / "fmvss126.yaml")
    assert loaded.config.road.mu == 0.5
    assert _differences(base.config, loaded.config) == {"road.mu"}
    assert loaded.resolved["name"] == base.resolved["name"]


def test_nested_extends_and_relative_paths(configs):
    write(configs / "studies" / "mid.yaml", "extends: ../fmvss126.yaml\nroad: {mu: 0.6}\n")
    write(
        configs / "studies" / "deep" / "leaf.yaml",
        "extends: ../mid.yaml\nname: leaf\nvehicle: {mass_kg: 1400}\n",
    )
    loaded = load_config(configs / "studies" / "deep" / "leaf.yaml")
    assert loaded.config.name == "leaf"
    assert loaded.config.road.mu == 0.6
    assert loaded.config.vehicle.mass_kg == 1400
    assert loaded.config.vehicle.lf_m == 1.2247  # the rest of the vehicle still comes from below
    assert loaded.config.vehicle.gvwr_kg == 1700
    names = [f.name for f in loaded.files]
    assert names[:3] == ["leaf.yaml", "mid.yaml", "fmvss126.yaml"]


def test_extends_a_list_later_entries_win(configs):
    write(configs / "a.yaml", "road: {mu: 0.4}\ndescription: from a\n")
    write(configs / "b.yaml", "road: {mu: 0.7}\n")
    path = write(configs / "two.yaml", "extends: [fmvss126.yaml, a.yaml, b.yaml]\n")
    c = load_config(path).config
    assert c.road.mu == 0.7
    assert c.description == "from a"


def test_extends_inside_a_nested_mapping(configs):
    write(configs / "vehicles" / "heavy.yaml", "mass_kg: 1500\ngvwr_kg: 1900\n")
    path = study(configs, "vehicle:\n  extends: ../vehicles/heavy.yaml\n  gvwr_kg: 2000\n")
    v = load_config(path).config.vehicle
    assert (v.mass_kg, v.gvwr_kg, v.lf_m) == (1500, 2000, 1.2247)


def test_string_shorthand_for_vehicle_controller_and_gains(configs):
    path = write(
        configs / "standalone.yaml",
        "name: standalone\n"
        "vehicle: vehicles/thesis_table31.yaml\n"
        "controller:\n"
        "  extends: controllers/ivdc.yaml\n"
        "  gains: controllers/gains/table_4_1.yaml\n",
    )
    c = load_config(path).config
    assert c.controller.gains.name == "Table 4.1"
    assert c.vehicle.mass_kg == 1300
    assert c.procedures.sis is None and c.procedures.swd is None and c.procedures.dlc is None


def test_lists_replace_and_mappings_merge(configs):
    path = study(configs, "procedures:\n  swd:\n    directions: [cw]\n")
    swd = load_config(path).config.procedures.swd
    assert swd.directions == ["cw"]
    assert swd.vehicles == ["controlled", "uncontrolled"]


def test_a_null_section_is_not_run(configs):
    c = load_config(study(configs, "procedures: {dlc: null}\n")).config
    assert c.procedures.dlc is None and c.procedures.sis is not None


def test_gvwr_defaults_to_the_mass(configs):
    text = (configs / "vehicles" / "thesis_table31.yaml").read_text()
    text = "\n".join(line for line in text.splitlines() if not line.startswith("gvwr_kg"))
    write(configs / "vehicles" / "thesis_table31.yaml", text + "\n")
    c = load_config(configs / "fmvss126.yaml").config
    assert c.vehicle.gvwr_kg == c.vehicle.mass_kg == 1300


def test_an_extends_cycle_is_a_problem(configs):
    write(configs / "c1.yaml", "extends: c2.yaml\nname: one\n")
    write(configs / "c2.yaml", "extends: [fmvss126.yaml, c1.yaml]\n")
    file, key, message = the_problem(configs / "c1.yaml")
    assert Path(file).name == "c2.yaml" and key == "extends"
    assert "cycle" in message and re.search(r"c1\.yaml -> \S*c2\.yaml -> \S*c1\.yaml$", message)


def test_a_file_extending_itself_is_a_cycle(configs):
    path = write(configs / "self.yaml", "extends: self.yaml\n")
    file, key, message = the_problem(path)
    assert Path(file).name == "self.yaml" and key == "extends" and "cycle" in message


def test_a_nested_cycle_through_the_vehicle_is_a_problem(configs):
    write(configs / "vehicles" / "loop.yaml", "extends: ../loop_top.yaml\n")
    path = write(configs / "loop_top.yaml", "extends: fmvss126.yaml\nvehicle: vehicles/loop.yaml\n")
    file, key, message = the_problem(path)
    assert Path(file).name == "loop.yaml" and key == "vehicle.extends" and "cycle" in message


def test_extends_must_be_paths(configs):
    found = problems(study(configs, "vehicle: {extends: 5}\n"))
    assert has_problem(found, "study.yaml", "vehicle.extends", "path")


def test_a_diamond_is_not_a_cycle(configs):
    write(configs / "left.yaml", "extends: fmvss126.yaml\nroad: {mu: 0.5}\n")
    write(configs / "right.yaml", "extends: fmvss126.yaml\ndescription: right\n")
    path = write(configs / "diamond.yaml", "extends: [left.yaml, right.yaml]\n")
    c = load_config(path).config
    assert c.description == "right"
    assert c.road.mu == 0.9  # right.yaml's base (fmvss126.yaml) overrides left's mu


# --------------------------------------------------------------------------------------------
# overrides (--set)
# --------------------------------------------------------------------------------------------


def test_set_overrides(configs):
    loaded = load_config(
        configs / "fmvss126.yaml",
        [
            "road.mu=0.5",
            "procedures.swd.directions=[cw]",
            "procedures.swd.fixed_amplitudes_deg=[100, 200]",
            "procedures.dlc=null",
            "controller.rho_override=1",
            "name = renamed",
        ],
    )
    c = loaded.config
    assert c.road.mu == 0.5
    assert c.procedures.swd.directions == ["cw"]
    assert c.procedures.swd.fixed_amplitudes_deg == [100, 200]
    assert c.procedures.dlc is None
    assert c.controller.rho_override == 1
    assert c.name == "renamed"
    assert loaded.resolved["road"]["mu"] == 0.5


def test_set_applies_last_and_in_order(configs):
    path = study(configs, "road: {mu: 0.6}\n")
    c = load_config(path, ["road.mu=0.4", "road.mu=0.3"]).config
    assert c.road.mu == 0.3


def test_set_a_gain_set_by_path_relative_to_the_working_directory(configs, monkeypatch):
    monkeypatch.chdir(configs.parent)
    gains = "controller.gains=configs/controllers/gains/table_4_1.yaml"
    c = load_config("configs/fmvss126.yaml", [gains]).config
    assert c.controller.gains.name == "Table 4.1"


def test_a_bad_set_value_is_reported_as_set(configs):
    file, key, message = the_problem(configs / "fmvss126.yaml", ["road.mu=-1"])
    assert (file, key) == ("--set", "road.mu")
    assert "must be > 0" in message and "-1" in message


@pytest.mark.parametrize(
    "override, key, words",
    [
        ("road.mu", "", ("KEY=VALUE",)),
        ("road..mu=1", "", ("key path",)),
        ("=1", "", ("key path",)),
        ("road.mu=[0.5", "road.mu", ("not valid YAML",)),
        ("vehicle.mass_kgg=1200", "vehicle.mass_kgg", ("unknown key", "mass_kg")),
        ("procedures.swd.directions=[left]", "procedures.swd.directions[0]", ("'ccw'", "left")),
    ],
)
def test_malformed_set_is_reported(configs, override, key, words):
    found = problems(configs / "fmvss126.yaml", [override])
    assert has_problem(found, "--set", key, *words), found


def test_set_shorthand_to_a_missing_file_is_reported(configs, monkeypatch):
    monkeypatch.chdir(configs)
    file, key, message = the_problem("fmvss126.yaml", ["vehicle=nowhere.yaml"])
    assert (file, key) == ("--set", "vehicle") and "nowhere.yaml" in message


# --------------------------------------------------------------------------------------------
# bad inputs: each names the file and the key path
# --------------------------------------------------------------------------------------------


def test_unknown_key_at_the_top(configs):
    file, key, message = the_problem(study(configs, "nmae: typo\n"))
    assert (Path(file).name, key) == ("study.yaml", "nmae")
    assert "unknown key" in message and "'name'" in message


def test_unknown_key_nested(configs):
    found = problems(study(configs, "vehicle:\n  tire:\n    peak_friction_scal: 1.1\n"))
    assert has_problem(
        found, "study.yaml", "vehicle.tire.peak_friction_scal", "unknown key", "peak_friction_scale"
    ), found
    assert len(found) == 1


def test_unknown_key_in_an_extended_file_names_that_file(configs):
    path = configs / "vehicles" / "thesis_table31.yaml"
    write(path, path.read_text() + "roll_centre: 0.1\n")
    file, key, message = the_problem(configs / "fmvss126.yaml")
    assert (Path(file).name, key) == ("thesis_table31.yaml", "vehicle.roll_centre")
    assert "unknown key" in message


@pytest.mark.parametrize(
    "text, key, words",
    [
        ("vehicle: {mass_kg: heavy}\n", "vehicle.mass_kg", ("must be a number", "heavy")),
        ("procedures: {sis: {runs_per_direction: 1.5}}\n", "procedures.sis.runs_per_direction", ("integer",)),
        ("controller: {enabled: maybe}\n", "controller.enabled", ("true or false",)),
        ("name: 42\n", "name", ("must be a string",)),
        ("road: 0.5\n", "road", ("mapping",)),
        ("vehicle: 5\n", "vehicle", ("mapping", "path")),
        ("procedures: {swd: {directions: ccw}}\n", "procedures.swd.directions", ("list",)),
        ("regulation: ece\n", "regulation", ("'fmvss126'", "'unece-r140'", "ece")),
        ("procedures: {dlc: {cases: [none, esc]}}\n", "procedures.dlc.cases[1]", ("afs_dyc", "esc")),
        ("simulation: {dt_s: .nan}\n", "simulation.dt_s", ("finite",)),
        ("controller: {model: {understeer_gradient_deg_per_g: plant}}\n",
         "controller.model.understeer_gradient_deg_per_g", ("'vehicle'", "'bicycle'", "number")),
        ("controller: {side_slip_estimator: {method: kalman}}\n", "controller.side_slip_estimator.method",
         ("'complementary'", "'integral'", "kalman")),
        ("controller: {side_slip_estimator: {roll_gradient_deg_per_g: bicycle}}\n",
         "controller.side_slip_estimator.roll_gradient_deg_per_g", ("'vehicle'", "number", "bicycle")),
    ],
)
def test_wrong_type(configs, text, key, words):
    found = problems(study(configs, text))
    assert has_problem(found, "study.yaml", key, *words), found


def test_missing_required_key_in_the_top_file(configs):
    path = write(
        configs / "nameless.yaml",
        "vehicle: vehicles/thesis_table31.yaml\ncontroller: controllers/ivdc.yaml\n",
    )
    assert the_problem(path) == (str(Path(os.path.normpath(path))), "name", "field required")


def test_missing_required_key_in_an_extended_file_names_that_file(configs):
    path = configs / "vehicles" / "thesis_table31.yaml"
    write(path, "".join(line for line in path.read_text().splitlines(True) if not line.startswith("lf_m")))
    file, key, message = the_problem(configs / "fmvss126.yaml")
    assert (Path(file).name, key) == ("thesis_table31.yaml", "vehicle.lf_m")
    assert message == "field required"


def test_missing_sections_of_an_empty_top_file(configs):
    found = problems(write(configs / "empty_map.yaml", "{}\n"))
    assert {k for _, k, _ in found} == {"name", "vehicle", "controller"}
    assert all(Path(f).name == "empty_map.yaml" and m == "field required" for f, _, m in found)


@pytest.mark.parametrize(
    "text, key, words",
    [
        ("vehicle: {mass_kg: -1300}\n", "vehicle.mass_kg", ("must be > 0", "-1300")),
        ("vehicle: {tire: {nominal_load_n: 0}}\n", "vehicle.tire.nominal_load_n", ("must be > 0",)),
        ("road: {mu: 0}\n", "road.mu", ("must be > 0", "got 0")),
        ("road: {mu: -0.2}\n", "road.mu", ("must be > 0",)),
        ("road: {mu: 1.6}\n", "road.mu", ("must be <= 1.5",)),
        ("procedures: {dlc: {mu: 0}}\n", "procedures.dlc.mu", ("must be > 0",)),
        ("vehicle: {steering_ratio: 0}\n", "vehicle.steering_ratio", ("must be > 0",)),
        ("controller: {model: {steering_ratio: 0}}\n", "controller.model.steering_ratio", ("must be > 0",)),
        (
            "procedures: {swd: {fixed_amplitudes_deg: [60, 310]}}\n",
            "procedures.swd.fixed_amplitudes_deg[1]",
            ("300", "310", "cap"),
        ),
        ("procedures: {swd: {fixed_amplitudes_deg: [0]}}\n", "procedures.swd.fixed_amplitudes_deg[0]",
         ("must be > 0",)),
        ("procedures: {swd: {fixed_amplitudes_deg: []}}\n", "procedures.swd.fixed_amplitudes_deg", ("at least 1",)),
        ("procedures: {swd: {directions: [ccw, ccw]}}\n", "procedures.swd.directions", ("repeat",)),
        ("procedures: {sis: {runs_per_direction: 0}}\n", "procedures.sis.runs_per_direction", ("must be >= 1",)),
        ("simulation: {dt_s: 0.02}\n", "simulation.dt_s", ("must be <= 0.01",)),
        ("vehicle: {roll_stiffness_front_fraction: 1.0}\n", "vehicle.roll_stiffness_front_fraction", ("< 1",)),
        ("vehicle: {tire: {load_sensitivity: -1}}\n", "vehicle.tire.load_sensitivity", ("> -1",)),
        ("vehicle: {tire: {lateral_shape_c: 2.2}}\n", "vehicle.tire.lateral_shape_c", ("< 2",)),
        ("vehicle: {tire: {lateral_curvature_e: 1.5}}\n", "vehicle.tire.lateral_curvature_e", ("<= 1",)),
        ("controller: {gains: {afs_side_slip: {gamma: 1.2}}}\n", "controller.gains.afs_side_slip.gamma", ("< 1",)),
        ("controller: {gains: {afs_yaw: {gamma2: 2.0}}}\n", "controller.gains.afs_yaw.gamma2", ("< 2",)),
        ("controller: {gains: {dyc_side_slip: {gamma1: 1.0}}}\n", "controller.gains.dyc_side_slip.gamma1", ("> 1",)),
        ("controller: {gains: {afs_yaw: {k2: -1.5}}}\n", "controller.gains.afs_yaw.k2", ("> 0",)),
        ("controller: {rho_override: 1.5}\n", "controller.rho_override", ("<= 1",)),
        ("controller: {rho: {rho: [1.0, 1.2, 0.0]}}\n", "controller.rho.rho[1]", ("<= 1",)),
        ("controller: {model: {understeer_gradient_deg_per_g: 25}}\n",
         "controller.model.understeer_gradient_deg_per_g", ("[0, 20]", "25")),
        ("controller: {model: {understeer_gradient_deg_per_g: -1}}\n",
         "controller.model.understeer_gradient_deg_per_g", ("[0, 20]",)),
        ("controller: {side_slip_estimator: {time_constant_s: 0}}\n",
         "controller.side_slip_estimator.time_constant_s", ("> 0",)),
        ("controller: {side_slip_estimator: {transient_rate_deg_s: -3}}\n",
         "controller.side_slip_estimator.transient_rate_deg_s", ("> 0",)),
        ("controller: {side_slip_estimator: {roll_gradient_deg_per_g: 30}}\n",
         "controller.side_slip_estimator.roll_gradient_deg_per_g", ("[0, 20]",)),
        ("road: {bank_deg: 20}\n", "road.bank_deg", ("<= 15",)),
    ],
)
def test_physically_invalid_values(configs, text, key, words):
    found = problems(study(configs, text))
    assert has_problem(found, "study.yaml", key, *words), found
    assert len(found) == 1, found


@pytest.mark.parametrize(
    "text, key, words",
    [
        ("vehicle: {sprung_mass_kg: 1300}\n", "vehicle.sprung_mass_kg", ("must be < mass_kg",)),
        ("vehicle: {mass_kg: 1100}\n", "vehicle.mass_kg", ("sprung_mass_kg (1150) must be < mass_kg (1100)",)),
        ("vehicle: {roll_axis_height_m: 0.5}\n", "vehicle.roll_axis_height_m", ("cg_height_m",)),
        ("controller: {afs: {weight_yaw: 0.8}}\n", "controller.afs.weight_yaw",
         ("must be 1", "0.8 + 0.1", "ivdc.yaml")),
        ("controller: {afs: {weight_side_slip: 0.2}}\n", "controller.afs.weight_side_slip", ("must be 1",)),
        ("controller: {rho: {chi: [0.0, 0.6, 0.6]}}\n", "controller.rho.chi", ("strictly increasing",)),
        ("controller: {rho: {chi: [0.0, 1.0]}}\n", "controller.rho.chi", ("one value per chi",)),
        ("controller: {rho: {chi: [0.0, 0.5, 1.1]}}\n", "controller.rho.chi[2]", ("<= 1",)),
        ("simulation: {controller_period_s: 0.0015}\n", "simulation.controller_period_s", ("multiple of dt_s",)),
        ("simulation: {output_rate_hz: 2000}\n", "simulation.output_rate_hz", ("1/dt_s",)),
        ("simulation: {max_side_slip_abort_deg: 20}\n", "simulation.max_side_slip_abort_deg", ("spin_side_slip_deg",)),
        ("procedures: {sis: {fit_window_g: [0.35, 0.375]}}\n", "procedures.sis.fit_window_g", ("target_g",)),
        ("procedures: {sis: {fit_window_g: [0.375, 0.1]}}\n", "procedures.sis.fit_window_g", ("low < high",)),
        ("procedures: {dlc: {end_s: 7.0}}\n", "procedures.dlc.end_s", ("7.22", "end of steering")),
    ],
)
def test_cross_field_rules(configs, text, key, words):
    found = problems(study(configs, text))
    assert has_problem(found, "study.yaml", key, *words), found
    assert len(found) == 1, found


def test_cross_field_rules_that_pass(configs):
    c = load_config(
        study(
            configs,
            "controller: {afs: {distribution: variable, weight_yaw: 0.3}}\n"
            "simulation: {controller_period_s: 0.01}\n"
            "procedures: {dlc: {end_s: 7.22}, sis: {method: threshold}}\n",
        )
    ).config
    assert c.controller.afs.distribution == "variable"
    assert c.simulation.controller_period_s == 0.01
    weights = load_config(
        study(configs, "controller: {afs: {weight_yaw: 0.7, weight_side_slip: 0.3}}\n")
    )
    assert weights.config.controller.afs.weight_side_slip == 0.3


def test_yaml_syntax_error_gives_line_and_column(configs):
    path = study(configs, "road:\n  mu: [0.9\nname: x\n")
    file, key, message = the_problem(path)
    assert Path(file).name == "study.yaml" and key == ""
    assert re.search(r"line \d+, column \d+", message), message


def test_syntax_error_in_an_extended_file_names_that_file(configs):
    write(configs / "controllers" / "gains" / "production.yaml", "afs_yaw: {alpha: 2.1\n")
    file, key, message = the_problem(configs / "fmvss126.yaml")
    assert Path(file).name == "production.yaml" and "line" in message and "column" in message


def test_a_binary_file_is_not_yaml(tmp_path):
    path = tmp_path / "image.yaml"
    path.write_bytes(bytes(range(256)) * 4)
    file, key, message = the_problem(path)
    assert Path(file).name == "image.yaml" and "not a YAML file" in message


def test_a_text_file_that_is_not_a_mapping(tmp_path):
    path = write(tmp_path / "notes.yaml", "just some prose, not a config\n")
    file, key, message = the_problem(path)
    assert Path(file).name == "notes.yaml" and "mapping" in message and "string" in message


def test_the_top_level_a_list(tmp_path):
    path = write(tmp_path / "list.yaml", "- name: x\n- road: {mu: 0.9}\n")
    file, key, message = the_problem(path)
    assert (Path(file).name, key) == ("list.yaml", "")
    assert "mapping" in message and "list" in message


def test_an_empty_file(tmp_path):
    file, key, message = the_problem(write(tmp_path / "empty.yaml", ""))
    assert Path(file).name == "empty.yaml" and "mapping" in message


def test_an_extended_file_whose_top_level_is_a_list(configs):
    write(configs / "vehicles" / "list.yaml", "- 1\n- 2\n")
    file, key, message = the_problem(study(configs, "vehicle: ../vehicles/list.yaml\n"))
    assert Path(file).name == "list.yaml" and "list" in message


def test_a_missing_top_file(tmp_path):
    file, key, message = the_problem(tmp_path / "nowhere.yaml")
    assert Path(file).name == "nowhere.yaml" and key == "" and "cannot read" in message


def test_an_unreadable_file(tmp_path):
    directory = tmp_path / "folder.yaml"
    directory.mkdir()
    file, key, message = the_problem(directory)
    assert Path(file).name == "folder.yaml" and "cannot read" in message


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root reads anything")
def test_a_file_without_read_permission(tmp_path):
    path = write(tmp_path / "secret.yaml", "name: x\n")
    path.chmod(0)
    try:
        file, key, message = the_problem(path)
    finally:
        path.chmod(0o644)
    assert Path(file).name == "secret.yaml" and "cannot read" in message


def test_a_missing_referenced_file_names_the_referencing_key(configs):
    found = problems(study(configs, "controller: {gains: ../controllers/gains/nowhere.yaml}\n"))
    assert len(found) == 1, found  # no follow-on noise from the missing gain set
    file, key, message = found[0]
    assert (Path(file).name, key) == ("study.yaml", "controller.gains")
    assert "cannot read" in message and "nowhere.yaml" in message


def test_a_missing_vehicle_file_is_one_problem_not_a_list_of_missing_keys(configs):
    path = write(
        configs / "standalone.yaml",
        "name: x\nvehicle: vehicles/nowhere.yaml\ncontroller: controllers/ivdc.yaml\n",
    )
    file, key, message = the_problem(path)
    assert (Path(file).name, key) == ("standalone.yaml", "vehicle") and "cannot read" in message


def test_a_missing_base_names_the_extends_key(configs):
    path = write(configs / "orphan.yaml", "extends: gone.yaml\nname: x\n")
    file, key, message = the_problem(path)
    assert (Path(file).name, key) == ("orphan.yaml", "extends") and "gone.yaml" in message


def test_non_string_keys(configs):
    found = problems(study(configs, "road: {1: 2}\n"))
    assert has_problem(found, "study.yaml", "road", "keys must be strings"), found


# --------------------------------------------------------------------------------------------
# several problems at once
# --------------------------------------------------------------------------------------------


def test_every_problem_of_every_file_is_reported(configs):
    vehicle = configs / "vehicles" / "thesis_table31.yaml"
    write(vehicle, vehicle.read_text().replace("mass_kg: 1300", "mass_kg: -1"))
    write(configs / "broken.yaml", "road: {mu: [\n")
    study(
        configs,
        "nmae: typo\n"
        "road: {mu: 0}\n"
        "vehicle: {steering_ratio: 0, tire: {peak_friction_scale: -1}}\n"
        "controller: {afs: {weight_yaw: 0.5}, model: {mass_kg: heavy}}\n"
        "procedures: {swd: {fixed_amplitudes_deg: [310, 320]}}\n",
    )
    extra = write(configs / "studies" / "outer.yaml", "extends: [study.yaml, ../broken.yaml]\n")
    found = problems(extra, ["procedures.dlc.speed_kph=-120"])
    expected = [
        ("broken.yaml", "", "YAML syntax error"),
        ("study.yaml", "nmae", "unknown key"),
        ("study.yaml", "road.mu", "must be > 0"),
        ("study.yaml", "vehicle.steering_ratio", "must be > 0"),
        ("study.yaml", "vehicle.tire.peak_friction_scale", "must be > 0"),
        ("study.yaml", "controller.afs.weight_yaw", "must be 1"),
        ("study.yaml", "controller.model.mass_kg", "must be a number"),
        ("study.yaml", "procedures.swd.fixed_amplitudes_deg[0]", "310"),
        ("study.yaml", "procedures.swd.fixed_amplitudes_deg[1]", "320"),
        ("thesis_table31.yaml", "vehicle.mass_kg", "must be > 0"),
        ("--set", "procedures.dlc.speed_kph", "must be > 0"),
    ]
    for file, key, word in expected:
        assert has_problem(found, file, key, word), (file, key, found)
    assert len(found) == len(expected), found
    message = str(ConfigError(found))
    assert "study.yaml: road.mu: must be > 0" in message


def test_problems_are_tuples_of_strings(configs):
    found = problems(study(configs, "road: {mu: 0}\n"))
    assert all(isinstance(part, str) for problem in found for part in problem)


@pytest.mark.parametrize("config, controller", [
    ("fmvss126.yaml", "controllers/ivdc_production_chain.yaml"),
    ("fmvss126_ideal_chain.yaml", "controllers/ivdc.yaml"),
    ("thesis_ideal.yaml", "controllers/ivdc_thesis.yaml"),
    ("studies/table_4_1_gains.yaml", "controllers/ivdc_thesis.yaml"),
])
def test_a_config_that_names_another_controller_file_gets_that_setting_whole(config, controller):
    """A config that extends another and names its own controller file (a nested ``extends``)
    merges over the parent's controller: every key the parent's setting sets that the new file does
    not would leak into it. The shipped configs' controllers are their files' settings, key for key
    (the hardware and, for Table 4.1, the gains are the configs' own)."""
    from ivdc_bench.config import load_part

    ran = load_config(CONFIGS / config).config.controller.model_dump(mode="json")
    alone = load_part(CONFIGS / controller, "controller").config.model_dump(mode="json")
    for key in ("hardware", "gains"):
        ran.pop(key), alone.pop(key)
    assert ran == alone
