"""The dashboard's expensive work, cached by its inputs and bounded in memory.

Keys are what the result depends on, never a big array: a store read is keyed by the store's path
and modification time (``read_recording``), a statistic or spectrum by that plus recording,
channel, window (s) and settings, a simulation by the model's hash (file text + overrides) and its
settings, a comparison (views.model) by the simulation's key and the measured side's key. Arguments whose name
starts with ``_`` are not hashed by Streamlit (a ``Model``, a ``SimulationResult``): their key
stands next to them. ``max_entries`` bounds every cache (least recently used entries go first).
"""

from __future__ import annotations

import os

import numpy as np
import streamlit as st

from ingest.store.overview import OVERVIEW_MIN_SAMPLES as LONG_RECORD_SAMPLES


def mtime(store: str) -> int:
    """The store file's (or model file's) modification time (ns): part of every key of data read from it;
    -1 when it cannot be read."""
    try:
        return os.stat(store).st_mtime_ns
    except OSError:
        return -1


# ------------------------------------------------------------------------------------- store and model reads
@st.cache_data(show_spinner=False, max_entries=16)
def _list_recordings(path: str, mtime_ns: int) -> list[dict]:
    import ingest

    return [info.to_json() for info in ingest.Store(path, create=False).list_recordings()]


def list_recordings(path: str) -> list[dict]:
    """Recordings of a store as the ``harvib list --json`` rows (cached until the file changes)."""
    return _list_recordings(path, mtime(path))


list_recordings.clear = _list_recordings.clear  # type: ignore[attr-defined]


@st.cache_resource(show_spinner=False, max_entries=8)
def _read_recording(path: str, name: str, mtime_ns: int):
    import ingest

    return ingest.Store(path, create=False).read_recording(name)


def read_recording(path: str, name: str):
    """A stored ``Recording`` (shared, read-only arrays; cached until the store file changes)."""
    return _read_recording(path, name, mtime(path))


@st.cache_data(show_spinner=False, max_entries=32)
def _recording_header(path: str, name: str, mtime_ns: int):
    import ingest

    return ingest.Store(path, create=False).recording_header(name)


def recording_header(path: str, name: str):
    """A stored recording without its samples (``ingest.RecordingHeader``; cached until the store file changes)."""
    return _recording_header(path, name, mtime(path))


@st.cache_resource(show_spinner=False, max_entries=32)
def _overviews(path: str, name: str, mtime_ns: int) -> dict:
    import ingest

    return ingest.Store(path, create=False).overview(name)


def stored_overview(path: str, name: str, channel: str):
    """The overview stored with a long channel (``ingest.store.overview.ChannelOverview``), else None."""
    return _overviews(path, name, mtime(path)).get(channel)


@st.cache_data(show_spinner=False, max_entries=16)
def _list_runs(path: str, kind: str, mtime_ns: int) -> list[str]:
    import ingest

    return ingest.Store(path, create=False).list_runs(kind)


def list_runs(path: str, kind: str) -> list[str]:
    """Names of stored simulation/optimisation runs."""
    return _list_runs(path, kind, mtime(path))


@st.cache_resource(show_spinner=False, max_entries=8)
def _model_file(path: str, mtime_ns: int):
    from toolkit.model import load_model

    return load_model(path)


def model_file(path: str):
    """``toolkit.model.load_model`` of a model file (cached until the file changes)."""
    return _model_file(path, mtime(path))


