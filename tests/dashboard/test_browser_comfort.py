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


@pytest.mark.timeout(240)
def test_comfort_page_with_the_seat_box_shows_the_annex_b_zone_and_the_frame_point_warning(server):  # noqa: F811
    """Not a seat by default (no 'health'); the seat box gives the Annex B caution zone table for eqs. B.1 and
    B.2 and, the sample day's point being frame:3.5:0, says the declaration overrides it."""
    url, _ = server
    with browser_page(url) as page:
        _open(page, "Comfort (ISO 2631-1)")
        body = page.inner_text("body")
        assert "not assessed, the point is not a seat" in body and "caution zone" not in body
        page.get_by_text("These channels are at a person's seat", exact=False).click()
        _check(page, "comfort_seat")
        body = page.inner_text("body")
        assert "Annex B health guidance" in body and "eq. B.1" in body and "eq. B.2" in body
        assert "frame:3.5:0" in body and "The seat box declares" in body  # the zone table is a canvas
