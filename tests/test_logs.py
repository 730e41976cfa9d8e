"""Log readers: CSV through a mapping, ASAM MDF 3/4, the bench's own time series; the mapping
schema; every bad-data message names the file and the problem."""

import numpy as np
import pandas as pd
import pytest

from ivdc_bench import results
from ivdc_bench.errors import ConfigError, DataError
from ivdc_bench.measured.log_run import LogDataError
from ivdc_bench.measured.mapping import load_mapping, mapping_from_dict, unit_from_label
from ivdc_bench.measured.readers import (
    expand_inputs,
    read_bench_timeseries,
    read_csv_log,
    read_log,
    read_mdf_log,
)
from ivdc_bench.units import DEG, KPH, G

FS = 200.0
N = 600


def channels(**over):
    ch = {"time": {"column": "Time[ms]", "unit": "ms"}, "handwheel": {"column": "SWA[deg]", "unit": "deg"},
          "yaw_rate": {"column": "YawRate[deg/s]", "unit": "deg/s"},
          "lateral_acceleration": {"column": "AccY[g]", "unit": "g"},
          "roll": {"column": "Roll[deg]", "unit": "deg"}, "speed": {"column": "Speed[km/h]", "unit": "km/h"}}
    ch.update(over)
    return {k: v for k, v in ch.items() if v is not None}


def mapping(**over):
    return mapping_from_dict({"channels": channels(**over)})


def logger_frame(n=N, t0_ms=12_000.0):
    t = np.arange(n) / FS
    return pd.DataFrame({"Time[ms]": t0_ms + 1e3 * t, "SWA[deg]": 30 * np.sin(t), "YawRate[deg/s]": 5 * np.sin(t),
                         "AccY[g]": 0.4 * np.sin(t), "Roll[deg]": 2 * np.sin(t), "Speed[km/h]": 80 - t})


def write(tmp_path, frame, name="log.csv", **kw):
    path = tmp_path / name
    frame.to_csv(path, index=False, **kw)
    return path


# --- CSV --------------------------------------------------------------------------------------
def test_csv_units_to_si_and_time_shifted_to_zero(tmp_path):
    f = logger_frame()
    run = read_csv_log(write(tmp_path, f), mapping())
    t = np.arange(N) / FS
    np.testing.assert_allclose(run.t_s, t, atol=1e-12)
    np.testing.assert_allclose(run.handwheel_rad, 30 * np.sin(t) * DEG)
    np.testing.assert_allclose(run.yaw_rate_rad_s, 5 * np.sin(t) * DEG)
    np.testing.assert_allclose(run.ay_mps2, 0.4 * np.sin(t) * G)
    np.testing.assert_allclose(run.roll_rad, 2 * np.sin(t) * DEG)
    np.testing.assert_allclose(run.speed_mps, (80 - t) * KPH)
    assert run.lateral_position_m is None and not run.ay_roll_corrected and run.format == "csv"
    assert any("time shifted by -12 s" in n for n in run.notes)
    assert run.sample_rate_hz == pytest.approx(FS)
    assert list(run.frame().columns) == ["time_s", "handwheel_rad", "yaw_rate_rad_s", "ay_mps2", "roll_rad", "vx_mps"]


