"""The run explorer's data: channels from a time series, the compact encoding and its decoder, and
what the quick run's report embeds (every run, table rows linking to their runs)."""

import json

import numpy as np
import pandas as pd
import pytest
from bs4 import BeautifulSoup

from ivdc_bench import results
from ivdc_bench.report import explorer
from ivdc_bench.report.render import render_report
from ivdc_bench.units import DEG


def _series(n=400, dt=0.005):
    t = np.arange(n) * dt
    hw = 2.0 * np.sin(2 * np.pi * 0.7 * t)
    afs = np.where(t > 1.0, 0.05, 0.0)
    cols = {"time_s": t, "handwheel_rad": hw, "road_wheel_rad": hw / 18.4 + afs, "afs_correction_rad": afs,
            "yaw_rate_rad_s": 0.3 * np.sin(t), "yaw_rate_des_rad_s": 0.3 * np.sin(t), "vx_mps": np.full(n, 20.0),
            "side_slip_rad": 0.01 * t, "side_slip_rate_rad_s": np.full(n, 0.01), "ay_mps2": np.full(n, 4.905)}
    for w, fy, fz in (("lf", 3000.0, 5000.0), ("rf", -1000.0, 3000.0), ("lr", 0.0, 4000.0), ("rr", 0.0, 4000.0)):
        cols[f"fy_{w}_n"], cols[f"fz_{w}_n"] = np.full(n, fy), np.full(n, fz)
        cols[f"brake_{w}_nm"] = np.where(np.arange(n) % 3 == 0, 800.0, 0.0)   # switching every few samples
    return pd.DataFrame(cols)


def test_channels_in_display_units_with_the_driver_and_afs_parts():
    ts = _series()
    ch = explorer.channels(ts, mu=0.8)
    assert np.allclose(ch["hw"], ts["handwheel_rad"] / DEG)
    assert np.allclose(ch["drv"] + ch["afs"], ch["rw"])
    assert np.allclose(ch["drv"], ts["handwheel_rad"] / 18.4 / DEG)
    # (|3000| + |-1000|) / (0.8 (5000 + 3000)) = 0.625; rear: no lateral force
    assert np.allclose(ch["mu_front"], 0.625) and np.allclose(ch["mu_rear"], 0.0)
    assert np.allclose(ch["r_bound"], 0.85 * 0.8 * 9.80665 / 20.0 / DEG, rtol=1e-3)
    assert np.allclose(ch["ay"], 0.5, rtol=1e-3) and np.allclose(ch["speed"], 72.0)
    assert "alpha_lf" not in ch and "beta_est" not in ch          # columns the series does not have


def test_friction_use_counts_the_longitudinal_force_when_it_is_recorded():
    ts = _series()
    ts["fx_lf_n"], ts["fx_rf_n"], ts["fx_lr_n"], ts["fx_rr_n"] = 4000.0, 0.0, -3000.0, 0.0   # braking at LF
    ch = explorer.channels(ts, mu=0.8)
    # front: (hypot(4000, 3000) + |-1000|) / (0.8 (5000 + 3000)) = 6000 / 6400; rear: 3000 / 6400
    assert np.allclose(ch["mu_front"], 6000.0 / 6400.0) and np.allclose(ch["mu_rear"], 3000.0 / 6400.0)


def test_a_measured_log_without_tire_forces_has_no_friction_use():
    ts = _series().drop(columns=[c for c in _series().columns if c.startswith(("fy_", "fz_"))])
    ch = explorer.channels(ts, mu=0.9)
    assert "mu_front" not in ch and "hw" in ch


