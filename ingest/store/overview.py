"""A long channel's overview, written beside its samples: the min/max plot of the whole record and the moments of
its statistics, so a viewer draws an hour-long record and states its statistics without reading its samples
(docs/store.md, "Overview of a long record").

In the sample file, beside ``/recording``: ``/overview/<channel key>/index`` (int64) and ``.../value`` (float64),
the samples ``harvib.base.samples.minmax_indices(x, OVERVIEW_POINTS)`` keeps, and the JSON attribute ``moments``
(``harvib.base.samples.SampleMoments``), for every channel of at least ``OVERVIEW_MIN_SAMPLES`` samples. Both are
computed from the samples as they are written, by the functions the toolkit uses on any window, so they equal
what a full read would give, bit for bit (tests/ingest/test_store_overview.py). A store written before, or a
short record, has none: a reader then reads the samples. What is read is checked first (contiguous, the
shape and type written, inside the file); anything else is no overview, and ``harvib check`` names it.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass

import h5py
import numpy as np

from harvib.base.samples import SampleMoments, minmax_indices, sample_moments

GROUP = "overview"
OVERVIEW_POINTS = 2000  # samples kept per channel: 1000 min/max buckets, more than a plot has pixels
OVERVIEW_MIN_SAMPLES = 1 << 20  # channels this long get one (17 min at 1 kHz, 105 s at 10 kHz)


@dataclass(frozen=True)
class ChannelOverview:
    """One channel's overview: the sample ``index`` and ``value`` arrays of its min/max plot and its moments."""

    index: np.ndarray
    value: np.ndarray
    moments: SampleMoments


def compute(x: np.ndarray) -> ChannelOverview:
    """The overview of samples ``x`` (float64, as stored)."""
    idx = minmax_indices(x, OVERVIEW_POINTS).astype(np.int64)
    return ChannelOverview(idx, np.asarray(x)[idx], sample_moments(x))


def write(sample_file: h5py.Group, keys: list[str], n: int, samples: Callable[[str], np.ndarray]) -> None:
    """``/overview`` of a record of ``n`` samples a channel when it is long enough to need one (nothing
    otherwise); ``samples(key)`` gives a channel's samples, asked one channel at a time."""
    if n < OVERVIEW_MIN_SAMPLES:
        return
    top = sample_file.create_group(GROUP, track_order=True)
    top.attrs["points"] = OVERVIEW_POINTS
    for key in keys:
        ov = compute(samples(key))
        g = top.create_group(key)
        g.create_dataset("index", data=ov.index)  # contiguous, no filter: read without any inflate
        g.create_dataset("value", data=ov.value)
        g.attrs["moments"] = json.dumps(ov.moments.to_dict())


def lacking(sample_file: h5py.Group, keys, n: int) -> bool:
    """True when a record of ``n`` samples a channel should have an overview and lacks a sound one."""
    return n >= OVERVIEW_MIN_SAMPLES and any(problem(sample_file, k, n) is not None for k in keys)


def problem(sample_file: h5py.Group, key: str, n: int) -> str | None:
    """Why channel ``key``'s overview (of a channel of ``n`` samples) cannot be used, or None when it can;
    'missing' when the file has none for it."""
    if GROUP not in sample_file:
        return "missing"
    if not isinstance(sample_file.get(GROUP, getlink=True), h5py.HardLink) or not isinstance(
        sample_file[GROUP], h5py.Group
    ):
        return f"/{GROUP}: expected a group in the file"
    if key not in sample_file[GROUP]:
        return "missing"
    if not isinstance(sample_file[GROUP].get(key, getlink=True), h5py.HardLink) or not isinstance(
        sample_file[GROUP][key], h5py.Group
    ):
        return f"/{GROUP}/{key}: expected a group in the file"
    g = sample_file[f"{GROUP}/{key}"]
    m = None
    for name, kind in (("index", "i"), ("value", "f")):
        link = g.get(name, getlink=True)
        if not isinstance(link, h5py.HardLink) or g.get(name, getclass=True) is not h5py.Dataset:
            return f"{name}: expected a dataset in the file"
        ds = g[name]
        if ds.dtype.kind != kind or ds.dtype.itemsize != 8 or ds.ndim != 1 or ds.chunks is not None:
            return f"{name}: expected a contiguous 1-D 8-byte {'integer' if kind == 'i' else 'float'} dataset"
        if ds.external or ds.is_virtual or not (0 < ds.shape[0] <= OVERVIEW_POINTS):
            return f"{name}: expected 1 to {OVERVIEW_POINTS} values stored in the file"
        if ds.id.get_storage_size() != ds.shape[0] * 8:
            return f"{name}: its bytes are not all in the file"
        m = ds.shape[0] if m is None else m
        if ds.shape[0] != m:
            return "index and value differ in length"
    try:
        moments = SampleMoments.from_dict(json.loads(_text(g.attrs["moments"])))
    except (KeyError, ValueError, TypeError, RecursionError) as exc:
        return f"moments: expected the JSON of the channel's moments ({type(exc).__name__}: {exc})"
    if moments.n != n:
        return f"moments: for {moments.n} samples, the channel has {n}"
    return None


def read(sample_file: h5py.Group, key: str, n: int) -> ChannelOverview | None:
    """Channel ``key``'s overview if it is there and sound (:func:`problem`), else None."""
    if problem(sample_file, key, n) is not None:
        return None
    g = sample_file[f"{GROUP}/{key}"]
    index, value = g["index"][()], g["value"][()]
    if index[0] < 0 or index[-1] >= n or np.any(np.diff(index) <= 0):
        return None
    return ChannelOverview(index, value, SampleMoments.from_dict(json.loads(_text(g.attrs["moments"]))))


def _text(value) -> str:
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)
