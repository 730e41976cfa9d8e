"""The report's sections as a registry: each section's template is its anchor, a section that
has nothing is not in the page, and a results folder of the layout before the summary's format
key renders while one of a newer layout is refused with the reason."""

import re
import shutil
from importlib import resources

from click.testing import CliRunner

from ivdc_bench.cli.commands import cli
from ivdc_bench.report.render import render_report
from ivdc_bench.report.sections import SECTIONS
from ivdc_bench.results import store


def test_each_section_template_is_its_anchor():
    keys, ids = [s.key for s in SECTIONS], [s.id for s in SECTIONS]
    assert len(set(keys)) == len(keys) and len(set(ids)) == len(ids)
    templates = resources.files("ivdc_bench.report").joinpath("templates")
    for s in SECTIONS:
        if s.template is None:
            continue
        text = templates.joinpath(s.template).read_text(encoding="utf-8")
        assert re.search(rf'<section id="{re.escape(s.id)}"', text), s.key


def test_the_table_of_contents_lists_the_sections_in_the_page_in_order(quick_run_dir):
    html = render_report(quick_run_dir, workers=1)
    toc = re.search(r'<nav class="toc" aria-label="Sections">(.*?)</nav>', html, re.S).group(1)
    anchors = re.findall(r'href="#([^"]+)"', toc)
    page = [m for m in re.findall(r'<section id="([^"]+)"', html) if not m.startswith("study-")]
    assert anchors == page
    assert anchors[:4] == ["verdict", "sis", "swd", "dlc"] and anchors[-1] == "provenance"
    assert "robustness" not in anchors and "lane-change" not in anchors      # not run: no section


def test_a_folder_of_the_layout_before_renders_and_a_newer_one_is_refused(quick_run_dir, tmp_path):
    old, new = tmp_path / "old", tmp_path / "new"
    for d, fmt in ((old, None), (new, 99)):
        shutil.copytree(quick_run_dir, d)
        data = store.read_json(d / store.SUMMARY)
        data.pop("summary_format")
        if fmt is not None:
            data["summary_format"] = fmt
        store.write_json(d / store.SUMMARY, data)
    res = CliRunner().invoke(cli, ["report", str(old)])
    assert res.exit_code == 0, res.output
    assert "Slowly increasing steer" in (old / "report.html").read_text()
    res = CliRunner().invoke(cli, ["report", str(new)])
    assert res.exit_code == 2 and "written by a newer ivdc-bench (summary format 99" in res.output
    assert not (new / "report.html").exists()
