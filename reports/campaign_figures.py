"""Figures of the day's report (``reports.campaign_report``): matplotlib, vector, readable in grey."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from reports.figures import PAGE_WIDTH_IN, report_style

VERDICT_MARKERS = {
    "pass": {"marker": "o", "markerfacecolor": "black", "markeredgecolor": "black"},
    "fail": {"marker": "s", "markerfacecolor": "white", "markeredgecolor": "black"},
    "": {"marker": "x", "markerfacecolor": "none", "markeredgecolor": "0.35"},
}
VERDICT_LABELS = {"pass": "compared: pass", "fail": "compared: fail", "": "not compared"}


def rms_against_speed_figure(
    speeds_m_s: Sequence[float],
    rms_m_s2: Sequence[float],
    labels: Sequence[str],
    verdicts: Sequence[str],
    *,
    channel: str,
    unit: str,
    title: str,
    model_curve: tuple[np.ndarray, np.ndarray, str] | None = None,
) -> Figure:
    """RMS of the analysed channel against forward speed, one labelled marker per run (shape = verdict);
    ``model_curve`` = (speeds m/s, RMS, label) adds the model's expected RMS as a line."""
    with report_style():
        fig = Figure(figsize=(PAGE_WIDTH_IN, 3.6), layout="constrained")
        ax = fig.subplots()
        v = np.asarray(speeds_m_s, float)
        r = np.asarray(rms_m_s2, float)
        for key in ("pass", "fail", ""):
            sel = [i for i, d in enumerate(verdicts) if (d or "") == key and np.isfinite(v[i]) and np.isfinite(r[i])]
            if sel:
                ax.plot(v[sel], r[sel], linestyle="none", markersize=5, label=VERDICT_LABELS[key], **VERDICT_MARKERS[key])
        shown = [i for i in np.argsort(v, kind="stable") if np.isfinite(v[i]) and np.isfinite(r[i])]
        for k, i in enumerate(shown):  # labels alternate above and below so neighbours do not overwrite
            ax.annotate(labels[i], (v[i], r[i]), xytext=(3, 4 if k % 2 == 0 else -9), textcoords="offset points",
                        fontsize=6)
        if model_curve is not None:
            xs, ys, label = model_curve
            ax.plot(xs, ys, color="black", linestyle=":", linewidth=0.9, label=label)
        ax.set_xlabel("forward speed (m/s)")
        ax.set_ylabel(f"RMS of {channel} ({unit})")
        ax.set_ylim(bottom=0)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best")
        fig.suptitle(title)
    return fig
