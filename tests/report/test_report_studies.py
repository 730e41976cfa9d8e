"""The report's sections for the thesis's studies and the robustness study.

End to end (marked slow): the five studies of ``configs/thesis.yaml`` on reduced records and
the robustness study with three samples (fixtures in conftest.py), each rendered from disk.
The others exercise the table layout and the figures on synthetic data.
"""

import json
import re
import shutil

import numpy as np
import pandas as pd
import pytest
from bs4 import BeautifulSoup

from ivdc_bench.report import robustness_figures, study_figures
from ivdc_bench.report.building import TABLE_DIGITS, fmt, significant
from ivdc_bench.report.render import render_report
from ivdc_bench.report.study_sections import CASE_STUDIES, merged_keys, study_table
from ivdc_bench.results.store import read_json, write_json
from ivdc_bench.results.timeseries import read_timeseries, timeseries_run_ids, write_procedure_timeseries

STUDY_KEYS = ["steering_ratio", "cornering_stiffness", "afs_weights", "target_side_slip", "afs_distribution"]
HOLDS = {True: "holds", False: "does not hold", None: "not checked"}


def _soup(html):
    return BeautifulSoup(html, "html.parser")


def _text(tag):
    return " ".join(tag.get_text(" ", strip=True).split())


def _copy(src, tmp_path, name="copy"):
    dst = tmp_path / name
    shutil.copytree(src, dst)
    (dst / "report.html").unlink(missing_ok=True)
    return dst


def _body_rows(table):
    return [[td.get_text(strip=True) for td in tr.find_all("td")] for tr in table.select("tbody tr")]


def _no_external_refs(html, soup):
    for tag in soup.find_all(True):
        for attr in ("src", "href", "xlink:href", "data", "poster", "action"):
            v = tag.get(attr)
            assert not (v and re.match(r"\s*(https?:)?//", v, re.I)), (tag.name, attr, v)
    assert not re.search(r"url\(\s*['\"]?(https?:)?//", html, re.I)
    for name in ("link", "img", "iframe", "object", "embed"):
        assert soup.find(name) is None, name
    assert all(s.get("src") is None for s in soup.find_all("script"))     # the run explorer's, inline
    ids = [t["id"] for t in soup.find_all(id=True)]
    assert len(ids) == len(set(ids))


# ----------------------------------------------------------------------------- studies, end to end

def _rendered(run_dir):
    """The report of ``run_dir``: its HTML, the parsed page and the summary it was built from."""
    html = render_report(run_dir)
    return html, _soup(html), read_json(run_dir / "summary.json")


@pytest.fixture(scope="module")
def studies_report(studies_run_dir):
    return _rendered(studies_run_dir)


@pytest.mark.slow
def test_studies_section_order(studies_report):
    _, soup, summary = studies_report
    assert list(summary["studies"]) == STUDY_KEYS
    assert [s["id"] for s in soup.select("main > section")] == [
        "verdict", "studies", "explorer", "model-card", "provenance"]
    subs = [s["id"] for s in soup.select("section#studies > section.study")]
    assert subs == [f"study-{k}" for k in STUDY_KEYS]
    toc = [a["href"] for a in soup.select("header nav.toc a")]
    assert "#studies" in toc and "#robustness" not in toc


