"""AppTest of the Calibration page: a run on the sample field day gives its tables and figures,
a bad range gives an error message (never an exception element)."""

from __future__ import annotations

import pytest
from dashboard_helpers import build_sample_store
from streamlit.testing.v1 import AppTest


@pytest.fixture(scope="module")
def sample_store(tmp_path_factory):
    path = build_sample_store(tmp_path_factory.mktemp("cal_store"))
    if path is None:
        pytest.fail("the sample campaign is missing from sample_data/campaign")
    return str(path)


def _app(store):
    at = AppTest.from_string("from dashboard.app import main\nmain(page='calibration')", default_timeout=180)
    at.session_state["store_path"] = store
    return at


def test_calibration_runs_and_shows_intervals(sample_store):
    at = _app(sample_store)
    at.run()
    assert not at.exception
    at.text_area(key="cal_ranges").input("ka1=300000:2000000:log")
    at.text_input(key="cal_band").input("0.5:20")
    at.button(key="cal_run").click().run()
    assert not at.exception, [e.value for e in at.exception]
    assert not at.error, [e.value for e in at.error]
    table = at.dataframe[0].value
    lo, hi = table.loc["ka1", "95 % interval low"], table.loc["ka1", "95 % interval high"]
    assert lo <= 823000.0 <= hi  # the sample day is the paper model itself
    assert len(at.get("plotly_chart")) == 1
    fits = at.dataframe[2].value  # before and after, one row per recording: the verdict comes first
    assert list(fits.columns[:2]) == ["verdict before", "verdict after"]
    assert set(fits["verdict before"]) | set(fits["verdict after"]) <= {"pass", "fail"}
    # the road is fitted to each run's RMS: the RMS criterion is named as fitted and not counted (issue 22)
    note = next(c.value for c in at.caption if c.value.startswith("Verdict: toolkit.validation"))
    assert "Fitted to the run, not counted: RMS error." in note and "PSD inside the measured" in note


def test_bad_range_is_an_error_message(sample_store):
    at = _app(sample_store)
    at.run()
    at.text_area(key="cal_ranges").input("k4=-1:2")
    at.button(key="cal_run").click().run()
    assert not at.exception
    assert any("cannot be negative" in e.value for e in at.error)
