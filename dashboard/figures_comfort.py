"""Plotly figures of the comfort, FRF and source-contribution pages (they draw API results, compute nothing)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from dashboard.figures import (
    FREQUENCY_LOG_AXIS,
    MAX_PLOT_POINTS,
    TRACE_COLOURS,
    decade_log_axis,
    envelope,
    fast_figure,
)

_LAYOUT = dict(margin=dict(l=60, r=20, t=60, b=50))
AXIS_COLOURS = {"X": TRACE_COLOURS[0], "Y": TRACE_COLOURS[1], "Z": TRACE_COLOURS[2]}


def running_rms_figure(t: np.ndarray, result, *, max_points: int = MAX_PLOT_POINTS) -> go.Figure:
    """Running RMS (tau) of each weighted axis against time (``result.axes[a].running_m_s2``, kept by
    ``comfort_metrics(..., keep_running=True)``), with a_w and MTVV marked. SVG traces (``go.Scatter``) of
    min/max-decimated points: WebGL drew slower in a browser without a GPU (dashboard/figures.py)."""
    fig = go.Figure()
    for axis, a in result.axes.items():
        r = a.running_m_s2
        te, re = envelope(t, r, max_points)
        colour = AXIS_COLOURS.get(axis)
        fig.add_trace(
            go.Scatter(x=te, y=re, mode="lines", name=f"{axis} running RMS", line=dict(width=1, color=colour))
        )
        fig.add_hline(
            y=a.aw_m_s2,
            line=dict(dash="dash", width=1, color=colour),
            annotation_text=f"{axis} a_w {a.aw_m_s2:.3g}",
            annotation_position="top left",
        )
        i = int(np.argmax(r))
        fig.add_trace(
            go.Scatter(
                x=[t[i]],
                y=[r[i]],
                mode="markers",
                marker=dict(symbol="triangle-down", size=10, color=colour),
                name=f"{axis} MTVV {a.mtvv_m_s2:.3g}",
            )
        )
    fig.update_layout(
        title=f"Running RMS of the weighted acceleration (tau = {result.tau_s:g} s, ISO 2631-1 6.3.1)",
        xaxis_title="time (s)",
        yaxis_title="weighted acceleration (m/s²)",
        **_LAYOUT,
    )
    return fig


def exposure_figure(result) -> go.Figure:
    """A(8) and the daily VDV against the 2002/44/EC action and limit values: a bar each, in two panels side
    by side, the values as dashed (action) and solid (limit) lines. Built as plotly's spec (the layout of
    make_subplots(1, 2)); its add_hline calls took most of the page's first visit (1.2 s at load 10)."""
    from toolkit.comfort import EU_A8_ACTION_M_S2, EU_A8_LIMIT_M_S2, EU_VDV_ACTION_M_S175, EU_VDV_LIMIT_M_S175

    panels = ((result.a8_m_s2, EU_A8_ACTION_M_S2, EU_A8_LIMIT_M_S2, "A(8)", "A(8) (m/s²)", "m/s²", (0.0, 0.45)),
              (result.vdv_daily_m_s175, EU_VDV_ACTION_M_S175, EU_VDV_LIMIT_M_S175, "VDV", "daily VDV (m/s^1.75)",
               "m/s^1.75", (0.55, 1.0)))  # fmt: skip
    data, shapes, titles, notes = [], [], [], []
    layout: dict = {}
    for col, (value, action, limit, label, title, unit, domain) in enumerate(panels, start=1):
        x, y = ("x", "y") if col == 1 else (f"x{col}", f"y{col}")
        data.append({"type": "bar", "x": [label], "y": [value], "width": [0.4], "name": label, "marker": {"color": "#404040"},
                     "showlegend": False, "xaxis": x, "yaxis": y})  # fmt: skip
        layout[f"xaxis{'' if col == 1 else col}"] = {"anchor": y, "domain": list(domain)}
        layout[f"yaxis{'' if col == 1 else col}"] = {
            "anchor": x,
            "domain": [0.0, 1.0],
            "title": {"text": unit},
        }
        titles.append({"text": title, "x": sum(domain) / 2, "xanchor": "center", "xref": "paper", "y": 1.0,
                      "yanchor": "bottom", "yref": "paper", "showarrow": False, "font": {"size": 16}})  # fmt: skip
        for level, name, dash in ((action, "action value", "dash"), (limit, "limit value", "solid")):
            shapes.append({"type": "line", "x0": 0, "x1": 1, "xref": f"{x} domain", "y0": level, "y1": level,
                           "yref": y, "line": {"color": "#d62728", "dash": dash}})  # fmt: skip
            notes.append({"text": f"{name} {level:g}", "x": 1, "xanchor": "right", "xref": f"{x} domain",
                          "y": level, "yanchor": "bottom", "yref": y, "showarrow": False})  # fmt: skip
    where = "" if getattr(result, "seat", True) else f", {result.location}: if a person sat here"
    layout |= {"annotations": titles + notes, "shapes": shapes, **_LAYOUT,
               "title": {"text": f"Daily exposure for {result.exposure_h:g} h (Directive 2002/44/EC{where})"}}  # fmt: skip
    return fast_figure(data, layout)


