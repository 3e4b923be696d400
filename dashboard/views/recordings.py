"""Recordings page: the store's recordings, time plots with a window selector, statistics of the window."""

from __future__ import annotations

import math

import pandas as pd
import streamlit as st

from dashboard import cache, choices, figures, state
from dashboard.safety import plain
from dashboard.session import session
from dashboard.views import recording_admin
from toolkit.labels import header

TITLE = "Recordings"
STATS_COLUMNS = [
    "rms",
    "mean",
    "std",
    "max",
    "min",
    "peak_to_peak",
    "crest_factor",
    "kurtosis",
    "skewness",
    "median",
    "n",
]
CHART_KEY = "recordings_time_chart"
DETAIL_KEY = "recordings_window_chart"  # the window, re-decimated from the raw samples
CHANNELS_KEY = "recordings_channels"


def quality_of(row: dict):
    """The stored quality report of a ``harvib list --json`` row (None when not screened)."""
    from toolkit.quality import METADATA_KEY, QualityReport

    extra = (row.get("metadata") or {}).get("extra") or {}
    return QualityReport.from_metadata(row["name"], extra.get(METADATA_KEY, ""))


def quality_badge(report) -> str:
    """The badge of a recording: 'clean', 'n findings: kinds', 'UNSAFE, n findings: kinds' when a comparison
    with the model on it would be unsafe (plain text: headless browsers lack emoji fonts)."""
    if report is None:
        return "not screened"
    if not report.count:
        return "clean"
    return f"{'UNSAFE, ' if report.unsafe else ''}{report.count} finding(s): {', '.join(report.kinds)}"


def recordings_table(rows: list[dict]) -> pd.DataFrame:
    """One row per recording: name, quality badge, fs, samples, duration, start, channels, format, source file."""
    table = pd.DataFrame(
        [
            {
                "name": r["name"],
                "quality": quality_badge(quality_of(r)),
                "fs (Hz)": r["fs"],
                "samples": r["n"],
                "duration (s)": r["n"] / r["fs"],
                "start": r["start"],
                "channels": ", ".join(r["channels"]),
                "format": r["source_format"],
                "position": r.get("position", ""),
                "source": r["source"],
            }
            for r in rows
        ]
    )
    return table.set_index("name")


def window_step(duration_s: float, fs: float, *, max_steps: int = 2000) -> float:
    """A round slider step (1, 2 or 5 × 10^k s) of at most ``max_steps`` over the record, at least one sample."""
    target = max(duration_s / max_steps, 1.0 / fs)
    k = math.floor(math.log10(target))
    for m in (1, 2, 5, 10):
        step = m * 10.0**k
        if step >= target * (1 - 1e-9):
            return round(step, max(0, -k))
    return target


def step_decimals(step: float) -> int:
    """Decimals that show every multiple of ``step`` exactly (0.02 -> 2, 0.5 -> 1, 1 -> 0)."""
    return max(0, -math.floor(math.log10(step) + 1e-9))


def snap(span: tuple[float, float], step: float, duration_s: float) -> tuple[float, float]:
    """A window rounded to the slider's grid, inside the record (what the slider and the heading show); never empty."""
    d = step_decimals(step)
    end = math.floor(duration_s / step + 1e-9)  # last grid point inside the record, in steps
    lo = min(max(0, round(span[0] / step)), end)
    hi = min(max(0, round(span[1] / step)), end)
    if hi <= lo:
        lo, hi = (lo, lo + 1) if lo + 1 <= end else (max(0, hi - 1), end)
    return round(lo * step, d), round(hi * step, d)


def window_from_selection(event, duration_s: float) -> tuple[float, float] | None:
    """The time span of the last box drawn on the time plot (clipped to the record), else None."""
    try:
        boxes = event["selection"]["box"] if event else []
    except (KeyError, TypeError):
        return None
    if not boxes:
        return None
    x = boxes[-1].get("x") or []
    if len(x) != 2:
        return None
    lo, hi = sorted(float(v) for v in x)
    lo, hi = max(0.0, lo), min(float(duration_s), hi)
    return (lo, hi) if hi > lo else None


