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
    psd = pd.DataFrame(
        {"psd": np.ones(101), "psd_lower": 0.5 * np.ones(101), "psd_upper": 2 * np.ones(101)}, index=f
    )
    psd.attrs.update(confidence=0.9, resolution_hz=0.5, n_segments=10)
    fig = figures.psd_figure(psd, fmax_hz=20)
    names = [tr.name for tr in fig.data]
    assert "PSD" in names and "90% band" in names
    assert max(fig.data[-1].x) <= 20
    assert fig.layout.yaxis.type == "log"


def test_spectrogram_figure_limits_heatmap_size():
    sg = pd.DataFrame(
        np.ones((2001, 3000)),
        index=pd.Index(np.linspace(0, 100, 2001), name="frequency (Hz)"),
        columns=pd.Index(np.arange(3000) * 0.1, name="time (s)"),
    )
    fig = figures.spectrogram_figure(sg)
    z = np.asarray(fig.data[0].z)
    assert z.size <= figures.MAX_HEATMAP_CELLS
    assert np.allclose(z, 0.0)  # 10 log10(1)


def test_time_figure_has_one_row_per_channel_on_a_shared_time_axis():
    t = np.arange(3000) / 100.0
    fig = figures.time_figure(
        t,
        {"X": np.sin(t), "Y": np.cos(t), "Z": 2 * np.sin(t)},
        units={"X": "m/s²", "Y": "m/s²", "Z": "g"},
        window=(1.0, 2.0),
    )
    assert [tr.yaxis for tr in fig.data] == ["y", "y2", "y3"]
    assert fig.layout.yaxis3.title.text == "Z (g)" and fig.layout.yaxis.title.text == "X (m/s²)"
    assert fig.layout.xaxis3.title.text == "time (s)"
    assert fig.layout.xaxis.matches == "x3" or fig.layout.xaxis2.matches == "x3"  # shared time axis
    assert len(fig.layout.shapes) == 3  # the window shaded on every row


def test_third_octave_bands_on_a_log_axis_with_labelled_centres():
    from toolkit.spectra import third_octave_bands

    bands = third_octave_bands(1.0, 50.0)
    bands["rms"] = 1.0
    fig = figures.band_rms_figure(bands, unit="m/s²")
    assert fig.layout.xaxis.type == "log"
    assert list(fig.layout.xaxis.ticktext) == [f"{v:g}" for v in bands.index]
    np.testing.assert_allclose(fig.layout.xaxis.tickvals, np.sqrt(bands.lower_hz * bands.upper_hz))
    assert "Hz" in fig.layout.xaxis.title.text and fig.layout.yaxis.title.text == "RMS (m/s²)"
    # each band is a bar from its lower to its upper edge (not a hairline at its centre)
    xs = [x for x in fig.data[0].x if x is not None]
    assert min(xs) == pytest.approx(bands.lower_hz.iloc[0]) and max(xs) == pytest.approx(
        bands.upper_hz.iloc[-1]
    )


def test_ratio_axis_reads_as_ratios():
    table = pd.DataFrame(
        {"rms_ratio": [0.45, 1.1, 3.0]}, index=pd.Index(["0-2 Hz", "2-4 Hz", "4-8 Hz"], name="band")
    )
    fig = figures.ratio_figure(table)
    assert fig.layout.yaxis.type == "log"
    assert list(fig.layout.yaxis.ticktext) == [
        "0.2",
        "0.5",
        "1",
        "2",
        "5",
    ]  # 0.45 and 3 inside, ticks as ratios
    assert tuple(fig.layout.yaxis.range) == pytest.approx((np.log10(0.2), np.log10(5.0)))
    near_one = figures.ratio_ticks([0.8, 1.4])
    assert near_one[0] <= 0.5 and near_one[-1] >= 2.0  # a tick below and one above 1 even for a close match
    assert "ratio" in fig.layout.yaxis.title.text and "log" in fig.layout.yaxis.title.text