def weightings_figure(curves: pd.DataFrame) -> go.Figure:
    """Magnitude of the weightings (columns) in dB against frequency (index, Hz)."""
    fig = go.Figure()
    for name in curves.columns:
        fig.add_trace(go.Scatter(x=curves.index, y=20 * np.log10(curves[name]), mode="lines", name=name))
    fig.update_layout(
        title="ISO 2631-1 frequency weightings (digital filters at the record's fs)",
        xaxis_title="frequency (Hz)",
        yaxis_title="weighting (dB)",
        **_LAYOUT,
    )
    fig.update_xaxes(**FREQUENCY_LOG_AXIS)
    return fig


def frf_figure(
    frames: Mapping[str, pd.DataFrame],
    *,
    unit: str = "",
    fmax_hz: float | None = None,
    peaks: Mapping[str, list] | None = None,
) -> go.Figure:
    """|H1| with its confidence band and |H2| (log), phase of H1, coherence; one colour per output."""
    fig = make_subplots(
        rows=3, cols=1, shared_xaxes=True, row_heights=[0.5, 0.25, 0.25], vertical_spacing=0.05
    )
    for k, (name, df) in enumerate(frames.items()):
        d = df[(df.index > 0) & (df.index <= (fmax_hz or np.inf))]
        c = TRACE_COLOURS[k % len(TRACE_COLOURS)]
        f = d.index.to_numpy()
        fig.add_trace(go.Scatter(x=np.concatenate([f, f[::-1]]),
                                 # a band reaching 0 is drawn down to 1 % of |H1| (a log axis has no 0)
                                 y=np.concatenate([d["h1_mag_upper"], np.maximum(d["h1_mag_lower"], 0.01 * d["h1_mag"])[::-1]]),
                                 fill="toself", fillcolor=c, opacity=0.2, line=dict(width=0), name=f"{name} H1 band"),
                      row=1, col=1)  # fmt: skip
        fig.add_trace(
            go.Scatter(x=f, y=d["h1_mag"], mode="lines", line=dict(color=c, width=1.5), name=f"{name} H1"),
            row=1,
            col=1,
        )
        fig.add_trace(go.Scatter(x=f, y=d["h2_mag"], mode="lines", line=dict(color=c, width=1, dash="dot"),
                                 name=f"{name} H2"), row=1, col=1)  # fmt: skip
        fig.add_trace(go.Scatter(x=f, y=np.degrees(d["h1_phase_rad"]), mode="lines", line=dict(color=c, width=1),
                                 name=f"{name} phase", showlegend=False), row=2, col=1)  # fmt: skip
        fig.add_trace(go.Scatter(x=f, y=d["coherence"], mode="lines", line=dict(color=c, width=1),
                                 name=f"{name} coherence", showlegend=False), row=3, col=1)  # fmt: skip
        for p in (peaks or {}).get(name, []):
            fig.add_trace(go.Scatter(x=[p.frequency_hz], y=[p.magnitude], mode="markers+text", text=[f"{p.frequency_hz:.3g} Hz"],
                                     textposition="top center", marker=dict(symbol="x", size=9, color=c),
                                     showlegend=False), row=1, col=1)  # fmt: skip
    fig.update_yaxes(
        **decade_log_axis(*(t.y for t in fig.data if t.yaxis in (None, "y") and t.y is not None)),
        title_text=f"|H| ({unit})" if unit else "|H|",
        row=1,
        col=1,
    )
    fig.update_yaxes(title_text="phase (°)", row=2, col=1)
    fig.update_yaxes(title_text="coherence", range=[0, 1.05], row=3, col=1)
    fig.update_xaxes(title_text="frequency (Hz)", row=3, col=1)
    fig.update_layout(
        title="Frequency-response function (H1 with its confidence band, H2 dotted)", height=700, **_LAYOUT
    )
    return fig


def contributions_figure(results: Mapping[str, object], *, fmax_hz: float | None = None) -> go.Figure:
    """Stacked bars of each source's mean square per 1/3-octave band, one panel per design (before/after)."""
    from plotly.colors import qualitative

    names = list(results)
    fig = make_subplots(rows=len(names), cols=1, shared_xaxes=True, subplot_titles=[
        f"{n}: total RMS {r.total_rms_m_s2:.4g} m/s²" for n, r in results.items()])  # fmt: skip
    sources = list(next(iter(results.values())).bands.index)
    colours = {s: qualitative.Set1[i % len(qualitative.Set1)] for i, s in enumerate(sources)}
    for row, res in enumerate(results.values(), start=1):
        bands = res.bands
        keep = [
            c
            for c, (lo, _) in zip(bands.columns, res.band_edges_hz, strict=True)
            if fmax_hz is None or lo < fmax_hz
        ]
        for s in sources:
            fig.add_trace(go.Bar(x=keep, y=bands.loc[s, keep], name=s, marker_color=colours[s], showlegend=row == 1,
                                 legendgroup=s), row=row, col=1)  # fmt: skip
        fig.update_yaxes(title_text="mean square ((m/s²)²)", row=row, col=1)
    fig.update_xaxes(
        title_text="1/3-octave band, nominal centre (Hz)", type="category", row=len(names), col=1
    )
    fig.update_layout(
        barmode="stack",
        title="Source contributions to the mean square acceleration per band",
        height=350 * len(names) + 100,
        **_LAYOUT,
    )
    return fig
