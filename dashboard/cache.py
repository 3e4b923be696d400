"""The dashboard's expensive work, cached by its inputs and bounded in memory.

Keys are what the result depends on, never a big array: a store read is keyed by the store's path
and modification time (``state.read_recording``), a statistic or spectrum by that plus recording,
channel, window (s) and settings, a simulation by the model's hash (file text + overrides) and its
settings, a comparison (views.model) by the simulation's key and the measured side's key. Arguments whose name
starts with ``_`` are not hashed by Streamlit (a ``Model``, a ``SimulationResult``): their key
stands next to them. ``max_entries`` bounds every cache (least recently used entries go first).
"""

from __future__ import annotations

import numpy as np
import streamlit as st

from dashboard import state


def mtime(store: str) -> int:
    """The store file's modification time (ns): part of every key of data read from it."""
    return state._mtime(store)


# ------------------------------------------------------------------------------------- measured side
@st.cache_data(show_spinner=False, max_entries=64)
def window_stats(
    store: str,
    mtime_ns: int,
    name: str,
    channel: str,
    start_s: float,
    end_s: float,
    detrend: str | None,
    highpass_hz: float | None,
) -> dict:
    """``toolkit.signals.time_stats`` of one channel over a window, as a dict with the unit."""
    from toolkit.signals import time_stats

    rec = state.read_recording(store, name)
    ch = rec.channel(channel)
    s = time_stats(
        ch.data, rec.fs, start_s=start_s, end_s=end_s, detrend=detrend, highpass_hz=highpass_hz, unit=ch.unit
    )
    return s.to_dict()


@st.cache_data(show_spinner=False, max_entries=32)
def overview(store: str, mtime_ns: int, name: str, channel: str) -> tuple[np.ndarray, np.ndarray]:
    """The whole-record plot of a channel, (t, x) min/max-decimated (``dashboard.figures.decimate``): a rerun
    for a new window redraws it without another pass over an hour of samples."""
    from dashboard.figures import decimate

    rec = state.read_recording(store, name)
    return decimate(rec.channel(channel).data, rec.fs)


@st.cache_resource(show_spinner=False, max_entries=32)
def segment(store: str, mtime_ns: int, name: str, channel: str, start_s: float, end_s: float) -> np.ndarray:
    """The window ``start_s``..``end_s`` of a channel (``toolkit.signals.condition``), read-only and shared:
    a view of the cached recording when it is at least half of it, else a copy (a short window must not keep
    a whole hour alive). Not ``st.cache_data``: that pickles the result and copies it back on every hit,
    0.4 s for the whole of a 10 kHz hour (36 M samples) on each rerun of the Spectra page."""
    from toolkit.signals import condition

    rec = state.read_recording(store, name)
    data = rec.channel(channel).data
    seg, _ = condition(data, rec.fs, start_s=start_s, end_s=end_s)
    seg = seg.view() if np.shares_memory(seg, data) and 2 * seg.size >= data.size else seg.copy()
    seg.flags.writeable = False
    return seg


def _seg(key: tuple) -> tuple[np.ndarray, float]:
    store, mtime_ns, name, channel, start_s, end_s = key
    return segment(store, mtime_ns, name, channel, start_s, end_s), state.read_recording(store, name).fs


@st.cache_data(show_spinner=False, max_entries=32)
def welch(key: tuple, resolution_hz: float, window: str, overlap: float, confidence: float, unit: str):
    """Welch PSD of the segment ``key`` = (store, mtime, recording, channel, start_s, end_s)."""
    from toolkit import spectra

    x, fs = _seg(key)
    return spectra.welch_psd(
        x, fs, resolution_hz=resolution_hz, window=window, overlap=overlap, confidence=confidence, unit=unit
    )


@st.cache_data(show_spinner=False, max_entries=32)
def amplitude(key: tuple, window: str, unit: str):
    """FFT amplitude spectrum of the segment ``key``."""
    from toolkit import spectra

    x, fs = _seg(key)
    return spectra.amplitude_spectrum(x, fs, window=window, unit=unit)


@st.cache_data(show_spinner=False, max_entries=16)
def spectrogram(key: tuple, resolution_hz: float, window: str, overlap: float):
    """Spectrogram of the segment ``key``."""
    from toolkit import spectra

    x, fs = _seg(key)
    return spectra.spectrogram(x, fs, resolution_hz=resolution_hz, window=window, overlap=overlap)


@st.cache_data(show_spinner=False, max_entries=32)
def band_rms(key: tuple, bands: tuple, window: str):
    """RMS per band of the segment ``key`` (bands as ((low_hz, high_hz), ...))."""
    from toolkit import spectra

    x, fs = _seg(key)
    return spectra.band_rms(x, fs, list(bands), window=window)


@st.cache_data(show_spinner=False, max_entries=32)
def third_octave(key: tuple, fmax_hz: float, window: str):
    """RMS per 1/3-octave band of the segment ``key`` up to ``fmax_hz``."""
    from toolkit import spectra

    x, fs = _seg(key)
    return spectra.third_octave_rms(x, fs, fmax_hz=fmax_hz, window=window)


# ------------------------------------------------------------------------------------- model side
@st.cache_resource(show_spinner=False, max_entries=8)
def modal(model_sha256: str, _model):
    """``toolkit.modes.modal_analysis`` of the model with this hash."""
    from toolkit.modes import modal_analysis

    return modal_analysis(_model)


def simulation_key(model, excitation, *, duration_s: float, fs: float, seed: int, internal: bool) -> tuple:
    """What a simulation depends on: model hash and settings (hashable)."""
    exc = tuple(sorted((k, str(v)) for k, v in excitation.to_dict().items()))
    return (model.sha256, exc, float(duration_s), float(fs), int(seed), bool(internal))


@st.cache_resource(show_spinner=False, max_entries=4)
def simulation(key: tuple, _model, _excitation):
    """``toolkit.simulate.simulate`` for :func:`simulation_key` ``key`` (shared, read-only result)."""
    from toolkit.simulate import simulate

    _, _, duration_s, fs, seed, internal = key
    return simulate(_model, _excitation, duration_s=duration_s, fs=fs, seed=seed, internal_sources=internal)


def result_key(result) -> tuple:
    """The cache key of a simulation result (model hash and settings)."""
    s = result.settings()
    exc = tuple(sorted((k, str(v)) for k, v in s["excitation"].items()))
    return (
        s["model_sha256"],
        exc,
        float(s["duration"]),
        float(s["fs"]),
        s["seed"],
        bool(s["internal_sources"]),
    )


@st.cache_resource(show_spinner=False, max_entries=8)
def model_comparison(
    sim_key: tuple,
    measured_key: tuple,
    targets_key: tuple,
    tolerance: float,
    name: str,
    _result,
    _signals,
    _targets,
):
    """``toolkit.compare_workflow.compare_with_model`` for (simulation, measured windows, targets, tolerance)."""
    import warnings

    from toolkit.compare_workflow import compare_with_model
    from toolkit.validation import ValidationSpec

    with warnings.catch_warnings():
        warnings.simplefilter(
            "ignore"
        )  # a short record clamps the resolution; the figures state what was used
        return compare_with_model(
            _signals,
            _targets,
            simulation=_result,
            spec=ValidationSpec(rms_error_max_percent=float(tolerance)),
            measured_label=lambda s: f"measured {name}:{s.name}",
            simulated_label=lambda t: f"simulated {t.value}",
        )