def test_a_long_overlay_is_an_envelope_band_with_a_sample_by_sample_zoom():
    t = np.arange(30_000) / 1000.0
    m = np.sin(2 * np.pi * 3 * t)
    s = 0.9 * np.sin(2 * np.pi * 3 * t + 0.2)
    fig = figures.overlay_figure({"measured": (t, m), "simulated": (t, s)}, unit="m/s²", zoom=(10.0, 12.0))
    top = [tr for tr in fig.data if tr.yaxis == "y"]
    zoom = [tr for tr in fig.data if tr.yaxis == "y2"]
    assert top[1].fill == "tonexty" and top[3].fill is None  # measured filled, simulated outlined
    assert all(len(tr.x) <= 2 * figures.OVERLAY_BINS for tr in top)
    assert len(zoom) == 2 and len(zoom[0].x) == 2001  # every sample of 10..12 s
    assert tuple(fig.layout.xaxis2.range) == (10.0, 12.0)


def test_log_axes_are_labelled_at_decades_never_at_2_and_5():
    """A PSD over three decades: a label per decade (dtick 1 in log10 units), minor ticks unlabelled;
    over 30 decades every 4th decade, as powers of ten, so the labels never overlap (at most 8)."""
    few = figures.decade_log_axis([1e-3, 0.5, 4.0])
    assert few["type"] == "log" and few["dtick"] == 1 and few["minor"]["ticks"] == "outside"
    many = figures.decade_log_axis(np.logspace(-28, 2, 50))
    assert many["dtick"] == 4 and many["exponentformat"] == "power" and 30 / many["dtick"] <= 8
    # zeros and NaN (a log axis cannot show them) do not decide the spacing
    assert figures.decade_log_axis([0.0, np.nan, 0.01, 1.0])["dtick"] == 1
    # frequency axes read 1-2-5: 0.5, 1, 2, 5, 10, 20 Hz
    freq = figures.FREQUENCY_LOG_AXIS
    shown = [t for v, t in zip(freq["tickvals"], freq["ticktext"], strict=True) if 0.5 <= v <= 20]
    assert shown == ["0.5", "1", "2", "5", "10", "20"]
    fig = figures.psd_figure(
        pd.DataFrame(
            {"psd": [1e-3, 1.0], "psd_lower": [5e-4, 0.5], "psd_upper": [2e-3, 2.0]},
            index=pd.Index([1.0, 2.0], name="frequency_hz"),
        ),
        unit="m/s²",
    )
    assert fig.layout.yaxis.dtick == 1


@pytest.mark.parametrize("n", [1, 2, 3, 5])
def test_the_stacked_rows_are_laid_out_as_make_subplots_lays_them(n):
    from plotly.subplots import make_subplots

    spacing = min(0.04, 0.3 / n)
    ref = make_subplots(rows=n, cols=1, shared_xaxes=True, vertical_spacing=spacing).to_dict()["layout"]
    ref.pop("template", None)
    ours = figures.stacked_rows_layout(n, spacing)
    assert ours.keys() == ref.keys()
    for key, axis in ref.items():
        assert {k: v for k, v in ours[key].items() if k != "domain"} == {
            k: v for k, v in axis.items() if k != "domain"
        }
        np.testing.assert_allclose(ours[key]["domain"], axis["domain"], atol=1e-12)


def test_the_time_figure_spec_is_valid_plotly_with_a_shaded_window_and_marks_on_their_row():
    import plotly.graph_objects as go

    x = np.random.default_rng(2).standard_normal(50_000)
    marks = [("Z", 10.0, 10.5, "clipping"), ("", 30.0, 31.0, "dropout")]
    fig = figures.time_figure(None, {"X": x, "Z": x}, fs=1000.0, units={"X": "g"}, unit="m/s²", window=(5.0, 20.0),
                              marks=marks, title="run")  # fmt: skip
    spec = fig.to_dict()
    go.Figure(spec)  # plotly's validation accepts every property (it raises on a misspelt or misplaced one)
    lay = spec["layout"]
    assert [s["xref"] for s in lay["shapes"]] == ["x", "x", "x2", "x2", "x2"]  # window, dropout; window, both
    assert [a["text"] for a in lay["annotations"]] == ["dropout", "clipping", "dropout"]
    assert lay["yaxis"]["title"]["text"] == "X (g)" and lay["yaxis2"]["title"]["text"] == "Z (m/s²)"
    assert lay["xaxis2"]["title"]["text"] == "time (s)" and lay["title"]["text"] == "run"
    assert [(d["xaxis"], d["yaxis"]) for d in spec["data"]] == [("x", "y"), ("x2", "y2")]
    assert all(len(tr.x) <= figures.MAX_PLOT_POINTS for tr in fig.data) and max(fig.data[1].y) == x.max()


