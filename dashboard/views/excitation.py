"""Excitation fitting page: fit K sines to a channel, see fit and residual, uncertainties, save as a source."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd
import streamlit as st

from dashboard import figures, safety, sidebar, state
from harvib.base.errors import HarvibError
from toolkit.labels import labelled
from toolkit.quality import mains_terms, without_mains
from toolkit.sines import fit_sines, save_fit_as_source, source_toml
from toolkit.timeseries import Signal

TITLE = "Excitation fitting"
FIT_KEY = "excitation_fit"


def component_table(fit, unit: str = "") -> pd.DataFrame:
    """The fit's components with their standard errors and resolvability, one row per sine, headers with units."""
    table = labelled(fit.table, unit)
    table.index = pd.RangeIndex(1, len(table) + 1, name="sine")
    table["mains?"] = [f"MAINS {m[0]:g} Hz ×{m[1]}" if m else "" for m in mains_terms(fit)]
    return table


def render() -> None:
    st.title(TITLE)
    picked = state.select_store_recording_channel()
    if picked is None:
        return
    store, name, rec, channel = picked
    ch = rec.channel(channel)
    t0, t1 = state.selected_window(store, name, rec.duration_s)
    nyq = rec.fs / 2
    c1, c2, c3 = st.columns(3)
    n_sines = c1.number_input(
        "Number of sines (0 = as many as stand out of the noise)",
        min_value=0,
        max_value=12,
        value=0,
        step=1,
        key="excitation_n",
    )
    fmin = c2.number_input(
        "Lowest frequency (Hz)", min_value=0.0, max_value=float(nyq), value=0.0, key="excitation_fmin"
    )
    fmax = c3.number_input(
        "Highest frequency (Hz)",
        min_value=0.0,
        max_value=float(nyq),
        value=float(min(nyq, 50.0)),
        key="excitation_fmax",
    )
    st.caption(
        safety.plain(
            f"Fitting {channel} [{ch.unit}] over {t0:.3f}–{t1:.3f} s (the Recordings page window), "
            f"{rec.fs:g} Hz. A record of T = {t1 - t0:.3g} s cannot identify frequencies below about "
            f"1/T = {1 / max(t1 - t0, 1e-9):.3g} Hz: such terms are flagged as not resolvable."
        )
    )
    if st.button("Fit sines", type="primary", key="excitation_run"):
        with st.spinner("Fitting…"), state.shown_errors("fit"):
            # the window keeps its time origin: the fit's phases refer to its first sample (phase_reference_s)
            sig = Signal.from_channel(ch, fs_hz=rec.fs, recording=name).window(t0, t1)
            fit = fit_sines(sig, n_sines=int(n_sines) or None, fmin_hz=fmin or None, fmax_hz=fmax or None)
            st.session_state[FIT_KEY] = {
                "fit": fit,
                "x": sig.data,
                "label": f"{name}:{channel}",
                "unit": ch.unit,
                "t0": sig.t0_s,
            }
    done = st.session_state.get(FIT_KEY)
    if not done:
        st.info("Choose the channel and the frequency range, then press Fit sines.")
        return
    fit, x, unit = done["fit"], done["x"], done["unit"]
    st.subheader(safety.plain(f"Fit of {done['label']}: {len(fit.components)} sine(s)"))
    m1, m2, m3 = st.columns(3)
    m1.metric("Residual RMS", f"{fit.residual_rms:.4g} {safety.plain(unit)}")
    m2.metric("Offset", f"{fit.offset:.4g} {safety.plain(unit)}")
    m3.metric("Resolvable terms", f"{sum(c.resolvable for c in fit.components)} of {len(fit.components)}")
    t = np.arange(x.size) / fit.fs
    st.plotly_chart(
        figures.sine_fit_figure(done["t0"] + t, x, fit.evaluate(t), unit=unit),
        width="stretch",
        key="excitation_fig",
    )
    st.dataframe(component_table(fit, unit), width="stretch")
    for w in fit.warnings:
        st.warning(w)
    for c in fit.components:
        if not c.resolvable:
            st.warning(f"{c.frequency_hz:.4g} Hz: not resolvable from a {fit.duration_s:.3g} s record.")
    mains = [c for c, m in zip(fit.components, mains_terms(fit), strict=True) if m]
    for c in mains:
        st.error(
            f"{c.frequency_hz:.5g} Hz ({c.amplitude:.3g} {unit}) sits at a mains frequency: usually hum from a "
            "ground loop, not a machine source (docs/quality.md). It is not saved unless you accept it below."
        )
    _save_controls(fit, unit, bool(mains))


def _save_controls(fit, unit: str, has_mains: bool = False) -> None:
    st.subheader("Save the fit as an internal source of a model file")
    if has_mains and not st.checkbox(
        "Accept the terms at a mains frequency as machine sources", value=False, key="excitation_accept_mains"
    ):
        fit = without_mains(fit)
        if not fit.components:
            st.warning("Every fitted term sits at a mains frequency: nothing to save.")
            return
    model = sidebar.model()
    if model is None:
        return
    c1, c2, c3, c4 = st.columns(4)
    body = c1.selectbox("Body", [b.name for b in model.bodies], key="excitation_body")
    source_name = c2.text_input("Source name", value="F_fit", key="excitation_source_name")
    force_per_unit = c3.number_input(
        f"Force per {unit or 'unit'} (N)",
        min_value=0.0,
        value=1.0,
        key="excitation_force_per_unit",
        help="1 uses the fitted amplitude as the force (the paper's choice); "
        "a body mass in kg turns an acceleration fit into an inertial force.",
    )
    resolvable_only = c4.checkbox("Resolvable terms only", value=True, key="excitation_resolvable_only")
    with state.shown_errors("source"):
        text = source_toml(
            fit,
            body=body,
            name=source_name,
            force_per_unit=float(force_per_unit),
            resolvable_only=resolvable_only,
        )
        st.code(text, language="toml")
        st.download_button(
            "Download model file with this source",
            (model.text.rstrip("\n") + "\n" + text).encode(),
            file_name=f"{Path(model.source_path).stem}_{source_name}.toml",
            mime="application/toml",
            key="excitation_download",
        )
    folder = safety.session_folder(st.session_state)  # private (mkdtemp), not a predictable /tmp name
    default_out = str(folder / safety.safe_name(f"{Path(model.source_path).stem}_{source_name}.toml"))
    out = st.text_input(
        "Write model file to",
        value=default_out,
        key="excitation_out",
        help="A path under the dashboard's root folder, or in this session's temporary folder.",
    )
    try:
        out_path = safety.resolve_store(out, also_allowed=()) if not _in(out, folder) else out
    except HarvibError as exc:
        st.error(safety.plain(exc))
        return
    exists = os.path.lexists(out_path)
    overwrite = exists and st.checkbox(
        safety.plain(f"{out_path} exists: overwrite it"), key="excitation_overwrite"
    )
    if st.button("Save model file", key="excitation_save", disabled=exists and not overwrite):
        with state.shown_errors("save"):
            if not os.path.exists(model.source_path):
                raise ValueError(
                    f"{model.source_path}: the model was uploaded; download it instead, or give a path"
                )
            path = save_fit_as_source(
                fit,
                model.source_path,
                body=body,
                name=source_name,
                out_path=out_path,
                force_per_unit=float(force_per_unit),
                resolvable_only=resolvable_only,
            )
            st.success(safety.plain(f"Wrote {path} (checked: it loads as a model)."))


def _in(path: str, folder: Path) -> bool:
    real, top = os.path.realpath(path), os.path.realpath(folder)
    return os.path.commonpath([real, top]) == top