@pytest.mark.slow
@pytest.mark.parametrize("key", STUDY_KEYS)
def test_study_subsection(studies_report, key):
    _, soup, summary = studies_report
    study = summary["studies"][key]
    sec = soup.find("section", id=f"study-{key}")
    assert sec is not None
    assert study["title"] in sec.find("h3").get_text()
    # the conclusion line, verbatim
    assert " ".join(study["conclusion"].split()) in _text(sec.select_one("p.conclusion"))
    # the thesis's rows and ours, in one table with a source column
    table = sec.find("table", id=f"table-study-{key}")
    assert table is not None and "data" in table["class"]
    header = [th.get_text(strip=True) for th in table.select("thead th")]
    assert header[0] == "source"
    sources = [r[0] for r in _body_rows(table)]
    assert sources.count("thesis") == len(study["thesis"])
    assert sources.count("ivdc-bench") == len(study["rows"])
    classes = [tr.get("class", [""])[0] for tr in table.select("tbody tr")]
    assert classes == [f"src-{s}" for s in sources]
    # the checks: one item per finding, tag and our numbers
    items = sec.select("ul.findings li")
    assert len(items) == len(study["checks"])
    for li, check in zip(items, study["checks"]):
        assert li.select_one(".tag").get_text(strip=True) == HOLDS[check["holds"]]
        assert " ".join(check["finding"].split()) in _text(li)
        assert " ".join(check["ours"].split()) in _text(li.select_one(".ours"))
        assert check["tolerance"] and " ".join(check["tolerance"].split()) in _text(li.select_one(".tolerance"))
    # one figure, an inline SVG with text; a DLC study's time histories are views of its runs
    if key in CASE_STUDIES:
        assert sec.select("figure svg") == []
        views = sec.select("figure.run-view")
        assert [v["data-view"] for v in views] == ["trajectory", "yaw-rate"]
        runs = ",".join(f"studies/{r['run_id']}" for r in study["rows"] if r.get("run_id"))
        assert all(v["data-runs"] == runs for v in views) and runs
        embedded = {r["key"] for r in json.loads(soup.find("script", id="explorer-data").string)["runs"]}
        assert set(runs.split(",")) <= embedded
    else:
        svgs = sec.select("figure svg")
        assert len(svgs) == 1 and svgs[0].find("text") is not None
    assert sec.select_one("figure figcaption").get_text(strip=True)


@pytest.mark.slow
def test_study_tables_pair_thesis_and_ours(studies_report):
    _, soup, summary = studies_report
    # steering ratio: per test the thesis row, then ours, with our ratio in the same column
    rows = _body_rows(soup.find("table", id="table-study-steering_ratio"))
    header = [th.get_text(strip=True) for th in soup.select("#table-study-steering_ratio thead th")]
    col = header.index("steering ratio [-]")
    ours = summary["studies"]["steering_ratio"]["rows"]
    thesis = summary["studies"]["steering_ratio"]["thesis"]
    assert [r[0] for r in rows] == ["thesis", "ivdc-bench"] * len(thesis)
    assert [r[col] for r in rows[0::2]] == [significant(t["steering_ratio"], TABLE_DIGITS) for t in thesis]
    assert [r[col] for r in rows[1::2]] == [significant(o["steering_ratio"], TABLE_DIGITS) for o in ours]
    # AFS weights (w1 = 0 and 1 only): all the thesis's rows, ours right after the matching one
    rows = _body_rows(soup.find("table", id="table-study-afs_weights"))
    coeff = [(r[0], r[1]) for r in rows]
    for label in ("Reference (no controller)", "0.0, 1.0", "1.0, 0.0"):
        i = coeff.index(("thesis", label))
        assert coeff[i + 1] == ("ivdc-bench", label)
    assert len(rows) == len(summary["studies"]["afs_weights"]["thesis"]) + 3
    # a case the thesis lacks (the AFS distribution's reference) still shows, ours only
    rows = _body_rows(soup.find("table", id="table-study-afs_distribution"))
    assert ("ivdc-bench", "reference") in [(r[0], r[1]) for r in rows]


@pytest.mark.slow
def test_studies_report_is_self_contained(studies_report):
    html, soup, _ = studies_report
    _no_external_refs(html, soup)
    assert "nan" not in {td.get_text(strip=True).lower() for td in soup.find_all("td")}
    for t in soup.find_all("table"):
        assert t.find("caption") is not None and t.find("caption").get_text(strip=True)


@pytest.mark.slow
def test_absent_studies_are_omitted(studies_run_dir, tmp_path):
    run_dir = _copy(studies_run_dir, tmp_path)

    def keep_two(s):
        s["studies"] = {k: s["studies"][k] for k in ("steering_ratio", "afs_weights")}

    summary = read_json(run_dir / "summary.json")
    keep_two(summary)
    write_json(run_dir / "summary.json", summary)
    soup = _soup(render_report(run_dir))
    assert [s["id"] for s in soup.select("section.study")] == ["study-steering_ratio", "study-afs_weights"]
    summary["studies"] = {}
    write_json(run_dir / "summary.json", summary)
    soup = _soup(render_report(run_dir))
    assert soup.find(id="studies") is None
    assert "#studies" not in [a["href"] for a in soup.select("header nav.toc a")]


