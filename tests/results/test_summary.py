"""The typed summary: written once with the keys of the layout before it, read back by attribute,
and a layout this version cannot read refused with the reason."""

import json

import pytest

from ivdc_bench.errors import ResultsError
from ivdc_bench.results import store
from ivdc_bench.results.summary import SUMMARY_FORMAT, Summary, format_problem, read_summary, write_summary


def _summary():
    return Summary(name="n", regulation="fmvss126", controller={"enabled": True}, tables={"sis": [{"run_id": "a"}]},
                   notes=["a note"], verdict={"state": "pass", "gated": True}, model_card={"vehicle_name": "v"},
                   blocks={"sis": {"a_deg": 30.2}, "verification": {"enabled": False}})


def test_the_blocks_are_top_level_keys_as_before_and_come_back_as_blocks():
    d = _summary().to_dict()
    assert d["sis"] == {"a_deg": 30.2} and d["verification"] == {"enabled": False}
    assert d["summary_format"] == SUMMARY_FORMAT and d["model_card"] == {"vehicle_name": "v"}
    assert "blocks" not in d and "simulation_completed" not in d and "calibration" not in d
    back = Summary.from_dict(json.loads(json.dumps(d)))
    assert back == _summary()
    assert back.block("sis")["a_deg"] == 30.2 and back.block("swd") is None
    assert back.table("sis") == [{"run_id": "a"}] and back.table("swd") == []


def test_a_block_may_not_take_the_key_of_a_field():
    with pytest.raises(ValueError, match="verdict"):
        Summary(blocks={"verdict": {}}).to_dict()


def test_the_layout_before_the_format_key_is_format_1_and_readable():
    old = {k: v for k, v in _summary().to_dict().items() if k != "summary_format"}
    assert format_problem(old) is None and Summary.from_dict(old).summary_format == 1


@pytest.mark.parametrize("fmt, words", [(SUMMARY_FORMAT + 1, "newer ivdc-bench"), (0, "unknown version"),
                                        ("2", "not a layout number"), (True, "not a layout number")])
def test_a_layout_this_version_cannot_read_is_named(fmt, words):
    assert words in format_problem({"summary_format": fmt})


def test_written_once_and_read_back(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    s = _summary()
    write_summary(run, {"status": "running", "started": "t0", "finished": "t1", "wall_time_s": 1.0}, s)
    assert s.run["started"] == "t0"
    manifest, back = read_summary(run)
    assert manifest["status"] == "complete" and back.block("sis") == {"a_deg": 30.2} and back.run == s.run
    data = store.read_json(run / store.SUMMARY)
    data["summary_format"] = SUMMARY_FORMAT + 1
    store.write_json(run / store.SUMMARY, data)
    with pytest.raises(ResultsError, match="newer ivdc-bench"):
        read_summary(run)
