"""Plotly figures of an optimisation run: convergence (paper Fig. 11), pairwise parameter maps
(Fig. 10) and before/after accelerations (Fig. 12). They draw ``toolkit.optimize`` results only."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from dashboard.figures import envelope
from toolkit.optimize import ObjectiveMap, OptimizationResult, before_after, objective_maps
from toolkit.simulate import SimulationResult

_LAYOUT = dict(
    margin=dict(l=60, r=20, t=70, b=110),
    legend=dict(orientation="h", x=0.0, y=-0.12, xanchor="left", yanchor="top"),
)
_COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]
DOF_LABELS = {"x1": "frame (x1)", "x4": "soil-cutting disc (x4)", "x6": "lifting chain (x6)"}


def convergence_figure(
    results: OptimizationResult | Mapping[str, OptimizationResult], *, target: float | None = None
) -> go.Figure:
    """Best objective so far against the iteration (and every evaluation as a dot), one line per run.

    ``target`` (e.g. a dense grid's optimum) is drawn with its 1 % band.
    """
    runs = {"": results} if isinstance(results, OptimizationResult) else dict(results)
    fig = go.Figure()
    for k, (label, res) in enumerate(runs.items()):
        colour = _COLOURS[k % len(_COLOURS)]
        name = label or res.method
        it = res.history["iteration"].to_numpy()
        fig.add_trace(
            go.Scatter(
                x=it,
                y=res.history["objective"].to_numpy(),
                mode="markers",
                name=f"{name}: evaluation",
                marker=dict(size=5, color=colour, opacity=0.45),
            )
        )
        fig.add_trace(
            go.Scatter(
                x=it,
                y=res.best_so_far().to_numpy(),
                mode="lines",
                line_shape="hv",
                name=f"{name}: best so far",
                line=dict(color=colour, width=2),
            )
        )
    first = next(iter(runs.values()))
    fig.add_hline(
        y=first.baseline_objective,
        line_dash="dot",
        line_color="gray",
        annotation_text="baseline",
        annotation_position="top right",
    )
    if target is not None:
        band = 0.01 * abs(target)
        fig.add_hrect(y0=target, y1=target + band, fillcolor="green", opacity=0.15, line_width=0)
        fig.add_hline(
            y=target,
            line_dash="dash",
            line_color="green",
            annotation_text="grid optimum (+1 % band)",
            annotation_position="bottom right",
        )
    fig.update_layout(
        title=f"Convergence: {first.spec.describe()}",
        xaxis_title="evaluation number (-)",
        yaxis_title="objective J (m/s²)",
        **_LAYOUT,
    )
    return fig


def parameter_maps_figure(
    result: OptimizationResult,
    maps: Sequence[ObjectiveMap] | None = None,
    *,
    resolution: int = 25,
    method: str = "surrogate",
    ncols: int = 3,
    mark: Mapping[str, float] | None = None,
    mark_label: str = "reference",
) -> go.Figure:
    """The pairwise maps of the objective through the optimum, sampled points and the optimum (star).

    ``mark`` adds another point (e.g. the paper's optimum) as a cross.
    """
    maps = list(maps) if maps is not None else objective_maps(result, resolution=resolution, method=method)
    nrows = max(1, math.ceil(len(maps) / ncols))
    fig = make_subplots(
        rows=nrows,
        cols=ncols,
        subplot_titles=[f"{m.y_name} vs {m.x_name}" for m in maps],
        horizontal_spacing=0.08,
        vertical_spacing=0.2,
    )
    zmin = min(float(np.nanmin(m.objective)) for m in maps)
    zmax = max(float(np.nanmax(m.objective)) for m in maps)
    for k, m in enumerate(maps):
        row, col = k // ncols + 1, k % ncols + 1
        first = k == 0
        fig.add_trace(
            go.Contour(
                x=m.x,
                y=m.y,
                z=m.objective,
                zmin=zmin,
                zmax=zmax,
                colorscale="Viridis",
                showscale=first,
                colorbar=dict(title="objective") if first else None,
                contours=dict(coloring="heatmap"),
                name=f"{m.method} objective",
                hovertemplate=f"{m.x_name}=%{{x:.4g}}<br>{m.y_name}=%{{y:.4g}}<br>J=%{{z:.4g}}"
                "<extra></extra>",
            ),
            row,
            col,
        )
        fig.add_trace(
            go.Scatter(
                x=result.history[m.x_name],
                y=result.history[m.y_name],
                mode="markers",
                marker=dict(size=4, color="white", line=dict(width=0.5, color="black")),
                name="evaluated",
                showlegend=first,
                legendgroup="evaluated",
            ),
            row,
            col,
        )
        fig.add_trace(
            go.Scatter(
                x=[m.best[0]],
                y=[m.best[1]],
                mode="markers",
                name="optimum",
                marker=dict(symbol="star", size=14, color="red", line=dict(width=1, color="black")),
                showlegend=first,
                legendgroup="optimum",
            ),
            row,
            col,
        )
        if mark is not None and m.x_name in mark and m.y_name in mark:
            fig.add_trace(
                go.Scatter(
                    x=[mark[m.x_name]],
                    y=[mark[m.y_name]],
                    mode="markers",
                    name=mark_label,
                    marker=dict(symbol="x", size=11, color="orange"),
                    showlegend=first,
                    legendgroup="mark",
                ),
                row,
                col,
            )
        fig.update_xaxes(title_text=m.x_name, row=row, col=col)
        fig.update_yaxes(title_text=m.y_name, row=row, col=col)
    kind = "GP surrogate" if maps and maps[0].method == "surrogate" else "objective"
    fig.update_layout(
        title=f"Objective maps ({kind}), other parameters at the optimum",
        height=330 * nrows,
        **(_LAYOUT | {"legend": dict(_LAYOUT["legend"], y=-0.1)}),
    )
    return fig


def before_after_figure(
    result: OptimizationResult,
    runs: tuple[SimulationResult, SimulationResult] | None = None,
    *,
    dofs: Sequence[str] = ("x1", "x4", "x6"),
) -> go.Figure:
    """Acceleration of frame, disc and chain with the baseline and the optimised parameters (one panel each)."""
    before, after = runs if runs is not None else before_after(result)
    titles = [
        f"{DOF_LABELS.get(d, d)}: RMS {_rms_of(before, d):.3g} → {_rms_of(after, d):.3g} m/s²" for d in dofs
    ]
    fig = make_subplots(
        rows=len(dofs), cols=1, shared_xaxes=True, vertical_spacing=0.07, subplot_titles=titles
    )
    for k, dof in enumerate(dofs):
        for sim, label, colour in ((before, "before", "#7f7f7f"), (after, "after", "#d62728")):
            t, a = envelope(sim.t, sim.acceleration[dof].to_numpy())
            fig.add_trace(
                go.Scatter(  # SVG: WebGL draws slower without a GPU (dashboard/figures.py)
                    x=t,
                    y=a,
                    mode="lines",
                    name=label,
                    line=dict(width=1, color=colour),
                    legendgroup=label,
                    showlegend=k == 0,
                ),
                k + 1,
                1,
            )
        fig.update_yaxes(title_text="m/s²", row=k + 1, col=1)
    fig.update_xaxes(title_text="time (s)", row=len(dofs), col=1)
    fig.update_layout(
        title=f"Before / after optimisation ({before.excitation.kind} excitation, {before.fs:g} Hz)",
        height=260 * len(dofs),
        **(_LAYOUT | {"legend": dict(_LAYOUT["legend"], y=-0.06)}),
    )
    return fig


def _rms_of(sim: SimulationResult, dof: str) -> float:
    return float(sim.rms_acceleration[dof])