def test_encoding_round_trip_within_one_quantization_step_and_nan_kept():
    ch = explorer.channels(_series(), mu=0.8)
    ch["beta"] = ch["beta"].copy()
    ch["beta"][[5, 6, 300]] = np.nan
    rec = explorer.encode_run(ch)
    back = explorer.decode_run(rec)
    assert rec["n"] == len(ch["t"]) and rec["stride"] == 1
    for i, k in enumerate(rec["keys"]):
        x, y = np.asarray(ch[k], float), back[k]
        assert np.array_equal(np.isnan(x), np.isnan(y)), k
        ok = np.isfinite(x)
        assert np.max(np.abs(x[ok] - y[ok])) <= 0.5 * rec["step"][i] + 1e-12, k
    # the brakes switch every third sample: every switch survives
    assert np.array_equal(back["brake_lf"] > 400.0, np.asarray(ch["brake_lf"]) > 400.0)
    raw = 2 * len(rec["keys"]) * rec["n"]
    assert len(rec["blob"]) < raw            # delta coding + deflate: smaller than the raw 16-bit codes


def test_a_long_record_is_thinned_to_the_sample_budget():
    ts = _series(n=2 * explorer.MAX_SAMPLES + 10)
    rec = explorer.encode_run(explorer.channels(ts, mu=0.9))
    assert rec["stride"] == 3 and rec["n"] <= explorer.MAX_SAMPLES
    assert np.allclose(explorer.decode_run(rec)["t"], ts["time_s"].to_numpy()[::3], atol=rec["step"][0])


def test_quantize_constant_and_all_nan_channels():
    codes, off, step = explorer.quantize(np.full(5, 3.5))
    assert np.all(codes == 0) and off == 3.5
    codes, _, _ = explorer.quantize(np.full(4, np.nan))
    assert np.all(codes == explorer.NAN_CODE)


def test_quantize_rows_each_over_their_own_range():
    """All channels quantized at once give each row what it gets alone; inf is coded as NaN."""
    rng = np.random.default_rng(3)
    x = rng.normal(size=(4, 50)) * np.array([[1.0], [1e3], [1e-6], [0.0]]) + np.array([[0.0], [5.0], [-2.0], [7.0]])
    x[1, 7], x[2, 9] = np.nan, np.inf
    codes, off, step = explorer.quantize(x)
    for i in range(4):
        c1, o1, s1 = explorer.quantize(x[i])
        assert np.array_equal(codes[i], c1) and off[i] == o1 and step[i] == s1
    ok = np.isfinite(x[0])
    assert codes[0].min() == 0 and codes[0].max() == explorer.NAN_CODE - 1 and ok.all()
    assert codes[1, 7] == codes[2, 9] == explorer.NAN_CODE and np.all(codes[3] == 0) and off[3] == 7.0


def test_default_run_is_the_first_failing_controlled_run_else_the_largest_amplitude():
    runs = [{"key": "swd/a", "procedure": "swd", "vehicle": "controlled", "series": "ccw", "amplitude": 45.0,
             "passed": True},
            {"key": "swd/b", "procedure": "swd", "vehicle": "controlled", "series": "ccw", "amplitude": 270.0,
             "passed": True},
            {"key": "swd/c", "procedure": "swd", "vehicle": "uncontrolled", "series": "ccw", "amplitude": 270.0,
             "passed": False}]
    assert explorer.default_run(runs) == "swd/b"
    runs[0]["passed"] = False
    assert explorer.default_run(runs) == "swd/a"
    assert explorer.default_run([{"key": "dlc/x", "procedure": "dlc"}]) == "dlc/x"
    assert explorer.default_run([]) is None


def test_embedded_json_cannot_end_its_script_element():
    text = str(explorer.embed_json({"name": "</script><b>&"}))
    assert "<" not in text and ">" not in text and json.loads(text)["name"] == "</script><b>&"


