"""The quality findings in headless Chromium: on the Recordings page the badge, the findings above the plot and
the flat line's span shaded on the time plot (screenshot quality.png); on the Excitation page the 50 Hz hum
line marked and not saved unless accepted (screenshot quality_excitation.png); on the FRF page the hum lines
left out of the peaks (quality_frf.png)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from needs import require
from test_browser import SHOTS, _check, _click, _open, _set_number, browser_page, shared_server

from sample_data import CAMPAIGN

pytestmark = [pytest.mark.browser]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    from ingest import Store, read_file
    from toolkit.quality import screen_store

    path = CAMPAIGN / "2025-09-14_field3_run08_frontframe.txt"
    require(path.exists(), "the sample campaign is not checked out")
    d = tmp_path_factory.mktemp("quality_store")
    rec = read_file(path)
    z = rec.channel("Z")
    data = np.array(z.data)
    data[10_000:12_000] = 0.0  # the cable came loose for 2 s
    rec = dataclasses.replace(
        rec, channels=tuple(dataclasses.replace(c, data=data) if c.name == "Z" else c for c in rec.channels)
    )
    store = Store(d / "q.h5")
    store.write_recording(rec, "run08_loose")
    screen_store(store, save=True)
    return shared_server(), str(d / "q.h5")  # the shared server without a store: the page opens this one


@pytest.mark.timeout(300)
def test_recordings_page_shows_the_findings_and_marks_the_span(server):
    url, store = server
    with browser_page(url, store=store, plot=True) as page:
        body = page.inner_text("body")
        assert "Data quality: UNSAFE, 4 finding(s): flat_line, mains_hum" in body
        assert "constant at 0 m/s^2 for 2 s from 10 s" in body
        # the flat line's span is a red rectangle on the Z row, labelled with its kind
        assert page.locator('[data-testid="stPlotlyChart"] .annotation-text:text("flat_line")').count() >= 1
        _check(page, "quality")
        _open(page, "Excitation fitting")
        _set_number(page, "Lowest frequency (Hz)", 40)
        _set_number(page, "Highest frequency (Hz)", 160)
        _click(page, "Fit sines")
        body = page.inner_text("body")
        assert "sits at a mains frequency" in body and "Accept the terms at a mains frequency" in body
        _check(page, "quality_excitation")
        _open(page, "FRF between channels")  # Y per X: the screen's 50 and 150 Hz hum lines are no peaks
        assert "Mains hum lines left out of the peaks (no resonances; docs/quality.md): 50.00, 150.00 Hz" in (
            page.inner_text("body")
        )
        _check(page, "quality_frf")
    assert all((SHOTS / f"quality{s}.png").exists() for s in ("", "_excitation", "_frf"))
