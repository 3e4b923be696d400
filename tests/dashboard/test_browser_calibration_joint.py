"""End-to-end in headless Chromium: the Calibration page calibrates k4 from two channels at once (issue 23);
screenshot to ``$HARVIB_SCREENSHOTS``."""

from __future__ import annotations

import pytest
from test_browser import _check, _open, _settle, browser_page, chromium, shared_server  # noqa: F401 - chromium: fixture
from test_browser_calibration import _fill
from test_calibration_joint_page import build_two_channel_store

pytestmark = [pytest.mark.browser, pytest.mark.usefixtures("chromium")]


def _pick(page, option: str) -> None:
    """Add ``option`` to the Channels multiselect (open it, click the option, close it with Escape)."""
    box = page.get_by_role(
        "combobox", name="Channels (several: joint calibration, each at its point.<channel>)"
    )
    box.click()
    page.get_by_role("option", name=option, exact=True).click()
    page.keyboard.press("Escape")
    _settle(page)


@pytest.mark.timeout(400)
def test_calibration_page_joint_in_a_real_browser(tmp_path):
    store = build_two_channel_store(tmp_path)
    with browser_page(shared_server(), store=store) as page:
        _open(page, "Calibration")
        _pick(page, "Z2")
        _fill(page, "Parameters and ranges (NAME=LOW:HIGH[:log], one per line)", "k4=1000:8000:log")
        _fill(page, "Band FMIN:FMAX (Hz)", "0.5:20")
        page.get_by_role("button", name="Run calibration").click()
        page.wait_for_selector('h3:has-text("Before and after")', timeout=300_000)
        _check(page, "calibration_joint")
        body = page.inner_text("body")
        assert "r0/Z1" in body and "r0/Z2" in body and "vector Whittle" in body
        # the joint result: k4's interval (the frame channel alone cannot pin it) holds the truth, 4176 N/m
        line = next(x for x in body.splitlines() if x.startswith("Joint calibration of 2 channels"))
        assert "r0/Z1 at frame:3.5:0" in line and "r0/Z2 at soil_cutting_disc:0:0" in line
        lo, hi = (float(x) for x in line.split("(95 %: ")[1].split(",")[0].split(" to "))
        assert lo <= 4176.0 <= hi and hi - lo < 200.0 and "k4" in line and "(not identifiable)" not in line
        assert page.locator('[data-testid="stPlotlyChart"]').count() == 2
        assert "at each channel's point on the road fitted to its RMS" in body  # each channel has its verdict
