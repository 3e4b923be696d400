"""End-to-end in headless Chromium: the Comfort, FRF and Source contributions pages (same server
fixture and checks as ``test_browser.py``; screenshots to ``$HARVIB_SCREENSHOTS``)."""

from __future__ import annotations

import pytest
from test_browser import (
    _check,
    _open,
    browser_page,
    chromium,  # noqa: F401 - the fixture that requires Chromium (skip off CI, fail in CI)
    server,  # noqa: F401 - the fixture serving the sample day
)

pytestmark = [pytest.mark.browser, pytest.mark.usefixtures("chromium")]  # skip off CI, fail in CI


@pytest.mark.timeout(240)
def test_comfort_frf_and_contributions_pages_in_a_real_browser(server):  # noqa: F811
    url, _ = server
    with browser_page(url) as page:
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
