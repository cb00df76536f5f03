"""The HTML reports in a real browser: headless Chromium (Debian's ``chromium``) driven by Playwright.

Each kind of page (a study's report, a diagnosis report, the index of ``twinrig report``) is opened
from disk with the network cut off; the page must raise no console error, request nothing that
fails, decode every image, hold its tables, and draw a screenshot that is not blank.

Where Chromium or Playwright is missing the test skips and says why; with ``TWINRIG_REQUIRE_BROWSER=1``
(set by ``.ci/run``) it fails instead, so CI cannot pass without the browser.
"""
import hashlib
import json
import os
import re
import shutil

import matplotlib.image
import numpy as np
import pandas as pd
import pytest

from studies.cli.main import main
from studies.figures import problems
from uq.diagnosis.synthetic import hidden_effect_measurements

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")


def chromium_path():
    """The browser to drive (``TWINRIG_CHROMIUM`` or the first of :data:`CHROMIUM_NAMES` on PATH), or None."""
    return os.environ.get("TWINRIG_CHROMIUM") or next(filter(None, map(shutil.which, CHROMIUM_NAMES)), None)


def browser_or_skip():
    reason = None
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        reason = "Playwright is not installed (pip install playwright; .ci/run installs it)"
    if reason is None and chromium_path() is None:
        reason = "no Chromium on PATH (Debian: apt-get install -y chromium; .ci/run installs it)"
    if reason is not None:
        if os.environ.get("TWINRIG_REQUIRE_BROWSER") == "1":
            pytest.fail(f"browser test required here (TWINRIG_REQUIRE_BROWSER=1) but {reason}")
        pytest.skip(reason)
    return sync_playwright


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium for the module's pages."""
    sync_playwright = browser_or_skip()
    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=chromium_path(), args=["--no-sandbox"])
        yield chromium
        chromium.close()


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """A study report (paper-support, the cheapest study: ~4 s), a diagnosis report, a hidden-effect report
    and the index of the three."""
    root = tmp_path_factory.mktemp("reports")
    assert main(["study", "paper-support", "-o", str(root / "study")]) == 0
    cond = pd.DataFrame({"temperature_C": [30, 30, 80, 80, 50, 65.0], "force_N": [1200, 3200, 1200, 3200, 2200, 1200.0],
                         "frequency_Hz": [40, 160, 40, 160, 80, 320.0]})
    hidden_effect_measurements({}, conditions=cond, repeats=3, seed=0).to_csv(root / "m.csv", index=False)
    assert main(["diagnose", str(root / "m.csv"), "-o", str(root / "diagnosis")]) == 0
    assert main(["study", "hidden-effect", "-o", str(root / "hidden"), "--effect", "end_seals"]) == 0
    assert main(["report", str(root / "study"), str(root / "diagnosis"), str(root / "hidden"),
                 "-o", str(root / "index.html")]) == 0
    return root


RAW_MARKDOWN = re.compile(r"\|\s*-{3}|\*\*|^#{1,6} |^\s*[-*] \S", re.MULTILINE)
EMPTY_CELLS = {"[]", "{}", "nan", "NaN", "None", "null"}
NUMBER = re.compile(r"[-−+]?(\d+(?:\.\d*)?|\.\d+)(?:e[-+]?\d+)?\s*%?", re.IGNORECASE)


def significant_digits(text: str) -> int:
    """Significant digits of a cell that is one number (``0.0001395`` -> 4, ``29280`` -> 4), else 0."""
    if not NUMBER.fullmatch(text.strip()):
        return 0
    mantissa = re.split(r"e", text.strip().lstrip("-−+").rstrip("% "), flags=re.IGNORECASE)[0]
    digits = mantissa.replace(".", "").lstrip("0")
    return len(digits.rstrip("0")) if "." not in mantissa else len(digits)


def assert_page_reads_as_a_report(page):
    """No raw Markdown, no cell of more than six significant digits or that is only [] / {} / nan / None /
    null, and the run block states the seed and the inputs."""
    text = page.inner_text("body")
    assert not RAW_MARKDOWN.search(text), RAW_MARKDOWN.search(text)
    cells = [c.strip() for c in page.eval_on_selector_all("td", "cells => cells.map(c => c.innerText)")]
    assert not EMPTY_CELLS & set(cells), EMPTY_CELLS & set(cells)
    long = [c for c in cells if significant_digits(c) > 6]
    assert not long, long
    run = dict(page.eval_on_selector_all("table.meta tr", "rows => rows.map(r => [r.cells[0].innerText, "
                                                          "r.cells[1].innerText])")) if page.query_selector(
        "table.meta") else {}
    return run


