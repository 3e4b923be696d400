"""Hour-long records on the Recordings and Spectra pages: the plots get a min/max decimation of the shown
span (a zoom is re-decimated from the raw samples), the statistics and spectra come from the raw samples."""

from __future__ import annotations

import numpy as np
import pytest
from test_dashboard_pages import _stats_frame, figure_json, no_exception, page_app, values

from dashboard import figures
from toolkit.signals import minmax_indices

FS = 1000.0
N = 3_600_000  # one hour at 1 kHz
SPIKE_AT = 2_345_678  # one sample of a shock, somewhere in the 40th minute


def test_every_bucket_keeps_its_min_and_max_and_a_lone_spike_survives():
    rng = np.random.default_rng(11)
    x = rng.standard_normal(N)
    x[SPIKE_AT] = 40.0
    idx = minmax_indices(x, 2000)
    k = -(-N // 1000)  # 3600 samples a bucket, 1000 buckets: the numpy reshape is the reference
    assert idx.size == 2000 and np.all(np.diff(idx) >= 0)
    kept = x[idx].reshape(-1, 2)
    np.testing.assert_array_equal(kept.min(axis=1), x.reshape(-1, k).min(axis=1))
    np.testing.assert_array_equal(kept.max(axis=1), x.reshape(-1, k).max(axis=1))
    assert SPIKE_AT in idx and x[idx].max() == 40.0


@pytest.mark.parametrize("n", [7, 2001, 4001, 123_457])
def test_a_shorter_last_bucket_is_kept_too(n):
    x = np.random.default_rng(n).standard_normal(n)
    idx = minmax_indices(x, 2000)
    k = -(-n // 1000) if n > 2000 else 1
    assert idx.size <= 2000 and np.all(np.diff(idx) >= 0)
    if n <= 2000:
        np.testing.assert_array_equal(idx, np.arange(n))
        return
    buckets = [x[i : i + k] for i in range(0, n, k)]
    kept = x[idx].reshape(-1, 2)
    assert len(kept) == len(buckets)
    np.testing.assert_array_equal(kept.min(axis=1), [b.min() for b in buckets])
    np.testing.assert_array_equal(kept.max(axis=1), [b.max() for b in buckets])


def test_decimate_a_window_gives_its_raw_samples_with_their_times():
    x = np.sin(np.arange(N) / FS)
    t, y = figures.decimate(x, FS, (100.0, 100.5))  # 501 samples: all of them
    np.testing.assert_array_equal(t, np.arange(100_000, 100_501) / FS)
    np.testing.assert_array_equal(y, x[100_000:100_501])
    t, y = figures.decimate(x, FS, (0.0, 3600.0))
    assert (
        t.size <= figures.MAX_PLOT_POINTS and 0.0 <= t[0] < 3.6 and 3596.4 <= t[-1] < 3600.0
    )  # first/last bucket
    np.testing.assert_array_equal(
        y, x[np.round(t * FS).astype(int)]
    )  # each point is a sample at its own time


@pytest.fixture(scope="module")
def hour_store(tmp_path_factory):
    import ingest
    from ingest.recording import Channel, Recording

    rng = np.random.default_rng(5)
    z = rng.standard_normal(N)
    z[SPIKE_AT] = 25.0
    rec = Recording(
        fs=FS,
        start_time=None,
        raw_header="",
        source_path="hour.csv",
        sha256="0" * 64,
        source_format="csv",
        channels=(Channel(name="Z", unit="m/s²", axis="Z", description="", data=z),),
    )
    store = tmp_path_factory.mktemp("hour") / "hour.h5"
    ingest.Store(store).write_recording(rec, name="hour")
    return str(store), z


def test_an_hour_is_drawn_decimated_and_a_window_refines_from_the_raw_samples(hour_store):
    store, z = hour_store
    at = page_app("recordings", store)
    at.run()
    no_exception(at)
    assert len(at.get("plotly_chart")) == 1  # the whole record: one plot
    y = values(figure_json(at)["data"][0]["y"])
    assert y.size <= figures.MAX_PLOT_POINTS and y.max() == 25.0  # the shock survives the decimation
    # A 2 s window around the shock (the slider's finest): a second plot shows its every sample, the statistics
    # are the raw ones.
    at.slider(key="recordings_window::hour").set_value((2344.0, 2346.0)).run()
    no_exception(at)
    detail = figure_json(at, 1)
    x_detail, y_detail = values(detail["data"][0]["x"]), values(detail["data"][0]["y"])
    np.testing.assert_array_equal(y_detail, z[2_344_000:2_346_001])
    np.testing.assert_allclose(x_detail, np.arange(2_344_000, 2_346_001) / FS)
    assert "every sample" in detail["layout"]["title"]["text"]
    raw = z[2_344_000:2_346_000]  # [start, end) of toolkit.signals.window_slice
    stats = _stats_frame(at)
    assert stats.loc["Z", "samples (-)"] == raw.size
    assert stats.loc["Z", "maximum (m/s²)"] == 25.0
    assert float(stats.loc["Z", "RMS (m/s²)"]) == pytest.approx(np.sqrt(np.mean(raw**2)), rel=1e-12)
    assert float(stats.loc["Z", "mean (m/s²)"]) == pytest.approx(raw.mean(), rel=1e-12, abs=1e-15)


def test_a_box_on_the_window_plot_narrows_the_window(hour_store):
    store, _ = hour_store
    at = page_app("recordings", store)
    at.session_state["recordings_window::hour"] = (2000.0, 2600.0)
    at.run()
    # 600 001 samples (both ends drawn) in at most 1000 buckets: 601 a bucket
    assert "min and max of every 601 samples" in figure_json(at, 1)["layout"]["title"]["text"]
    at.session_state["recordings_window_chart"] = {
        "selection": {"box": [{"x": [2345.2, 2345.9]}], "points": []}
    }
    at.run()
    no_exception(at)
    assert at.slider(key="recordings_window::hour").value == (
        2346.0,
        2348.0,
    )  # the 2 s grid of a one-hour slider


def test_spectra_of_a_window_of_an_hour_are_those_of_its_raw_samples(hour_store):
    from toolkit import spectra

    store, z = hour_store
    at = page_app("spectra", store)
    at.session_state["window::" + store + "::hour"] = (1000.0, 1600.0)
    at.run()
    no_exception(at)
    psd = figure_json(at)["data"][2]  # upper band, lower band, PSD
    ref = spectra.welch_psd(z[1_000_000:1_600_000], FS, resolution_hz=0.5)
    f_ref = ref.index.to_numpy()
    f, p = values(psd["x"]), values(psd["y"])
    np.testing.assert_allclose(p, np.interp(f, f_ref, ref["psd"].to_numpy()), rtol=1e-9)
    assert any("600000 samples" in c.value for c in at.caption)


def test_a_window_of_an_hour_is_read_alone_and_shared_on_each_rerun(hour_store, monkeypatch):
    """cache.segment is a resource: every rerun gets the same read-only array (a st.cache_data result is
    unpickled, i.e. copied, on every hit: 29 MB here, 288 MB at 10 kHz); a short window of an hour is read
    alone, a long one is a view of the hour read once."""
    import streamlit as st

    import ingest
    from dashboard import cache

    store, z = hour_store
    st.cache_resource.clear()
    with monkeypatch.context() as m:
        m.setattr(ingest.Store, "read_recording", _refused)
        short = cache.segment(store, cache.mtime(store), "hour", "Z", 100.0, 136.0)  # 1 %: read alone
    assert not short.flags.writeable
    np.testing.assert_array_equal(short, z[100_000:136_000])
    key = (store, cache.mtime(store), "hour", "Z", 100.0, 3600.0)
    first, again = cache.segment(*key), cache.segment(*key)
    assert again is first and not first.flags.writeable
    assert np.shares_memory(first, cache.read_recording(store, "hour").channel("Z").data)
    np.testing.assert_array_equal(first, z[100_000:])


def test_a_long_record_stored_without_an_overview_is_read_once(tmp_path, monkeypatch):
    """A store written before overviews existed: the first render reads the recording once (for the plot and
    the statistics), never channel by channel; the statistics are the samples' (docs/store.md)."""
    import streamlit as st

    import ingest
    from ingest.recording import Channel, Recording
    from ingest.store import overview
    from toolkit.signals import time_stats

    n = overview.OVERVIEW_MIN_SAMPLES
    z = np.random.default_rng(8).standard_normal(n)
    channel = Channel(name="Z", unit="m/s²", axis="Z", description="", data=z)
    rec = Recording(fs=FS, start_time=None, raw_header="", source_path="old.csv", sha256="1" * 64,
                    source_format="csv", channels=(channel,))  # fmt: skip
    store = str(tmp_path / "old.h5")
    monkeypatch.setattr(overview, "OVERVIEW_MIN_SAMPLES", 1 << 62)  # as before overviews existed
    ingest.Store(store).write_recording(rec, name="old")
    monkeypatch.undo()
    assert ingest.Store(store, create=False).overview("old") == {}
    st.cache_data.clear()
    st.cache_resource.clear()
    reads: list[str] = []
    real, real_samples = ingest.Store.read_recording, ingest.Store.read_samples
    monkeypatch.setattr(
        ingest.Store, "read_recording", lambda self, name: reads.append(name) or real(self, name)
    )
    monkeypatch.setattr(
        ingest.Store, "read_samples", lambda self, *a: reads.append(a) or real_samples(self, *a)
    )
    at = page_app("recordings", store)
    at.run()
    no_exception(at)
    assert reads == ["old"]
    assert at.slider(key="recordings_window::old").value == (0.0, 1048.0)  # the slider's 1 s grid ends there
    # the slider's end is the record's end
    assert float(_stats_frame(at).loc["Z", "RMS (m/s²)"]) == time_stats(z, FS).rms
    assert any(h.value == "Statistics of 0–1048.58 s" for h in at.subheader)


def _refused(*args, **kwargs):
    raise AssertionError("the whole recording was read")


def test_the_first_render_of_an_hour_reads_no_sample_and_states_its_exact_statistics(hour_store, monkeypatch):
    """The plot and the statistics of the whole hour come from the overview stored with it
    (ingest/store/overview.py): the same numbers as from the samples; a zoom reads only its window."""
    import streamlit as st

    import ingest
    from toolkit.signals import time_stats

    store, z = hour_store
    st.cache_data.clear()
    st.cache_resource.clear()
    reads: list[tuple] = []
    real = ingest.Store.read_samples
    monkeypatch.setattr(ingest.Store, "read_recording", _refused)
    monkeypatch.setattr(ingest.Store, "read_samples", lambda self, *a: reads.append(a) or real(self, *a))
    at = page_app("recordings", store)
    at.run()
    no_exception(at)
    assert reads == []  # nothing of the hour's samples
    t, y = figures.decimate(z, FS)
    whole = figure_json(at)["data"][0]
    np.testing.assert_array_equal(values(whole["y"]), y)
    np.testing.assert_allclose(values(whole["x"]), t, rtol=0, atol=1e-9)
    ref = time_stats(z, FS)
    stats = _stats_frame(at)
    assert stats.loc["Z", "samples (-)"] == N
    for column, value in [("RMS (m/s²)", ref.rms), ("median (m/s²)", ref.median), ("kurtosis, Pearson (-)", ref.kurtosis),
                          ("maximum (m/s²)", 25.0), ("standard deviation (m/s²)", ref.std)]:  # fmt: skip
        assert float(stats.loc["Z", column]) == value, column  # bit for bit
    at.slider(key="recordings_window::hour").set_value((2000.0, 2036.0)).run()  # 1 % of the hour
    no_exception(at)
    assert reads == [
        ("hour", "Z", 2_000_000, 2_036_001),
        ("hour", "Z", 2_000_000, 2_036_000),
    ]  # the plot's span, the stats'
    window = time_stats(z, FS, start_s=2000.0, end_s=2036.0)
    assert float(_stats_frame(at).loc["Z", "RMS (m/s²)"]) == window.rms
