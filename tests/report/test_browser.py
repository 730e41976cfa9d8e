"""The report of the quick run in a real browser: headless Chromium loads it, lays it out,
screenshots it and prints it to PDF, and the page requests nothing over the network.

Skipped when no Chromium is installed (``apt-get install chromium``; .ci/run installs it).
"""

import json
import re
import shutil
import struct
import subprocess

import pytest
from bs4 import BeautifulSoup

from ivdc_bench.report.render import write_report

pytestmark = pytest.mark.slow

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]
TIMEOUT_S = 180


def _browser():
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    return None


@pytest.fixture(scope="module")
def chromium():
    path = _browser()
    if path is None:
        pytest.skip("no Chromium found (looked for " + ", ".join(BROWSERS) + " on PATH); "
                    "install it with `apt-get install chromium` to run the browser test")
    return path


class Browser:
    """Runs headless Chromium on one page, each call with a fresh profile directory."""

    def __init__(self, exe, tmp_path):
        self.exe, self.tmp, self.n = exe, tmp_path, 0

    def run(self, url, *extra, window=None):
        self.n += 1
        args = [self.exe, *FLAGS, f"--user-data-dir={self.tmp / f'profile-{self.n}'}"]
        if window:
            args.append(f"--window-size={window}")
        proc = subprocess.run([*args, *extra, url], capture_output=True, timeout=TIMEOUT_S)
        return proc


@pytest.fixture(scope="module")
def page(quick_run_dir, tmp_path_factory, chromium):
    """The quick run's report, rendered into a temporary file, and a browser to open it."""
    tmp = tmp_path_factory.mktemp("browser")
    path = write_report(quick_run_dir, tmp / "report.html")
    return {"path": path, "url": path.as_uri(), "html": path.read_text(encoding="utf-8"),
            "browser": Browser(chromium, tmp), "tmp": tmp}


@pytest.fixture(scope="module")
def loaded(page):
    """The DOM after Chromium loaded the page, and its network log."""
    net = page["tmp"] / "net.json"
    proc = page["browser"].run(page["url"], f"--log-net-log={net}", "--dump-dom")
    assert proc.returncode == 0, proc.stderr.decode(errors="replace")[-2000:]
    return BeautifulSoup(proc.stdout.decode("utf-8"), "html.parser"), net


def test_dom_has_banner_sections_tables_and_figures(page, loaded):
    dom, _ = loaded
    source = BeautifulSoup(page["html"], "html.parser")
    banner = dom.select_one("#verdict .banner")
    assert banner is not None
    assert banner.select_one(".banner-label").get_text(strip=True) in ("PASS", "FAIL", "NOT COMPLIANT")
    assert [s["id"] for s in dom.select("main > section")] == [s["id"] for s in source.select("main > section")]
    assert [s["id"] for s in dom.select("main > section")] == ["verdict", "sis", "swd", "dlc", "model-card",
                                                                "provenance"]
    tables = dom.find_all("table")
    assert len(tables) == len(source.find_all("table")) >= 10
    assert [t.get("id") for t in tables] == [t.get("id") for t in source.find_all("table")]
    for t, s in zip(tables, source.find_all("table")):
        assert len(t.select("tbody tr")) == len(s.select("tbody tr")), t.get("id")
    svgs = dom.find_all("svg")
    assert len(svgs) == len(source.find_all("svg")) >= 13
    assert all(svg.find("text") is not None for svg in svgs)
    assert dom.find("script") is None


def _urls_in_html(html):
    attrs = re.findall(r'\b(?:src|href|xlink:href|poster|data|action)\s*=\s*["\']?\s*([^"\'\s>]+)', html, re.I)
    css = re.findall(r"url\(\s*['\"]?([^'\")]+)", html, re.I)
    imports = re.findall(r"@import\s+['\"]?([^'\";\s]+)", html, re.I)
    return [u for u in attrs + css + imports if re.match(r"(https?:)?//", u.strip(), re.I)]


def _page_requests(net_log_path):
    """URLs the page asked for, from Chromium's net log.

    The browser's own background requests (clock sync, accounts) carry the initiator
    ``not an origin``; anything the page loads has the file's (opaque, ``null``) origin as
    initiator and ``file://`` in its network isolation key.
    """
    log = json.loads(net_log_path.read_text(encoding="utf-8"))
    names = {v: k for k, v in log["constants"]["logEventTypes"].items()}
    urls = []
    for e in log["events"]:
        p = e.get("params") or {}
        if names.get(e["type"]) != "URL_REQUEST_START_JOB" or not p.get("url"):
            continue
        if p.get("initiator") != "not an origin" or "file://" in str(p.get("network_isolation_key", "")):
            urls.append(p["url"])
    return urls


def test_page_loads_no_remote_resource(page, loaded):
    assert _urls_in_html(page["html"]) == []
    _, net = loaded
    assert net.is_file()
    remote = [u for u in _page_requests(net) if re.match(r"(https?|wss?|ftp):", u, re.I)]
    assert remote == []


def test_net_log_check_catches_a_remote_request(page):
    """The net-log check is not vacuous: a page with remote references (to a closed local port)
    shows them as the page's requests."""
    canary = page["tmp"] / "canary.html"
    canary.write_text('<!DOCTYPE html><html><head><link rel="stylesheet" href="http://127.0.0.1:9/a.css">'
                      '</head><body><img src="http://127.0.0.1:9/b.png" alt=""></body></html>', encoding="utf-8")
    assert len(_urls_in_html(canary.read_text(encoding="utf-8"))) == 2
    net = page["tmp"] / "canary-net.json"
    proc = page["browser"].run(canary.as_uri(), f"--log-net-log={net}", "--dump-dom")
    assert proc.returncode == 0
    assert {u for u in _page_requests(net)} >= {"http://127.0.0.1:9/a.css", "http://127.0.0.1:9/b.png"}


def _png_size_and_colours(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    try:
        from PIL import Image
    except ImportError:                      # pragma: no cover - pillow comes with matplotlib
        return width, height, None
    with Image.open(path) as im:
        colours = im.convert("RGB").getcolors(maxcolors=1 << 20)
    return width, height, len(colours) if colours is not None else 1 << 20


def test_screenshot(page):
    shot = page["tmp"] / "shot.png"
    proc = page["browser"].run(page["url"], f"--screenshot={shot}", "--hide-scrollbars", window="1280,4000")
    assert proc.returncode == 0, proc.stderr.decode(errors="replace")[-2000:]
    assert shot.is_file() and shot.stat().st_size > 50_000
    width, height, colours = _png_size_and_colours(shot)
    assert (width, height) == (1280, 4000)
    assert colours is None or colours > 50      # text, tables, figures: not a blank page


def _pdf_pages(path):
    exe = shutil.which("pdfinfo")
    if exe:
        out = subprocess.run([exe, str(path)], capture_output=True, text=True, timeout=60).stdout
        m = re.search(r"^Pages:\s+(\d+)", out, re.M)
        if m:
            return int(m.group(1))
    return len(re.findall(rb"/Type\s*/Page(?!s)", path.read_bytes()))


def test_print_to_pdf(page):
    pdf = page["tmp"] / "r.pdf"
    proc = page["browser"].run(page["url"], f"--print-to-pdf={pdf}", "--no-pdf-header-footer")
    assert proc.returncode == 0, proc.stderr.decode(errors="replace")[-2000:]
    assert pdf.is_file() and pdf.read_bytes()[:5] == b"%PDF-"
    assert _pdf_pages(pdf) >= 5
