"""The HTML reports in a real browser: headless chromium driven by Selenium (chromedriver, Debian packages).

A short in-process run writes its report; the page must load without a console error, every <img> must decode
(naturalWidth > 0: the embedded data: URIs are valid PNGs, no file next to the page is needed), and the
provenance block must be visible and hold the revision git reports for this tree. The Monte Carlo report
(from its synthetic campaign table) and the review package page (from its fixture evidence) get the same checks.

Chromium refuses to start as root without --no-sandbox (this CI runs as root in a container) and /dev/shm of a
container is small (--disable-dev-shm-usage); --headless=new is the headless mode of current chromium. A
browser that cannot start fails the test: it is never skipped.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path
from typing import Iterator

import pytest

from adcs_harness import runner
from adcs_harness.paths import repo_root

pytestmark = pytest.mark.req("HAR-15")

CHROMIUM = ("chromium", "chromium-browser", "google-chrome")
CHROMEDRIVER = "chromedriver"


def _browser_paths() -> tuple[str, str]:
    binary = next((p for p in (shutil.which(c) for c in CHROMIUM) if p), None)
    driver = shutil.which(CHROMEDRIVER)
    if binary is None or driver is None:
        pytest.fail("chromium and chromedriver are needed (Debian packages chromium chromium-driver: tools/bootstrap)")
    return binary, driver


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    binary, driver = _browser_paths()
    opts = webdriver.ChromeOptions()
    opts.binary_location = binary
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu",
              "--window-size=1280,1024"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(options=opts, service=Service(driver))
    try:
        yield d
    finally:
        d.quit()


def _open(browser: object, page: Path) -> list[dict[str, object]]:
    """Load page (file: URL) and return the SEVERE console entries of that load."""
    browser.get_log("browser")  # type: ignore[attr-defined]  # drop entries of an earlier page
    browser.get(page.resolve().as_uri())  # type: ignore[attr-defined]
    browser.execute_script("return document.readyState")  # type: ignore[attr-defined]
    return [e for e in browser.get_log("browser") if e.get("level") == "SEVERE"]  # type: ignore[attr-defined]


def _images(browser: object) -> list[dict[str, object]]:
    """Every <img> of the page: its alt, whether it finished loading, its natural width and its src scheme."""
    return browser.execute_script(  # type: ignore[attr-defined]
        "return Array.from(document.images).map(i => ({alt: i.alt, complete: i.complete, "
        "w: i.naturalWidth, h: i.naturalHeight, scheme: i.src.split(':')[0]}));")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report_run")
    runner.run_scenario(repo_root() / "scenarios" / "uys1_pd_ekf.toml", out, link="inproc",
                        overrides=["simulation.duration_s=20"])
    return out


def test_run_report_opens_clean_with_images_and_provenance(browser: object, run_dir: Path) -> None:
    from selenium.webdriver.common.by import By

    page = run_dir / "report.html"
    # the page needs nothing next to it: open a copy in a folder that holds no PNG
    alone = run_dir / "alone"
    alone.mkdir()
    shutil.copy(page, alone / "report.html")
    severe = _open(browser, alone / "report.html")
    assert severe == [], f"console errors: {severe}"
    imgs = _images(browser)
    figures = sorted(p.name for p in run_dir.glob("*.png"))
    assert sorted(i["alt"] for i in imgs) == figures  # every figure the run wrote is on the page, once
    assert len(figures) >= 6
    for i in imgs:
        assert i["scheme"] == "data" and i["complete"] and int(i["w"]) > 0 and int(i["h"]) > 0, i
    block = browser.find_element(By.ID, "provenance")  # type: ignore[attr-defined]
    assert block.is_displayed()
    rev = subprocess.run(["git", "-C", str(repo_root()), "rev-parse", "HEAD"], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert len(rev) == 40
    cell = browser.find_element(By.ID, "git-revision")  # type: ignore[attr-defined]
    assert cell.is_displayed() and cell.text == rev
    text = block.text
    for label in ("build type", "C compiler", "variant", "link", "scenario", "FSW table CRC-32", "date (UTC)",
                  "harness version"):
        assert label in text, label
    # the timeline and the consistency metrics made it onto the page
    body = browser.find_element(By.TAG_NAME, "body").text  # type: ignore[attr-defined]
    assert "Modes, faults and FDIR events" in body and "REASON_" in body
    assert "nees_window_in_bounds_fraction" in body and "torque_at_limit_fraction" in body


def test_mc_report_opens_clean_with_images(browser: object, tmp_path: Path) -> None:
    from test_mc_report import METRICS, PROVENANCE, synthetic_campaign  # the Monte Carlo report's own fixture data

    from adcs_harness.mc import report, stats

    df, dispersed, traces = synthetic_campaign(n=30)
    summary = stats.summarize(df, dispersed, METRICS)
    page = report.write_report(tmp_path, summary, stats.compare_variants(df, METRICS), df, traces,
                               campaign_name="browser", provenance=PROVENANCE)
    severe = _open(browser, page)
    assert severe == [], f"console errors: {severe}"
    imgs = _images(browser)
    assert len(imgs) >= 3  # distributions, scatter, worst traces
    for i in imgs:
        assert i["scheme"] == "data" and i["complete"] and int(i["w"]) > 0, i


def test_review_page_opens_clean_with_images_and_revision(browser: object, tmp_path: Path) -> None:
    from selenium.webdriver.common.by import By
    from test_evidence_review import _evidence, _good, _review  # the review package's own fixture evidence

    doc = _review(tmp_path, _evidence(tmp_path, _good()))
    severe = _open(browser, tmp_path / "pkg" / "index.html")
    assert severe == [], f"console errors: {severe}"
    imgs = _images(browser)
    assert imgs, "the review page has its gate chart"
    for i in imgs:
        assert i["scheme"] == "data" and i["complete"] and int(i["w"]) > 0, i
    rev = doc["provenance"]["git_revision"]
    assert rev and rev in browser.find_element(By.TAG_NAME, "body").text  # type: ignore[attr-defined]