def open_in_browser(browser, page_path, screenshot):
    """Load ``page_path`` with every non-file request refused; return what the page did."""
    found = {"console": [], "failed": [], "outside": []}
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    try:
        page.on("console", lambda m: found["console"].append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: found["console"].append(str(e)))
        page.on("requestfailed", lambda r: found["failed"].append(r.url))

        def route(r):  # the page must open offline: anything but file: and data: is refused
            if r.request.url.startswith(("file:", "data:")):
                return r.continue_()
            found["outside"].append(r.request.url)
            return r.abort()

        page.route("**/*", route)
        page.goto(page_path.as_uri(), wait_until="load")
        found["images"] = page.evaluate("Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth])")
        found["tables"] = page.evaluate(
            "Array.from(document.querySelectorAll('table')).map(t => t.querySelectorAll('tr').length)")
        found["headline"] = page.inner_text(".headline")
        found["captions"] = page.evaluate("Array.from(document.querySelectorAll('figcaption')).map(c => c.innerText)")
        found["run"] = assert_page_reads_as_a_report(page)
        page.screenshot(path=str(screenshot), full_page=False)
    finally:
        page.close()
    return found


def assert_page_is_whole(found, screenshot, n_images, n_tables, folder=None):
    assert found["console"] == [] and found["failed"] == [] and found["outside"] == []
    if folder is not None:  # no figure twice, captions that are sentences, every parameter with its unit
        assert problems(folder) == []
        assert all(not c.split(" (")[0].endswith(".png") and " " in c for c in found["captions"]), found["captions"]
    assert len(found["images"]) == n_images  # every figure of the folder embedded
    assert all(complete and width > 0 for _, complete, width in found["images"]), found["images"]
    assert len(found["tables"]) >= n_tables and min(found["tables"]) >= 2  # a header and a row at least
    pixels = matplotlib.image.imread(screenshot)[..., :3]
    # not blank: a page of text and figures has well over 2 % non-white pixels and a spread of greys
    assert np.mean(pixels.min(axis=2) < 0.9) > 0.02 and pixels.std() > 0.05


def test_study_report_opens_whole_in_chromium(browser, reports, tmp_path):
    folder = reports / "study"
    meta = json.loads((folder / "report.json").read_text())
    found = open_in_browser(browser, folder / "report.html", tmp_path / "study.png")
    # its figures, claims.md's two tables (claims, error ladder) as HTML and the run table
    assert_page_is_whole(found, tmp_path / "study.png", n_images=len(meta["figures"]), n_tables=3, folder=folder)
    assert len(meta["figures"]) == len(list(folder.glob("*.png"))) >= 3
    # the key number and the counts of the claims table beneath it
    claims = pd.read_csv(folder / "claims.csv")
    numbered = claims[claims["verdict_c"] != "the paper gives no number"]
    agree = int((numbered["verdict_c"] == "agrees").sum())
    assert found["headline"].startswith("Damping at 30 °C (1200 N, 40 Hz): 29.3 kN s/m at level (c) (")
    assert "the paper's 49 kN s/m" in found["headline"]
    assert f"Of the {len(numbered)} claims of the paper with a number, {agree} agree" in found["headline"]
    assert found["run"]["seed"] == "0" and found["run"]["command"].startswith("twinrig study paper-support")
    assert found["run"]["configuration"] == "reference configuration" and "input: levels" in found["run"]


def test_diagnosis_report_opens_whole_in_chromium(browser, reports, tmp_path):
    folder = reports / "diagnosis"
    found = open_in_browser(browser, folder / "report.html", tmp_path / "diagnosis.png")
    # parity, the baseline's residuals (no second, identical sheet: nothing selected), candidates, ladder,
    # the discrepancy correction; three tables
    assert_page_is_whole(found, tmp_path / "diagnosis.png", n_images=5, n_tables=3, folder=folder)
    assert found["headline"].startswith("Nothing is missing") and "(verdict: adequate)" in found["headline"]
    digest = hashlib.sha256((reports / "m.csv").read_bytes()).hexdigest()
    assert found["run"]["seed"] == "0" and digest in found["run"]["input file: m.csv"]


def test_hidden_effect_report_states_the_hidden_truth(browser, reports, tmp_path):
    folder = reports / "hidden"
    found = open_in_browser(browser, folder / "report.html", tmp_path / "hidden.png")
    assert_page_is_whole(found, tmp_path / "hidden.png", n_images=6, n_tables=3, folder=folder)
    assert found["headline"].startswith("Explained by end_seals")
    truth = json.loads((folder / "report.json").read_text())["truth"]
    assert truth.startswith("end_seals (seal_fraction = 0.003) hidden in")  # the size too, not only the name
    assert found["run"]["seed"] == "0" and "input file: measurements.csv" in found["run"]


def test_index_page_opens_whole_in_chromium(browser, reports, tmp_path):
    found = open_in_browser(browser, reports / "index.html", tmp_path / "index.png")
    assert_page_is_whole(found, tmp_path / "index.png", n_images=3, n_tables=1)  # a thumbnail per run
    assert found["tables"] == [4]  # header + three runs
    titles = [json.loads((reports / f / "report.json").read_text())["title"] for f in ("diagnosis", "hidden")]
    assert titles[0] != titles[1]  # the hidden-effect run and the diagnosis are told apart
