"""End-to-end: the dashboard in headless Chromium (Debian's /usr/bin/chromium driven by Playwright).

Opens the shared ``streamlit run dashboard/app.py -- --store STORE`` server on the sample field day
(``browser_session.shared_server``, started once for every browser test that uses it), opens every page
through the sidebar navigation (one browser session, so the simulation and the
optimisation carry over to the Report page), runs a simulation, a sine fit, a 6-evaluation
optimisation and a report, fails on any Streamlit exception element, and saves a screenshot of each
page to ``$HARVIB_SCREENSHOTS/<page>.png`` (default: a temporary folder, so a test run leaves the
repository clean; ``HARVIB_SCREENSHOTS=docs/screenshots`` refreshes the README's screenshots).
"""

from __future__ import annotations

import os
import re
import tempfile
import time
from pathlib import Path

import pytest
from browser_session import (  # noqa: F401 - the helpers' API, imported from here by the other browser tests
    APP,
    CHROMIUM,
    CHROMIUM_ARGS,
    ROOT,
    RUNNING,
    STEP_TIMEOUT_MS,
    VIEWPORT,
    _settle,
    browser_page,
    open_store,
    serve_dashboard,
    shared_server,
)
from dashboard_helpers import SAMPLE_SENSOR
from needs import require

SHOTS = Path(os.environ.get("HARVIB_SCREENSHOTS", Path(tempfile.gettempdir()) / "harvib-screenshots"))
MAX_SHOT_HEIGHT = 5000
# Seconds for plotly to finish drawing (and to reflow after the viewport grows) before a screenshot. The wait
# only makes the picture complete; every assertion of ``_check`` runs before it. Refreshing screenshots for
# people to look at (HARVIB_SCREENSHOTS set) waits the full 0.8 s; a plain test run 0.1 s (23 screenshots a
# suite: 35 s of sleeping saved).
SHOT_DRAW_S = 0.8 if "HARVIB_SCREENSHOTS" in os.environ else 0.1

pytestmark = [pytest.mark.browser, pytest.mark.usefixtures("chromium")]


@pytest.fixture(scope="module")
def chromium():
    require(os.path.exists(CHROMIUM), f"{CHROMIUM} is missing (apt-get install chromium)")


@pytest.fixture(scope="module")
def server(sample_day_store):
    """(URL, seconds of the first recording) of the shared server on the sample field day (runs 01 and 02)."""
    import ingest

    first = ingest.Store(sample_day_store, create=False).list_recordings()[0]
    return shared_server(sample_day_store), first.n / first.fs


def _check(page, name: str, *, plots: bool = True) -> None:
    _settle(page)
    exceptions = page.locator('[data-testid="stException"]')
    assert exceptions.count() == 0, exceptions.first.inner_text()
    assert "unexpected error" not in page.inner_text("body")
    if plots:
        page.wait_for_selector('[data-testid="stPlotlyChart"] .main-svg', timeout=STEP_TIMEOUT_MS)
        time.sleep(SHOT_DRAW_S)  # let plotly finish drawing before the screenshot
    SHOTS.mkdir(parents=True, exist_ok=True)
    # The app scrolls inside its main block, not the document: grow the viewport to the content.
    height = page.evaluate("""() => Math.max(...['[data-testid="stMain"]', '[data-testid="stMainBlockContainer"]']
        .map(sel => document.querySelector(sel)).filter(Boolean).map(el => el.scrollHeight), 1000)""")
    page.set_viewport_size({"width": VIEWPORT["width"], "height": int(min(height + 40, MAX_SHOT_HEIGHT))})
    time.sleep(SHOT_DRAW_S)
    page.screenshot(path=str(SHOTS / f"{name}.png"))
    page.set_viewport_size(VIEWPORT)


def _open(page, title: str) -> None:
    page.locator('[data-testid="stSidebarNav"]').get_by_text(title, exact=True).click()
    page.wait_for_selector(f'h1:has-text("{title}")', timeout=STEP_TIMEOUT_MS)
    _settle(page)


def _set_number(page, label: str, value) -> None:
    box = page.get_by_label(label, exact=True)
    box.fill(str(value))
    box.press("Enter")
    _settle(page)


