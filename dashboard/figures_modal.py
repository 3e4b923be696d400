"""Plotly stabilisation diagram of a pLSCF modal identification (draws ``toolkit.modal_id`` results)."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go

from dashboard.figures import decade_log_axis

_LAYOUT = dict(margin=dict(l=60, r=60, t=60, b=50))


def stabilisation_figure(ident, freq_hz: np.ndarray, magnitude: np.ndarray, *, unit: str = "") -> go.Figure:
    """Poles per model order (stable: filled, new: open) over the band, the selected modes as vertical
    lines, and the summed |H1| on a second (log) axis."""
    d = ident.diagram
    fig = go.Figure()
    for stable, name, symbol in ((False, "pole", "circle-open"), (True, "stable pole", "circle")):
        part = d[d["stable"] == stable]
        fig.add_trace(go.Scatter(x=part["frequency_hz"], y=part["order"], mode="markers", name=name,
                                 marker=dict(symbol=symbol, size=6, color="#1f77b4" if stable else "#999999"),
                                 customdata=part["damping_ratio"],
                                 hovertemplate="%{x:.4g} Hz, order %{y}, ζ = %{customdata:.3g}<extra></extra>"))  # fmt: skip
    band = (freq_hz >= ident.fmin_hz) & (freq_hz <= ident.fmax_hz)
    fig.add_trace(go.Scatter(x=freq_hz[band], y=magnitude[band], mode="lines", line=dict(color="#444444", width=1),
                             name="Σ|H1|² ^½", yaxis="y2"))  # fmt: skip
    for m in ident.modes:
        fig.add_vline(
            x=m.frequency_hz,
            line=dict(color="#d62728", width=1, dash="dash"),
            annotation_text=f"{m.frequency_hz:.3g} Hz, ζ {m.damping_ratio:.3f}",
            annotation_textangle=-90,
        )
    for hum in ident.excluded_mains_hz:
        if ident.fmin_hz <= hum <= ident.fmax_hz:
            fig.add_vrect(x0=hum - 0.5, x1=hum + 0.5, fillcolor="#ff7f0e", opacity=0.2, line_width=0)
    axis2 = dict(title=f"|H1| ({unit})" if unit else "|H1|", overlaying="y", side="right", showgrid=False)
    fig.update_layout(title="Stabilisation diagram (pLSCF): poles per model order, selected modes dashed",
                      xaxis_title="frequency (Hz)", yaxis_title="model order",
                      yaxis2={**axis2, **decade_log_axis(magnitude[band])}, legend=dict(orientation="h", y=-0.2),
                      height=450, **_LAYOUT)  # fmt: skip
    return fig
