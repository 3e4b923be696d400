"""Spectra page: FFT amplitude, Welch PSD with confidence band, spectrogram and band RMS of one channel."""

from __future__ import annotations

import streamlit as st

from dashboard import cache, choices, figures, state
from dashboard.safety import plain
from harvib.base.errors import HarvibError
from toolkit.labels import labelled
from toolkit.spectra import spectral_peaks

TITLE = "Spectra"
WINDOWS = ["hann", "hamming", "blackman", "flattop", "boxcar"]
VIEWS = ["Welch PSD", "FFT amplitude", "Spectrogram", "Band RMS"]
VIEW_KEY = "spectra_view"
N_PEAKS = 5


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


def render() -> None:
    st.title(TITLE)
    picked = state.select_store_recording_channel(samples=False)  # the window's samples: cache.segment
    if picked is None:
        return
    store, name, rec, channel = picked
    ch = rec.channel(channel)
    t0, t1 = state.selected_window(store, name, rec.duration_s)
    use_window = choices.kept(
        st.checkbox,
        f"Only the window chosen on the Recordings page ({t0:.2f}–{t1:.2f} s)",
        key="spectra_use_window",
        default=True,
    )
    if not use_window:
        t0, t1 = 0.0, rec.duration_s
    nyq = rec.fs / 2
    c1, c2, c3, c4, c5 = st.columns(5)
    window = choices.kept(c1.selectbox, "Window", key="spectra_window", default="hann", options=WINDOWS)
    resolution = choices.kept(
        c2.number_input,
        "Resolution (Hz)",
        key="spectra_resolution",
        default=min(0.5, nyq / 4),
        lo=0.001,
        min_value=0.001,
        step=0.1,
        format="%.3f",
    )
    overlap = choices.kept(c3.slider, "Overlap (-)", 0.0, 0.9, key="spectra_overlap", default=0.5, step=0.05)
    confidence = choices.kept(
        c4.slider, "Confidence (-)", 0.5, 0.99, key="spectra_confidence", default=0.95, step=0.01
    )
    fmax = choices.kept(
        c5.number_input,
        "Show up to (Hz)",
        key="spectra_fmax",
        default=float(min(nyq, 50.0)),
        lo=0.1,
        hi=float(nyq),
        min_value=0.1,
        max_value=float(nyq),
    )

    with state.shown_errors("spectra"):
        key = (store, cache.mtime(store), name, channel, float(t0), float(min(t1, rec.duration_s)))
        x = cache.segment(*key)
        st.caption(
            plain(
                f"{channel} [{ch.unit or '-'}], {x.size} samples at {rec.fs:g} Hz from {t0:.3f} s to "
                f"{t1:.3f} s"
            )
        )
        # One view at a time: only what is looked at is computed and sent to the browser.
        choices.restore(VIEW_KEY, VIEWS, VIEWS[0])
        view = st.radio("Show", VIEWS, horizontal=True, key=VIEW_KEY, label_visibility="collapsed")
        choices.remember(VIEW_KEY, VIEWS)
        if view == "Welch PSD":
            _psd_view(key, name, channel, ch.unit, resolution, window, overlap, confidence, fmax)
        elif view == "FFT amplitude":
            with state.shown_errors("FFT amplitude"):
                amp = cache.amplitude(key, window, ch.unit)
                st.plotly_chart(
                    figures.amplitude_figure(amp, unit=ch.unit, fmax_hz=fmax),
                    width="stretch",
                    key="spectra_fft",
                )
                _peaks_table(amp[amp.index <= fmax], ch.unit, "amplitude")
        elif view == "Spectrogram":
            with state.shown_errors("spectrogram"):
                sg_res = choices.kept(
                    st.number_input,
                    "Spectrogram resolution (Hz)",
                    key="spectra_sg_resolution",
                    default=max(resolution, 0.5),
                    lo=0.01,
                    min_value=0.01,
                    step=0.1,
                )
                sg = cache.spectrogram(key, sg_res, window, overlap)
                st.plotly_chart(
                    figures.spectrogram_figure(sg, fmax_hz=fmax, unit=ch.unit),
                    width="stretch",
                    key="spectra_sg",
                )
        else:
            with state.shown_errors("band RMS"):
                text = choices.kept(
                    st.text_input, "Bands (Hz)", key="spectra_bands", default="0.5-2, 2-5, 5-10, 10-20, 20-50"
                )
                bands = cache.band_rms(key, tuple(parse_bands(text)), window)
                st.plotly_chart(
                    figures.band_rms_figure(bands, unit=ch.unit), width="stretch", key="spectra_bands_fig"
                )
                st.dataframe(labelled(bands, ch.unit), width="stretch")
                third = cache.third_octave(key, float(fmax), window)
                st.plotly_chart(
                    figures.band_rms_figure(third, unit=ch.unit, title="1/3-octave RMS (IEC 61260-1)"),
                    width="stretch",
                    key="spectra_third",
                )
                st.dataframe(labelled(third, ch.unit), width="stretch")


def _psd_view(key, name, channel, unit, resolution, window, overlap, confidence, fmax) -> None:
    with state.shown_errors("Welch PSD"):
        psd = cache.welch(key, resolution, window, overlap, confidence, unit)
        st.plotly_chart(figures.psd_figure(psd, unit=unit, fmax_hz=fmax), width="stretch", key="spectra_psd")
        a = psd.attrs
        st.caption(
            f"{a['n_segments']} segments of {a['nperseg']} samples, {a['resolution_hz']:.4g} Hz bins, "
            f"ENBW {a['enbw_hz']:.4g} Hz, {a['dof']:.1f} degrees of freedom, "
            f"{a['confidence']:.0%} chi-square band."
        )
        _peaks_table(psd["psd"][psd.index <= fmax], unit, "PSD")
        st.download_button(
            "Download PSD (CSV)",
            labelled(psd, unit).to_csv().encode(),
            file_name=f"{name}_{channel}_psd.csv",
            mime="text/csv",
            key="spectra_psd_csv",
        )


def _peaks_table(spec, unit: str, what: str) -> None:
    """The strongest peaks, one row per peak (toolkit.spectra.spectral_peaks)."""
    peaks = spectral_peaks(spec, n=N_PEAKS)
    st.markdown(
        f"**Strongest {what} peaks up to the shown frequency** (local maxima; maxima within "
        f"{peaks.attrs['merge_bins']} bins are one peak)"
    )
    st.dataframe(labelled(peaks.drop(columns="bin"), unit), width="stretch")
