"""Comfort page: ISO 2631-1 whole-body vibration of a recording and the 2002/44/EC daily exposure."""

from __future__ import annotations

import numpy as np
import pandas as pd
import streamlit as st

from dashboard import cache, figures_comfort, state
from toolkit.timeseries import Signal

TITLE = "Comfort (ISO 2631-1)"


# A resource (shared, never copied): the result's running RMS and the time axis are full-rate arrays, which st.cache_data
# would pickle and copy back on every rerun (115 MB for an hour at 1 kHz). The page only reads them.
@st.cache_resource(show_spinner=False, max_entries=16)
def _evaluate(
    store: str,
    mtime: float,
    name: str,
    channels: tuple[tuple[str, str], ...],
    t0: float,
    t1: float,
    posture: str,
    exposure_h: float,
    tau_s: float,
    seat: bool = False,
):
    from toolkit.comfort import comfort_metrics
    from toolkit.signals import window_slice

    rec = cache.read_recording(store, name)
    sl = window_slice(rec.n_samples, rec.fs, t0, min(t1, rec.duration_s))
    axes, notes = {}, []
    for axis, ch_name in channels:
        ch = rec.channel(ch_name)
        sig = Signal.from_channel(ch, fs_hz=rec.fs, where=f"{store}: recording {name!r}").in_si()
        axes[axis] = sig.data[sl]
        if sig.unit_note:
            notes.append(sig.unit_note)
    # each axis keeps the running RMS its MTVV is the maximum of: the figure draws those numbers
    res = comfort_metrics(axes, rec.fs, posture=posture, exposure_h=exposure_h, tau_s=tau_s, seat=seat,
                          keep_running=True)  # fmt: skip
    t = sl.start / rec.fs + np.arange(sl.stop - sl.start) / rec.fs
    return res, t, notes


@st.cache_resource(show_spinner=False, max_entries=16)
def _figures(
    store: str,
    mtime: float,
    name: str,
    channels: tuple[tuple[str, str], ...],
    t0: float,
    t1: float,
    posture: str,
    exposure_h: float,
    tau_s: float,
    seat: bool = False,
):
    """The page's three figures, built once per evaluation: building them (plotly's add_hline and
    validation) took 1 s of each switch to this page; cached, a switch costs what the other pages do.
    ``seat`` as the page's evaluation has it: the figures draw that evaluation (without it, a seat's
    first visit evaluated everything twice)."""
    from toolkit.weighting import WEIGHTINGS, digital_response

    res, t, _ = _evaluate(store, mtime, name, channels, t0, t1, posture, exposure_h, tau_s, seat)
    f = np.geomspace(0.05, min(400.0, res.fs / 2 * 0.99), 300)
    curves = pd.DataFrame({n: np.abs(digital_response(n, res.fs, f)) for n in WEIGHTINGS}, index=f)
    return (
        figures_comfort.exposure_figure(res),
        figures_comfort.running_rms_figure(t, res),
        figures_comfort.weightings_figure(curves),
    )


def axis_table(result) -> pd.DataFrame:
    rows = {a: {"weighting": r.weighting, "k": r.k_comfort, "k (A(8))": r.k_health, "a_w (m/s²)": r.aw_m_s2,
                "crest factor": r.crest, "MTVV (m/s²)": r.mtvv_m_s2, "VDV (m/s^1.75)": r.vdv_m_s175,
                "MTVV/a_w": r.mtvv_ratio, "VDV/(a_w T^1/4)": r.vdv_ratio} for a, r in result.axes.items()}  # fmt: skip
    return pd.DataFrame(rows).T.rename_axis("axis")


def zone_table(health) -> pd.DataFrame:
    """The Annex B caution zone of eqs. B.1 and B.2 for the exposure time, and where k·a_w falls."""
    rows = {f"eq. {eq}": {"lower (m/s²)": lo, "upper (m/s²)": hi, "k·a_w (m/s²)": health.aw_m_s2,
                          "assessment": health.status(eq)} for eq, (lo, hi) in health.bounds_m_s2.items()}  # fmt: skip
    return pd.DataFrame(rows).T.rename_axis(
        f"{health.exposure_h:g} h"
    )  # short: the header is one column wide


