"""The Campaign page in headless Chromium: the table, the PSD overlay, and hovering a point of RMS against
speed names its run. Screenshot to ``$HARVIB_SCREENSHOTS/campaign.png`` (see test_browser.py)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest
from campaign_fixtures import build_campaign_store
from test_browser import (
    STEP_TIMEOUT_MS,
    _check,
    _open,
    browser_page,
    chromium,  # noqa: F401 - the fixture that requires Chromium (skip off CI, fail in CI)
    shared_server,
)

pytestmark = [pytest.mark.browser, pytest.mark.usefixtures("chromium")]


@pytest.fixture(scope="module")
def campaign_server(tmp_path_factory):
    """(URL, store): the shared server without a store, and a campaign store the page opens (a server whose
    root is its folder for a store of your own in HARVIB_CAMPAIGN_STORE)."""
    own = os.environ.get("HARVIB_CAMPAIGN_STORE")
    store = own or build_campaign_store(tmp_path_factory.mktemp("browser_campaign") / "day.h5")
    return shared_server(env={"HARVIB_ROOT": str(Path(own).resolve().parent)} if own else None), store


@pytest.mark.timeout(180)
def test_campaign_page_in_a_real_browser(campaign_server):
    url, store = campaign_server
    from ingest import Store

    names = [i.name for i in Store(store, create=False).list_recordings() if i.metadata.speed_m_s is not None]
    with browser_page(url, store=store) as page:
        _open(page, "Campaign")
        page.wait_for_selector('[data-testid="stDataFrame"]', timeout=STEP_TIMEOUT_MS)
        charts = page.locator('[data-testid="stPlotlyChart"]')
        charts.nth(1).locator(".main-svg").first.wait_for(timeout=STEP_TIMEOUT_MS)
        assert charts.count() == 2
        assert page.get_by_text("Spectra of chosen runs").count() == 1
        # the pooled verdict of the paper's model over the runs with a point and a speed (a 2 Hz sine is no model)
        page.get_by_text("Campaign verdict: FAIL").first.wait_for(timeout=STEP_TIMEOUT_MS)
        # and what it could not have seen over these runs (toolkit.campaign_power)
        assert page.get_by_text("the campaign verdict could not have seen a change of any size").count() == 1
        # hover each point of RMS against speed: plotly's hover label names the run
        points = charts.nth(1).locator(".scatterlayer .trace .points path")
        assert points.count() == len(names)
        seen = set()
        for k in range(points.count()):
            points.nth(k).hover(force=True)
            time.sleep(0.4)
            label = charts.nth(1).locator(".hoverlayer .hovertext")
            if label.count():
                seen |= {n for n in names if n in (label.first.text_content() or "")}
        assert seen == set(names), seen
        _check(page, "campaign")
