"""Measured spectra for calibration from stored recordings: channel in m/s^2, point and speed.

Point and speed come from the recording's metadata (``Store.recording_metadata(name)`` with
``point`` and ``speed_m_s``, issue 12) when the store has it, else from the arguments; with
neither, :class:`MissingContextError` names the recording and the missing field.
"""

from __future__ import annotations

import warnings

import numpy as np

from harvib.base.errors import HarvibError, HarvibWarning
from toolkit.model import Model
from toolkit.response import point_label
from toolkit.timeseries import Signal
from toolkit.whittle import MeasuredSpectrum, measured_spectrum


class MissingContextError(HarvibError):
    """A recording's point or speed is known neither from its metadata nor from the arguments."""

    def __init__(self, store: str, recording: str, field: str):
        self.store, self.recording, self.field = store, recording, field
        super().__init__(
            f"{store}: recording {recording!r}: no {field} known (not in its metadata); pass {field}"
        )


def recording_context(store, name: str, point: str | None, speed_m_s: float | None) -> tuple[str, float]:
    """(point label, speed in m/s) of a stored recording: metadata first, then the arguments."""
    meta = {}
    get = getattr(store, "recording_metadata", None)  # hook: Store.recording_metadata of issue 12
    if callable(get):
        found = get(name)  # an ingest.metadata.RunMetadata
        meta = found.to_json() if hasattr(found, "to_json") else dict(found or {})
    for key, given in (("point", point), ("speed_m_s", speed_m_s)):
        if meta.get(key) and given is not None and str(meta[key]) != str(given):
            warnings.warn(
                f"recording {name!r}: its metadata {key} {meta[key]} is used, not {given}",
                HarvibWarning,
                stacklevel=2,
            )
    p = meta.get("point") or point
    v = meta.get("speed_m_s") or speed_m_s
    if not p:
        raise MissingContextError(str(store.path), name, "point")
    if v is None:
        raise MissingContextError(str(store.path), name, "speed_m_s")
    if not float(v) > 0:
        raise HarvibError(f"{store.path}: recording {name!r}: speed_m_s {v}: expected a positive speed")
    return point_label(p), float(v)


def spectra_from_store(
    store_path,
    names,
    model: Model,
    *,
    channel: str = "Z",
    point: str | None = None,
    speed_m_s: float | None = None,
    band: tuple[float, float] = (0.5, 25.0),
    resolution_hz: float = 0.1,
) -> list[MeasuredSpectrum]:
    """One :class:`MeasuredSpectrum` per recording; the model's sine-line bins are masked."""
    from ingest import Store

    store = Store(store_path, create=False)
    lines = tuple(t.frequency_hz for s in model.sources for t in s.terms if t.frequency_hz > 0)
    out = []
    for name in names:
        rec, data, where = _channel_m_s2(store, name, channel)
        if rec.fs < 2 * band[1]:
            raise HarvibError(
                f"{where}: fs {rec.fs:g} Hz is below twice the band's upper edge {band[1]:g} Hz"
            )
        p, v = recording_context(store, name, point, speed_m_s)
        out.append(
            measured_spectrum(
                data,
                rec.fs,
                band=band,
                resolution_hz=resolution_hz,
                name=name,
                point=p,
                speed_m_s=v,
                sha256=rec.sha256,
                exclude_hz=lines,
            )
        )
    return out


def series_from_store(store_path, names, *, channel: str = "Z") -> dict[str, tuple[np.ndarray, float]]:
    """``{name: (acceleration in m/s^2, fs in Hz)}`` of the channel the spectra were taken from."""
    from ingest import Store

    store = Store(store_path, create=False)
    out = {}
    for name in names:
        rec, data, _ = _channel_m_s2(store, name, channel)
        out[name] = (np.asarray(data, dtype=float), float(rec.fs))
    return out


def joint_series_from_store(store_path, runs) -> dict[str, tuple[np.ndarray, float]]:
    """``{"recording/channel": (acceleration in m/s^2, fs in Hz)}`` of every channel of a joint calibration's
    ``runs`` (``toolkit.whittle_vector.MeasuredCSD``; keys as ``toolkit.calibrate_joint.ChannelFit.key``)."""
    return {
        f"{r.name}/{channel}": x
        for r in runs
        for channel in r.channels
        for x in series_from_store(store_path, [r.name], channel=channel).values()
    }


def _channel_m_s2(store, name: str, channel: str):
    """(Recording, channel data in m/s^2, where-text for errors)."""
    rec = store.read_recording(name)
    where = f"{store.path}: recording {name!r}"
    ch = rec.channel(channel)
    data = Signal.from_channel(ch, fs_hz=rec.fs, where=where).in_si().data
    return rec, data, where