@pytest.mark.slow
def test_the_quick_report_embeds_every_run_and_links_each_table_row(quick_run_dir):
    soup = BeautifulSoup(render_report(quick_run_dir), "html.parser")
    doc = json.loads(soup.find("script", id="explorer-data").string)
    summary = results.read_json(quick_run_dir / "summary.json")
    on_disk = {f"{proc}/{rid}" for proc in results.timeseries_procedures(quick_run_dir)
               for rid in results.timeseries_run_ids(quick_run_dir, proc)}
    expected = {f"{proc}/{r['run_id']}" for proc in ("sis", "swd", "dlc") for r in summary["tables"][proc]}
    keys = [r["key"] for r in doc["runs"]]
    assert set(keys) == expected and expected <= on_disk and len(keys) == len(set(keys))
    assert doc["default"] in keys
    options = [o["value"] for o in soup.select("#explorer-run option")]
    assert options == keys
    assert soup.select_one("#explorer-run option[selected]")["value"] == doc["default"]
    links = {a["href"] for a in soup.select("#swd table a, #sis table a, #dlc table a")}
    assert links == {f"#run={k}" for k in keys}
    swd = next(r for r in doc["runs"] if r["procedure"] == "swd")
    marks = [m[0] for m in swd["marks"]]
    assert marks[:2] == ["BOS", "BOS + 1.07 s"] and "COS + 1.75 s" in marks
    ts = results.read_timeseries(quick_run_dir, "swd", swd["run_id"])
    back = explorer.decode_run(swd)
    assert np.allclose(back["afs"], ts["afs_correction_rad"] / DEG, atol=swd["step"][swd["keys"].index("afs")])
    assert {"brake_lf", "brake_rf", "brake_lr", "brake_rr", "alpha_lf", "mu_front", "beta_est"} <= set(swd["keys"])


def test_swd_criteria_are_the_rows_values_and_the_limits_of_s5_2():
    row = {"run_id": "swd_x", "peak_yaw_rate_deg_s": -20.0, "t_peak_s": 2.3, "cos_s": 3.0,
           "yaw_rate_cos_1_deg_s": 1.5, "yaw_rate_cos_175_deg_s": None, "displacement_m": 2.1234}
    cr = explorer._criteria(row)
    assert cr["peak"] == [2.3, -20.0]
    assert cr["points"] == [["COS + 1.00 s", 4.0, 1.5, pytest.approx(-7.0)],
                            ["COS + 1.75 s", 4.75, None, pytest.approx(-4.0)]]
    assert cr["displacement"].endswith("= 2.123 m") and "BOS + 1.07 s" in cr["displacement"]
    assert explorer._criteria({"run_id": "swd_y", "outcome": "spin-out"}) is None
    # no peak: the instants still show the yaw rate, without a limit
    assert explorer._criteria({"cos_s": 3.0, "yaw_rate_cos_1_deg_s": 0.5})["points"][0][3] is None


def test_the_cg_position_is_a_channel_when_recorded():
    ts = _series()
    ts["x_m"], ts["y_m"] = 20.0 * ts["time_s"], np.sin(ts["time_s"])
    ch = explorer.channels(ts, mu=0.8)
    assert np.array_equal(ch["x"], ts["x_m"]) and np.array_equal(ch["y"], ts["y_m"])
    assert "x" not in explorer.channels(_series(), mu=0.8)
    assert "x" not in explorer.channels(ts, mu=0.8, position=False)


