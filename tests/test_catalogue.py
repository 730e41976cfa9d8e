"""Catalogue of bad inputs and faults across run, validate, report and evaluate (issue 14).

Each case asserts the exit code, a message without a traceback (one line, or one line per
config problem under one header) and that nothing complete-looking was written. The commands
run in-process through click's CliRunner; the signal and kill cases run the real CLI in a
subprocess (marked slow). Property-based fuzzing (hypothesis) of the config loader and of
``evaluate`` on mutated logs runs with a fixed budget and must find no exception but the
project's own (``ivdc_bench.errors``).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ivdc_bench import results
from ivdc_bench.cli.commands import cli
from ivdc_bench.config import load_config
from ivdc_bench.errors import IvdcBenchError
from ivdc_bench.measured.evaluate import evaluate_logs

REPO = Path(__file__).resolve().parents[1]
CONFIGS = REPO / "configs"
QUICK = CONFIGS / "quick.yaml"
SAMPLE = REPO / "examples" / "track_log"
MAPPING = SAMPLE / "mapping.yaml"
SAMPLE_CSV = sorted(SAMPLE.glob("*.csv"))

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------


def complete_dirs(root: Path) -> set:
    """Every folder under ``root`` whose manifest reads as complete."""
    out = set()
    for m in Path(root).rglob(results.MANIFEST):
        try:
            if json.loads(m.read_text()).get("status") == "complete":
                out.add(m.parent)
        except (OSError, ValueError):
            pass
    return out


def invoke(args, cwd: Path):
    """Run the CLI in-process in ``cwd``; returns the click Result."""
    old = os.getcwd()
    os.chdir(cwd)
    try:
        return CliRunner().invoke(cli, [str(a) for a in args])
    finally:
        os.chdir(old)


def assert_clean(res, code, before=frozenset(), root=None, contains=None):
    """Exit ``code``, no traceback, a message on stderr whose lines are the header and the
    problems (config) or one line; no new complete results folder under ``root``."""
    err = res.stderr
    assert res.exit_code == code, (res.exit_code, res.output, res.exception)
    assert "Traceback" not in res.output, res.output
    assert not isinstance(res.exception, Exception) or isinstance(res.exception, SystemExit), repr(res.exception)
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("ivdc-bench ")
             and not ln.lstrip().startswith(("sis:", "swd:", "dlc:", "read:"))]
    assert lines, "no message"
    if lines[0].startswith("Usage:"):           # click's own usage error: usage, hint, one error line
        assert lines[-1].startswith("Error:") and len(lines) == 3, lines
    elif not lines[0].startswith("error: invalid configuration"):
        assert len(lines) == 1, lines
    if contains is not None:
        assert contains.lower() in err.lower(), err
    if root is not None:
        assert complete_dirs(root) <= set(before), complete_dirs(root) - set(before)


@pytest.fixture
def work(tmp_path):
    (tmp_path / "cfg").mkdir()
    return tmp_path


def write(path: Path, text: str | bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


QUICK_EXT = f"extends: {QUICK}\n"
# A valid controller.hardware.brake_hydraulics, open (the cases add to it).
HYD = ("brake_hydraulics: {build_rate_bar_s: 300, release_rate_bar_s: 1000, gain_front_nm_per_bar: 22, "
       "gain_rear_nm_per_bar: 10, max_pressure_bar: 180")

# --------------------------------------------------------------------------------------------
# Config files: (id, text, words the message must contain); each tried by validate and by run
# --------------------------------------------------------------------------------------------

CONFIG_CASES = [
    ("empty", "", "top level must be a mapping"),
    ("a list", "- a\n- b\n", "top level must be a mapping"),
    ("a scalar", "42\n", "top level must be a mapping"),
    ("syntax", "name: [unclosed\n", "YAML syntax error"),
    ("tab indent", "name: x\n\tvehicle: y\n", "YAML syntax error"),
    ("duplicate key", QUICK_EXT + "name: a\nname: b\n", "duplicate key"),
    ("duplicate nested key", QUICK_EXT + "road: {mu: 0.5, mu: 0.6}\n", "duplicate key"),
    ("set tag", QUICK_EXT + "name: !!set {a, b}\n", "not allowed"),
    ("binary tag", QUICK_EXT + "name: !!binary aGVsbG8=\n", "not allowed"),
    ("python tag", QUICK_EXT + "name: !!python/object:os.system {}\n", "not allowed"),
    ("python name tag", QUICK_EXT + "name: !!python/name:os.system\n", "not allowed"),
    ("custom tag", QUICK_EXT + "name: !custom x\n", "not allowed"),
    ("omap tag", QUICK_EXT + "road: !!omap [{mu: 0.5}]\n", "not allowed"),
    ("timestamp tag", QUICK_EXT + "name: !!timestamp 2024-01-01\n", "not allowed"),
    ("alias bomb", "a: &a [x,x,x,x,x,x,x,x,x]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]\n"
                   "c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]\nd: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]\n"
                   "e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]\n", "nodes after alias expansion"),
    ("small alias bomb", "a: &a [x,x,x,x,x,x,x,x,x,x]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a,*a]\n"
                         "c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b,*b]\nd: [*c,*c,*c,*c,*c,*c,*c,*c,*c,*c,*c]\n",
     "nodes after alias expansion"),
    ("nested 500 deep", "a: " + "[" * 500 + "]" * 500 + "\n", "nested deeper"),
    ("nested mappings 60 deep", "".join("  " * i + f"k{i}:\n" for i in range(60)) + "  " * 60 + "v: 1\n",
     "nested deeper"),
    ("nested 5000 deep", "a: " + "[" * 5000 + "]" * 5000 + "\n", "nested deeper"),
    ("unknown key", QUICK_EXT + "nmae: x\n", "unknown key"),
    ("unknown nested key", QUICK_EXT + "road: {muu: 0.5}\n", "unknown key"),
    ("mu true", QUICK_EXT + "road: {mu: true}\n", "must be a number"),
    ("mu string number", QUICK_EXT + "road: {mu: '0.5'}\n", "must be a number"),
    ("mu word", QUICK_EXT + "road: {mu: slippery}\n", "must be a number"),
    ("mu zero", QUICK_EXT + "road: {mu: 0}\n", "must be >"),
    ("mu negative", QUICK_EXT + "road: {mu: -0.5}\n", "must be >"),
    ("mu huge", QUICK_EXT + "road: {mu: 50}\n", "must be <="),
    ("mu nan", QUICK_EXT + "road: {mu: .nan}\n", "finite"),
    ("mu inf", QUICK_EXT + "road: {mu: .inf}\n", "finite"),
    ("mu list", QUICK_EXT + "road: {mu: [0.5]}\n", "must be a number"),
    ("road a list", QUICK_EXT + "road: [1, 2]\n", "must be a mapping"),
    ("dt tiny", QUICK_EXT + "simulation: {dt_s: 1.0e-12}\n", "dt_s"),
    ("dt zero", QUICK_EXT + "simulation: {dt_s: 0}\n", "must be >"),
    ("dt large", QUICK_EXT + "simulation: {dt_s: 1}\n", "must be <="),
    ("dt bool", QUICK_EXT + "simulation: {dt_s: false}\n", "must be a number"),
    ("output rate 20", QUICK_EXT + "simulation: {output_rate_hz: 20}\n", "output_rate_hz"),
    ("output rate 0", QUICK_EXT + "simulation: {output_rate_hz: 0}\n", "output_rate_hz"),
    ("output rate above 1/dt", QUICK_EXT + "simulation: {output_rate_hz: 5000}\n", "output_rate_hz"),
    ("controller period not a multiple", QUICK_EXT + "simulation: {controller_period_s: 0.0015}\n",
     "whole multiple"),
    ("abort below spin", QUICK_EXT + "simulation: {max_side_slip_abort_deg: 10}\n", "spin_side_slip_deg"),
    ("verify yes please", QUICK_EXT + "simulation: {verify: 'yes please'}\n",
     "simulation.verify: must be true, false or a mapping"),
    ("verify a number", QUICK_EXT + "simulation: {verify: 1}\n", "simulation.verify: must be true, false"),
    ("verify enabled a string", QUICK_EXT + "simulation: {verify: {enabled: 'yes'}}\n",
     "simulation.verify.enabled: must be true or false"),
    ("verify unknown tolerance", QUICK_EXT + "simulation: {verify: {tolerances: {peak_yaw_rate: {abs: 0.1}}}}\n",
     "simulation.verify.tolerances.peak_yaw_rate: unknown key (did you mean 'peak_yaw_rate_deg_s'?)"),
    ("verify tolerance unknown bound", QUICK_EXT + "simulation: {verify: {tolerances: {ratio_1_pct: {absolute: 1}}}}\n",
     "simulation.verify.tolerances.ratio_1_pct.absolute: unknown key"),
    ("verify tolerance negative", QUICK_EXT + "simulation: {verify: {tolerances: {ratio_1_pct: {abs: -0.1}}}}\n",
     "simulation.verify.tolerances.ratio_1_pct.abs: must be >= 0"),
    ("verify tolerance a string", QUICK_EXT + "simulation: {verify: {tolerances: {displacement_m: {abs: '5 mm'}}}}\n",
     "simulation.verify.tolerances.displacement_m.abs: must be a number"),
    ("sis runs 3000", QUICK_EXT + "procedures: {sis: {runs_per_direction: 3000}}\n", "runs_per_direction"),
    ("sis runs 0", QUICK_EXT + "procedures: {sis: {runs_per_direction: 0}}\n", "runs_per_direction"),
    ("sis runs fractional", QUICK_EXT + "procedures: {sis: {runs_per_direction: 2.5}}\n", "integer"),
    ("sis runs true", QUICK_EXT + "procedures: {sis: {runs_per_direction: true}}\n", "must be a number"),
    ("sis speed huge", QUICK_EXT + "procedures: {sis: {speed_kph: 5000}}\n", "speed_kph"),
    ("sis ramp 1e6 s", QUICK_EXT + "procedures: {sis: {ramp_duration_s: 1.0e6}}\n", "ramp_duration_s"),
    ("sis steer rate 1e9", QUICK_EXT + "procedures: {sis: {steer_rate_deg_s: 1.0e9}}\n", "steer_rate_deg_s"),
    ("sis fit window reversed", QUICK_EXT + "procedures: {sis: {fit_window_g: [0.375, 0.1]}}\n", "fit_window_g"),
    ("sis fit window strings", QUICK_EXT + "procedures: {sis: {fit_window_g: ['0.1', '0.4']}}\n",
     "must be a number"),
    ("sis target 5 g", QUICK_EXT + "procedures: {sis: {target_g: 5}}\n", "target_g"),
    ("swd amplitude 1e12", QUICK_EXT + "procedures: {swd: {fixed_amplitudes_deg: [1.0e12]}}\n", "amplitude"),
    ("swd amplitude negative", QUICK_EXT + "procedures: {swd: {fixed_amplitudes_deg: [-60]}}\n", "must be >"),
    ("swd amplitude bool", QUICK_EXT + "procedures: {swd: {fixed_amplitudes_deg: [true]}}\n", "must be a number"),
    ("swd frequency 1000", QUICK_EXT + "procedures: {swd: {frequency_hz: 1000}}\n", "frequency_hz"),
    ("swd direction unknown", QUICK_EXT + "procedures: {swd: {directions: [up]}}\n", "must be one of"),
    ("swd direction repeated", QUICK_EXT + "procedures: {swd: {directions: [ccw, ccw]}}\n", "repeat"),
    ("swd post steer 1e5", QUICK_EXT + "procedures: {swd: {post_steer_s: 1.0e5}}\n", "post_steer_s"),
    ("swd speed string", QUICK_EXT + "procedures: {swd: {speed_kph: fast}}\n", "must be a number"),
    ("dlc amplitude 1e12", QUICK_EXT + "procedures: {dlc: {amplitude_deg: 1.0e12}}\n", "amplitude_deg"),
    ("dlc speed 0", QUICK_EXT + "procedures: {dlc: {speed_kph: 0}}\n", "must be >"),
    ("dlc end before steering", QUICK_EXT + "procedures: {dlc: {end_s: 2.0}}\n", "end_s"),
    # the calibrated plant's and the corrected controller's keys
    ("compliance steer negative", QUICK_EXT + "vehicle: {front_compliance_steer_deg_per_kn: -0.2}\n", "must be >="),
    ("compliance steer huge", QUICK_EXT + "vehicle: {front_compliance_steer_deg_per_kn: 50}\n", "must be <="),
    ("compliance steer string", QUICK_EXT + "vehicle: {front_compliance_steer_deg_per_kn: soft}\n",
     "must be a number"),
    ("roll steer huge", QUICK_EXT + "vehicle: {front_roll_steer_deg_per_deg: 3}\n", "must be <="),
    ("axle stiffness one value", QUICK_EXT + "vehicle: {tire: {axle_cornering_stiffness_n_per_rad: [40000]}}\n",
     "axle_cornering_stiffness_n_per_rad"),
    ("axle stiffness negative", QUICK_EXT + "vehicle: {tire: {axle_cornering_stiffness_n_per_rad: [40000, -1]}}\n",
     "must be >"),
    ("axle stiffness words", QUICK_EXT + "vehicle: {tire: {axle_cornering_stiffness_n_per_rad: stiff}}\n",
     "axle_cornering_stiffness_n_per_rad"),
    ("afs deadband negative", QUICK_EXT + "controller: {afs: {deadband_deg_s: -1}}\n", "must be >="),
    ("afs deadband huge", QUICK_EXT + "controller: {afs: {deadband_deg_s: 1000}}\n", "must be <="),
    ("afs oversteer deadband negative", QUICK_EXT + "controller: {afs: {oversteer_deadband_deg_s: -0.5}}\n",
     "must be >="),
    ("afs oversteer deadband huge", QUICK_EXT + "controller: {afs: {oversteer_deadband_deg_s: 50}}\n", "must be <="),
    ("anti windup word", QUICK_EXT + "controller: {afs: {anti_windup: sometimes}}\n", "anti_windup"),
    ("wheel selection unknown", QUICK_EXT + "controller: {dyc: {wheel_selection: random}}\n", "must be one of"),
    ("front lever unknown", QUICK_EXT + "controller: {dyc: {front_lever: long}}\n", "must be one of"),
    ("afs residual number", QUICK_EXT + "controller: {dyc: {afs_residual: 2}}\n", "afs_residual"),
    ("target filter negative", QUICK_EXT + "controller: {yaw_rate_target_filter_s: -0.1}\n", "must be >="),
    ("target filter huge", QUICK_EXT + "controller: {yaw_rate_target_filter_s: 100}\n", "must be <="),
    ("dlc case unknown", QUICK_EXT + "procedures: {dlc: {cases: [warp]}}\n", "must be one of"),
    ("dlc mu 7", QUICK_EXT + "procedures: {dlc: {mu: 7}}\n", "mu"),
    ("vehicle mass 1e9", QUICK_EXT + "vehicle: {mass_kg: 1.0e9}\n", "mass_kg"),
    ("vehicle mass 0", QUICK_EXT + "vehicle: {mass_kg: 0}\n", "mass_kg"),
    ("vehicle mass string", QUICK_EXT + "vehicle: {mass_kg: '1300'}\n", "must be a number"),
    ("vehicle lf 1 km", QUICK_EXT + "vehicle: {lf_m: 1000}\n", "lf_m"),
    ("steering ratio 1e6", QUICK_EXT + "vehicle: {steering_ratio: 1.0e6}\n", "steering_ratio"),
    ("roll front fraction 2", QUICK_EXT + "vehicle: {roll_stiffness_front_fraction: 2}\n", "fraction"),
    ("tire load 1e12", QUICK_EXT + "vehicle: {tire: {nominal_load_n: 1.0e12}}\n", "nominal_load_n"),
    ("power 1e12", QUICK_EXT + "vehicle: {powertrain: {max_power_w: 1.0e12}}\n", "max_power_w"),
    ("brake torque 1e12", QUICK_EXT + "vehicle: {brake: {max_torque_nm: 1.0e12}}\n", "max_torque_nm"),
    ("vehicle a number", QUICK_EXT + "vehicle: 5\n", "mapping"),
    ("controller weights sum", QUICK_EXT + "controller: {afs: {weight_yaw: 0.3}}\n", "weight"),
    ("controller mode unknown", QUICK_EXT + "controller: {mode: drive}\n", "must be one of"),
    ("hardware unknown key", QUICK_EXT + "controller: {hardware: {sensor: {}}}\n", "unknown key"),
    ("hardware missing file", QUICK_EXT + "controller: {hardware: nowhere.yaml}\n", "nowhere.yaml"),
    ("gyro noise negative", QUICK_EXT + "controller: {hardware: {sensors: {yaw_rate: "
     "{noise_density_deg_s_per_sqrt_hz: -0.01}}}}\n", "must be >="),
    ("gyro bandwidth zero", QUICK_EXT + "controller: {hardware: {sensors: {yaw_rate: {bandwidth_hz: 0}}}}\n",
     "must be >"),
    ("gyro scale error huge", QUICK_EXT + "controller: {hardware: {sensors: {yaw_rate: {scale_error: 0.5}}}}\n",
     "must be <="),
    ("accelerometer off the car", QUICK_EXT + "controller: {hardware: {sensors: "
     "{accelerometer_position_m: [5, 0, 0]}}}\n", "within +-3 m"),
    ("accelerometer position two numbers", QUICK_EXT + "controller: {hardware: {sensors: "
     "{accelerometer_position_m: [0.1, 0]}}}\n", "accelerometer_position_m"),
    ("tone wheel few teeth", QUICK_EXT + "controller: {hardware: {sensors: {wheel_speed: {teeth: 3}}}}\n",
     "must be >="),
    ("tone wheel fractional teeth", QUICK_EXT + "controller: {hardware: {sensors: {wheel_speed: {teeth: 44.5}}}}\n",
     "teeth"),
    ("noise seed negative", QUICK_EXT + "controller: {hardware: {sensors: {seed: -1}}}\n", "must be >="),
    ("bus latency too long", QUICK_EXT + "controller: {hardware: {ecu: {latency_periods: {yaw_rate: 9}}}}\n",
     "must be <="),
    ("ecu period too slow", QUICK_EXT + "controller: {hardware: {ecu: {period_s: 0.05}}}\n", "must be <="),
    ("ecu period not whole steps", QUICK_EXT + "controller: {hardware: {ecu: {period_s: 0.0025}}}\n"
     "simulation: {dt_s: 0.002}\n", "whole multiple"),
    ("speed estimate unknown", QUICK_EXT + "controller: {hardware: {estimation: {speed: gps}}}\n",
     "must be one of"),
    ("mu estimate out of range", QUICK_EXT + "controller: {hardware: {estimation: {mu: 3}}}\n", "0.1, 1.5"),
    ("mu estimate word", QUICK_EXT + "controller: {hardware: {estimation: {mu: wet}}}\n", "mu"),
    ("abs without hydraulics", QUICK_EXT + "controller: {hardware: {brake_hydraulics: null, "
     "abs: {slip_hold: 0.08, slip_release: 0.15}}}\n", "brake_hydraulics"),
    ("abs release inside hold", QUICK_EXT + "controller: {hardware: {" + HYD + "}, "
     "abs: {slip_hold: 0.2, slip_release: 0.1}}}\n", "must exceed slip_hold"),
    ("brake dead time long", QUICK_EXT + "controller: {hardware: {" + HYD + ", dead_time_s: 0.2}}}\n", "must be <="),
    ("brake gain zero", QUICK_EXT + "controller: {hardware: {"
     + HYD.replace("front_nm_per_bar: 22", "front_nm_per_bar: 0") + "}}}\n", "must be >"),
    ("brake hydraulics rate null", QUICK_EXT + "controller: {hardware: {brake_hydraulics: "
     "{build_rate_bar_s: null}}}\n", "build_rate_bar_s"),
    ("brake dead time beyond its buffer", QUICK_EXT + "controller: {hardware: {ecu: {period_s: null}, "
     "brake_hydraulics: {dead_time_s: 0.05}}}\nsimulation: {dt_s: 0.0001, controller_period_s: null}\n",
     "ecu periods"),
    ("afs motor bandwidth zero", QUICK_EXT + "controller: {hardware: {steering_actuator: {bandwidth_hz: 0}}}\n",
     "must be >"),
    ("afs motor damping negative", QUICK_EXT + "controller: {hardware: {steering_actuator: {bandwidth_hz: 10, "
     "damping_ratio: -1}}}\n", "must be >"),
    ("controller enabled string", QUICK_EXT + "controller: {enabled: maybe}\n", "true or false"),
    ("afs max angle 1e9", QUICK_EXT + "controller: {afs: {max_angle_deg: 1.0e9}}\n", "max_angle_deg"),
    ("afs max rate 1e9", QUICK_EXT + "controller: {afs: {max_rate_deg_s: 1.0e9}}\n", "max_rate_deg_s"),
    ("rho breakpoints mismatch", QUICK_EXT + "controller: {rho: {chi: [0, 1], rho: [1, 0, 0]}}\n", "rho"),
    ("gains a number", QUICK_EXT + "controller: {gains: 5}\n", "mapping"),
    ("regulation unknown", QUICK_EXT + "regulation: ece-r79\n", "regulation"),
    ("name empty", QUICK_EXT + "name: ''\n", "name"),
    ("name a list", QUICK_EXT + "name: [a]\n", "string"),
    ("key a number", QUICK_EXT + "1: x\n", "keys must be strings"),
    ("extends missing", "extends: nothing_here.yaml\nname: x\n", "cannot read"),
    ("extends a number", "extends: 5\nname: x\n", "extends"),
    ("extends outside (shadow)", "extends: /etc/shadow\nname: x\n", "outside"),
    ("extends outside (passwd)", "extends: /etc/passwd\nname: x\n", "outside"),
    ("extends dotdot", "extends: ../../../../../../etc/hostname\nname: x\n", "outside"),
    ("extends a directory", "extends: .\nname: x\n", "directory"),
    ("extends dev zero", "extends: /dev/zero\nname: x\n", "outside"),
    ("extends self", "extends: self.yaml\nname: x\n", "cycle"),
    ("output directory absolute", QUICK_EXT + "output: {directory: /tmp/elsewhere}\n", "relative"),
    ("output directory dotdot", QUICK_EXT + "output: {directory: ../../elsewhere}\n", "relative"),
    ("output directory empty", QUICK_EXT + "output: {directory: ''}\n", "empty"),
    ("work bound", QUICK_EXT + "procedures: {sis: {runs_per_direction: 20, ramp_duration_s: 500}}\n"
                               "simulation: {dt_s: 1.0e-5, output_rate_hz: 50}\n", "simulated steps"),
    ("memory bound", QUICK_EXT + "procedures: {sis: {runs_per_direction: 20, ramp_duration_s: 590}}\n"
                                 "simulation: {dt_s: 1.0e-4, output_rate_hz: 10000}\n", "GiB"),
    ("not utf-8", b"name: \xff\xfe\x00bad\n", "UTF-8"),
    ("nul bytes", b"name: a\x00b\n", "YAML"),
    ("robustness samples 0", QUICK_EXT + "procedures: {robustness: {samples: 0}}\n", "samples"),
    ("held-out variant named twice", QUICK_EXT + "procedures: {held_out: {variants: [{name: a, mu: 0.8}, "
                                         "{name: a, mu: 0.9}]}}\n", "must be unique"),
    ("robustness samples string", QUICK_EXT + "procedures: {robustness: {samples: 'ten'}}\n", "integer"),
    ("study duration 1e6", QUICK_EXT + "procedures: {studies: {steering_ratio: {duration_s: 1.0e6, cases: "
                                       "[{kind: constant, speed_kph: 80, handwheel_deg: 20}]}}}\n", "duration_s"),
    ("replay no logs", QUICK_EXT + "procedures: {replay: {logs: []}}\n", "procedures.replay.logs"),
    ("replay no such log", QUICK_EXT + "procedures: {replay: {logs: [no/such/*.csv]}}\n", "no log file matches"),
    ("replay no mapping file", QUICK_EXT + f"procedures: {{replay: {{logs: ['{SAMPLE_CSV[0]}'], "
                                           "mapping: nope.yaml}}\n", "cannot read the mapping"),
    ("replay bad mapping", QUICK_EXT + f"procedures: {{replay: {{logs: ['{SAMPLE_CSV[0]}'], mapping: '{QUICK}'}}}}\n",
     "unknown key"),
    ("replay longitudinal", QUICK_EXT + f"procedures: {{replay: {{logs: ['{SAMPLE_CSV[0]}'], longitudinal: brake}}}}\n",
     "procedures.replay.longitudinal"),
    ("replay unknown key", QUICK_EXT + f"procedures: {{replay: {{logs: ['{SAMPLE_CSV[0]}'], speed_kph: 80}}}}\n",
     "procedures.replay.speed_kph"),
    ("fmu timeout zero", QUICK_EXT + "simulation: {fmu_call_timeout_s: 0}\n", "must be >"),
    ("fmu timeout a week", QUICK_EXT + "simulation: {fmu_call_timeout_s: 604800}\n", "must be <="),
    ("fmu timeout words", QUICK_EXT + "simulation: {fmu_call_timeout_s: forever}\n", "must be a number"),
    ("iso7401 speed 0", QUICK_EXT + "procedures: {iso7401: {speed_kph: 0}}\n", "procedures.iso7401.speed_kph"),
    ("iso7401 lateral acceleration 2 g", QUICK_EXT + "procedures: {iso7401: {lateral_acceleration_g: 2}}\n",
     "must be <="),
    ("iso7401 vehicle unknown", QUICK_EXT + "procedures: {iso7401: {vehicles: [robot]}}\n", "must be one of"),
    ("iso7401 direction repeated", QUICK_EXT + "procedures: {iso7401: {directions: [ccw, ccw]}}\n", "repeat"),
    ("iso7401 ramp 0", QUICK_EXT + "procedures: {iso7401: {step: {ramp_s: 0}}}\n", "procedures.iso7401.step.ramp_s"),
    ("iso7401 steady longer than hold", QUICK_EXT + "procedures: {iso7401: {step: {hold_s: 1, steady_s: 2}}}\n",
     "shorter than hold_s"),
    ("iso7401 input unknown", QUICK_EXT + "procedures: {iso7401: {frequency_response: {input: chirp}}}\n",
     "must be one of"),
    ("iso7401 pulse spectrum zero", QUICK_EXT + "procedures: {iso7401: {frequency_response: {pulse_s: 1.0}}}\n",
     "first zero"),
    ("iso7401 random segment", QUICK_EXT + "procedures: {iso7401: {frequency_response: {input: random, "
                                           "random_s: 10, segment_s: 8}}}\n", "half of random_s"),
    ("iso7401 unknown key", QUICK_EXT + "procedures: {iso7401: {step: {angle_deg: 10}}}\n",
     "procedures.iso7401.step.angle_deg"),
]


def _config_file(work: Path, case_id: str, text) -> Path:
    path = work / "cfg" / "self.yaml" if case_id == "extends self" else work / "cfg" / "bad.yaml"
    return write(path, text)


@pytest.mark.parametrize("command", ["validate", "run"])
@pytest.mark.parametrize("case_id,text,words", CONFIG_CASES, ids=[c[0] for c in CONFIG_CASES])
def test_bad_config(work, command, case_id, text, words):
    path = _config_file(work, case_id, text)
    args = [command, path] + (["-o", work / "out", "-q", "--no-report", "-j", "1"] if command == "run" else [])
    res = invoke(args, work)
    assert_clean(res, 2, root=work, contains=words)
    assert not (work / "out").exists()
    if "passwd" in case_id or "shadow" in case_id:
        assert "root:" not in res.output


def test_catalogue_has_200_cases():
    n = (2 * len(CONFIG_CASES) + 2 * len(SET_CASES) + len(SPECIAL_CONFIGS) + len(RESULTS_CASES)
         + len(LOG_CASES) + len(MAPPING_CASES) + len(ARG_CASES) + len(PART_CASES) + len(TOLERANCE_CASES))
    assert n >= 200, n


# --------------------------------------------------------------------------------------------
# Special files as the config
# --------------------------------------------------------------------------------------------

SPECIAL_CONFIGS = ["fifo", "dev zero", "directory", "missing", "too large", "dev null", "unreadable"]


@pytest.mark.parametrize("kind", SPECIAL_CONFIGS)
def test_special_config_file(work, kind):
    path = work / "cfg" / "special.yaml"
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "dev zero":
        path = Path("/dev/zero")
    elif kind == "dev null":
        path = Path("/dev/null")
    elif kind == "directory":
        path = work / "cfg"
    elif kind == "too large":
        write(path, "name: x\n" + "# padding\n" * 200_000)
    elif kind == "unreadable":
        write(path, "name: x\n")
        path.chmod(0)
        if os.access(path, os.R_OK):   # root reads anything: an unreadable file cannot be made
            path.chmod(0o644)
            path = work / "cfg" / "absent.yaml"
    else:
        path = work / "cfg" / "absent.yaml"
    t0 = time.perf_counter()
    res = invoke(["validate", path], work)
    assert time.perf_counter() - t0 < 10
    assert_clean(res, 2, root=work)


# --------------------------------------------------------------------------------------------
# --set overrides: charged to --set, never to the file
# --------------------------------------------------------------------------------------------

SET_CASES = [
    ("road.mu=true", "must be a number"), ("road.mu='0.5'", "must be a number"), ("road.mu=abc", "number"),
    ("road.mu=-1", "must be >"), ("road.mu=1e9", "must be <="), ("road.mu=[", "not valid YAML"),
    ("road.mu", "expected KEY=VALUE"), ("=0.5", "bad key path"), ("road..mu=0.5", "bad key path"),
    ("road.muu=0.5", "unknown key"), ("simulation.dt_s=1e-12", "dt_s"), ("simulation.output_rate_hz=20", "output"),
    ("procedures.sis.runs_per_direction=3000", "runs_per_direction"),
    ("procedures.dlc.amplitude_deg=1e12", "amplitude_deg"), ("road.mu=!!set {a}", "not allowed"),
    ("road.mu=!!python/object:os.system {}", "not allowed"), ("name=!!binary aGk=", "not allowed"),
    ("road={mu: 0.5, mu: 0.6}", "duplicate key"), ("vehicle.mass_kg=1e9", "mass_kg"),
    ("controller.gains=/etc/passwd", "outside"), ("controller.gains=nothing.yaml", "cannot read"),
    ("procedures.swd.directions=[up]", "must be one of"), ("procedures.swd.frequency_hz=1e6", "frequency"),
    ("output.directory=/abs/path", "relative"), ("simulation=5", "mapping"),
    ("controller.sliding_law=fuzzy", "boundary_layer"), ("controller.boundary_layer.yaw_rate_error_deg_s=0", "> 0"),
    ("controller.boundary_layer.dyc_surface_deg=1e6", "<="), ("controller.boundary_layer.width=1", "unknown key"),
    ("controller.dyc.engagement_ramp_deg_s=-1", ">="), ("controller.stability_index_filter_s=5", "<="),
    ("procedures.held_out={variants: [{name: a}, {name: a}]}", "unique"),
    ("procedures.held_out={variants: [{name: a, mu: 0}]}", "mu"), ("procedures.held_out={variants: []}", "at least"),
    ("controller.tuning={summary: ''}", "must not be empty"),
    ("controller.tuning={summary: s, conditions: {speed_kph: -80}}", "must be >"),
    ("simulation.verify=yes please", "simulation.verify: must be true, false or a mapping"),
    ("simulation.verify.tolerances.ratio_1_pct.rel=-1", "must be >= 0"),
]


@pytest.mark.parametrize("command", ["validate", "run"])
@pytest.mark.parametrize("item,words", SET_CASES, ids=[c[0] for c in SET_CASES])
def test_bad_set(work, command, item, words):
    args = [command, QUICK, "--set", item] + (["-o", work / "out", "-q", "--no-report", "-j", "1"]
                                              if command == "run" else [])
    res = invoke(args, work)
    assert_clean(res, 2, root=work, contains=words)
    problems = [ln.strip() for ln in res.stderr.splitlines()[1:] if ln.strip()]
    assert problems and all(p.startswith("--set") for p in problems), problems
    assert not (work / "out").exists()


def test_validate_and_run_check_the_same_work_bound(work):
    """validate refuses exactly what run refuses (the work bound is the loader's)."""
    items = ["--set", "procedures.sis.runs_per_direction=20", "--set", "procedures.sis.ramp_duration_s=590",
             "--set", "simulation.dt_s=1.0e-5"]
    a = invoke(["validate", QUICK, *items], work)
    b = invoke(["run", QUICK, *items, "-o", work / "out", "-q"], work)
    assert a.exit_code == b.exit_code == 2 and a.stderr == b.stderr


# --------------------------------------------------------------------------------------------
# validate of a vehicle or controller file alone
# --------------------------------------------------------------------------------------------

PART_CASES = [
    ("vehicle ok", CONFIGS / "vehicles" / "thesis_table31.yaml", [], 0, "valid vehicle file"),
    ("controller ok", CONFIGS / "controllers" / "ivdc.yaml", [], 0, "valid controller file"),
    ("vehicle --kind", CONFIGS / "vehicles" / "thesis_table31.yaml", ["--kind", "vehicle"], 0, "valid"),
    ("vehicle as controller", CONFIGS / "vehicles" / "thesis_table31.yaml", ["--kind", "controller"], 2,
     "unknown key"),
    ("vehicle bad mass", CONFIGS / "vehicles" / "thesis_table31.yaml", ["--set", "mass_kg=true"], 2,
     "must be a number"),
    ("controller bad weight", CONFIGS / "controllers" / "ivdc.yaml", ["--set", "afs.weight_yaw=2"], 2, "weight"),
    ("bad kind", CONFIGS / "controllers" / "ivdc.yaml", ["--kind", "tire"], 2, "invalid value"),
]


@pytest.mark.parametrize("case_id,path,extra,code,words", PART_CASES, ids=[c[0] for c in PART_CASES])
def test_validate_part(work, case_id, path, extra, code, words):
    res = invoke(["validate", path, *extra], work)
    if code == 0:
        assert res.exit_code == 0 and words in res.stdout, res.output
    else:
        assert_clean(res, code, contains=words)


# --------------------------------------------------------------------------------------------
# Results folders given to report
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def measured_results(tmp_path_factory):
    """A complete results folder of the sample logs (evaluate, no report)."""
    out = tmp_path_factory.mktemp("measured") / "out"
    evaluate_logs(SAMPLE_CSV, MAPPING, out_dir=out, render_report=False)
    return out


def _damage(run_dir: Path, how: str):
    m, s = run_dir / results.MANIFEST, run_dir / results.SUMMARY
    manifest = json.loads(m.read_text())
    damage = {
        "manifest missing": lambda: m.unlink(),
        "manifest empty": lambda: m.write_text(""),
        "manifest not json": lambda: m.write_text("{not json"),
        "manifest a list": lambda: m.write_text("[1, 2]"),
        "manifest binary": lambda: m.write_bytes(b"\xff\xfe\x00"),
        "manifest a directory": lambda: (m.unlink(), m.mkdir()),
        "status running": lambda: m.write_text(json.dumps({**manifest, "status": "running"})),
        "status failed": lambda: m.write_text(json.dumps({**manifest, "status": "failed",
                                                          "status_reason": "boom"})),
        "status interrupted": lambda: m.write_text(json.dumps({**manifest, "status": "interrupted"})),
        "status missing": lambda: m.write_text(json.dumps({k: v for k, v in manifest.items() if k != "status"})),
        "summary missing": lambda: s.unlink(),
        "summary empty": lambda: s.write_text(""),
        "summary truncated": lambda: s.write_text(s.read_text()[:100]),
        "summary a list": lambda: s.write_text("[]"),
        "summary without verdict": lambda: s.write_text(json.dumps({"tables": {}})),
        "summary tables a list": lambda: s.write_text(json.dumps({"verdict": {}, "tables": []})),
        "summary a directory": lambda: (s.unlink(), s.mkdir()),
        "summary rows strings": lambda: _edit_summary(s, lambda d: d["tables"].update(swd=["a", "b"])),
        "summary table a string": lambda: _edit_summary(s, lambda d: d["tables"].update(sis="rows")),
        "summary section a string": lambda: _edit_summary(s, lambda d: d.update(swd="judged")),
        "summary notes numbers": lambda: _edit_summary(s, lambda d: d.update(notes=[1, 2])),
        "summary verdicts strings": lambda: _edit_summary(s, lambda d: d["swd"].update(verdicts={"measured": "x"})),
    }
    damage[how]()


def _edit_summary(path: Path, edit):
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))


