"""The one in-memory type every reader returns: a multi-channel record at one sample rate."""

from __future__ import annotations

import hashlib
import math
import os
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime

import numpy as np

from ingest.errors import IngestError

AXES = ("X", "Y", "Z", "")
SOURCE_FORMATS = ("dhdas-txt", "dasylab-asc", "dhdas-mat", "uff58", "csv")


@dataclass(frozen=True, kw_only=True, eq=False)
class Channel:
    """One measured quantity: ``data`` (float64, 1-D, read-only) in ``unit``, sensor ``axis`` X/Y/Z or '';
    ``sensitivity`` is the sensor's as the export or the user states it (e.g. mV per unit), None if unknown."""

    name: str
    unit: str
    axis: str
    description: str
    data: np.ndarray
    sensitivity: float | None = None

    def __post_init__(self):
        data = np.ascontiguousarray(self.data, dtype=np.float64)
        if data.ndim != 1:
            raise IngestError(None, None, f"channel {self.name!r}: expected 1-D data, got shape {data.shape}")
        if data is self.data and data.flags.writeable:
            data = data.view()  # a read-only view, the caller's array stays writable
        data.flags.writeable = False
        object.__setattr__(self, "data", data)
        if not self.name:
            raise IngestError(None, None, "channel with an empty name")
        if self.axis not in AXES:
            raise IngestError(
                None, None, f"channel {self.name!r}: axis must be X, Y, Z or '', got {self.axis!r}"
            )
        if self.sensitivity is not None:
            if not (
                isinstance(self.sensitivity, (int, float, np.floating)) and math.isfinite(self.sensitivity)
            ):
                raise IngestError(
                    None, None, f"channel {self.name!r}: sensitivity must be a finite number or None"
                )
            object.__setattr__(self, "sensitivity", float(self.sensitivity))

    def __eq__(self, other):
        """Bit-exact equality (NaN equals NaN when the bits match)."""
        if not isinstance(other, Channel):
            return NotImplemented
        return (
            (self.name, self.unit, self.axis, self.description, self.sensitivity)
            == (other.name, other.unit, other.axis, other.description, other.sensitivity)
            and self.data.shape == other.data.shape
            and self.data.tobytes() == other.data.tobytes()
        )

    __hash__ = None


class _ChannelLookup:
    """Channel names and lookup, and the duration, shared by a record and its header."""

    @property
    def duration_s(self) -> float:
        """Record length n/fs in seconds."""
        return self.n_samples / self.fs

    @property
    def channel_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.channels)

    def channel(self, name_or_axis: str):
        """The channel with this name, else the only channel on this axis (X/Y/Z, case-insensitive)."""
        for c in self.channels:
            if c.name == name_or_axis:
                return c
        on_axis = [c for c in self.channels if c.axis and c.axis == name_or_axis.upper()]
        if len(on_axis) == 1:
            return on_axis[0]
        raise IngestError(
            self.source_path,
            None,
            f"no channel {name_or_axis!r}; channels are {', '.join(self.channel_names)}",
        )


@dataclass(frozen=True, kw_only=True, eq=False)
class Recording(_ChannelLookup):
    """A record from one export: channels sampled together at ``fs`` (Hz) from ``start_time``."""

    fs: float
    start_time: datetime | None
    channels: tuple[Channel, ...]
    raw_header: str
    source_path: str
    sha256: str
    source_format: str
    warnings: tuple[str, ...] = field(default=())

    def __post_init__(self):
        object.__setattr__(self, "channels", tuple(self.channels))
        object.__setattr__(self, "warnings", tuple(self.warnings))
        path = self.source_path
        if not (isinstance(self.fs, (int, float, np.floating)) and math.isfinite(self.fs) and self.fs > 0):
            raise IngestError(path, None, f"sample rate must be a positive number of Hz, got {self.fs!r}")
        object.__setattr__(self, "fs", float(self.fs))
        if not self.channels:
            raise IngestError(path, None, "no channels")
        lengths = {c.data.size for c in self.channels}
        if len(lengths) != 1:
            raise IngestError(path, None, f"channels have different lengths {sorted(lengths)}")
        names = [c.name for c in self.channels]
        if len(set(names)) != len(names):
            raise IngestError(path, None, f"duplicate channel names in {names}")
        if self.source_format not in SOURCE_FORMATS:
            raise IngestError(path, None, f"unknown source format {self.source_format!r}")

    @property
    def n_samples(self) -> int:
        return int(self.channels[0].data.size)

    def header(self) -> RecordingHeader:
        """This record without its samples (what ``Store.recording_header`` reads from the store)."""
        return RecordingHeader(
            fs=self.fs, start_time=self.start_time, n_samples=self.n_samples, raw_header=self.raw_header,
            source_path=self.source_path, sha256=self.sha256, source_format=self.source_format,
            warnings=self.warnings,
            channels=tuple(ChannelHeader(name=c.name, unit=c.unit, axis=c.axis, description=c.description,
                                         sensitivity=c.sensitivity) for c in self.channels),
        )  # fmt: skip

    def time(self) -> np.ndarray:
        """Sample times t = i/fs in seconds from the record start."""
        return np.arange(self.n_samples) / self.fs

    def to_dataframe(self):
        """Time-indexed frame (index ``time (s)``), one column per channel."""
        import pandas as pd  # only here: pandas costs ~0.3 s to import, and `harvib list` never needs it

        index = pd.Index(self.time(), name="time (s)")
        return pd.DataFrame({c.name: np.array(c.data) for c in self.channels}, index=index)

    def __eq__(self, other):
        if not isinstance(other, Recording):
            return NotImplemented
        return (
            self.fs == other.fs
            and self.start_time == other.start_time
            and self.channels == other.channels
            and self.raw_header == other.raw_header
            and self.source_path == other.source_path
            and self.sha256 == other.sha256
            and self.source_format == other.source_format
            and self.warnings == other.warnings
        )

    __hash__ = None


@dataclass(frozen=True, kw_only=True)
class ChannelHeader:
    """A stored channel without its samples: the labels of a :class:`Channel`."""

    name: str
    unit: str
    axis: str
    description: str
    sensitivity: float | None = None


@dataclass(frozen=True, kw_only=True)
class RecordingHeader(_ChannelLookup):
    """A stored record without its samples (``Store.recording_header``): the fields of a :class:`Recording`,
    its ``n_samples`` per channel and the channels' labels; samples are read by window
    (``Store.read_samples``)."""

    fs: float
    start_time: datetime | None
    n_samples: int
    channels: tuple[ChannelHeader, ...]
    raw_header: str
    source_path: str
    sha256: str
    source_format: str
    warnings: tuple[str, ...] = field(default=())


def sha256_in_background(path: str | os.PathLike) -> Callable[[], str]:
    """Start hashing a file in a thread (hashlib releases the GIL, so it overlaps parsing); call to get it."""
    box: dict = {}

    def work():
        try:
            box["sha"] = file_sha256(path)
        except BaseException as exc:  # handed to the caller
            box["error"] = exc

    thread = threading.Thread(target=work, name="ingest-sha256", daemon=True)
    thread.start()

    def result() -> str:
        thread.join()
        if "error" in box:
            raise box["error"]
        return box["sha"]

    return result


def file_sha256(path: str | os.PathLike) -> str:
    """SHA-256 of a file's bytes, read in 1 MiB blocks."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