def test_csv_units_from_headers_or_a_units_row_invert_and_candidates(tmp_path):
    f = logger_frame()
    m = mapping(handwheel={"column": "SWA[deg]"}, yaw_rate={"column": ["Gier", "YawRate[deg/s]"], "invert": True},
                lateral_acceleration={"column": "accy[G]", "roll_corrected": True})
    run = read_csv_log(write(tmp_path, f), m)
    np.testing.assert_allclose(run.handwheel_rad, f["SWA[deg]"] * DEG)
    np.testing.assert_allclose(run.yaw_rate_rad_s, -f["YawRate[deg/s]"] * DEG)
    np.testing.assert_allclose(run.ay_mps2, f["AccY[g]"] * G)
    assert run.ay_roll_corrected and any("ignoring case" in n for n in run.notes)
    # a units row after the header, ';' separated, decimal comma, two preamble lines
    g = pd.DataFrame({"t": f["Time[ms]"] / 1e3, "swa": f["SWA[deg]"], "r": f["YawRate[deg/s]"] * DEG,
                      "ay": f["AccY[g]"] * G})
    path = tmp_path / "units.csv"
    body = g.to_csv(index=False, sep=";", decimal=",").splitlines()
    path.write_text("\n".join(["logger X v1.2", "track 2", body[0], "s;deg;rad/s;m/s^2", *body[1:]]) + "\n")
    m2 = mapping_from_dict({"channels": {"time": {"column": "t"}, "handwheel": {"column": "swa"},
                                         "yaw_rate": {"column": "r"}, "lateral_acceleration": {"column": "ay"}},
                            "csv": {"delimiter": ";", "decimal": ",", "skip_rows": 2, "units_row": True}})
    run2 = read_csv_log(path, m2)
    np.testing.assert_allclose(run2.handwheel_rad, f["SWA[deg]"] * DEG, rtol=1e-6)
    np.testing.assert_allclose(run2.ay_mps2, f["AccY[g]"] * G, rtol=1e-6)
    assert run2.t_s[1] == pytest.approx(1 / FS)


def test_unit_labels():
    assert unit_from_label("SWA[deg]") == "deg" and unit_from_label("AccY (m/s2)") == "m/s^2"
    assert unit_from_label("Speed[kph]") == "km/h" and unit_from_label("Yaw") is None


@pytest.mark.parametrize("edit, message", [
    (lambda f: f.drop(columns=["AccY[g]"]), r"log.csv: column 'AccY\[g\]' \(channels.lateral_acceleration\) is not in "
                                            r"the file; its columns are 'Time\[ms\]', 'SWA\[deg\]'"),
    (lambda f: f.assign(**{"YawRate[deg/s]": f["YawRate[deg/s]"].where(~f.index.isin(range(100, 104)))}),
     r"channel yaw_rate \(column 'YawRate\[deg/s\]', deg/s\) has 4 missing \(NaN\) or non-numeric value\(s\) in 1 "
     r"gap\(s\), the first at data rows 101-104 \(t = 12.5-12.515 s\)"),
    (lambda f: f.astype({"SWA[deg]": object}).assign(
        **{"SWA[deg]": lambda g: g["SWA[deg]"].where(g.index != 7, "n/a")}),
     r"channel handwheel .* 1 missing \(NaN\) or non-numeric value\(s\) .* data row 8 "),
    (lambda f: f.assign(**{"Time[ms]": f["Time[ms]"].where(f.index != 50, f["Time[ms]"].shift(1))}),
     r"duplicated time stamp 12.245 s at data rows 50 and 51"),
    (lambda f: f.assign(**{"Time[ms]": f["Time[ms]"].where(f.index != 50, f["Time[ms]"] - 20)}),
     r"not monotonic: it goes back from 12.245 s to 12.23 s at data row 51"),
    (lambda f: f.drop(index=range(200, 260)), r"gap in the time stamps .* 0.305 s without samples after 12.995 s"),
    (lambda f: f.assign(**{"Time[ms]": np.nan}), r"time \(column 'Time\[ms\]', ms\) has 600 missing"),
    (lambda f: f.iloc[:1], r"the record holds 1 sample\(s\)"),
])
def test_csv_bad_data_messages_name_the_file(tmp_path, edit, message):
    path = write(tmp_path, edit(logger_frame()))
    with pytest.raises(LogDataError, match=message) as exc:
        read_csv_log(path, mapping())
    assert exc.value.source == str(path) and str(exc.value).startswith(str(path))
    assert isinstance(exc.value, DataError)


