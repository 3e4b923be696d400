"""Spectra page: FFT amplitude, Welch PSD with confidence band, spectrogram and band RMS of one channel."""

from __future__ import annotations

import numpy as np
import pandas as pd
import streamlit as st

from dashboard import figures, state
from harvib.base.errors import HarvibError
from toolkit import spectra
from toolkit.signals import condition

TITLE = "Spectra"
WINDOWS = ["hann", "hamming", "blackman", "flattop", "boxcar"]


def parse_bands(text: str) -> list[tuple[float, float]]:
    """``"0-2, 2-5, 5-20"`` -> [(0, 2), (2, 5), (5, 20)] (Hz); a malformed band names itself."""
    bands = []
    for part in text.replace(";", ",").split(","):
        part = part.strip()
        if not part:
            continue
        lo, sep, hi = part.partition("-")
        try:
            if not sep:
                raise ValueError
            bands.append((float(lo), float(hi)))
        except ValueError:
            raise HarvibError(f"band {part!r}: expected LOW-HIGH in Hz, e.g. 2-5") from None
    if not bands:
        raise HarvibError("bands: expected at least one LOW-HIGH band in Hz, e.g. 0-2, 2-5")
    return bands


@st.cache_data(show_spinner=False, max_entries=32)
def _segment(store: str, mtime: float, name: str, channel: str, start_s: float, end_s: float) -> np.ndarray:
    rec = state.read_recording(store, name)
    seg, _ = condition(rec.channel(channel).data, rec.fs, start_s=start_s, end_s=end_s)
    return seg


@st.cache_data(show_spinner=False, max_entries=32)
def _welch(x: np.ndarray, fs: float, resolution_hz: float, window: str, overlap: float, confidence: float,
           unit: str) -> pd.DataFrame:
    return spectra.welch_psd(x, fs, resolution_hz=resolution_hz, window=window, overlap=overlap,
                             confidence=confidence, unit=unit)


@st.cache_data(show_spinner=False, max_entries=16)
def _spectrogram(x: np.ndarray, fs: float, resolution_hz: float, window: str, overlap: float) -> pd.DataFrame:
    return spectra.spectrogram(x, fs, resolution_hz=resolution_hz, window=window, overlap=overlap)


def render() -> None:
    st.title(TITLE)
    picked = state.select_store_recording_channel()
    if picked is None:
        return
    store, name, rec, channel = picked
    ch = rec.channel(channel)
    t0, t1 = state.selected_window(store, name, rec.duration_s)
    use_window = st.checkbox(f"Only the window chosen on the Recordings page ({t0:.2f}–{t1:.2f} s)", value=True,
                             key="spectra_use_window")
    if not use_window:
        t0, t1 = 0.0, rec.duration_s
    nyq = rec.fs / 2
    c1, c2, c3, c4, c5 = st.columns(5)
    window = c1.selectbox("Window", WINDOWS, key="spectra_window")
    resolution = c2.number_input("Resolution (Hz)", min_value=0.001, value=min(0.5, nyq / 4), step=0.1,
                                 format="%.3f", key="spectra_resolution")
    overlap = c3.slider("Overlap", 0.0, 0.9, 0.5, 0.05, key="spectra_overlap")
    confidence = c4.slider("Confidence", 0.5, 0.99, 0.95, 0.01, key="spectra_confidence")
    fmax = c5.number_input("Show up to (Hz)", min_value=0.1, max_value=float(nyq), value=float(min(nyq, 50.0)),
                           key="spectra_fmax")

    with state.shown_errors("spectra"):
        x = _segment(store, state._mtime(store), name, channel, t0, min(t1, rec.duration_s))
        st.caption(f"{channel} [{ch.unit}], {x.size} samples at {rec.fs:g} Hz from {t0:.3f} s to {t1:.3f} s")
        tab_psd, tab_fft, tab_sg, tab_bands = st.tabs(["Welch PSD", "FFT amplitude", "Spectrogram", "Band RMS"])
        with tab_psd, state.shown_errors("Welch PSD"):
            psd = _welch(x, rec.fs, resolution, window, overlap, confidence, ch.unit)
            st.plotly_chart(figures.psd_figure(psd, unit=ch.unit, fmax_hz=fmax), width="stretch", key="spectra_psd")
            a = psd.attrs
            st.caption(f"{a['n_segments']} segments of {a['nperseg']} samples, {a['resolution_hz']:.4g} Hz bins, "
                       f"ENBW {a['enbw_hz']:.4g} Hz, {a['dof']:.1f} degrees of freedom, "
                       f"{a['confidence']:.0%} chi-square band.")
            st.download_button("Download PSD (CSV)", psd.to_csv().encode(), file_name=f"{name}_{channel}_psd.csv",
                               mime="text/csv", key="spectra_psd_csv")
        with tab_fft, state.shown_errors("FFT amplitude"):
            amp = spectra.amplitude_spectrum(x, rec.fs, window=window, unit=ch.unit)
            st.plotly_chart(figures.amplitude_figure(amp, unit=ch.unit, fmax_hz=fmax), width="stretch",
                            key="spectra_fft")
        with tab_sg, state.shown_errors("spectrogram"):
            sg_res = st.number_input("Spectrogram resolution (Hz)", min_value=0.01, value=max(resolution, 0.5),
                                     step=0.1, key="spectra_sg_resolution")
            sg = _spectrogram(x, rec.fs, sg_res, window, overlap)
            st.plotly_chart(figures.spectrogram_figure(sg, fmax_hz=fmax), width="stretch", key="spectra_sg")
        with tab_bands, state.shown_errors("band RMS"):
            text = st.text_input("Bands (Hz)", value="0.5-2, 2-5, 5-10, 10-20, 20-50", key="spectra_bands")
            bands = spectra.band_rms(x, rec.fs, parse_bands(text), window=window)
            st.plotly_chart(figures.band_rms_figure(bands, unit=ch.unit), width="stretch", key="spectra_bands_fig")
            st.dataframe(bands, width="stretch")
            third = spectra.third_octave_rms(x, rec.fs, fmax_hz=fmax, window=window)
            st.plotly_chart(figures.band_rms_figure(third, unit=ch.unit, title="1/3-octave RMS (IEC 61260-1)"),
                            width="stretch", key="spectra_third")