def _drag_box(page, start: float, end: float) -> None:
    """Drag a horizontal selection box on the first plot, from/to these fractions of its width."""
    drag = page.locator('[data-testid="stPlotlyChart"] .nsewdrag').first
    drag.scroll_into_view_if_needed()  # the time plot (one row per channel) may start below the fold
    time.sleep(0.5)
    area = drag.bounding_box()
    y = area["y"] + area["height"] / 2
    page.mouse.move(area["x"] + start * area["width"], y)
    page.mouse.down()
    for k in range(1, 11):
        page.mouse.move(area["x"] + (start + (end - start) * k / 10) * area["width"], y)
    page.mouse.up()
    _settle(page)


def _click(page, label: str) -> None:
    page.get_by_role("button", name=label, exact=True).click()
    _settle(page)


@pytest.mark.timeout(480)
def test_every_page_in_a_real_browser(server):
    url, duration = server
    with browser_page(url, plot=True) as page:
        assert page.locator('[data-testid="stMetric"]').count() == 3  # RMS of X, Y, Z
        assert page.locator('[data-testid="stDataFrame"]').count() >= 3
        assert (
            page.get_by_text(f"Statistics of 0.00–{duration:.2f} s").count() == 1
        )  # the slider's 0.02 s grid
        _drag_box(page, 0.3, 0.5)  # a box over the middle of the record becomes the analysis window
        heading = page.get_by_text("Statistics of ")
        lo, hi = (float(v) for v in heading.inner_text().split("of ")[1].rstrip(" s").split("–"))
        assert 0.2 * duration < lo < 0.4 * duration and 0.4 * duration < hi < 0.6 * duration
        _check(page, "recordings")

        _open(page, "Spectra")
        _check(page, "spectra")
        page.get_by_text("Band RMS", exact=True).click()  # one view at a time: the bands, on a log axis
        _settle(page)
        _check(page, "spectra_bands")

        _open(page, "Model vs measurement")
        _set_number(page, "Sensor longitudinal offset (m)", SAMPLE_SENSOR[0])
        _click(page, "Simulate")
        page.get_by_text(
            "Measured: only the window chosen on the Recordings page"
        ).click()  # compare all of it
        _settle(page)
        whole = page.get_by_text(f"over {duration:.2f} s;")
        whole.first.wait_for(timeout=STEP_TIMEOUT_MS)  # the rerun simulates and computes the verdict's power
        assert whole.count() == 1
        _check(page, "model")
        assert page.get_by_text("Table 6: measured vs simulated").count() == 1

        _open(page, "Excitation fitting")
        _set_number(page, "Number of sines (0 = as many as stand out of the noise)", 3)
        _click(page, "Fit sines")
        _check(page, "excitation")
        assert page.get_by_text("Residual RMS", exact=True).count() == 1

        _open(page, "Optimisation")
        _set_number(page, "Evaluations", 6)
        _set_number(page, "Initial points", 3)
        _set_number(page, "Sample rate (Hz)", 100)
        _click(page, "Run optimisation")
        page.get_by_text("Best of 6 evaluations").wait_for(timeout=STEP_TIMEOUT_MS)
        _check(page, "optimisation")
        # Stop early: a long run, stopped from the page after a few evaluations, keeps them.
        _set_number(page, "Evaluations", 300)
        page.get_by_role("button", name="Run optimisation", exact=True).click()
        # any progress line at or past the third evaluation (the text changes with every evaluation)
        page.get_by_text(re.compile(r"Evaluation ([3-9]|\d\d+) of 300")).first.wait_for(
            timeout=STEP_TIMEOUT_MS
        )
        # the page's own Stop button (Streamlit's header shows another "Stop" while the script runs)
        page.get_by_test_id("stMainBlockContainer").get_by_role("button", name="Stop", exact=True).click()
        _settle(page)
        stopped = page.get_by_text("Stopped early after")
        assert stopped.count() == 1
        n_done = int(stopped.inner_text().split("after ")[1].split()[0])
        assert 3 <= n_done < 300

        _open(page, "Report")
        _click(page, "Build PDF report")
        page.get_by_role("button", name="Download the PDF report").wait_for(timeout=STEP_TIMEOUT_MS)
        _check(page, "report", plots=False)