@pytest.mark.slow
def test_missing_study_time_series_is_noted(studies_run_dir, tmp_path):
    run_dir = _copy(studies_run_dir, tmp_path)
    kept = {r: read_timeseries(run_dir, "studies", r) for r in timeseries_run_ids(run_dir, "studies")
            if r != "cornering_stiffness_references"}
    write_procedure_timeseries(run_dir, "studies", kept)
    soup = _soup(render_report(run_dir))
    assert "cornering_stiffness_references" in soup.select_one("#verdict ul.notes").get_text()
    # the plant's yaw rate is still drawn, without the references
    assert soup.select_one("#study-cornering_stiffness figure svg") is not None


# ----------------------------------------------------------------------------- robustness, end to end

@pytest.fixture(scope="module")
def robustness_report(robustness_run_dir):
    return _rendered(robustness_run_dir)


@pytest.mark.slow
def test_robustness_section_matches_summary(robustness_report):
    html, soup, summary = robustness_report
    rob, rows = summary["robustness"], summary["tables"]["robustness"]
    assert [s["id"] for s in soup.select("main > section")] == ["verdict", "robustness", "model-card", "provenance"]
    sec = soup.find("section", id="robustness")
    banner = sec.select_one(".banner")
    assert rob["text"] in _text(banner)
    assert banner.select_one(".banner-label").get_text(strip=True) == f"{rob['passed']} / {rob['samples']}"
    assert ("banner-pass" if rob["passed"] == rob["samples"] else "banner-fail") in banner["class"]
    assert banner.select_one(".pass-rate").get_text(strip=True) == f"{100 * rob['pass_rate']:.1f} %"
    lo, hi = rob["pass_rate_ci"]
    assert _text(banner.select_one(".pass-rate-ci")) == f"{100 * lo:.1f} % \u2013 {100 * hi:.1f} %"
    assert f"seed {rob['seed']}" in _text(banner)
    # the ranges
    ranges = {r[0]: (r[2], r[3]) for r in _body_rows(sec.find("table", id="table-robustness-ranges"))}
    assert ranges == {k: (fmt(v[0]), fmt(v[1])) for k, v in rob["ranges"].items()}
    # the worst samples, in the summary's order, with their parameters
    by_id = {r["sample"]: r for r in rows}
    worst = _body_rows(sec.find("table", id="table-robustness-worst"))
    assert [int(r[0]) for r in worst] == rob["worst_samples"]
    header = [th.get_text(strip=True) for th in sec.select("#table-robustness-worst thead th")]
    for r in worst:
        s = by_id[int(r[0])]
        assert r[header.index("mu")] == significant(s["mu"], TABLE_DIGITS)
        assert r[header.index("payload [kg]")] == significant(s["payload_kg"], TABLE_DIGITS)
        assert r[header.index("utilisation")] == significant(s["utilisation"], TABLE_DIGITS)
        assert r[header.index("runs passed")] == f"{s['runs_passed']} of {s['runs']}"
        assert r[header.index("verdict")] == ("pass" if s["passed"] else "fail")
    # every sample, in a collapsible block
    full = sec.select_one("details.samples table#table-robustness-samples")
    assert full is not None
    assert [int(r[0]) for r in _body_rows(full)] == [r["sample"] for r in rows]
    # the two figures
    svgs = sec.select("figure svg")
    assert len(svgs) == 2
    assert [s["aria-label"] for s in svgs] == ["fig-robustness-histograms", "fig-robustness-utilisation"]
    _no_external_refs(html, soup)


@pytest.mark.slow
def test_robustness_section_absent_without_the_study(robustness_run_dir, tmp_path):
    run_dir = _copy(robustness_run_dir, tmp_path)
    summary = read_json(run_dir / "summary.json")
    summary.pop("robustness")
    summary["tables"].pop("robustness")
    write_json(run_dir / "summary.json", summary)
    soup = _soup(render_report(run_dir))
    assert soup.find(id="robustness") is None
    assert [s["id"] for s in soup.select("main > section")] == ["verdict", "model-card", "provenance"]


