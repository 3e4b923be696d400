"""Thin plotly figure builders for the dashboard: they draw API results and compute nothing of science.

The one piece of arithmetic here is the display decimation (min/max per bucket, :func:`envelope`
and :func:`decimate`), so a browser never receives 10^6 raw points of a long record; a window of
the record is re-decimated from the raw samples (a zoom refines down to every sample). Traces are SVG (``go.Scatter``), not WebGL:
with at most a few thousand points each, SVG draws faster than WebGL does in a browser without a GPU
(headless Chromium, remote desktops: 1.1 s vs 5.8 s per window change, tests/dashboard/test_browser_glance.py).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from ingest.store.overview import OVERVIEW_POINTS
from toolkit.signals import minmax_band, minmax_indices
from toolkit.signals import minmax_envelope as envelope  # also used by the views

# per trace sent to the browser: 2000 (1000 min/max bins, more than the plot has pixels), as the store's overview
MAX_PLOT_POINTS = OVERVIEW_POINTS
OVERLAY_BINS = 300  # min/max bins of a whole-record overlay: an envelope that reads as one, not a block
ZOOM_POINTS = 8000  # per trace of a zoom panel (2 s at 4 kHz, sample by sample)
MAX_HEATMAP_CELLS = 250_000
_LAYOUT = dict(margin=dict(l=60, r=20, t=60, b=50))
OVERLAY_COLOURS = ("#404040", "#d62728", "#1f77b4", "#2ca02c", "#9467bd")
TRACE_COLOURS = ("#1f77b4", "#2ca02c", "#d62728", "#9467bd", "#ff7f0e", "#8c564b")  # X, Y, Z, then others


def span_indices(n: int, fs: float, span_s: tuple[float, float] | None) -> tuple[int, int]:
    """The samples [i0, i1) a plot of ``span_s`` (s from the record's start; all n by default) draws: the
    sample at or before its start to the one at or after its end."""
    if span_s is None:
        return 0, n
    i0 = max(0, int(np.floor(span_s[0] * fs)))
    return i0, max(i0, min(n, int(np.ceil(span_s[1] * fs)) + 1))


def decimate_part(
    seg, first_index: int, fs: float, max_points: int = MAX_PLOT_POINTS
) -> tuple[np.ndarray, np.ndarray]:
    """(t, x) to draw of samples ``seg`` that start at sample ``first_index`` of their record: every sample
    when they are at most ``max_points``, else each bucket's min and max in time order
    (``toolkit.signals.minmax_indices``), so no peak is lost. Times are i/fs: no time array is built."""
    seg = np.asarray(seg)
    idx = minmax_indices(seg, max_points)
    return (first_index + idx) / fs, seg[idx]


def decimate(
    x, fs: float, span_s: tuple[float, float] | None = None, max_points: int = MAX_PLOT_POINTS
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`decimate_part` of the samples of ``x`` inside ``span_s`` (:func:`span_indices`)."""
    x = np.asarray(x)
    i0, i1 = span_indices(x.size, fs, span_s)
    return decimate_part(x[i0:i1], i0, fs, max_points)


def _axis(k: int, letter: str) -> str:
    """Plotly's name of row ``k``'s axis (1-based): 'x', 'x2', ... as a reference, 'xaxis', 'xaxis2' as a key."""
    return letter if k == 1 else f"{letter}{k}"


def stacked_rows_layout(n: int, vertical_spacing: float) -> dict:
    """The axes of ``n`` rows sharing one time axis, as ``plotly.subplots.make_subplots(rows=n, cols=1,
    shared_xaxes=True)`` lays them out (tests/dashboard/test_dashboard_figures.py compares them), built as a
    dict: make_subplots and plotly's property validation cost tens of ms a row on every rerun."""
    h = (1.0 - vertical_spacing * (n - 1)) / n
    layout: dict = {}
    for k in range(1, n + 1):
        top = 1.0 - (k - 1) * (h + vertical_spacing)
        x = {"anchor": _axis(k, "y"), "domain": [0.0, 1.0]}
        if k < n:
            x |= {"matches": _axis(n, "x"), "showticklabels": False}
        layout[f"xaxis{'' if k == 1 else k}"] = x
        layout[f"yaxis{'' if k == 1 else k}"] = {"anchor": _axis(k, "x"), "domain": [max(0.0, top - h), top]}
    return layout


def _span_shape(k: int, x0: float, x1: float, **style) -> dict:
    """A vertical band over row ``k`` (what ``Figure.add_vrect(row=k)`` adds)."""
    return {"type": "rect", "xref": _axis(k, "x"), "yref": f"{_axis(k, 'y')} domain", "x0": x0, "x1": x1,
            "y0": 0, "y1": 1, **style}  # fmt: skip


def time_figure(
    t,
    traces: Mapping[str, np.ndarray],
    *,
    units: Mapping[str, str] | None = None,
    unit: str = "",
    window: tuple[float, float] | None = None,
    title: str = "",
    max_points: int = MAX_PLOT_POINTS,
    marks: Sequence[tuple[str, float, float, str]] = (),
    fs: float | None = None,
    span_s: tuple[float, float] | None = None,
    row_height_px: int = 170,
) -> go.Figure:
    """One row per channel (X, Y, Z each on its own axis) sharing the time axis, envelope-decimated,
    with the analysed window shaded on every row. ``units`` gives each channel's unit (else ``unit``).
    ``marks``: (channel or '' for every row, start_s, end_s, label) spans shaded red (quality findings).
    With ``fs`` (``t`` then unused, may be None) the traces are sampled at ``fs`` from 0 s and only
    ``span_s`` of them is drawn, re-decimated from the raw samples (:func:`decimate`); a trace given as a
    (t, x) pair is drawn as it is (a decimation computed before, e.g. cached).

    The figure is built as plotly's JSON spec and wrapped unvalidated (:func:`fast_figure`): this plot is
    redrawn on every change of the window, and make_subplots, add_vrect and validation took 80 ms of CPU
    for three rows (4 ms this way)."""
    names = list(traces)
    n = max(1, len(names))
    if fs is not None:
        first = next(iter(traces.values()), np.zeros(0))
        n_samples = int(round(first[0][-1] * fs)) + 1 if isinstance(first, tuple) else len(first)
        extent = span_s or (0.0, (n_samples - 1) / fs if n_samples else 0.0)
    else:
        extent = (float(t[0]), float(t[-1])) if len(t) > 1 else (0.0, 1.0)
    layout = stacked_rows_layout(n, min(0.04, 0.3 / n))
    data, shapes, notes = [], [], []
    for k, name in enumerate(names, start=1):
        tr = traces[name]
        if isinstance(tr, tuple):
            te, xe = tr
        elif fs is not None:
            te, xe = decimate(tr, fs, span_s, max_points)
        else:
            te, xe = envelope(t, tr, max_points)
        data.append({"type": "scatter", "x": np.asarray(te), "y": np.asarray(xe), "mode": "lines", "name": name,
                     "line": {"width": 1, "color": TRACE_COLOURS[(k - 1) % len(TRACE_COLOURS)]},
                     "xaxis": _axis(k, "x"), "yaxis": _axis(k, "y")})  # fmt: skip
        u = (units or {}).get(name, unit) or "-"
        layout[f"yaxis{'' if k == 1 else k}"]["title"] = {"text": f"{name} ({u})"}
        if window is not None:
            shapes.append(
                _span_shape(k, window[0], window[1], fillcolor="orange", opacity=0.12, line={"width": 0})
            )
        for channel, start, end, label in marks:
            if channel in ("", name) and end >= extent[0] and start <= extent[1]:
                width = max(end - start, 0.004 * (extent[1] - extent[0] or 1.0))
                shapes.append(_span_shape(k, start, start + width, fillcolor="red", opacity=0.25,
                                          line={"color": "red", "width": 1}))  # fmt: skip
                notes.append({"text": label, "x": start, "xanchor": "left", "xref": _axis(k, "x"), "y": 1,
                              "yanchor": "top", "yref": f"{_axis(k, 'y')} domain", "showarrow": False,
                              "font": {"color": "red", "size": 10}})  # fmt: skip
    bottom = layout[f"xaxis{'' if n == 1 else n}"]
    bottom["title"] = {"text": "time (s)"}
    if span_s is not None:
        for k in range(1, n + 1):
            layout[f"xaxis{'' if k == 1 else k}"]["range"] = list(span_s)
    layout |= {"title": {"text": title}, "dragmode": "select", "selectdirection": "h", "showlegend": False,
               "height": max(260, 90 + row_height_px * n), "shapes": shapes, "annotations": notes, **_LAYOUT}  # fmt: skip
    return fast_figure(data, layout)


def fast_figure(data: list[dict], layout: dict) -> go.Figure:
    """A ``go.Figure`` of a spec built as plain dicts, not validated property by property (plotly's
    ``_validate=False``: what a figure redrawn on every rerun saves); the tests validate such specs."""
    return go.Figure({"data": data, "layout": layout}, _validate=False)


def _thin(series: pd.Series | pd.DataFrame, max_points: int):
    """Keep at most ``max_points`` rows of a spectrum for display (evenly strided; spectra are smooth here)."""
    step = max(1, int(np.ceil(len(series) / max_points)))
    return series.iloc[::step]


def amplitude_figure(spec: pd.Series, *, unit: str = "", fmax_hz: float | None = None) -> go.Figure:
    """Single-sided FFT amplitude spectrum."""
    s = spec if fmax_hz is None else spec[spec.index <= fmax_hz]
    f, a = envelope(s.index.to_numpy(), s.to_numpy(), 2 * MAX_PLOT_POINTS)
    fig = go.Figure(go.Scatter(x=f, y=a, mode="lines", name="amplitude", line=dict(width=1)))
    fig.update_layout(
        title=f"FFT amplitude ({spec.attrs.get('resolution_hz', float('nan')):.3g} Hz resolution)",
        xaxis_title="frequency (Hz)",
        yaxis_title=f"amplitude ({unit or '-'})",
        **_LAYOUT,
    )
    return fig


def psd_figure(
    psd: pd.DataFrame, *, unit: str = "", fmax_hz: float | None = None, log_y: bool = True
) -> go.Figure:
    """Welch PSD with its confidence band (``psd``, ``psd_lower``, ``psd_upper`` columns)."""
    d = psd if fmax_hz is None else psd[psd.index <= fmax_hz]
    d = _thin(d, 2 * MAX_PLOT_POINTS)
    f = d.index.to_numpy()
    conf = psd.attrs.get("confidence")
    label = f"{conf:.0%} band" if conf else "confidence band"
    fig = go.Figure()
    fig.add_trace(
        go.Scatter(
            x=f, y=d["psd_upper"], mode="lines", line=dict(width=0), showlegend=False, hoverinfo="skip"
        )
    )
    fig.add_trace(
        go.Scatter(
            x=f,
            y=d["psd_lower"],
            mode="lines",
            line=dict(width=0),
            fill="tonexty",
            fillcolor="rgba(31,119,180,0.2)",
            name=label,
            hoverinfo="skip",
        )
    )
    fig.add_trace(
        go.Scatter(x=f, y=d["psd"], mode="lines", name="PSD", line=dict(color="#1f77b4", width=1.5))
    )
    psd_unit = psd.attrs.get("psd_unit") or (f"({unit})²/Hz" if unit else "unit²/Hz")
    res = psd.attrs.get("resolution_hz")
    title = "Welch PSD" + (
        f" ({res:.3g} Hz resolution, {psd.attrs.get('n_segments', '?')} segments)" if res else ""
    )
    fig.update_layout(title=title, xaxis_title="frequency (Hz)", yaxis_title=f"PSD ({psd_unit})", **_LAYOUT)
    if log_y:
        fig.update_yaxes(**decade_log_axis(d["psd_lower"], d["psd_upper"]))
    return fig


def spectrogram_figure(spec: pd.DataFrame, *, fmax_hz: float | None = None, unit: str = "") -> go.Figure:
    """Spectrogram as a heatmap of 10·log10(PSD) (rows frequency, columns time)."""
    d = spec if fmax_hz is None else spec[spec.index <= fmax_hz]
    col_step = max(1, int(np.ceil(d.shape[1] / 500)))
    d = d.iloc[:, ::col_step]
    row_step = max(1, int(np.ceil(d.shape[0] * d.shape[1] / MAX_HEATMAP_CELLS)))
    d = d.iloc[::row_step]
    z = 10 * np.log10(np.maximum(d.to_numpy(), np.finfo(float).tiny))
    psd_unit = f"({unit})²/Hz" if unit else "unit²/Hz"
    fig = go.Figure(
        go.Heatmap(
            x=d.columns.to_numpy(),
            y=d.index.to_numpy(),
            z=z,
            colorscale="Viridis",
            colorbar=dict(title=f"PSD (dB re 1 {psd_unit})"),
        )
    )
    fig.update_layout(
        title="Spectrogram (10·log10 PSD)", xaxis_title="time (s)", yaxis_title="frequency (Hz)", **_LAYOUT
    )
    return fig


def band_rms_figure(bands: pd.DataFrame, *, unit: str = "", title: str = "Band RMS") -> go.Figure:
    """RMS per band (``lower_hz``, ``upper_hz``, ``rms`` columns) as bars spanning each band on a log frequency
    axis, each band's centre labelled (the nominal centre for 1/3-octave bands, else the band's label)."""
    lo = bands["lower_hz"].to_numpy(float)
    hi = bands["upper_hz"].to_numpy(float)
    rms = bands["rms"].to_numpy(float)
    floor = np.where(
        lo > 0, lo, np.where(hi > 0, hi / 10, 1e-3)
    )  # a band from 0 Hz starts a decade below its top
    centre = np.sqrt(floor * hi)
    if bands.index.name and "centre" in str(bands.index.name):
        labels = [f"{v:g}" for v in bands.index]
        x_title = "1/3-octave band, nominal centre frequency (Hz, log scale)"
    else:
        labels = [str(v).replace(" Hz", "") for v in bands.index]
        x_title = "frequency band (Hz, log scale)"
    xs, ys = [], []
    for a, b, v in zip(floor, hi, rms, strict=True):
        xs += [a, a, b, b, None]
        ys += [0.0, v, v, 0.0, None]
    fig = go.Figure(
        go.Scatter(
            x=xs,
            y=ys,
            mode="lines",
            fill="toself",
            fillcolor="rgba(31,119,180,0.55)",
            line=dict(color="#1f77b4", width=1),
            name="RMS",
            hoverinfo="skip",
        )
    )
    fig.add_trace(
        go.Scatter(
            x=centre,
            y=rms,
            mode="markers",
            marker=dict(size=4, color="#1f77b4"),
            name="band RMS",
            customdata=np.column_stack([lo, hi]),
            hovertemplate="%{customdata[0]:.3g}–%{customdata[1]:.3g} Hz: %{y:.4g}<extra></extra>",
        )
    )
    fig.update_xaxes(
        type="log",
        tickmode="array",
        tickvals=centre,
        ticktext=labels,
        tickangle=-45 if len(labels) > 8 else 0,
        title_text=x_title,
    )
    fig.update_layout(title=title, yaxis_title=f"RMS ({unit or '-'})", showlegend=False, **_LAYOUT)
    return fig


def overlay_figure(
    traces: Mapping[str, tuple[np.ndarray, np.ndarray]],
    *,
    unit: str = "",
    title: str = "",
    zoom: tuple[float, float] | None = None,
    max_points: int = MAX_PLOT_POINTS,
) -> go.Figure:
    """Several (t, x) traces on one time axis (measured vs simulated).

    A long record is drawn as its min/max envelope (``toolkit.signals.minmax_band``): the first
    trace as a filled band, the others as outlines, so neither hides the other. With ``zoom``
    (start, end in s) a second row shows every sample of that window, shaded on the first row.
    """
    from plotly.subplots import make_subplots

    rows = 2 if zoom is not None else 1
    fig = make_subplots(
        rows=rows,
        cols=1,
        vertical_spacing=0.14,
        row_heights=[0.5, 0.5][:rows],
        subplot_titles=(
            "whole record: min/max envelope per bin" if rows == 2 else None,
            f"zoom {zoom[0]:.2f}–{zoom[1]:.2f} s: every sample" if zoom else None,
        )[:rows],
    )
    for k, (name, (t, x)) in enumerate(traces.items()):
        colour = OVERLAY_COLOURS[k % len(OVERLAY_COLOURS)]
        band = minmax_band(np.asarray(t), np.asarray(x), min(max_points, 2 * OVERLAY_BINS))
        if band is None:
            fig.add_trace(
                go.Scatter(
                    x=t, y=x, mode="lines", name=name, legendgroup=name, line=dict(width=1, color=colour)
                ),
                1,
                1,
            )
        else:
            tb_, lo, hi = band
            fill = "tonexty" if k == 0 else None
            fig.add_trace(
                go.Scatter(
                    x=tb_,
                    y=lo,
                    mode="lines",
                    line=dict(width=0.8 if k else 0, color=colour),
                    name=name,
                    legendgroup=name,
                    showlegend=False,
                    hoverinfo="skip",
                ),
                1,
                1,
            )
            fig.add_trace(
                go.Scatter(
                    x=tb_,
                    y=hi,
                    mode="lines",
                    line=dict(width=0.8 if k else 0, color=colour),
                    fill=fill,
                    fillcolor="rgba(64,64,64,0.45)" if k == 0 else None,
                    name=f"{name} (min/max)",
                    legendgroup=name,
                ),
                1,
                1,
            )
        if zoom is not None:
            t_arr, x_arr = np.asarray(t), np.asarray(x)
            sel = (t_arr >= zoom[0]) & (t_arr <= zoom[1])
            te, xe = envelope(t_arr[sel], x_arr[sel], ZOOM_POINTS)  # a zoom of a few s: every sample
            fig.add_trace(
                go.Scatter(
                    x=te,
                    y=xe,
                    mode="lines",
                    name=name,
                    legendgroup=name,
                    showlegend=band is not None,
                    line=dict(width=1.2, color=colour, dash="solid" if k == 0 else "dash"),
                ),
                2,
                1,
            )
    label = f"acceleration ({unit or '-'})"
    for r in range(1, rows + 1):
        fig.update_xaxes(title_text="time (s)", row=r, col=1)
        fig.update_yaxes(title_text=label, row=r, col=1)
    if zoom is not None:
        fig.add_vrect(x0=zoom[0], x1=zoom[1], fillcolor="orange", opacity=0.15, line_width=0, row=1, col=1)
        fig.update_xaxes(range=list(zoom), row=2, col=1)
    fig.update_layout(title=title, height=320 * rows + 80, **_LAYOUT)
    return fig


def largest_peak_window(t: np.ndarray, x: np.ndarray, width_s: float = 2.0) -> tuple[float, float]:
    """A ``width_s`` window centred on the largest |x| (clipped to the record): the default zoom."""
    t = np.asarray(t)
    centre = float(t[int(np.argmax(np.abs(x)))])
    lo = max(float(t[0]), centre - width_s / 2)
    hi = min(float(t[-1]), lo + width_s)
    return round(max(float(t[0]), hi - width_s), 2), round(hi, 2)


def spectra_overlay_figure(
    psds: pd.DataFrame,
    *,
    unit: str = "",
    fmax_hz: float | None = None,
    title: str = "PSD: measured vs simulated",
) -> go.Figure:
    """Several PSDs (one column each, index ``frequency (Hz)``), log PSD against a log frequency axis so
    the 1-10 Hz of the body modes is as wide as the decades above (0 Hz, the mean, is left out)."""
    d = psds[psds.index > 0] if fmax_hz is None else psds[(psds.index > 0) & (psds.index <= fmax_hz)]
    d = _thin(d, 2 * MAX_PLOT_POINTS)
    fig = go.Figure()
    for k, c in enumerate(d.columns):
        fig.add_trace(
            go.Scatter(
                x=d.index.to_numpy(),
                y=d[c].to_numpy(),
                mode="lines",
                name=str(c),
                line=dict(width=1.5, color=OVERLAY_COLOURS[k % len(OVERLAY_COLOURS)]),
            )
        )
    fig.update_layout(
        title=title, xaxis_title="frequency (Hz)", yaxis_title=f"PSD (({unit or '-'})²/Hz)", **_LAYOUT
    )
    fig.update_yaxes(**decade_log_axis(d.to_numpy()))
    fig.update_xaxes(**FREQUENCY_LOG_AXIS)
    return fig


def decade_log_axis(*series) -> dict:
    """Axis settings: log, labelled at decades (0.001, 0.01, 0.1, 1, 10) with unlabelled minor ticks, every
    k-th decade when the values span more than 8 (powers of ten then). Plotly's default labels the 2 and 5
    of each decade too, which read as values ("5" under "0.1")."""
    v = np.concatenate([np.asarray(s, dtype=float).ravel() for s in series]) if series else np.ones(1)
    v = v[np.isfinite(v) & (v > 0)]
    decades = float(np.log10(v.max() / v.min())) if v.size else 1.0
    step = max(1, int(np.ceil(decades / 8)))
    return dict(
        type="log",
        dtick=step,
        exponentformat="power" if step > 1 else "none",
        minor=dict(ticks="outside", ticklen=3, showgrid=False),
    )


# A log frequency axis labelled 1-2-5 (0.5, 1, 2, 5, 10, 20 Hz): the numbers an engineer reads a spectrum by.
FREQUENCY_LOG_AXIS = dict(
    type="log",
    tickmode="array",
    tickvals=[m * 10.0**k for k in range(-3, 6) for m in (1, 2, 5)],
    ticktext=[f"{m * 10.0**k:g}" for k in range(-3, 6) for m in (1, 2, 5)],
)


RATIO_TICKS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)


