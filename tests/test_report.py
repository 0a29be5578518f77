"""The HTML report: self-contained, every figure renders, no console errors
(headless Chromium via Selenium, as DESIGN.md requires)."""

from __future__ import annotations

import os
import re
import shutil

import pytest

import insloop
from insloop.report import error_metrics, write_report


@pytest.fixture(scope="module")
def report(tmp_path_factory, turn_data):
    results = {
        "seed": insloop.replay(
            turn_data.imu("rates"), turn_data.init, truth=turn_data.truth(), algorithm="seed"
        ),
        "increments": insloop.replay(turn_data.imu(), turn_data.init, truth=turn_data.truth()),
    }
    path = write_report(
        results, tmp_path_factory.mktemp("rep") / "report.html", "test report", {"case": "turn"}
    )
    return path, results


def test_report_is_self_contained(report):
    path, results = report
    text = path.read_text()
    # No external resource of any kind: only data: URIs.
    assert not re.search(r"(src|href)=['\"](?!data:)", text)
    assert "http://" not in text and "https://" not in text
    n_img = text.count("<img ")
    assert n_img >= 9  # 8 thesis quantities + the ground track
    # The error table carries the numbers of the results it came from.
    m = error_metrics(results["increments"])
    assert f"{m['err_up_m'][0]:.4g}" in text


def _chromium():
    for exe in ("chromium", "chromium-browser", "google-chrome"):
        p = shutil.which(exe)
        if p:
            return p
    return None


@pytest.mark.skipif(
    not os.environ.get("CI") and (_chromium() is None or shutil.which("chromedriver") is None),
    reason="headless Chromium not installed (CI installs it)",
)
def test_report_renders_in_headless_chromium(report, tmp_path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    path, _ = report
    opts = webdriver.ChromeOptions()
    opts.binary_location = _chromium()
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--window-size=1200,2000",
    ):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=opts)
    try:
        driver.get(path.as_uri())
        assert driver.title == "test report"
        images = driver.execute_script(
            "return Array.from(document.images).map(i => [i.complete, i.naturalWidth, i.alt]);"
        )
        assert len(images) >= 9
        for complete, width, alt in images:
            assert complete and width > 0, f"figure '{alt}' did not load"
        errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        assert not errors, errors
        shot = tmp_path / "report.png"
        assert driver.save_screenshot(str(shot))
        assert shot.stat().st_size > 10_000
    finally:
        driver.quit()