@pytest.mark.slow
def test_every_section_in_order(quick_run_dir, studies_run_dir, robustness_run_dir, tmp_path):
    """A run with everything: the studies and the robustness study after the DLC, before the model card."""
    run_dir = _copy(quick_run_dir, tmp_path)
    shutil.copy(studies_run_dir / "timeseries" / "studies.parquet", run_dir / "timeseries" / "studies.parquet")
    summary = read_json(run_dir / "summary.json")
    summary["studies"] = read_json(studies_run_dir / "summary.json")["studies"]
    rob = read_json(robustness_run_dir / "summary.json")
    summary["robustness"] = rob["robustness"]
    summary["tables"]["robustness"] = rob["tables"]["robustness"]
    write_json(run_dir / "summary.json", summary)
    soup = _soup(render_report(run_dir))
    assert [s["id"] for s in soup.select("main > section")] == [
        "verdict", "sis", "swd", "dlc", "verification", "studies", "robustness", "explorer", "model-card",
        "provenance"]
    assert [a["href"] for a in soup.select("header nav.toc > a")] == [
        "#verdict", "#sis", "#swd", "#dlc", "#verification", "#studies", "#robustness", "#explorer", "#model-card",
        "#provenance"]
    assert len(soup.select("#studies figure svg")) == len(STUDY_KEYS) - len(CASE_STUDIES)
    assert len(soup.select("#studies figure.run-view")) == 2 * len(CASE_STUDIES)
    assert len(soup.select("#robustness figure svg")) == 2
    assert soup.select_one("#verdict ul.notes li.warn") is None      # every time series found


# ----------------------------------------------------------------------------- units

def test_merged_keys():
    assert merged_keys(["fixed", "variable"], ["reference", "fixed", "variable"]) == ["reference", "fixed", "variable"]
    assert merged_keys([None, 0.0, 0.5, 1.0], [None, 0.0, 1.0, 2.0]) == [None, 0.0, 0.5, 1.0, 2.0]
    assert merged_keys(["a"], ["a", "x", "y"]) == ["a", "x", "y"]


def test_study_table_layout_and_unknown_study():
    thesis = [{"case": "a", "value": 1.0}, {"case": "b", "value": 2.0, "note": "only in the thesis"}]
    ours = [{"run_id": "s_b", "case": "b", "value": 2.5, "outcome": "ok"},
            {"run_id": "s_c", "case": "c", "value": None}]
    t = study_table("some_new_study", "A new study", thesis, ours)
    assert t.id == "table-study-some_new_study"
    assert t.headers[0] == "source" and t.headers[-1] == "run"
    sources = [cells[0].text for _, cells in t.rows]
    cases = [cells[t.headers.index("case")].text for _, cells in t.rows]
    assert list(zip(sources, cases)) == [("thesis", "a"), ("thesis", "b"), ("ivdc-bench", "b"), ("ivdc-bench", "c")]
    assert [rc for rc, _ in t.rows] == ["src-thesis", "src-thesis", "src-ivdc-bench", "src-ivdc-bench"]
    values = [cells[t.headers.index("value")].text for _, cells in t.rows]
    assert values == ["1", "2", "2.500", "\u2014"]   # 4 significant digits a number, whole numbers as they are
    # a study without run ids has no run column
    assert study_table("cornering_stiffness", "C", [{"set": "static"}], [{"set": "static"}]).headers[-1] != "run"