def ratio_ticks(values) -> list[float]:
    """Ratio ticks (…, 0.2, 0.5, 1, 2, 5, …) from the one at or below the smallest value (and 1) to the one at
    or above the largest: the axis range, so at least one tick below and one above 1 are drawn."""
    v = np.asarray([x for x in np.asarray(values, float) if np.isfinite(x) and x > 0] + [1.0])
    below = [t for t in RATIO_TICKS if t <= min(v.min(), 0.5)] or [RATIO_TICKS[0]]
    above = [t for t in RATIO_TICKS if t >= max(v.max(), 2.0)] or [RATIO_TICKS[-1]]
    return [t for t in RATIO_TICKS if below[-1] <= t <= above[0]]


def ratio_figure(
    table: pd.DataFrame, *, column: str = "rms_ratio", title: str = "RMS ratio simulated / measured per band"
) -> go.Figure:
    """Per-band ratio as bars on a log axis whose ticks read as ratios (0.5, 1, 2), 1 = agreement dashed."""
    labels = [str(v) for v in table.index]
    y = table[column].to_numpy(float)
    fig = go.Figure(go.Bar(x=labels, y=y, name="ratio", base=None))
    fig.add_hline(y=1.0, line_dash="dash", line_color="gray")
    ticks = ratio_ticks(y)
    fig.update_yaxes(
        type="log",
        tickmode="array",
        tickvals=ticks,
        ticktext=[f"{t:g}" for t in ticks],
        range=[float(np.log10(ticks[0])), float(np.log10(ticks[-1]))],
        title_text="RMS ratio simulated / measured (-, log scale; 1 = agreement)",
    )
    fig.update_layout(title=title, xaxis_title="frequency band", **_LAYOUT)
    return fig