RESULTS_CASES = ["manifest missing", "manifest empty", "manifest not json", "manifest a list", "manifest binary",
                 "manifest a directory", "status running", "status failed", "status interrupted", "status missing",
                 "summary missing", "summary empty", "summary truncated", "summary a list",
                 "summary without verdict", "summary tables a list", "summary a directory",
                 "summary rows strings", "summary table a string", "summary section a string",
                 "summary notes numbers", "summary verdicts strings",
                 "no such folder", "a file", "empty folder", "staging folder"]


@pytest.mark.parametrize("how", RESULTS_CASES)
def test_report_refuses_damaged_results(tmp_path, measured_results, how):
    import shutil

    run_dir = tmp_path / "copy"
    if how == "no such folder":
        pass
    elif how == "a file":
        write(run_dir, "x")
    elif how == "empty folder":
        run_dir.mkdir()
    elif how == "staging folder":
        shutil.copytree(measured_results, run_dir)
        results.set_status(run_dir, "interrupted", "killed")
    else:
        shutil.copytree(measured_results, run_dir)
        _damage(run_dir, how)
    res = invoke(["report", run_dir], tmp_path)
    assert_clean(res, 2)
    assert not (run_dir / "report.html").exists() or how in ("a file",)
    msg = res.stderr
    if how.startswith("status") and how != "status missing":
        assert how.split()[1] in msg
    if how.startswith("summary") and how != "summary missing" and "directory" not in how:
        assert "summary.json" in msg