def test_the_running_rms_is_drawn_as_svg_within_the_point_limit_keeping_its_peak():
    from types import SimpleNamespace

    from dashboard import figures_comfort

    t = np.arange(3_600_000) / 1000.0  # an hour at 1 kHz
    r = np.abs(np.sin(t / 100.0))
    r[2_345_678] = 9.0  # the MTVV, one sample
    axes = {"Z": SimpleNamespace(aw_m_s2=0.6, mtvv_m_s2=9.0, running_m_s2=r)}
    fig = figures_comfort.running_rms_figure(t, SimpleNamespace(axes=axes, tau_s=1.0))
    lines = [tr for tr in fig.data if tr.mode == "lines"]
    assert [tr.type for tr in fig.data] == ["scatter", "scatter"]  # no WebGL (slow without a GPU)
    assert len(lines[0].x) <= figures.MAX_PLOT_POINTS and max(lines[0].y) == 9.0


def test_the_exposure_figure_draws_each_value_against_its_directive_levels():
    """Two panels as make_subplots(1, 2) lays them out, a bar each, the 2002/44/EC action (dashed) and
    limit (solid) values as lines on their own panel; plotly's validation accepts the spec."""
    from types import SimpleNamespace

    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    from dashboard import figures_comfort

    res = SimpleNamespace(a8_m_s2=0.62, vdv_daily_m_s175=12.5, exposure_h=6.0, seat=False, location="frame")
    spec = figures_comfort.exposure_figure(res).to_dict()
    go.Figure(spec)
    lay = spec["layout"]
    ref = make_subplots(rows=1, cols=2).to_dict()["layout"]
    assert [lay[k]["domain"] for k in ("xaxis", "xaxis2")] == [ref[k]["domain"] for k in ("xaxis", "xaxis2")]
    assert [(d["x"], d["y"], d["xaxis"]) for d in spec["data"]] == [
        (["A(8)"], [0.62], "x"),
        (["VDV"], [12.5], "x2"),
    ]
    lines = [(s["yref"], s["y0"], s["line"]["dash"]) for s in lay["shapes"]]
    assert lines == [("y", 0.5, "dash"), ("y", 1.15, "solid"), ("y2", 9.1, "dash"), ("y2", 21.0, "solid")]
    assert [a["text"] for a in lay["annotations"]][2:] == ["action value 0.5", "limit value 1.15",
                                                           "action value 9.1", "limit value 21"]  # fmt: skip
    assert (
        lay["title"]["text"] == "Daily exposure for 6 h (Directive 2002/44/EC, frame: if a person sat here)"
    )


def test_the_model_pages_psd_overlay_has_a_log_frequency_axis_that_gives_1_to_10_hz_a_decade():
    """Issue 26: the Model page's PSD was on a linear 0-500 Hz axis (1-10 Hz squeezed into a few pixels).
    On a log axis 1-10 Hz spans as much as 10-100 Hz; 0 Hz (the mean) is left out, as log cannot draw it."""
    f = np.arange(0, 500.5, 0.5)
    psds = pd.DataFrame({"measured": 1.0 / (1.0 + f), "simulated": 2.0 / (1.0 + f)}, index=f)
    psds.index.name = "frequency (Hz)"
    fig = figures.spectra_overlay_figure(psds, unit="m/s²")
    assert fig.layout.xaxis.type == "log" and fig.layout.yaxis.type == "log"
    xs = [np.asarray(t.x) for t in fig.data]
    assert all(x.min() > 0 for x in xs) and xs[0].max() == pytest.approx(500.0)
