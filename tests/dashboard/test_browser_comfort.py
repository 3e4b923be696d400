"""End-to-end in headless Chromium: the Comfort, FRF and Source contributions pages (same server
fixture and checks as ``test_browser.py``; screenshots to ``$HARVIB_SCREENSHOTS``)."""

from __future__ import annotations

import pytest
from test_browser import (  # noqa: F401 - chromium and server are fixtures
    CHROMIUM,
    CHROMIUM_ARGS,
    STEP_TIMEOUT_MS,
    VIEWPORT,
    _check,
    _open,
    _settle,
    chromium,
    server,
)

pytestmark = [pytest.mark.browser, pytest.mark.usefixtures("chromium")]  # skip off CI, fail in CI


@pytest.mark.timeout(240)
def test_comfort_frf_and_contributions_pages_in_a_real_browser(server):  # noqa: F811
    from playwright.sync_api import sync_playwright

    url, _ = server
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport=VIEWPORT)
            page.goto(url)
            page.wait_for_selector('h1:has-text("Recordings")', timeout=STEP_TIMEOUT_MS)
            _settle(page)

            _open(page, "Comfort (ISO 2631-1)")
            _check(page, "comfort")
            assert page.locator('[data-testid="stMetric"]').count() == 3  # a_v, A(8), daily VDV
            assert page.get_by_text("A(8) for 8 h").count() == 1

            _open(page, "FRF between channels")
            _check(page, "frf")
            assert page.get_by_text("Peaks of |H1|").count() == 1

            _open(page, "Source contributions")
            _check(page, "contributions")
            assert page.get_by_text("Contributions at frame:3.5:0").count() == 1
        finally:
            browser.close()