@pytest.mark.parametrize("how", ["missing", "truncated", "garbage", "empty"])
def test_report_with_a_damaged_time_series_says_so_and_exits_7(tmp_path, measured_results, how):
    import shutil

    run_dir = tmp_path / "copy"
    shutil.copytree(measured_results, run_dir)
    ts = run_dir / "timeseries" / "swd.parquet"
    if how == "missing":
        ts.unlink()
    elif how == "truncated":
        ts.write_bytes(ts.read_bytes()[: ts.stat().st_size // 2])
    elif how == "garbage":
        ts.write_bytes(os.urandom(4096))
    else:
        ts.write_bytes(b"")
    res = invoke(["report", run_dir], tmp_path)
    assert res.exit_code == 7, res.output
    assert "Traceback" not in res.output
    assert (run_dir / "report.html").is_file() and res.stdout.strip().endswith("report.html")
    warnings = [ln for ln in res.stderr.splitlines() if ln.startswith("warning: the report is incomplete: ")]
    assert warnings and all("swd.parquet" in w for w in warnings), res.stderr
    assert len(warnings) == len(set(warnings))
    assert ("missing" if how == "missing" else "damaged") in warnings[0]


def test_report_of_intact_results_exits_0_without_warnings(tmp_path, measured_results):
    import shutil

    run_dir = tmp_path / "copy"
    shutil.copytree(measured_results, run_dir)
    res = invoke(["report", run_dir], tmp_path)
    assert res.exit_code == 0 and "warning" not in res.stderr, res.output


@pytest.mark.parametrize("command", ["run", "evaluate"])
def test_an_unwritable_output_names_the_folder_typed_not_its_lock(tmp_path, command):
    write(tmp_path / "afile", "x")
    out = tmp_path / "afile" / "out"          # below a file: nothing can be made there, even by root
    args = (["run", QUICK, "-o", out, "-q", "--no-report", "-j", "1"] if command == "run"
            else ["evaluate", GOOD, "--mapping", MAPPING, "--a-deg", "22.5", "-o", out, "--no-report"])
    res = invoke(args, tmp_path)
    assert_clean(res, 2, contains=f"{out}: cannot write the results there")
    assert ".lock" not in res.stderr


def test_report_renders_when_every_swd_run_diverged(tmp_path, measured_results):
    import shutil

    run_dir = tmp_path / "diverged"
    shutil.copytree(measured_results, run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    for row in summary["tables"]["swd"]:
        row.update(outcome="diverged", ratio_1_pct=None, ratio_175_pct=None, displacement_m=None,
                   peak_yaw_rate_deg_s=None, passed=False)
    (run_dir / "summary.json").write_text(json.dumps(summary))
    res = invoke(["report", run_dir], tmp_path)
    assert res.exit_code == 0, res.output
    assert (run_dir / "report.html").stat().st_size > 1000


# --------------------------------------------------------------------------------------------
# Measured logs given to evaluate (each with a good file beside it: the good one is judged)
# --------------------------------------------------------------------------------------------

GOOD = SAMPLE / "swd_ccw_3A.csv"


def _sample():
    return pd.read_csv(GOOD)


def _csv(df, **kw):
    return df.to_csv(index=False, **kw)


def _stuck(df):
    return df.assign(**{"YawRate[deg/s]": 0.35})


def _dead(df):
    return df.assign(**{"YawRate[deg/s]": 0.0})


def _unit_mismatch(df):
    return df.assign(**{"AccY[g]": df["AccY[g]"] * 9.80665})


LOG_CASES = {
    "stuck yaw rate": (lambda: _csv(_stuck(_sample())), "stuck sensor"),
    "dead yaw rate": (lambda: _csv(_dead(_sample())), "dead channel"),
    "dead lateral acceleration": (lambda: _csv(_sample().assign(**{"AccY[g]": 0.0})), "dead channel"),
    "dead handwheel": (lambda: _csv(_sample().assign(**{"SWA[deg]": 0.0})), "dead channel"),
    "stuck handwheel": (lambda: _csv(_sample().assign(**{"SWA[deg]": 12.0})), "stuck"),
    "a_y in m/s^2 mapped as g": (lambda: _csv(_unit_mismatch(_sample())), "unit"),   # status implausible
    "yaw rate in rad/s mapped as deg/s": (lambda: _csv(_sample().assign(
        **{"YawRate[deg/s]": _sample()["YawRate[deg/s]"] / 57.3})), "unit"),
    "yaw rate x 100": (lambda: _csv(_sample().assign(**{"YawRate[deg/s]": _sample()["YawRate[deg/s]"] * 100})),
                       "yaw rate"),
    "a_y x 1000": (lambda: _csv(_sample().assign(**{"AccY[g]": _sample()["AccY[g]"] * 1000})), "lateral"),
    "empty file": (lambda: "", "empty"),
    "header only": (lambda: ",".join(_sample().columns) + "\n", ""),
    "binary garbage": (lambda: bytes(range(256)) * 10, ""),
    "not utf-8": (lambda: _csv(_sample()).encode("utf-16"), ""),
    "missing yaw column": (lambda: _csv(_sample().drop(columns=["YawRate[deg/s]"])), "not in the file"),
    "missing time column": (lambda: _csv(_sample().drop(columns=["Time[ms]"])), "not in the file"),
    "text in a column": (lambda: _csv(_sample().assign(**{"SWA[deg]": "abc"})), ""),
    "NaN gap": (lambda: _csv(_sample().assign(**{"AccY[g]": _sample()["AccY[g]"].where(
        (_sample().index < 300) | (_sample().index > 320))})), "nan"),
    "inf values": (lambda: _csv(_sample().assign(**{"AccY[g]": np.inf})), ""),
    "duplicated time": (lambda: _csv(pd.concat([_sample().iloc[:400], _sample().iloc[399:]])), "time"),
    "reversed time": (lambda: _csv(_sample().iloc[::-1]), "time"),
    "constant time": (lambda: _csv(_sample().assign(**{"Time[ms]": 5.0})), "time"),
    "too short": (lambda: _csv(_sample().iloc[:50]), ""),
    "one row": (lambda: _csv(_sample().iloc[:1]), ""),
    "10 Hz": (lambda: _csv(_sample().iloc[::20]), ""),
    "units row undeclared": (lambda: ",".join(_sample().columns) + "\n" + "ms,deg,deg/s,g,deg,km/h\n"
                             + _csv(_sample()).split("\n", 1)[1], "units row"),
    "semicolons with decimal commas": (lambda: _csv(_sample(), sep=";", decimal=","), ""),
    "ragged rows": (lambda: _csv(_sample()) + "1,2,3,4,5,6,7,8,9\n", ""),
    "huge values": (lambda: _csv(_sample().assign(**{"SWA[deg]": 1e300})), ""),
}


@pytest.mark.parametrize("case_id", list(LOG_CASES))
def test_bad_log_reported_and_the_good_one_judged(tmp_path, case_id):
    make, words = LOG_CASES[case_id]
    bad = write(tmp_path / "logs" / "bad.csv", make())
    out = tmp_path / "out"
    res = invoke(["evaluate", GOOD, bad, "--mapping", MAPPING, "--a-deg", "22.5", "-o", out, "--no-report"],
                 tmp_path)
    assert res.exit_code in (1, 4), res.output             # never a plain PASS with a bad file
    assert "Traceback" not in res.output
    files = pd.read_csv(out / "tables" / "files.csv")
    status = dict(zip(files["file"].map(lambda f: Path(f).name), files["status"]))
    message = dict(zip(files["file"].map(lambda f: Path(f).name), files["message"].fillna("")))
    assert status["swd_ccw_3A.csv"] == "judged"
    assert status["bad.csv"] != "judged", message["bad.csv"]
    assert words.lower() in message["bad.csv"].lower(), message["bad.csv"]


def test_stuck_unit_mismatch_and_dead_logs_are_implausible_and_the_good_ones_judged(tmp_path):
    logs = tmp_path / "logs"
    for name, fn in (("stuck.csv", _stuck), ("mismatch.csv", _unit_mismatch), ("dead.csv", _dead)):
        write(logs / name, _csv(fn(_sample())))
    out = tmp_path / "out"
    res = invoke(["evaluate", *SAMPLE_CSV, logs / "stuck.csv", logs / "mismatch.csv", logs / "dead.csv",
                  "--mapping", MAPPING, "-o", out, "--no-report"], tmp_path)
    assert res.exit_code in (1, 4) and "Traceback" not in res.output
    files = pd.read_csv(out / "tables" / "files.csv")
    by = {Path(f).name: (s, m) for f, s, m in zip(files["file"], files["status"], files["message"])}
    for name in ("stuck.csv", "mismatch.csv", "dead.csv"):
        assert by[name][0] == "implausible", by[name]
    assert all(by[p.name][0] == "judged" for p in SAMPLE_CSV)
    assert "PASS: " not in res.stdout.splitlines()[0][:6]


MAPPING_CASES = {
    "not yaml": ("channels: [", "YAML"),
    "a list": ("- a\n", ""),
    "unknown key": ("chanels: {}\n", ""),
    "unknown unit": (MAPPING.read_text().replace("unit: g}", "unit: furlong}"), "unit"),
    "no time": ("channels:\n  handwheel: {column: SWA}\n  yaw_rate: {column: Y}\n  lateral_acceleration: "
                "{column: A}\n", ""),
    "mass string": (MAPPING.read_text().replace("vehicle_mass_kg: 1700", "vehicle_mass_kg: heavy"), ""),
    "mass negative": (MAPPING.read_text().replace("vehicle_mass_kg: 1700", "vehicle_mass_kg: -1"), ""),
    "empty": ("", ""),
    "delimiter equals decimal": (MAPPING.read_text() + "csv: {delimiter: ',', decimal: ','}\n", ""),
    "unknown encoding": (MAPPING.read_text() + "csv: {encoding: klingon}\n", ""),
    "max_gap_s beyond 200 ms": (MAPPING.read_text() + "max_gap_s: 0.5\n", "max_gap_s"),
    "max_gap_s zero": (MAPPING.read_text() + "max_gap_s: 0\n", "max_gap_s"),
    "side slip in g": (MAPPING.read_text().replace("channels:", "channels:\n  side_slip: {column: B, unit: g}", 1),
                       "side_slip.unit"),
    "skip_rows past the file": (MAPPING.read_text() + "csv: {skip_rows: 100000000}\n", "exceeds the file's"),
    "units row that is data": (MAPPING.read_text() + "csv: {units_row: true}\n", "units_row is true"),
}

#: validate-model's tolerance files: (text, words of the one problem line); each exit 2, nothing written.
TOLERANCE_CASES = {
    "unknown variable": ("swd: {time_histories: {yaw: {abs: 1}}}\n", "swd.time_histories.yaw: unknown key"),
    "negative abs": ("sis: {cross_plots: {roll_deg: {abs: -0.1}}}\n", "sis.cross_plots.roll_deg.abs"),
    "rel above 1": ("swd: {metrics: {peak_yaw_rate_deg_s: {abs: 1, rel: 2}}}\n", "peak_yaw_rate_deg_s.rel"),
    "shift too long": ("swd: {time_histories: {handwheel_deg: {abs: 1, shift_s: 3}}}\n", "shift_s"),
    "two runs": ("min_runs: 2\n", "min_runs"),
    "range upside down": ("sis: {ay_min_g: 0.5, ay_max_g: 0.2}\n", "sis.ay_max_g"),
    "not yaml": ("swd: [", "cannot read the tolerances"),
    "a number": ("3\n", "must be a YAML mapping"),
}


@pytest.mark.parametrize("case_id", list(TOLERANCE_CASES))
def test_bad_tolerance_file(tmp_path, case_id):
    text, words = TOLERANCE_CASES[case_id]
    tol = write(tmp_path / "tol.yaml", text)
    res = invoke(["validate-model", QUICK, GOOD, "--mapping", MAPPING, "--tolerances", tol, "-o", tmp_path / "out"],
                 tmp_path)
    assert_clean(res, 2, root=tmp_path, contains=words)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("case_id", list(MAPPING_CASES))
def test_bad_mapping(tmp_path, case_id):
    text, words = MAPPING_CASES[case_id]
    mapping = write(tmp_path / "map.yaml", text)
    out = tmp_path / "out"
    res = invoke(["evaluate", GOOD, "--mapping", mapping, "-o", out, "--no-report"], tmp_path)
    assert res.exit_code in (1, 2, 4), res.output
    assert "Traceback" not in res.output
    if res.exit_code == 2 and not out.exists():    # the mapping is refused: nothing is written
        assert_clean(res, 2, root=tmp_path, contains=words)
    elif res.exit_code == 2:                         # no usable file: an evaluation without a verdict
        summary = json.loads((out / "summary.json").read_text())
        assert summary["verdict"]["passed"] is None and summary["verdict"]["gated"] is False
        files = pd.read_csv(out / "tables" / "files.csv")
        assert (files["status"] != "judged").all()
    else:                                    # a per-file problem: the file is listed, not judged
        files = pd.read_csv(out / "tables" / "files.csv")
        assert (files["status"] != "judged").all()
        assert words.lower() in " ".join(files["message"].fillna("")).lower()


ARG_CASES = [
    (["--a-deg", "-5"], "--a-deg"), (["--a-deg", "nan"], "--a-deg"), (["--a-deg", "inf"], "--a-deg"),
    (["--mass-kg", "0"], "--mass-kg"), (["--mass-kg", "-1"], "--mass-kg"), (["--fit-window-g", "0.5", "0.1"], "fit"),
    (["--fit-window-g", "0.4", "0.5"], "fit"), (["--regulation", "ece-r79"], "regulation"),
    (["--no-such-option"], "no such option"), (["--mapping", "/nonexistent/map.yaml"], ""),
]


@pytest.mark.parametrize("extra,words", ARG_CASES, ids=[" ".join(c[0]) for c in ARG_CASES])
def test_bad_evaluate_arguments(tmp_path, extra, words):
    out = tmp_path / "out"
    res = invoke(["evaluate", GOOD, "--mapping", MAPPING, "-o", out, "--no-report", *extra], tmp_path)
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output and words.lower() in res.output.lower()
    assert not out.exists()


@pytest.mark.parametrize("what", ["no such file", "directory without logs", "unknown suffix", "fifo log"])
def test_bad_data_arguments(tmp_path, what):
    out = tmp_path / "out"
    if what == "no such file":
        data = [tmp_path / "absent.csv"]
    elif what == "directory without logs":
        (tmp_path / "d").mkdir()
        data = [tmp_path / "d"]
    elif what == "unknown suffix":
        data = [write(tmp_path / "log.xyz", "a,b\n1,2\n")]
    else:
        os.mkfifo(tmp_path / "pipe.csv")
        data = [tmp_path / "pipe.csv"]
    t0 = time.perf_counter()
    res = invoke(["evaluate", *data, "--mapping", MAPPING, "-o", out, "--no-report"], tmp_path)
    assert time.perf_counter() - t0 < 10
    assert res.exit_code == 2 and "Traceback" not in res.output, res.output


# --------------------------------------------------------------------------------------------
# Concurrent runs, locks, staging
# --------------------------------------------------------------------------------------------


def test_a_live_lock_is_refused_naming_it(tmp_path):
    out = tmp_path / "out"
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        write(results.lock_path(out), f"{holder.pid}\n")
        res = invoke(["evaluate", GOOD, "--mapping", MAPPING, "--a-deg", "22.5", "-o", out, "--no-report"],
                     tmp_path)
        assert_clean(res, 2, root=tmp_path, contains=str(results.lock_path(out)))
        assert not out.exists()
    finally:
        holder.kill()
        holder.wait()


def test_a_stale_lock_is_taken_over_and_an_orphan_stage_marked_interrupted(tmp_path):
    out = tmp_path / "out"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    write(results.lock_path(out), f"{dead.pid}\n")
    orphan = results.staging_path(out, dead.pid)
    write(orphan / results.MANIFEST, json.dumps({"status": "running"}))
    res = invoke(["evaluate", GOOD, "--mapping", MAPPING, "--a-deg", "22.5", "-o", out, "--no-report"], tmp_path)
    assert res.exit_code in (0, 1, 4), res.output
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"
    assert json.loads((orphan / "manifest.json").read_text())["status"] == "interrupted"
    assert not results.lock_path(out).exists()


def test_two_runs_into_one_folder_do_not_mix(tmp_path):
    """The second run replaces the first whole: no file of the first is left."""
    out = tmp_path / "out"
    evaluate_logs(SAMPLE_CSV, MAPPING, out_dir=out, render_report=False)
    assert (out / "tables" / "sis.csv").exists()
    evaluate_logs([GOOD], MAPPING, out_dir=out, render_report=False, a_deg=22.5)
    assert not (out / "tables" / "sis.csv").exists()
    assert not (out / "timeseries" / "sis.parquet").exists()
    assert not list(tmp_path.glob("out.staging-*")) and not results.lock_path(out).exists()


def test_a_failure_mid_run_leaves_a_failed_stage_and_the_old_results(tmp_path, monkeypatch):
    out = tmp_path / "out"
    evaluate_logs([GOOD], MAPPING, out_dir=out, render_report=False, a_deg=22.5)
    before = (out / "manifest.json").read_text()
    import ivdc_bench.measured.evaluate as ev

    def boom(*a, **k):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(ev, "series_summary", boom)
    res = invoke(["evaluate", GOOD, "--mapping", MAPPING, "--a-deg", "22.5", "-o", out, "--no-report"], tmp_path)
    assert_clean(res, 3, contains="disk on fire")
    assert (out / "manifest.json").read_text() == before
    stage = results.staging_path(out)
    manifest = json.loads((stage / "manifest.json").read_text())
    assert manifest["status"] == "failed" and "disk on fire" in manifest["status_reason"]
    assert invoke(["report", stage], tmp_path).exit_code == 2


def test_keyboard_interrupt_exits_130_and_marks_interrupted(tmp_path, monkeypatch):
    out = tmp_path / "out"
    import ivdc_bench.measured.evaluate as ev

    def interrupt(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(ev, "series_summary", interrupt)
    res = invoke(["evaluate", GOOD, "--mapping", MAPPING, "--a-deg", "22.5", "-o", out, "--no-report"], tmp_path)
    assert_clean(res, 130, root=tmp_path, contains="interrupted")
    assert not out.exists()
    assert json.loads((results.staging_path(out) / "manifest.json").read_text())["status"] == "interrupted"


@pytest.mark.parametrize("exc,code", [(MemoryError(), 3), (RecursionError("deep"), 3), (ValueError("v"), 3),
                                      (OSError(28, "No space left on device"), 2), (ZeroDivisionError(), 3)])
def test_any_exception_is_one_line_and_debug_adds_the_traceback(tmp_path, monkeypatch, exc, code):
    import ivdc_bench.measured.evaluate as ev

    def fail(*a, **k):
        raise exc

    monkeypatch.setattr(ev, "series_summary", fail)
    args = ["evaluate", GOOD, "--mapping", MAPPING, "--a-deg", "22.5", "-o", tmp_path / "o", "--no-report"]
    assert_clean(invoke(args, tmp_path), code, root=tmp_path)
    res = invoke(args + ["--debug"], tmp_path)
    assert res.exit_code == code and "Traceback" in res.stderr


def test_bad_scheduler_is_a_usage_error_within_seconds(tmp_path):
    t0 = time.perf_counter()
    res = invoke(["run", QUICK, "-o", tmp_path / "out", "-q", "--executor", "dask", "--scheduler", "nonsense"],
                 tmp_path)
    assert time.perf_counter() - t0 < 20
    assert_clean(res, 2, root=tmp_path, contains="scheduler")


def test_scheduler_without_dask_executor_is_a_usage_error(tmp_path):
    res = invoke(["run", QUICK, "-o", tmp_path / "out", "-q", "--scheduler", "tcp://127.0.0.1:1"], tmp_path)
    assert_clean(res, 2, root=tmp_path, contains="--executor dask")


# --------------------------------------------------------------------------------------------
# Outcomes, not crashes (end to end: slow)
# --------------------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("override", ["road.mu=0.1", "procedures.sis.speed_kph=5"])
def test_a_not_reached_is_an_outcome(tmp_path, override):
    out = tmp_path / "out"
    res = invoke(["run", QUICK, "-o", out, "-q", "-j", "1", "--set", override, "--set", "procedures.dlc=null"],
                 tmp_path)
    assert res.exit_code == 1, res.output
    assert "A not reached" in res.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["sis"]["a_deg"] is None and summary["verdict"]["passed"] is False
    assert (out / "report.html").exists()


@pytest.mark.slow
def test_a_dlc_only_run_into_a_full_run_folder_leaves_no_swd(tmp_path):
    out = tmp_path / "out"
    base = ["run", QUICK, "-o", out, "-q", "-j", "1", "--no-report"]
    assert invoke(base + ["--set", "procedures.dlc=null"], tmp_path).exit_code in (0, 1, 4)
    assert (out / "tables" / "swd.csv").exists()
    res = invoke(base + ["--set", "procedures.sis=null", "--set", "procedures.swd=null"], tmp_path)
    assert res.exit_code == 0, res.output
    assert not (out / "tables" / "swd.csv").exists() and not (out / "timeseries" / "swd.parquet").exists()


# --------------------------------------------------------------------------------------------
# Signals: SIGTERM and SIGKILL of a real run during the sweep (subprocess; slow)
# --------------------------------------------------------------------------------------------


def _children(pid):
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout.split()
    return [int(p) for p in out]


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ")[1][0] != "Z"
    except OSError:
        return False


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="parent-death signal and /proc are Linux's")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
@pytest.mark.parametrize("where", ["threads", "processes"])
def test_killing_run_leaves_no_live_child_and_nothing_complete(tmp_path, sig, where):
    """Killed mid-sweep: the compiled loop's chunks run in threads of the CLI's process (no child
    to leave behind; the chunks stop at their next kernel call), the robustness study's
    simulate-and-judge jobs in worker processes (which must die with it)."""
    out = tmp_path / "out"
    if where == "threads":
        # 40 SIS runs of 61.5 s: about 2.5 M run-steps, seconds of simulation on two threads
        cmd = [sys.executable, "-m", "ivdc_bench.cli", "run", str(QUICK), "-o", str(out), "-j", "2", "--no-report",
               "--set", "procedures.sis.runs_per_direction=20", "--set", "procedures.sis.ramp_duration_s=60"]
    else:
        cmd = [sys.executable, "-m", "ivdc_bench.cli", "run", str(REPO / "configs" / "studies" / "robustness.yaml"),
               "-o", str(out), "-j", "2", "--no-report", "--set", "procedures.robustness.samples=400"]
    # As from a terminal: Ctrl-C not ignored, whatever an earlier test left in this process's
    # signal dispositions (an ignored SIGINT is inherited, and Python then keeps ignoring it).
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    children = []
    deadline = time.monotonic() + 180
    if where == "threads":          # running: its staging folder exists and the sweep is under way
        while time.monotonic() < deadline and proc.poll() is None and not list(tmp_path.glob("out.staging-*")):
            time.sleep(0.2)
        time.sleep(1.0)
        assert proc.poll() is None, "the sweep ended before it could be stopped"
        children = _children(proc.pid)
    else:
        while time.monotonic() < deadline and not children and proc.poll() is None:
            time.sleep(0.2)
            children = _children(proc.pid)
        assert children, "the study did not start its pool"
    time.sleep(0.5)
    proc.send_signal(sig)
    # Python acts on a signal between bytecodes: one that lands in a long C call (the first run's
    # numba compilation of the loop, 20-30 s on a loaded machine) is handled when it returns.
    proc.wait(timeout=120)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(_alive(c) for c in children):
        time.sleep(0.1)
    assert not any(_alive(c) for c in children)
    assert complete_dirs(tmp_path) == set()
    if sig != signal.SIGKILL:
        assert proc.returncode == (130 if sig == signal.SIGINT else 128 + signal.SIGTERM)
        stage = next(tmp_path.glob("out.staging-*"))
        assert json.loads((stage / "manifest.json").read_text())["status"] == "interrupted"
        assert "Traceback" not in proc.stderr.read().decode()
    # A re-run into the same folder completes normally (the quick config: NOT COMPLIANT, exit 4).
    again = subprocess.run([sys.executable, "-m", "ivdc_bench.cli", "run", str(QUICK), "-o", str(out), "-j", "1",
                            "--no-report", "-q"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert again.returncode == 4, again.stderr[-2000:]
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"


# --------------------------------------------------------------------------------------------
# Property-based fuzzing: only the project's own errors
# --------------------------------------------------------------------------------------------

_FUZZ = settings(max_examples=50, deadline=10_000, derandomize=True,
                 suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

_SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12),
                     st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
                     st.sampled_from(["!!set {a}", "*x", "&x", "!!binary aGk=", "[", "{", "1e-3", ".inf"]))
_KEYS = st.sampled_from(["road", "mu", "simulation", "dt_s", "output_rate_hz", "procedures", "sis", "swd", "dlc",
                         "amplitude_deg", "speed_kph", "vehicle", "mass_kg", "controller", "extends", "name",
                         "runs_per_direction", "fixed_amplitudes_deg", "directions", "output", "directory"])
_TREES = st.recursive(_SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                        st.dictionaries(_KEYS, inner, max_size=4)), max_leaves=20)


@_FUZZ
@given(tree=st.dictionaries(_KEYS, _TREES, max_size=6), overrides=st.lists(
    st.tuples(st.sampled_from(["road.mu", "simulation.dt_s", "procedures.swd.directions", "name", "vehicle"]),
              _SCALARS.map(str)), max_size=3))
def test_fuzz_config_loader(tmp_path_factory, tree, overrides):
    import yaml

    d = tmp_path_factory.mktemp("fuzz")
    path = d / "c.yaml"
    tree = {"extends": str(QUICK), **tree} if "extends" not in tree else tree
    try:
        text = yaml.safe_dump(tree, allow_unicode=True)
    except yaml.YAMLError:
        return
    path.write_text(text)
    try:
        load_config(path, [f"{k}={v}" for k, v in overrides])
    except IvdcBenchError:
        pass


@_FUZZ
@given(text=st.text(max_size=300))
def test_fuzz_config_text(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("fuzzt") / "c.yaml"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    try:
        load_config(path)
    except IvdcBenchError:
        pass


_BASE_LOG = pd.read_csv(GOOD)


@_FUZZ
@given(column=st.sampled_from(list(_BASE_LOG.columns)),
       op=st.sampled_from(["scale", "offset", "const", "nan", "shuffle", "truncate", "spike", "zero"]),
       factor=st.floats(-1e6, 1e6, allow_nan=False), start=st.integers(0, len(_BASE_LOG) - 1))
def test_fuzz_evaluate_on_mutated_logs(tmp_path_factory, column, op, factor, start):
    d = tmp_path_factory.mktemp("fuzzlog")
    df = _BASE_LOG.copy()
    x = df[column].to_numpy(dtype=float).copy()
    if op == "scale":
        x = x * factor
    elif op == "offset":
        x = x + factor
    elif op == "const":
        x[:] = factor
    elif op == "nan":
        x[start:start + 50] = np.nan
    elif op == "shuffle":
        x = np.random.default_rng(start).permutation(x)
    elif op == "truncate":
        df = df.iloc[: max(1, start)]
        x = x[: len(df)]
    elif op == "spike":
        x[start] = factor * 1e6
    else:
        x[:] = 0.0
    df[column] = x
    df.to_csv(d / "mutated.csv", index=False)
    try:
        summary = evaluate_logs([GOOD, d / "mutated.csv"], MAPPING, out_dir=d / "out", a_deg=22.5,
                                render_report=False)
    except IvdcBenchError:
        return
    entry = next(e for e in summary["files"] if e["file"].endswith("mutated.csv"))
    if entry["status"] == "judged" and entry.get("passed"):
        row = next(r for r in summary["tables"]["swd"] if r["file"].endswith("mutated.csv"))
        assert abs(row["displacement_m"]) <= 10.0
