"""toolkit.campaign: one row per recording x channel, statistics against closed forms, metadata columns."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from campaign_fixtures import RUNS, build_campaign_store, expected_z_rms_si

from harvib.base.errors import HarvibError  # noqa: E402
from toolkit.campaign import campaign_stats, recording_stats  # noqa: E402


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return build_campaign_store(tmp_path_factory.mktemp("campaign") / "day.h5")


def test_one_row_per_recording_and_channel_with_metadata(store):
    table = campaign_stats(store)
    assert len(table) == 3 * len(RUNS)
    assert list(table["recording"].unique()) == [r[0] for r in RUNS]
    run1 = table[table["recording"] == RUNS[0][0]].set_index("channel")
    assert run1.loc["Z", "point"] == "frame:3.5:0" and run1.loc["Z", "speed_m_s"] == 0.58
    assert run1.loc["Z", "field"] == "field3" and run1.loc["Z", "condition"] == "dry"
    assert run1.loc["Z", "extra.operator"] == "ml"
    assert run1.loc["X", "sensitivity"] == 10.2 and math.isnan(run1.loc["Z", "sensitivity"])
    last = table[table["recording"] == RUNS[3][0]].iloc[0]
    assert last["point"] is None and (last["speed_m_s"] is None or math.isnan(last["speed_m_s"]))


def test_z_rms_is_the_closed_form_and_g_is_converted(store):
    table = campaign_stats(store, channel="Z")
    assert len(table) == len(RUNS) and set(table["unit"]) == {"m/s²"}
    for (name, *_, amp, unit), (_, row) in zip(RUNS, table.iterrows(), strict=True):
        assert row["recording"] == name
        assert row["rms"] == pytest.approx(expected_z_rms_si(amp, unit), rel=1e-9)
        assert row["mean"] == pytest.approx(0.1 * (9.80665 if unit == "g" else 1), abs=1e-9)
        scale = 9.80665 if unit == "g" else 1.0
        assert row["peak_to_peak"] == pytest.approx(2 * amp * scale, rel=1e-3)


def test_per_recording_function_is_what_the_campaign_concatenates(store):
    """The campaign table is the per-recording frames in order, whatever mapper runs them (threads here)."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(2) as pool:
        mapped = campaign_stats(store, mapper=pool.map)
    one_by_one = [recording_stats(store, r[0]) for r in RUNS]
    for k, frame in enumerate(one_by_one):
        rows = mapped.iloc[3 * k : 3 * k + 3].reset_index(drop=True)
        assert np.allclose(rows["rms"], frame["rms"]) and list(rows["channel"]) == list(frame["channel"])


def test_window_and_errors(store):
    half = recording_stats(store, RUNS[0][0], channel="Z", start_s=0.0, end_s=5.0)
    assert half.loc[0, "duration_s"] == pytest.approx(5.0) and half.loc[0, "n"] == 1000
    with pytest.raises(HarvibError, match="no recording 'nope'"):
        campaign_stats(store, names=["nope"])
    with pytest.raises(HarvibError, match="no channel 'W'"):
        campaign_stats(store, channel="W")


def test_a_channel_without_a_unit_is_labelled_unknown_never_m_s2(tmp_path):
    """A MAT export's ch1-ch3 carry no unit: their statistics stay in the stored numbers, unit 'unknown'."""
    from ingest import Channel, Recording, Store

    data = np.sin(np.arange(2000) / 10.0)
    chans = (Channel(name="ch1", unit="", axis="", description="", data=data),
             Channel(name="acc", unit="g", axis="Z", description="", data=data))  # fmt: skip
    rec = Recording(fs=100.0, start_time=None, raw_header="", source_path="x.mat", sha256="3" * 64, source_format="dhdas-mat",
                    channels=chans)  # fmt: skip
    path = tmp_path / "mat.h5"
    Store(path).write_recording(rec, "mat")
    table = recording_stats(path, "mat").set_index("channel")
    assert table.loc["ch1", "unit"] == "unknown" and table.loc["acc", "unit"] == "m/s²"
    assert table.loc["ch1", "rms"] == pytest.approx(np.sqrt(np.mean(data**2)), rel=1e-9)
    assert table.loc["acc", "rms"] == pytest.approx(9.80665 * np.sqrt(np.mean(data**2)), rel=1e-9)


def test_worker_processes_give_the_same_rows_in_order_and_name_a_missing_channel(store, monkeypatch):
    """campaign_rows in two worker processes (a season-sized campaign's default) equals the one-process rows
    exactly, in order, with progress reaching every recording; an error in a worker reaches the caller."""
    from toolkit import campaign

    monkeypatch.setattr(campaign, "PROCESS_TASKS", 3)  # several tasks even for this small day
    seen = []
    here = campaign.campaign_rows(store, processes=1)
    there = campaign.campaign_rows(store, processes=2, progress=lambda i, n, name: seen.append((i, n)))
    exact = json.dumps(there, default=str) == json.dumps(here, default=str)  # NaN-aware, every float's repr
    assert exact and len(here) == 3 * len(RUNS)
    assert seen[-1] == (len(RUNS), len(RUNS)) and [i for i, _ in seen] == sorted(i for i, _ in seen)
    with pytest.raises(HarvibError, match="no channel 'W'"):
        campaign.campaign_rows(store, channel="W", processes=2)
    assert campaign.default_processes(campaign.PROCESS_MIN_RECORDINGS - 1) == 1
    monkeypatch.setenv(campaign.ENV_PROCESSES, "3")
    assert campaign.default_processes(1) == 3
