"""AppTest of the Campaign page: the table of every run with metadata, filters, sorting, PSD overlay
(log axes, units) and RMS against speed with one named point per run."""

from __future__ import annotations

import json

import numpy as np
import pytest
from campaign_fixtures import RUNS, build_campaign_store, expected_z_rms_si
from streamlit.testing.v1 import AppTest

TIMEOUT_S = 90


@pytest.fixture(scope="module")
def day(tmp_path_factory):
    return build_campaign_store(tmp_path_factory.mktemp("campaign_page") / "day.h5")


def page(store: str) -> AppTest:
    at = AppTest.from_string(
        "from dashboard.app import main\nmain(page='campaign')", default_timeout=TIMEOUT_S
    )
    at.session_state["store_path"] = store
    return at.run()


def _values(v) -> np.ndarray:
    import base64

    if isinstance(v, dict) and "bdata" in v:
        return np.frombuffer(base64.b64decode(v["bdata"]), dtype=np.dtype(v["dtype"]))
    return np.asarray(v, dtype=float)


def test_table_filters_psd_and_scatter(day):
    at = page(day)
    assert not at.exception, [e.value for e in at.exception]
    table = at.dataframe[0].value
    # headers in words (the unit column gives each row's unit)
    assert (
        list(table["recording"]) == [r[0] for r in RUNS] and "speed (m/s)" in table and "condition" in table
    )
    assert "crest factor (-)" in table and "kurtosis, Pearson (-)" in table and "crest_factor" not in table
    assert table["RMS"].to_numpy() == pytest.approx([expected_z_rms_si(r[5], r[6]) for r in RUNS], rel=1e-9)

    psd = json.loads(at.get("plotly_chart")[0].proto.spec)
    assert psd["layout"]["xaxis"]["type"] == "log" and psd["layout"]["yaxis"]["type"] == "log"
    assert psd["layout"]["yaxis"]["title"]["text"] == "PSD ((m/s²)²/Hz)"
    assert [t["name"] for t in psd["data"]] == [r[0] for r in RUNS[:3]]

    scatter = json.loads(at.get("plotly_chart")[1].proto.spec)
    trace = scatter["data"][0]
    assert trace["name"] == "Z axis"  # one series per axis (dashboard/figures_campaign.py)
    assert list(trace["text"]) == [f"{r[0]} (Z)" for r in RUNS[:3]]  # run 4 has no speed: not plotted
    assert _values(trace["x"]) == pytest.approx([0.58, 0.83, 1.11])
    assert _values(trace["y"]) == pytest.approx([expected_z_rms_si(r[5], r[6]) for r in RUNS[:3]], rel=1e-9)
    assert (
        "%{text}" in trace["hovertemplate"]
        and scatter["layout"]["xaxis"]["title"]["text"] == "forward speed (m/s)"
    )

    at.multiselect(key="campaign_filter_condition").set_value(["wet"]).run()
    assert list(at.dataframe[0].value["recording"]) == [RUNS[2][0]]
    at.multiselect(key="campaign_filter_condition").set_value(["dry", "wet", "(not set)"]).run()
    at.selectbox(key="campaign_sort").set_value("rms").run()
    at.checkbox(key="campaign_descending").check().run()
    rms = at.dataframe[0].value["RMS"].to_numpy()  # headers in words: the unit column gives the unit
    assert list(rms) == sorted(rms, reverse=True)
    at.selectbox(key="campaign_stat").set_value("kurtosis").run()
    scatter = json.loads(at.get("plotly_chart")[1].proto.spec)
    assert _values(scatter["data"][0]["y"]) == pytest.approx(1.5, abs=0.02)  # a sine plus a small offset
    assert not at.exception


def test_all_channels_and_an_empty_store(day, tmp_path):
    at = page(day)
    at.selectbox(key="campaign_channel").set_value("all channels").run()
    assert not at.exception and len(at.dataframe[0].value) == 3 * len(RUNS)
    scatter = json.loads(at.get("plotly_chart")[1].proto.spec)
    assert [t["name"] for t in scatter["data"]] == ["X axis", "Y axis", "Z axis"]
    from ingest import Store

    empty = tmp_path / "empty.h5"
    Store(empty)
    at = page(str(empty))
    assert not at.exception and any("no recordings" in w.value for w in at.warning)


def test_a_large_campaign_lists_its_runs_first_and_reads_every_sample_when_asked(day, monkeypatch):
    """Over AUTO_SAMPLES the first render reads no samples: the runs come from the store's listing (their
    metadata as the statistics table has it); the button reads every run and gives the statistics."""
    from dashboard.views import campaign

    n_samples = sum(r["n"] * len(r["channels"]) for r in _listing(day))
    assert campaign.campaign_samples(_listing(day)) == n_samples
    monkeypatch.setattr(campaign, "AUTO_SAMPLES", n_samples - 1)
    reads = []
    monkeypatch.setattr(campaign, "_table", lambda *a: reads.append(a) or pytest.fail("samples read"))
    monkeypatch.setattr(campaign, "_psd", lambda *a: reads.append(a) or pytest.fail("a run's samples read"))
    at = page(day)
    assert not at.exception, [e.value for e in at.exception]
    assert not reads and not at.multiselect(key="campaign_psd_runs").value  # no spectra until runs are picked
    table = at.dataframe[0].value
    assert list(table["recording"]) == [r[0] for r in RUNS] and "RMS" not in table
    speeds = [r[1] for r in _listing_speeds(day)]
    assert table["speed (m/s)"].tolist() == pytest.approx(speeds, nan_ok=True)
    assert "million samples" in at.info[0].value and not any("verdict" in s.value for s in at.subheader)
    monkeypatch.undo()
    monkeypatch.setattr(campaign, "AUTO_SAMPLES", n_samples - 1)
    at.button(key="campaign_read_button").click().run()
    assert not at.exception, [e.value for e in at.exception]
    table = at.dataframe[0].value
    assert table["RMS"].to_numpy() == pytest.approx([expected_z_rms_si(r[5], r[6]) for r in RUNS], rel=1e-9)
    assert any("verdict" in s.value for s in at.subheader)


def _listing(store: str) -> list[dict]:
    import ingest

    return [i.to_json() for i in ingest.Store(store, create=False).list_recordings()]


def _listing_speeds(store: str) -> list[tuple[str, float]]:
    return [(r["name"], r["metadata"]["speed_m_s"] if r["metadata"]["speed_m_s"] is not None else float("nan"))
            for r in _listing(store)]  # fmt: skip