def render() -> None:
    st.title(TITLE)
    picked = state.select_store_recording()
    if picked is None:
        return
    store, name, rec = picked
    names = ["(none)", *rec.channel_names]
    c1, c2, c3, c4, c5 = st.columns(5)
    chosen = {}
    for col, axis in zip((c1, c2, c3), ("X", "Y", "Z"), strict=True):
        default = next((c.name for c in rec.channels if c.axis == axis), "(none)")
        pick = col.selectbox(f"{axis} axis channel", names, index=names.index(default), key=f"comfort_{axis}")
        if pick != "(none)":
            chosen[axis] = pick
    posture = c4.radio("Posture", ["seated", "standing"], horizontal=True, key="comfort_posture")
    exposure_h = c5.number_input("Daily exposure (h)", min_value=0.1, max_value=24.0, value=8.0, step=0.5,
                                 key="comfort_exposure")  # fmt: skip
    t0, t1 = state.selected_window(store, name, rec.duration_s)
    if not chosen:
        st.info("Pick at least one channel for an axis.")
        return
    from toolkit.comfort import is_seat_label, seat_declared_over

    labelled = all(is_seat_label(rec.channel(c).name, rec.channel(c).description) for c in chosen.values())
    seat = st.checkbox(
        "These channels are at a person's seat (or standing floor)",
        value=labelled,
        key="comfort_seat",
        help="Only then are A(8) and the daily VDV an exposure and the ISO 2631-1 Annex B caution zone "
        "assessed; ticked when every channel names a seat",
    )
    with state.shown_errors("comfort"):
        res, _, notes = _evaluate(store, cache.mtime(store), name, tuple(chosen.items()), t0, t1, posture,
                                           float(exposure_h), 1.0, bool(seat))  # fmt: skip
        st.caption(
            f"{res.duration_s:g} s at {res.fs:g} Hz from {t0:.3f} s (the window of the Recordings page); "
            "weightings Wd (x, y) and Wk (z), clause 8.2; the filter starts settled. "
            f"Measurement point: **{res.location}**."
        )
        m1, m2, m3 = st.columns(3)
        m1.metric(
            "a_v (vector sum)", f"{res.av_m_s2:.3g} m/s²", help="ISO 2631-1 clause 6.5, k from clause 8.2"
        )
        m2.metric(
            f"A(8) for {res.exposure_h:g} h",
            f"{res.a8_m_s2:.3g} m/s²",
            help="2002/44/EC: 1.4 a_wx, 1.4 a_wy, a_wz",
        )
        m3.metric("daily VDV", f"{res.vdv_daily_m_s175:.3g} m/s^1.75")
        st.write(
            f"**Comfort** (Annex C): {' / '.join(res.comfort)}. **A(8)**: {res.a8_status} (axis "
            f"{res.a8_axis}). **VDV**: {res.vdv_status} (axis {res.vdv_daily_axis})."
        )
        st.write(res.health_text + ".")
        if res.health is not None:
            st.dataframe(zone_table(res.health), width="stretch")
        st.dataframe(axis_table(res), width="stretch")
        meta = next((r.get("metadata") or {} for r in cache.list_recordings(store) if r["name"] == name), {})
        declared = seat and not labelled and seat_declared_over(meta.get("point"), "The seat box")
        for w in [*notes, *([declared] if declared else []), *res.warnings]:
            st.warning(w)
        args = (
            store,
            cache.mtime(store),
            name,
            tuple(chosen.items()),
            t0,
            t1,
            posture,
            float(exposure_h),
            1.0,
            bool(seat),
        )
        exposure, running_fig, weightings = _figures(*args)
        st.plotly_chart(exposure, width="stretch", key="comfort_exposure_fig")
        st.plotly_chart(running_fig, width="stretch", key="comfort_running")
        with st.expander("The weightings at this sample rate"):
            st.plotly_chart(weightings, width="stretch", key="comfort_weightings")