def _apply_chart_selection(slider_key: str, duration: float, step: float) -> None:
    """A box newly drawn on either time plot becomes the window, on the slider's grid (applied before the slider
    is drawn); each plot's box is applied once, so a box left on one plot does not undo a newer one on the other."""
    for key in (CHART_KEY, DETAIL_KEY):
        span = window_from_selection(st.session_state.get(key), duration)
        if span is None:
            continue
        span = snap(span, step, duration)
        marker = (slider_key, round(span[0], 6), round(span[1], 6))
        if st.session_state.get(f"_applied_selection::{key}") != marker:
            st.session_state[slider_key] = span
            st.session_state[f"_applied_selection::{key}"] = marker


def detail_points(window: tuple[float, float], fs: float) -> int:
    """Points per trace of the window plot: every sample when they are at most ``figures.ZOOM_POINTS``, else
    ``figures.MAX_PLOT_POINTS`` (min/max buckets: as many as the plot has pixels, so a zoom redraws fast)."""
    n = int(round((window[1] - window[0]) * fs)) + 1
    return figures.ZOOM_POINTS if n <= figures.ZOOM_POINTS else figures.MAX_PLOT_POINTS


def detail_title(window: tuple[float, float], fs: float) -> str:
    """The window plot's title: whether it shows every sample or min/max buckets (and how many samples each)."""
    n = int(round((window[1] - window[0]) * fs)) + 1
    max_points = detail_points(window, fs)
    if n <= max_points:
        return f"Window {window[0]:g}–{window[1]:g} s: every sample ({n})"
    k = -(-n // (max_points // 2))
    return (
        f"Window {window[0]:g}–{window[1]:g} s: min and max of every {k} samples (drag a box to zoom further)"
    )


def render() -> None:
    st.title(TITLE)
    store = state.open_store()
    if store is None:
        return
    rows = cache.list_recordings(store)
    st.caption(plain(f"Store: {store} — {len(rows)} recording(s)"))
    if rows:
        st.dataframe(recordings_table(rows), width="stretch")
    picked = state.select_recording(store, samples=False)  # samples are read by window, below
    if picked is None:
        return
    name, rec = picked
    quality = next((quality_of(r) for r in rows if r["name"] == name), None)
    _show_findings(quality)
    st.dataframe(
        pd.DataFrame(
            [
                {"channel": c.name, "unit": c.unit, "axis": c.axis, "description": c.description}
                for c in rec.channels
            ]
        ).set_index("channel"),
        width="stretch",
    )
    if rec.warnings:
        with st.expander(f"File-reading notes ({len(rec.warnings)})"):
            for w in rec.warnings:
                st.warning(plain(f"ingest: {w}"))

    names = list(rec.channel_names)
    default = [c.name for c in rec.channels if c.axis in ("X", "Y", "Z")] or names[:3]
    wanted = choices.last(CHANNELS_KEY)
    if wanted and not all(w in names for w in wanted) and state.same_axis(rec, wanted):
        st.session_state[CHANNELS_KEY] = state.same_axis(rec, wanted)  # another recording: the same axes
    state.learn_axes(rec)
    choices.restore(CHANNELS_KEY, names, default, multi=True)
    shown = st.multiselect("Channels", names, key=CHANNELS_KEY)
    choices.remember(CHANNELS_KEY, names)
    duration = rec.duration_s
    slider_key = f"recordings_window::{name}"
    step = window_step(duration, rec.fs)
    decimals = step_decimals(step)
    grid_end = round(math.floor(duration / step + 1e-9) * step, decimals)
    _apply_chart_selection(slider_key, duration, step)
    if slider_key not in st.session_state:
        st.session_state[slider_key] = snap(state.selected_window(store, name, duration), step, grid_end)
    col1, col2, col3 = st.columns([3, 1, 1])
    with col1:
        window = st.slider(
            "Analysis window (s) — or drag a box on the plot",
            min_value=0.0,
            max_value=float(grid_end),
            step=float(step),
            format=f"%.{decimals}f",
            key=slider_key,
        )
    with col2:
        detrend = choices.kept(
            st.selectbox,
            "Detrend",
            key="recordings_detrend",
            default="none",
            options=["none", "constant", "linear"],
        )
    with col3:
        hp = choices.kept(
            st.number_input,
            "High-pass (Hz, 0 = off)",
            key="recordings_hp",
            default=0.0,
            lo=0.0,
            hi=rec.fs / 2,
            min_value=0.0,
            step=0.1,
        )
    window = (round(window[0], decimals), round(window[1], decimals))
    if window[1] >= grid_end and duration > grid_end:  # the slider's end is the record's end (off the grid)
        window = (window[0], duration)
    session.set_window(store, name, window)
    if not shown:
        st.info("Pick at least one channel to plot.")
        recording_admin.render(store, name, rec)
        return
    units = {c: rec.channel(c).unit for c in shown}
    marks = finding_marks(quality, rec.duration_s)
    mtime = cache.mtime(store)
    whole = {c: cache.overview(store, mtime, name, c) for c in shown}
    fig = figures.time_figure(
        None, whole, fs=rec.fs, units=units, window=window, title=f"{name}", marks=marks
    )
    st.plotly_chart(fig, key=CHART_KEY, on_select="rerun", selection_mode="box", width="stretch")
    if window[1] - window[0] < 0.999 * duration:  # a zoom: the window again, from the raw samples
        points = detail_points(window, rec.fs)
        detail = figures.time_figure(
            None,
            {c: cache.window_plot(store, mtime, name, c, window[0], window[1], points) for c in shown},
            fs=rec.fs,
            units=units,
            span_s=window,
            marks=marks,
            title=detail_title(window, rec.fs),
            row_height_px=130,
        )
        st.plotly_chart(detail, key=DETAIL_KEY, on_select="rerun", selection_mode="box", width="stretch")

    with state.shown_errors("statistics"):
        stats = {
            c: cache.window_stats(
                store,
                mtime,
                name,
                c,
                window[0],
                min(window[1], duration),
                None if detrend == "none" else detrend,
                hp or None,
            )
            for c in shown
        }
        off_grid = round(window[1], decimals) != window[1]  # the record's end, off the slider's grid
        end = f"{window[1]:g}" if off_grid else f"{window[1]:.{decimals}f}"
        st.subheader(f"Statistics of {window[0]:.{decimals}f}–{end} s")
        first = shown[0]
        cols = st.columns(min(len(shown), 4))
        for col, c in zip(cols, shown, strict=False):
            col.metric(plain(f"RMS {c}"), f"{stats[c]['rms']:.4g} {plain(stats[c]['unit'])}")
        st.dataframe(stats_table(stats), width="stretch")
        st.caption(
            f"{stats[first]['n']} samples per channel at {rec.fs:g} Hz; kurtosis is Pearson's (normal = 3)."
        )
    recording_admin.render(store, name, rec)  # metadata and housekeeping, below the analysis


def finding_marks(report, duration_s: float) -> list[tuple[str, float, float, str]]:
    """Spans of the findings to shade on the time plot (findings over the whole record are not shaded)."""
    if report is None:
        return []
    out = []
    for f in report.findings:
        if math.isfinite(f.end_s) and not (f.start_s <= 0 and f.end_s >= duration_s * 0.999):
            out.append((f.channel, f.start_s, f.end_s, f.kind))
    return out


def _show_findings(report) -> None:
    """The quality findings of the picked recording (docs/quality.md), above its plot."""
    if report is None:
        st.info("Not screened for data quality yet: `harvib quality STORE REC` screens it.")
        return
    if not report.count:
        st.success("Data quality: the screen found nothing.")
        return
    with st.expander(f"Data quality: {quality_badge(report)}", expanded=True):
        for f in report.findings:
            span = f"{f.start_s:.4g}–{f.end_s:.4g} s" if math.isfinite(f.end_s) else "whole record"
            (st.error if f.unsafe else st.warning)(
                f"**{f.kind}** ({f.channel or 'recording'}, {span}): {f.message}"
            )
        st.caption(
            "Spans are shaded red on the plot. Red findings make a comparison with the model on this "
            "recording unsafe (docs/quality.md)."
        )


def stats_table(stats: dict[str, dict]) -> pd.DataFrame:
    """One row per channel: its unit column, then the statistics under headers in words (with the unit if shared)."""
    units = {s["unit"] or "-" for s in stats.values()}
    unit = units.pop() if len(units) == 1 else None  # mixed units: the unit column says which
    rows = {c: {"unit": s["unit"] or "-", **{k: s[k] for k in STATS_COLUMNS}} for c, s in stats.items()}
    table = pd.DataFrame(rows).T
    table.columns = ["unit", *[header(k, unit) for k in STATS_COLUMNS]]
    table.index.name = "channel"
    return table