# ------------------------------------------------------------------------------------- FRF and test plan pages
@st.cache_data(show_spinner=False, max_entries=16)
def frfs(
    store: str,
    mtime: float,
    name: str,
    input_ch: str,
    outputs: tuple[str, ...],
    resolution_hz: float,
    confidence: float,
    t0: float,
    t1: float,
):
    """``toolkit.transfer.frf`` (measured H1/H2) from ``input_ch`` to each of ``outputs`` over a window."""
    from toolkit.signals import window_slice
    from toolkit.transfer import frf

    rec = read_recording(store, name)
    sl = window_slice(rec.n_samples, rec.fs, t0, min(t1, rec.duration_s))
    x = rec.channel(input_ch)
    return [frf(x.data[sl], rec.channel(o).data[sl], rec.fs, resolution_hz=resolution_hz, confidence=confidence,
                input_name=x.name, output_name=o, input_unit=x.unit, output_unit=rec.channel(o).unit)
            for o in outputs]  # fmt: skip


@st.cache_data(show_spinner=False, max_entries=16)
def hum_lines_hz(
    store: str, mtime: float, name: str, channels: tuple[str, ...], t0: float, t1: float
) -> list[float]:
    """``toolkit.quality.hum_frequencies_hz``: the mains lines the quality screen finds on ``channels`` over a
    window (what the FRF page's peaks and modes leave out)."""
    import dataclasses

    from toolkit.quality import hum_frequencies_hz
    from toolkit.signals import window_slice

    rec = read_recording(store, name)
    sl = window_slice(rec.n_samples, rec.fs, t0, min(t1, rec.duration_s))
    return hum_frequencies_hz([dataclasses.replace(rec.channel(c), data=rec.channel(c).data[sl]) for c in channels],
                              rec.fs)  # fmt: skip


@st.cache_data(show_spinner="Fisher information of every sensor set…", max_entries=8)
def test_plan(
    model_text: str,
    source: str,
    params: tuple[str, ...],
    candidates: tuple[str, ...],
    sensors: int,
    settings: tuple,
    target: float,
):
    """``toolkit.plan.plan`` of the model file's text (the Test plan page)."""
    from toolkit.model import load_model_text
    from toolkit.plan import PlanSettings, plan

    model = load_model_text(model_text, source=source)
    duration, runs, speed, road_class, noise, fs = settings
    ps = PlanSettings(
        duration_s=duration, runs=runs, speed_m_s=speed, road_class=road_class, noise_rms_m_s2=noise, fs=fs
    )
    return plan(
        model,
        [model.parameters[p].range for p in params],
        candidates=list(candidates),
        sensors=sensors,
        settings=ps,
        target=target,
    )


@st.cache_data(show_spinner="Power of the validation verdict at the chosen sensors…", max_entries=8)
def plan_power(
    model_text: str, source: str, points: tuple[str, ...], params: tuple[str, ...], settings: tuple
) -> str:
    """``toolkit.plan_power.set_power(...).words()``: the verdict's power at the chosen sensors."""
    from toolkit.model import load_model_text
    from toolkit.plan_power import set_power

    duration, _, speed, road_class, _, fs = settings
    return set_power(
        load_model_text(model_text, source=source),
        points,
        params,
        duration_s=duration,
        fs=fs,
        speed_m_s=speed,
        road_class=road_class,
    ).words()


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
    """``toolkit.signals.time_stats`` of one channel over a window, as a dict with the unit. Without a
    high-pass (which filters the whole record first) only the window's samples are read, and the whole
    record's statistics come from its stored moments when it has them (``ingest.store.overview``): the same
    numbers, bit for bit (tests/dashboard/test_long_records.py)."""
    from toolkit import signals

    hdr = recording_header(store, name)
    ch = hdr.channel(channel)
    if highpass_hz:
        rec = read_recording(store, name)
        return signals.time_stats(
            rec.channel(channel).data, rec.fs, start_s=start_s, end_s=end_s, detrend=detrend,
            highpass_hz=highpass_hz, unit=ch.unit,
        ).to_dict()  # fmt: skip
    sl = signals.window_slice(hdr.n_samples, hdr.fs, start_s, end_s)
    ov = stored_overview(store, name, ch.name)
    whole = (sl.start, sl.stop) == (0, hdr.n_samples)
    if whole and detrend is None and ov is not None and _finite(ov.moments):
        return signals.moments_stats(ov.moments, hdr.fs, unit=ch.unit).to_dict()
    seg, _ = signals.as_signal(segment(store, mtime_ns, name, ch.name, start_s, end_s), hdr.fs)
    return signals.segment_stats(
        signals.detrend(seg, detrend), hdr.fs, first_index=sl.start, unit=ch.unit, detrend=detrend
    ).to_dict()