def test_csv_without_time_column_or_unit_or_file(tmp_path):
    path = write(tmp_path, logger_frame().rename(columns={"SWA[deg]": "SWA"}))
    with pytest.raises(LogDataError, match="channels.time is not mapped: a CSV log needs a time column"):
        read_csv_log(path, mapping(time=None, handwheel={"column": "SWA", "unit": "deg"}))
    with pytest.raises(LogDataError, match=r"no unit for channel handwheel \(column 'SWA'\): give channels.handwheel"):
        read_csv_log(path, mapping(handwheel={"column": "SWA"}))
    with pytest.raises(LogDataError, match="no such file"):
        read_csv_log(tmp_path / "missing.csv", mapping())
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(LogDataError, match="cannot be read as CSV"):
        read_csv_log(tmp_path / "empty.csv", mapping())


# --- mapping schema -------------------------------------------------------------------------
def test_mapping_problems_have_file_and_key(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text("channels:\n  time: {column: t, unit: hours}\n  handwheel: {column: SWA, colour: red}\n"
                    "  yaw_rate: {column: r, unit: deg/s, roll_corrected: true}\n"
                    "runs:\n  - {file: '*.csv', kind: dlc}\nextra: 1\n")
    with pytest.raises(ConfigError) as exc:
        load_mapping(path)
    problems = {(k, m) for f, k, m in exc.value.problems}
    assert all(f == str(path) for f, _, _ in exc.value.problems)
    keys = {k for k, _ in problems}
    assert {"channels.time.unit", "channels.handwheel.colour", "channels.yaw_rate.roll_corrected",
            "channels.lateral_acceleration", "runs.0.kind", "extra"} <= keys
    assert ("channels.handwheel.colour", "unknown key") in problems
    assert ("channels.lateral_acceleration", "required key missing") in problems
    assert any(k == "channels.time.unit" and "'hours' is not one of s | ms | us" in m for k, m in problems)
    (tmp_path / "bad.yaml").write_text("channels: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_mapping(tmp_path / "bad.yaml")
    with pytest.raises(ConfigError, match="cannot read the mapping"):
        load_mapping(tmp_path / "none.yaml")


def test_mapping_aliases_and_run_specs():
    m = mapping_from_dict({"channels": channels(lateral_acceleration={"column": "a", "unit": "m/s2"},
                                                speed={"column": "v", "unit": "kph"}),
                           "runs": [{"file": "sis_*.csv", "kind": "sis"}, {"file": "*/swd_cw_*", "direction": "cw"}]})
    assert m.channels.lateral_acceleration.unit == "m/s^2" and m.channels.speed.unit == "km/h"
    assert m.run_spec("logs/sis_1.csv").kind == "sis"
    assert m.run_spec("logs/swd_cw_3.csv").direction == "cw"
    assert m.run_spec("logs/swd_ccw_3.csv") is None


# --- MDF --------------------------------------------------------------------------------------
def _mdf(path, version="4.10", hw_name="SWA"):
    asammdf = pytest.importorskip("asammdf")
    t = np.arange(N) / FS
    mdf = asammdf.MDF(version=version)
    mdf.append([asammdf.Signal(30 * np.sin(t), t + 3.0, name=hw_name, unit="deg")])
    t2 = t[::2]                                       # IMU on a 100 Hz raster
    mdf.append([asammdf.Signal(5 * np.sin(t2), t2 + 3.0, name="YawRate", unit="deg/s"),
                asammdf.Signal(0.4 * np.sin(t2) * G, t2 + 3.0, name="AccY", unit="m/s^2")])
    mdf.save(path, overwrite=True)
    mdf.close()
    return path


MDF_MAP = {"handwheel": {"column": ["SWA[deg]", "SWA"]}, "yaw_rate": {"column": "YawRate"},
           "lateral_acceleration": {"column": "AccY"}, "roll": None, "speed": None}


@pytest.mark.parametrize("version, suffix", [("4.10", ".mf4"), ("3.30", ".mdf")])
def test_mdf_channels_resampled_onto_the_handwheel_raster(tmp_path, version, suffix):
    path = _mdf(tmp_path / f"run{suffix}", version)
    run = read_mdf_log(path, mapping(**MDF_MAP))
    t = np.arange(N) / FS
    assert run.format == "mdf"
    assert run.t_s[-1] == pytest.approx(t[-2])         # cut to the span the 100 Hz channels cover
    np.testing.assert_allclose(run.handwheel_rad, 30 * np.sin(t[:-1]) * DEG, atol=1e-12)
    np.testing.assert_allclose(run.yaw_rate_rad_s, 5 * np.sin(t[:-1]) * DEG, atol=2e-6)   # linear interpolation
    np.testing.assert_allclose(run.ay_mps2, 0.4 * G * np.sin(t[:-1]), atol=1e-4)
    assert any("resampled from its own raster (100 Hz)" in n for n in run.notes)
    assert any("time shifted by -3 s" in n for n in run.notes)
    assert run_via_read_log(path).format == "mdf"


def run_via_read_log(path):
    return read_log(path, mapping(**MDF_MAP))


def test_mdf_missing_channel_and_bad_file(tmp_path):
    path = _mdf(tmp_path / "run.mf4", hw_name="SteeringAngle")
    with pytest.raises(LogDataError, match=r"channel 'SWA\[deg\]' / 'SWA' \(channels.handwheel\) is not in the MDF "
                                           r"file; its channels are .*'SteeringAngle'"):
        read_mdf_log(path, mapping(**MDF_MAP))
    (tmp_path / "junk.mf4").write_bytes(b"not an mdf file at all" * 10)
    with pytest.raises(LogDataError, match="cannot be read as ASAM MDF"):
        read_mdf_log(tmp_path / "junk.mf4", mapping(**MDF_MAP))
    with pytest.raises(LogDataError, match="an MDF file needs a mapping"):
        read_log(path, None)


# --- the bench's own time series and dispatch -------------------------------------------------
def _bench_file(tmp_path, run_id="swd_x_ccw_01"):
    t = np.arange(N) / FS
    frame = pd.DataFrame({"time_s": t, "handwheel_rad": np.sin(t), "road_wheel_rad": np.sin(t) / 16,
                          "yaw_rate_rad_s": 0.3 * np.sin(t), "ay_mps2": 4 * np.sin(t), "vx_mps": 22.2 - t,
                          "y_m": t ** 2, "roll_rad": 0.02 * np.sin(t)})
    return results.write_timeseries(tmp_path, "swd", run_id, frame)


def test_bench_time_series_need_no_mapping(tmp_path):
    path = _bench_file(tmp_path)
    run = read_bench_timeseries(path)
    t = np.arange(N) / FS
    np.testing.assert_allclose(run.handwheel_rad, np.sin(t), rtol=1e-6)
    np.testing.assert_allclose(run.lateral_position_m, t ** 2, rtol=1e-6, atol=1e-12)
    assert run.ay_roll_corrected and run.roll_rad is not None and run.format == "bench"
    assert read_log(path).format == "bench"
    # with a mapping whose columns the file lacks, the bench's own names are used (noted)
    assert any("bench's own column names" in n for n in read_log(path, mapping()).notes)
    foreign = write(tmp_path, logger_frame())
    with pytest.raises(LogDataError, match=r"not a bench time series and no mapping for its columns: missing "
                                           r"time_s, handwheel_rad, yaw_rate_rad_s, ay_mps2"):
        read_log(foreign)
    with pytest.raises(LogDataError, match=r"unknown file type '.xlsx'"):
        read_log(tmp_path / "x.xlsx", mapping())


def test_expand_inputs_keeps_missing_and_orders_directories(tmp_path):
    a = _bench_file(tmp_path, "b_run")
    b = _bench_file(tmp_path, "a_run")
    (a.parent / "readme.md").write_text("x")
    got = expand_inputs([a.parent, a, tmp_path / "nope.csv"])
    assert got == [b, a, tmp_path / "nope.csv"]
