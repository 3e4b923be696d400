"""Recordings page: the store's recordings, time plots with a window selector, statistics of the window."""

from __future__ import annotations

import pandas as pd
import streamlit as st

from dashboard import figures, state
from dashboard.views import recording_admin
from toolkit.signals import time_stats

TITLE = "Recordings"
STATS_COLUMNS = ["rms", "mean", "std", "max", "min", "peak_to_peak", "crest_factor", "kurtosis", "skewness",
                 "median", "n"]
CHART_KEY = "recordings_time_chart"


def recordings_table(rows: list[dict]) -> pd.DataFrame:
    """One row per recording: name, fs, samples, duration, start, channels, format, source file."""
    table = pd.DataFrame(
        [{"name": r["name"], "fs (Hz)": r["fs"], "samples": r["n"], "duration (s)": r["n"] / r["fs"],
          "start": r["start"], "channels": ", ".join(r["channels"]), "format": r["source_format"],
          "position": r.get("position", ""), "source": r["source"]} for r in rows]
    )
    return table.set_index("name")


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


def _apply_chart_selection(slider_key: str, duration: float) -> None:
    """A box drawn on the time plot becomes the window (applied before the slider is drawn)."""
    span = window_from_selection(st.session_state.get(CHART_KEY), duration)
    if span is None:
        return
    marker = (slider_key, round(span[0], 6), round(span[1], 6))
    if st.session_state.get("_applied_selection") != marker:
        st.session_state[slider_key] = span
        st.session_state["_applied_selection"] = marker


def render() -> None:
    st.title(TITLE)
    store = state.open_store()
    if store is None:
        return
    rows = state.list_recordings(store)
    st.caption(f"Store: `{store}` — {len(rows)} recording(s)")
    if rows:
        st.dataframe(recordings_table(rows), width="stretch")
    picked = state.select_recording(store)
    if picked is None:
        return
    name, rec = picked
    st.dataframe(
        pd.DataFrame([{"channel": c.name, "unit": c.unit, "axis": c.axis, "description": c.description}
                      for c in rec.channels]).set_index("channel"),
        width="stretch",
    )
    for w in rec.warnings:
        st.warning(f"ingest: {w}")

    default = [c.name for c in rec.channels if c.axis in ("X", "Y", "Z")] or list(rec.channel_names[:3])
    shown = st.multiselect("Channels", list(rec.channel_names), default=default, key="recordings_channels")
    duration = rec.duration_s
    slider_key = f"recordings_window::{name}"
    _apply_chart_selection(slider_key, duration)
    step = max(1.0 / rec.fs, round(duration / 2000, 3) or 1.0 / rec.fs)
    if slider_key not in st.session_state:
        st.session_state[slider_key] = state.selected_window(store, name, duration)
    col1, col2, col3 = st.columns([3, 1, 1])
    with col1:
        window = st.slider("Analysis window (s) — or drag a box on the plot", min_value=0.0,
                           max_value=float(duration), step=float(step), key=slider_key)
    with col2:
        detrend = st.selectbox("Detrend", ["none", "constant", "linear"], key="recordings_detrend")
    with col3:
        hp = st.number_input("High-pass (Hz, 0 = off)", min_value=0.0, value=0.0, step=0.1, key="recordings_hp")
    st.session_state[state.window_key(store, name)] = window
    if not shown:
        st.info("Pick at least one channel to plot.")
        recording_admin.render(store, name, rec)
        return
    units = {rec.channel(c).unit for c in shown}
    t = rec.time()
    fig = figures.time_figure(t, {c: rec.channel(c).data for c in shown}, unit=" / ".join(sorted(units)),
                              window=window, title=f"{name}")
    st.plotly_chart(fig, key=CHART_KEY, on_select="rerun", selection_mode="box", width="stretch")

    with state.shown_errors("statistics"):
        stats = {}
        for c in shown:
            ch = rec.channel(c)
            s = time_stats(ch.data, rec.fs, start_s=window[0], end_s=min(window[1], duration),
                           detrend=None if detrend == "none" else detrend, highpass_hz=hp or None, unit=ch.unit)
            stats[c] = {**{k: getattr(s, k) for k in STATS_COLUMNS}, "unit": ch.unit}
        st.subheader(f"Statistics of {window[0]:.3f}–{window[1]:.3f} s")
        table = pd.DataFrame(stats).T
        first = shown[0]
        cols = st.columns(min(len(shown), 4))
        for col, c in zip(cols, shown, strict=False):
            col.metric(f"RMS {c}", f"{stats[c]['rms']:.4g} {stats[c]['unit']}")
        st.dataframe(table, width="stretch")
        st.caption(f"{stats[first]['n']} samples per channel at {rec.fs:g} Hz; kurtosis is Pearson's (normal = 3).")
    recording_admin.render(store, name, rec)  # metadata and housekeeping, below the analysis