def test_study_figures_svg():
    ratio = study_figures.study_steering_ratio(
        [{"test": 1, "setting": "constant 160 deg", "speed_kph": 120, "steering_ratio": 18.4}],
        [{"test": 1, "setting": "constant 160 deg", "speed_kph": 120, "steering_ratio": 18.1}])
    assert "18.10" in ratio and "18.40" in ratio and "thesis" in ratio
    t = np.linspace(0, 6, 300)
    plant = pd.DataFrame({"time_s": t, "yaw_rate_rad_s": 0.02 * t})
    refs = pd.DataFrame({"time_s": t, **{f"yaw_rate_ref_{k}_rad_s": (0.02 + 0.001 * i) * t
                                         for i, k in enumerate(("static", "live", "literature", "mean"))}})
    cs = study_figures.study_cornering_stiffness(plant, refs, [{"set": "literature", "rmse_yaw_rate_deg_s": 0.87}])
    for label in ("plant yaw rate", "static set", "live set", "literature set (RMSE 0.87 deg/s)", "mean set"):
        assert label in cs, label
    assert study_figures.study_cornering_stiffness(plant, None).startswith("<svg")
    for svg in (ratio, cs):
        assert svg.startswith("<svg") and "http" not in svg and "<text" in svg


def test_afs_weight_figure_thesis_dashed_and_reference_lines():
    cols = [c for c, _ in study_figures.AFS_WEIGHT_COLUMNS]
    ours = [{"weight_yaw": None, "outcome": "spin-out", **dict(zip(cols, (36.0, 79.0, 123.0, 111.0)))},
            {"weight_yaw": 0.0, "outcome": "ok", **dict(zip(cols, (26.0, 6.0, 0.036, 0.097)))},
            {"weight_yaw": 1.0, "outcome": "ok", **dict(zip(cols, (4.8, 4.4, 0.035, 0.12)))}]
    thesis = [{"weight_yaw": None, **dict(zip(cols, (12.1, 7.46, 0.236, 0.208)))},
              {"weight_yaw": 0.0, **dict(zip(cols, (4.43, 5.16, 0.038, 0.121)))},
              {"weight_yaw": 1.0, **dict(zip(cols, (1.13, 5.70, 0.011, 0.489)))}]
    svg = study_figures.study_afs_weights(ours, thesis)
    for label in ("ivdc-bench, controlled", "thesis (Table 4.2), controlled", "no controller (spin-out)",
                  "thesis, no controller", "(log)", "RMSE yaw rate", "RMSE side-slip-rate estimator"):
        assert label in svg, label
    assert "stroke-dasharray" in svg
    assert study_figures.study_afs_weights([], thesis).startswith("<svg")


def _samples(n=8, failing=(2,)):
    rng = np.random.default_rng(1)
    out = []
    for i in range(n):
        fail = i in failing
        out.append({"sample": i, "mu": rng.uniform(0.7, 1.0), "payload_kg": rng.uniform(0, 250),
                    "cornering_stiffness_scale": rng.uniform(0.8, 1.2), "peak_friction_scale": rng.uniform(0.8, 1.2),
                    "cg_height_offset_m": rng.uniform(-0.05, 0.05), "passed": not fail,
                    "max_ratio_1_pct": 60.0 if fail else rng.uniform(0.3, 20.0),
                    "max_ratio_175_pct": 40.0 if fail else rng.uniform(0.3, 10.0),
                    "min_displacement_m": rng.uniform(1.9, 2.4), "utilisation": 1.7 if fail else rng.uniform(0.5, 0.9)})
    return out


def test_robustness_figures_svg():
    rows = _samples()
    hist = robustness_figures.robustness_histograms(rows)
    assert "sample passes" in hist and "sample fails" in hist
    assert "limit 35 %" in hist and "limit 20 %" in hist and "limit 1.83 m" in hist
    far = robustness_figures.robustness_histograms([dict(r, max_ratio_1_pct=0.4, passed=True) for r in rows])
    assert "off scale" in far
    ranges = {"mu": [0.7, 1.0], "payload_kg": [0, 250]}
    util = robustness_figures.robustness_utilisation(rows, ranges, worst=[2, 5])
    for label in ("road mu", "payload [kg]", "CG height offset [m]", "utilisation", "sample fails", "at a limit"):
        assert label in util, label
    for svg in (hist, far, util):
        assert svg.startswith("<svg") and "http" not in svg
    assert robustness_figures.robustness_histograms([]).startswith("<svg")
    assert robustness_figures.robustness_utilisation([]).startswith("<svg")