@pytest.mark.slow
def test_the_sections_time_histories_are_views_of_embedded_runs(quick_run_dir):
    """Every time-history figure of the SwD and DLC sections names runs the page embeds, the SwD
    section its selected runs, the DLC section every case in each of its six views; a SwD run's
    record carries what S5.2 judged, a DLC run's its CG path."""
    from ivdc_bench.report.dlc_section import DLC_VIEWS
    from ivdc_bench.report.regulation_sections import selected_runs
    from ivdc_bench.report.run_views import KINDS

    soup = BeautifulSoup(render_report(quick_run_dir), "html.parser")
    summary = results.read_json(quick_run_dir / "summary.json")
    doc = json.loads(soup.find("script", id="explorer-data").string)
    by_key = {r["key"]: r for r in doc["runs"]}
    views = soup.select("figure.run-view")
    assert views and all(v["data-view"] in KINDS for v in views)
    for v in views:
        keys = v["data-runs"].split(",")
        assert keys and set(keys) <= set(by_key), v["data-runs"]
        assert v["data-state"] == "static" and v.find("figcaption").get_text(strip=True)
    swd = [v["data-runs"] for v in soup.select("#swd figure.run-view")]
    assert swd == [f"swd/{rid}" for rid in selected_runs(summary["tables"]["swd"], summary["swd"]["verdicts"])]
    assert all(v["data-view"] == "swd-run" for v in soup.select("#swd figure.run-view"))
    dlc = soup.select("#dlc figure.run-view")
    assert [v["data-view"] for v in dlc] == [k for k, _ in DLC_VIEWS]
    cases = ",".join(f"dlc/{r['run_id']}" for r in summary["tables"]["dlc"])
    assert all(v["data-runs"] == cases for v in dlc)
    rec = by_key[swd[0]]
    row = next(r for r in summary["tables"]["swd"] if r["run_id"] == rec["run_id"])
    assert rec["criteria"]["peak"] == [row["t_peak_s"], row["peak_yaw_rate_deg_s"]]
    assert rec["criteria"]["points"][0][1] == pytest.approx(row["cos_s"] + 1.0)
    dlc_rec = by_key[cases.split(",")[0]]
    assert {"x", "y"} <= set(dlc_rec["keys"]) and dlc_rec["criteria"] is None
    assert "x" not in rec["keys"]       # a SwD run's path is not drawn: not embedded


def test_a_run_view_of_an_unknown_kind_is_refused():
    from ivdc_bench.report.run_views import run_view

    v = run_view("brakes", "dlc", ["dlc_none", "dlc_afs"], "Brake torques")
    assert v["runs"] == "dlc/dlc_none,dlc/dlc_afs" and v["caption"].startswith("Brake torques: the four")
    with pytest.raises(ValueError, match="unknown run view 'brake'"):
        run_view("brake", "dlc", ["dlc_none"], "x")


def test_quantize_without_nan_gives_the_masked_paths_codes():
    """The all-finite shortcut of :func:`explorer.quantize` gives the codes, offsets and steps of
    the general path (the same rows with a NaN appended, which takes it)."""
    rng = np.random.default_rng(7)
    x = np.vstack([rng.normal(0.0, 30.0, 3000), np.full(3000, 2.5), np.linspace(-1.0, 1.0, 3000) ** 3])
    fast = explorer.quantize(x)
    slow = explorer.quantize(np.hstack([x, np.full((3, 1), np.nan)]))
    np.testing.assert_array_equal(fast[0], slow[0][:, :-1])
    np.testing.assert_array_equal(fast[1], slow[1])
    np.testing.assert_array_equal(fast[2], slow[2])
    one = explorer.quantize(x[0])
    np.testing.assert_array_equal(one[0], fast[0][0])
    assert one[1] == fast[1][0] and one[2] == fast[2][0]


def test_the_columns_the_explorer_decodes_are_all_its_channels_read(quick_run_dir):
    """The explorer reads only :data:`explorer.SOURCE_COLUMNS` of a time-series file: every
    column :func:`explorer.channels` looks at is among them (a recording mapping logs each
    look-up), and the channels of a simulated run are the same from those as from all columns."""
    class Recording(dict):
        def __getitem__(self, key):
            looked_up.add(key)
            return super().__getitem__(key)

    for proc in ("sis", "swd", "dlc"):
        run_id = results.timeseries_run_ids(quick_run_dir, proc)[0]
        full = results.read_timeseries_columns(quick_run_dir, proc, run_id)
        looked_up = set()
        every = explorer.channels(Recording(full), mu=0.8)
        assert looked_up and looked_up <= set(explorer.SOURCE_COLUMNS), looked_up - set(explorer.SOURCE_COLUMNS)
        subset = explorer.channels(results.read_timeseries_columns(quick_run_dir, proc, run_id,
                                                                   explorer.SOURCE_COLUMNS), mu=0.8)
        assert list(subset) == list(every)
        for key in every:
            np.testing.assert_array_equal(subset[key], every[key])