def sine_fit_figure(t, x, fitted, *, unit: str = "", max_points: int = MAX_PLOT_POINTS) -> go.Figure:
    """Data, fitted sine sum and residual (two stacked panels sharing the time axis)."""
    from plotly.subplots import make_subplots

    x = np.asarray(x)
    fitted = np.asarray(fitted)
    fig = make_subplots(
        rows=2,
        cols=1,
        shared_xaxes=True,
        row_heights=[0.65, 0.35],
        vertical_spacing=0.06,
        subplot_titles=("data and fit", "residual"),
    )
    te, xe = envelope(t, x, max_points)
    fig.add_trace(
        go.Scatter(x=te, y=xe, mode="lines", name="data", line=dict(width=1, color="#7f7f7f")), 1, 1
    )
    tf, ff = envelope(t, fitted, max_points)
    fig.add_trace(
        go.Scatter(x=tf, y=ff, mode="lines", name="fit", line=dict(width=1.5, color="#d62728")), 1, 1
    )
    tr, rr = envelope(t, x - fitted, max_points)
    fig.add_trace(
        go.Scatter(x=tr, y=rr, mode="lines", name="residual", line=dict(width=1, color="#1f77b4")), 2, 1
    )
    fig.update_xaxes(title_text="time (s)", row=2, col=1)
    fig.update_yaxes(title_text=f"signal ({unit or '-'})", row=1, col=1)
    fig.update_yaxes(title_text=f"residual ({unit or '-'})", row=2, col=1)
    fig.update_layout(**_LAYOUT)
    return fig
