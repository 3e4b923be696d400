"""Thin plotly figure builders for the dashboard: they draw API results and compute nothing of science.

The one piece of arithmetic here is :func:`envelope`, a display decimation (min/max per bin) so a
browser never receives 10^6 raw points of a long record.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from toolkit.signals import minmax_envelope as envelope  # also used by the views

MAX_PLOT_POINTS = 4000  # per trace sent to the browser
MAX_HEATMAP_CELLS = 250_000
_LAYOUT = dict(margin=dict(l=60, r=20, t=60, b=50))
OVERLAY_COLOURS = ("#404040", "#d62728", "#1f77b4", "#2ca02c", "#9467bd")
TRACE_COLOURS = ("#1f77b4", "#2ca02c", "#d62728", "#9467bd", "#ff7f0e", "#8c564b")  # X, Y, Z, then others


def time_figure(
    t,
    traces: Mapping[str, np.ndarray],
    *,
    unit: str = "",
    window: tuple[float, float] | None = None,
    title: str = "",
    max_points: int = MAX_PLOT_POINTS,
) -> go.Figure:
    """Time traces (envelope-decimated), with the analysed window shaded."""
    fig = go.Figure()
    for k, (name, x) in enumerate(traces.items()):
        te, xe = envelope(t, x, max_points)
        fig.add_trace(go.Scattergl(x=te, y=xe, mode="lines", name=name,
                                   line=dict(width=1, color=TRACE_COLOURS[k % len(TRACE_COLOURS)])))
    if window is not None:
        fig.add_vrect(x0=window[0], x1=window[1], fillcolor="orange", opacity=0.12, line_width=0)
    fig.update_layout(title=title, xaxis_title="time (s)", yaxis_title=f"acceleration ({unit})" if unit else "value",
                      dragmode="select", selectdirection="h", **_LAYOUT)
    return fig


def _thin(series: pd.Series | pd.DataFrame, max_points: int):
    """Keep at most ``max_points`` rows of a spectrum for display (evenly strided; spectra are smooth here)."""
    step = max(1, int(np.ceil(len(series) / max_points)))
    return series.iloc[::step]


def amplitude_figure(spec: pd.Series, *, unit: str = "", fmax_hz: float | None = None) -> go.Figure:
    """Single-sided FFT amplitude spectrum."""
    s = spec if fmax_hz is None else spec[spec.index <= fmax_hz]
    f, a = envelope(s.index.to_numpy(), s.to_numpy(), 2 * MAX_PLOT_POINTS)
    fig = go.Figure(go.Scattergl(x=f, y=a, mode="lines", name="amplitude", line=dict(width=1)))
    fig.update_layout(title=f"FFT amplitude ({spec.attrs.get('resolution_hz', float('nan')):.3g} Hz resolution)",
                      xaxis_title="frequency (Hz)", yaxis_title=f"amplitude ({unit})" if unit else "amplitude",
                      **_LAYOUT)
    return fig


def psd_figure(psd: pd.DataFrame, *, unit: str = "", fmax_hz: float | None = None, log_y: bool = True) -> go.Figure:
    """Welch PSD with its confidence band (``psd``, ``psd_lower``, ``psd_upper`` columns)."""
    d = psd if fmax_hz is None else psd[psd.index <= fmax_hz]
    d = _thin(d, 2 * MAX_PLOT_POINTS)
    f = d.index.to_numpy()
    conf = psd.attrs.get("confidence")
    label = f"{conf:.0%} band" if conf else "confidence band"
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=f, y=d["psd_upper"], mode="lines", line=dict(width=0), showlegend=False,
                             hoverinfo="skip"))
    fig.add_trace(go.Scatter(x=f, y=d["psd_lower"], mode="lines", line=dict(width=0), fill="tonexty",
                             fillcolor="rgba(31,119,180,0.2)", name=label, hoverinfo="skip"))
    fig.add_trace(go.Scatter(x=f, y=d["psd"], mode="lines", name="PSD", line=dict(color="#1f77b4", width=1.5)))
    psd_unit = psd.attrs.get("psd_unit") or (f"({unit})²/Hz" if unit else "unit²/Hz")
    res = psd.attrs.get("resolution_hz")
    title = "Welch PSD" + (f" ({res:.3g} Hz resolution, {psd.attrs.get('n_segments', '?')} segments)" if res else "")
    fig.update_layout(title=title, xaxis_title="frequency (Hz)", yaxis_title=f"PSD {psd_unit}", **_LAYOUT)
    if log_y:
        fig.update_yaxes(type="log")
    return fig


def spectrogram_figure(spec: pd.DataFrame, *, fmax_hz: float | None = None) -> go.Figure:
    """Spectrogram as a heatmap of 10·log10(PSD) (rows frequency, columns time)."""
    d = spec if fmax_hz is None else spec[spec.index <= fmax_hz]
    col_step = max(1, int(np.ceil(d.shape[1] / 500)))
    d = d.iloc[:, ::col_step]
    row_step = max(1, int(np.ceil(d.shape[0] * d.shape[1] / MAX_HEATMAP_CELLS)))
    d = d.iloc[::row_step]
    z = 10 * np.log10(np.maximum(d.to_numpy(), np.finfo(float).tiny))
    fig = go.Figure(go.Heatmap(x=d.columns.to_numpy(), y=d.index.to_numpy(), z=z, colorscale="Viridis",
                               colorbar=dict(title="dB")))
    fig.update_layout(title="Spectrogram (10·log10 PSD)", xaxis_title="time (s)", yaxis_title="frequency (Hz)",
                      **_LAYOUT)
    return fig


def band_rms_figure(bands: pd.DataFrame, *, unit: str = "", title: str = "Band RMS") -> go.Figure:
    """Bar chart of an RMS-per-band table (index = band label, column ``rms``)."""
    labels = [f"{v:g}" if isinstance(v, (int, float, np.floating)) else str(v) for v in bands.index]
    fig = go.Figure(go.Bar(x=labels, y=bands["rms"].to_numpy(), name="RMS"))
    fig.update_layout(title=title, xaxis_title=str(bands.index.name or "band"),
                      yaxis_title=f"RMS ({unit})" if unit else "RMS", **_LAYOUT)
    return fig


def overlay_figure(traces: Mapping[str, tuple[np.ndarray, np.ndarray]], *, unit: str = "", title: str = "") -> go.Figure:
    """Several (t, x) traces on one time axis, each envelope-decimated (measured vs simulated)."""
    fig = go.Figure()
    for k, (name, (t, x)) in enumerate(traces.items()):
        te, xe = envelope(t, x)
        fig.add_trace(go.Scattergl(x=te, y=xe, mode="lines", name=name, opacity=0.85,
                                   line=dict(width=1, color=OVERLAY_COLOURS[k % len(OVERLAY_COLOURS)])))
    fig.update_layout(title=title, xaxis_title="time (s)", yaxis_title=f"acceleration ({unit})" if unit else "value",
                      **_LAYOUT)
    return fig


def spectra_overlay_figure(psds: pd.DataFrame, *, unit: str = "", fmax_hz: float | None = None,
                           title: str = "PSD: measured vs simulated") -> go.Figure:
    """Several PSDs (one column each, index ``frequency (Hz)``) on one log axis."""
    d = psds if fmax_hz is None else psds[psds.index <= fmax_hz]
    d = _thin(d, 2 * MAX_PLOT_POINTS)
    fig = go.Figure()
    for k, c in enumerate(d.columns):
        fig.add_trace(go.Scatter(x=d.index.to_numpy(), y=d[c].to_numpy(), mode="lines", name=str(c),
                                 line=dict(width=1.5, color=OVERLAY_COLOURS[k % len(OVERLAY_COLOURS)])))
    fig.update_layout(title=title, xaxis_title="frequency (Hz)",
                      yaxis_title=f"PSD ({unit})²/Hz" if unit else "PSD", **_LAYOUT)
    fig.update_yaxes(type="log")
    return fig


def ratio_figure(table: pd.DataFrame, *, column: str = "ratio", title: str = "PSD ratio simulated / measured") -> go.Figure:
    """Bar chart of a per-band ratio (1 = agreement), with the unit line drawn."""
    labels = [str(v) for v in table.index]
    fig = go.Figure(go.Bar(x=labels, y=table[column].to_numpy(), name=column))
    fig.add_hline(y=1.0, line_dash="dash", line_color="gray")
    fig.update_layout(title=title, xaxis_title=str(table.index.name or "band"), yaxis_title=column, **_LAYOUT)
    fig.update_yaxes(type="log")
    return fig


def sine_fit_figure(t, x, fitted, *, unit: str = "", max_points: int = MAX_PLOT_POINTS) -> go.Figure:
    """Data, fitted sine sum and residual (two stacked panels sharing the time axis)."""
    from plotly.subplots import make_subplots

    x = np.asarray(x)
    fitted = np.asarray(fitted)
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, row_heights=[0.65, 0.35], vertical_spacing=0.06,
                        subplot_titles=("data and fit", "residual"))
    te, xe = envelope(t, x, max_points)
    fig.add_trace(go.Scattergl(x=te, y=xe, mode="lines", name="data", line=dict(width=1, color="#7f7f7f")), 1, 1)
    tf, ff = envelope(t, fitted, max_points)
    fig.add_trace(go.Scattergl(x=tf, y=ff, mode="lines", name="fit", line=dict(width=1.5, color="#d62728")), 1, 1)
    tr, rr = envelope(t, x - fitted, max_points)
    fig.add_trace(go.Scattergl(x=tr, y=rr, mode="lines", name="residual", line=dict(width=1, color="#1f77b4")), 2, 1)
    fig.update_xaxes(title_text="time (s)", row=2, col=1)
    fig.update_yaxes(title_text=unit or "value", row=1, col=1)
    fig.update_layout(**_LAYOUT)
    return fig