def _finite(m) -> bool:
    """Moments of finite samples (NaN samples are the toolkit's to refuse, with its message)."""
    return bool(np.isfinite([m.max, m.min, m.mean, m.m2, m.m3, m.m4, m.rms, m.median]).all())


@st.cache_data(show_spinner=False, max_entries=32)
def overview(store: str, mtime_ns: int, name: str, channel: str) -> tuple[np.ndarray, np.ndarray]:
    """The whole-record plot of a channel, (t, x) min/max-decimated (``dashboard.figures.decimate``): the
    overview stored with a long record when it has one (no sample read), else computed from its samples."""
    from dashboard.figures import decimate

    hdr = recording_header(store, name)
    ov = stored_overview(store, name, hdr.channel(channel).name)
    if ov is not None:
        return ov.index / hdr.fs, ov.value
    return decimate(read_recording(store, name).channel(channel).data, hdr.fs)


@st.cache_data(show_spinner=False, max_entries=32)
def window_plot(
    store: str, mtime_ns: int, name: str, channel: str, start_s: float, end_s: float, max_points: int
) -> tuple[np.ndarray, np.ndarray]:
    """(t, x) of a window's plot (``dashboard.figures.decimate`` of the span), from that span's samples only."""
    from dashboard.figures import decimate_part, span_indices

    hdr = recording_header(store, name)
    i0, i1 = span_indices(hdr.n_samples, hdr.fs, (start_s, end_s))
    return decimate_part(samples(store, name, hdr.channel(channel).name, i0, i1), i0, hdr.fs, max_points)


def samples(store: str, name: str, channel: str, start: int, stop: int) -> np.ndarray:
    """Samples ``start:stop`` of a channel: of a long record (``ingest.store.overview.OVERVIEW_MIN_SAMPLES`` a
    channel) less than half of it only these samples, read from the store (a window of an hour does not read
    the hour); else a view of its cached whole recording (read once for every channel and window)."""
    n = recording_header(store, name).n_samples
    if n < LONG_RECORD_SAMPLES or 2 * (stop - start) >= n:
        return read_recording(store, name).channel(channel).data[start:stop]
    import ingest

    return ingest.Store(store, create=False).read_samples(name, channel, start, stop)


@st.cache_resource(show_spinner=False, max_entries=32)
def segment(store: str, mtime_ns: int, name: str, channel: str, start_s: float, end_s: float) -> np.ndarray:
    """The window ``start_s``..``end_s`` of a channel's samples (``toolkit.signals.window_slice``, read by
    :func:`samples`), read-only and shared: a view of the cached recording when at least half of it, else a
    copy or the window read alone (a short window must not keep a whole record alive). Not ``st.cache_data``:
    that pickles the result and copies it back on every hit, 0.4 s for the whole of a 10 kHz hour (36 M
    samples) on each rerun of the Spectra page."""
    from toolkit.signals import window_slice

    hdr = recording_header(store, name)
    sl = window_slice(hdr.n_samples, hdr.fs, start_s, end_s)
    seg = samples(store, name, channel, sl.start, sl.stop)
    seg = seg.copy() if seg.base is not None and 2 * seg.size < hdr.n_samples else seg.view()
    seg.flags.writeable = False
    return seg


def _seg(key: tuple) -> tuple[np.ndarray, float]:
    store, mtime_ns, name, channel, start_s, end_s = key
    return segment(store, mtime_ns, name, channel, start_s, end_s), recording_header(store, name).fs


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
