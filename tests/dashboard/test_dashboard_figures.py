"""The display decimation and the figure builders of dashboard/figures.py."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dashboard import figures


def test_short_record_is_returned_unchanged():
    t = np.arange(100) / 10.0
    x = np.sin(t)
    te, xe = figures.envelope(t, x, 200)
    assert te is t or np.array_equal(te, t)
    assert np.array_equal(xe, x)


def test_envelope_of_a_million_samples_keeps_every_bin_extreme():
    fs = 1000.0
    n = 1_000_000
    rng = np.random.default_rng(3)
    t = np.arange(n) / fs
    x = rng.standard_normal(n)
    x[123_457] = 50.0  # one isolated spike must survive decimation
    x[876_543] = -40.0
    te, xe = figures.envelope(t, x, 4000)
    assert te.size <= 4000
    assert xe.max() == 50.0 and xe.min() == -40.0
    # Each output pair is the min and max of its bin: check against a direct loop on a few bins.
    edges = np.linspace(0, n, 2001).astype(int)
    for b in (0, 1, 999, 1999):
        seg = x[edges[b] : edges[b + 1]]
        pair = xe[2 * b : 2 * b + 2]
        assert sorted(pair) == [seg.min(), seg.max()]
    assert np.all(np.diff(te) >= 0)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(3, 5000), max_points=st.integers(2, 600), seed=st.integers(0, 10_000))
def test_envelope_properties(n, max_points, seed):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 10, n))
    x = rng.standard_normal(n)
    te, xe = figures.envelope(t, x, max_points)
    assert te.size == xe.size <= max(max_points, 2)
    assert np.all(np.diff(te) >= 0)  # time order is kept
    assert xe.max() == x.max() and xe.min() == x.min()  # the global extremes are never lost
    assert np.isin(xe, x).all() and np.isin(te, t).all()  # every output point is a sample of the record


def test_envelope_rejects_mismatched_arrays():
    with pytest.raises(ValueError, match="same length"):
        figures.envelope(np.arange(3.0), np.arange(4.0), 10)


def test_time_figure_never_sends_more_than_the_limit():
    t = np.arange(200_000) / 1000.0
    fig = figures.time_figure(t, {"Z": np.sin(t), "X": np.cos(t)}, unit="m/s²", window=(1.0, 2.0))
    assert len(fig.data) == 2
    assert all(len(tr.x) <= figures.MAX_PLOT_POINTS for tr in fig.data)
    assert fig.layout.shapes[0].x0 == 1.0 and fig.layout.shapes[0].x1 == 2.0


def test_psd_figure_draws_the_band_and_the_estimate():
    f = pd.Index(np.linspace(0, 50, 101), name="frequency (Hz)")
    psd = pd.DataFrame({"psd": np.ones(101), "psd_lower": 0.5 * np.ones(101), "psd_upper": 2 * np.ones(101)}, index=f)
    psd.attrs.update(confidence=0.9, resolution_hz=0.5, n_segments=10)
    fig = figures.psd_figure(psd, fmax_hz=20)
    names = [tr.name for tr in fig.data]
    assert "PSD" in names and "90% band" in names
    assert max(fig.data[-1].x) <= 20
    assert fig.layout.yaxis.type == "log"


def test_spectrogram_figure_limits_heatmap_size():
    sg = pd.DataFrame(np.ones((2001, 3000)), index=pd.Index(np.linspace(0, 100, 2001), name="frequency (Hz)"),
                      columns=pd.Index(np.arange(3000) * 0.1, name="time (s)"))
    fig = figures.spectrogram_figure(sg)
    z = np.asarray(fig.data[0].z)
    assert z.size <= figures.MAX_HEATMAP_CELLS
    assert np.allclose(z, 0.0)  # 10 log10(1)
