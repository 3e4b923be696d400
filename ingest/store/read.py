"""The store's read path at the speed of the disk (measured in ``benchmarks/bench_read.py``, docs/speed.md).

Three things made reading a recording slow, and each is avoided here without changing the file format
(plain gzip + shuffle, readable by any h5py or MATLAB):

- *HDF5 attribute reads cost tens of µs each*; a recording has about 30 and they were read three times
  (the checks, the checksum, the channel labels). ``store_check.recording`` now reads each once and hands
  them on in its ``RecordingLayout``.
- *Decompression ran under h5py's global lock*, so threads could not overlap it. :func:`samples` fetches
  each chunk's compressed bytes (``read_direct_chunk``, under the lock, fast) and inflates and unshuffles
  them outside it (``ingest.store.chunks.inflate_exact``: at most the chunk's size), with ISA-L's
  inflate when ``isal`` is installed (about 2x zlib's; the same
  RFC 1950 stream, Adler-32 checked) else :mod:`zlib`. A dataset with any other filter pipeline, a skipped
  filter or a missing chunk is read by HDF5 as before (:func:`ingest.store.check.read_samples`).
- *One open per recording*: a campaign read opens the index once and shares it across the reading threads
  (:func:`map_recordings`; one thread unless ``HARVIB_READ_THREADS`` says more, see :func:`default_threads`);
  each recording's sample file is opened once through its external link.

``HARVIB_READ_PATH=hdf5`` makes :func:`samples` always read through HDF5 (the old path, kept for the
benchmark and as a fallback).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor

import h5py
import numpy as np

from ingest.recording import Channel, ChannelHeader, Recording, RecordingHeader
from ingest.store import check as store_check
from ingest.store import metadata as smeta
from ingest.store import overview
from ingest.store.chunks import inflate_exact
from ingest.store.summary import Entry

ENV_READ_PATH = "HARVIB_READ_PATH"  # "hdf5": every dataset read by HDF5 itself (the old path)
_SHUFFLE_DEFLATE = (h5py.h5z.FILTER_SHUFFLE, h5py.h5z.FILTER_DEFLATE)
_DEFLATE = (h5py.h5z.FILTER_DEFLATE,)


def default_threads() -> int:
    """Reading threads for a campaign: ``$HARVIB_READ_THREADS``, else 1. Measured near idle on the 2-core
    machine (load 1.3-1.6, 200 recordings), ``campaign_stats`` took 2.28-2.81 s on one thread and 3.23-3.40 s
    on two: the per-recording HDF5 and Python work holds the GIL longer than the inflate releases it."""
    try:
        return max(1, int(os.environ.get("HARVIB_READ_THREADS", "1")))
    except ValueError:
        return 1


def _fast_plan(ds: h5py.Dataset) -> tuple[bool, list[tuple[int, int]]] | None:
    """(shuffled, [(first sample, chunk length)]) when every chunk can be inflated here, else None."""
    if (
        os.environ.get(ENV_READ_PATH) == "hdf5"
        or ds.ndim != 1
        or ds.dtype.kind not in "fiu"
        or ds.chunks is None
    ):
        return None
    dcpl = ds.id.get_create_plist()
    filters = tuple(dcpl.get_filter(i)[0] for i in range(dcpl.get_nfilters()))
    if filters not in (_SHUFFLE_DEFLATE, _DEFLATE):
        return None
    n, (c,) = ds.shape[0], ds.chunks
    if n == 0 or ds.id.get_num_chunks() != -(-n // c):  # unwritten chunks (fill value): HDF5 knows what to do
        return None
    return filters == _SHUFFLE_DEFLATE, [(i, c) for i in range(0, n, c)]


def samples(ds: h5py.Dataset, where: str, start: int = 0, stop: int | None = None) -> np.ndarray:
    """Samples ``start:stop`` (all by default) of a validated 1-D dataset, equal bit for bit to
    ``ds[start:stop]``; only the chunks holding them are inflated. A damaged chunk is a ``StoreDamaged``
    naming ``where`` (as :func:`ingest.store.check.read_samples`)."""
    n_all = ds.shape[0] if ds.ndim == 1 else 0
    start, stop, _ = slice(start, stop).indices(n_all)
    stop = max(start, stop)
    plan = _fast_plan(ds)
    if plan is None:
        whole = (start, stop) == (0, n_all)
        return store_check.read_samples(ds, where, None if whole else slice(start, stop))
    shuffled, chunks = plan
    size = ds.dtype.itemsize
    out = np.empty(stop - start, dtype=ds.dtype)
    raw_out = out.view(np.uint8).reshape(stop - start, size)
    for first, c in chunks:
        if first + c <= start or first >= stop:
            continue
        try:
            mask, raw = ds.id.read_direct_chunk((first,))
        except (OSError, RuntimeError, ValueError) as exc:
            raise store_check.StoreDamaged(f"{where}: the samples cannot be read, the file is damaged here "
                                           f"({exc})") from None  # fmt: skip
        if mask != 0:  # a filter was skipped for this chunk: let HDF5 decode it
            return store_check.read_samples(ds, where)
        plain, bad = inflate_exact(raw, c * size, f"chunk at sample {first}")  # at most one byte more
        if bad:
            raise store_check.StoreDamaged(
                f"{where}: the samples cannot be read, the file is damaged here ({bad})"
            )
        a, b = max(start, first), min(stop, first + c)  # the part of this chunk wanted
        src = np.frombuffer(plain, dtype=np.uint8)
        if shuffled:  # HDF5's shuffle filter: byte j of every value stored together (a row per byte is 2x
            planes = src.reshape(size, c)  # faster than one transposed copy)
            for j in range(size):
                raw_out[a - start : b - start, j] = planes[j, a - first : b - first]
        else:
            raw_out[a - start : b - start] = src.reshape(c, size)[a - first : b - first]
    return out


def _labelled(
    f: h5py.File, path: str, name: str, allow_external: bool, summary: Entry | None
) -> tuple[h5py.Group, store_check.RecordingLayout, list[dict]]:
    """(group, validated layout, channel labels) of recording ``name``: attributes read once; with its
    ``summary`` entry (``ingest.store.summary``), only the attributes' checksum is read."""
    g, layout = store_check.recording(f, path, name, allow_external=allow_external,
                                      known=None if summary is None else summary.known)  # fmt: skip
    if summary is not None and layout.attrs is summary.attrs:  # the summary's attributes, checked: its labels
        labels = summary.labels
    else:
        labels = [smeta.channel_labels(f, name, k, layout.channel_attrs[k]) for k in layout.keys]
    return g, layout, labels


def _fields(layout: store_check.RecordingLayout) -> dict:
    ga = layout.attrs
    return dict(fs=layout.fs, start_time=layout.start, raw_header=_text(ga.get("raw_header", "")),
                source_path=_text(ga.get("source_file", "")), sha256=_text(ga.get("source_sha256", "")),
                source_format=_text(ga.get("source_format", "")), warnings=layout.warnings)  # fmt: skip


def recording(
    f: h5py.File, path: str, name: str, *, allow_external: bool, summary: Entry | None = None
) -> Recording:
    """Recording ``name`` of the open index ``f``, validated (``store_check.recording``), with its samples."""
    g, layout, labels = _labelled(f, path, name, allow_external, summary)
    channels = []
    for key, label in zip(layout.keys, labels, strict=True):
        attrs, ds = layout.channel_attrs[key], layout.datasets.get(key)
        channels.append(Channel(
            name=label["name"], unit=label["unit"], axis=label["axis"], sensitivity=label["sensitivity"],
            description=_text(attrs.get("description", "")),
            data=samples(g[key] if ds is None else ds, f"{path}: recording {name!r}: channel {key!r}"),
        ))  # fmt: skip
    return Recording(channels=tuple(channels), **_fields(layout))


def _header(layout: store_check.RecordingLayout, labels: list[dict]) -> RecordingHeader:
    channels = tuple(
        ChannelHeader(name=label["name"], unit=label["unit"], axis=label["axis"], sensitivity=label["sensitivity"],
                      description=_text(layout.channel_attrs[key].get("description", "")))
        for key, label in zip(layout.keys, labels, strict=True)
    )  # fmt: skip
    return RecordingHeader(channels=channels, n_samples=layout.n, **_fields(layout))


def header(
    f: h5py.File, path: str, name: str, *, allow_external: bool, summary: Entry | None = None
) -> RecordingHeader:
    """Recording ``name`` without its samples (validated as :func:`recording` validates it)."""
    _, layout, labels = _labelled(f, path, name, allow_external, summary)
    return _header(layout, labels)


def channel_samples(
    f: h5py.File, path: str, name: str, channel: str, start: int, stop: int, *, allow_external: bool
) -> np.ndarray:
    """Samples ``start:stop`` of recording ``name``'s channel ``channel`` (its name, or its axis as
    ``Recording.channel`` takes it)."""
    g, layout, labels = _labelled(f, path, name, allow_external, None)
    hdr = _header(layout, labels)
    key = layout.keys[hdr.channel_names.index(hdr.channel(channel).name)]
    ds = layout.datasets.get(key)
    return samples(g[key] if ds is None else ds, f"{path}: recording {name!r}: channel {key!r}", start, stop)


def overviews(
    f: h5py.File, path: str, name: str, *, allow_external: bool
) -> dict[str, overview.ChannelOverview]:
    """The stored overviews (``ingest.store.overview``) of recording ``name``'s channels, by channel name;
    a channel without a sound one is left out."""
    g, layout, labels = _labelled(f, path, name, allow_external, None)
    out = {}
    for key, label in zip(layout.keys, labels, strict=True):
        ov = overview.read(g.file, key, layout.n)
        if ov is not None:
            out[label["name"]] = ov
    return out


def map_recordings(
    f: h5py.File,
    path: str,
    names: Iterable[str],
    func: Callable[[str, Recording], object],
    *,
    allow_external: bool,
    threads: int | None = None,
    summaries: dict[str, Entry] | None = None,
) -> Iterator[object]:
    """``func(name, recording)`` for each name, in order, read and run in ``threads`` threads sharing the open index
    ``f`` (HDF5 calls take turns under h5py's lock; inflating and ``func``'s numpy work overlap); ``summaries``:
    the summary entries by name (``ingest.store.summary.fresh``)."""
    names = list(names)
    threads = default_threads() if threads is None else max(1, int(threads))
    summaries = summaries or {}

    def one(name: str):
        return func(
            name, recording(f, path, name, allow_external=allow_external, summary=summaries.get(name))
        )

    if threads == 1 or len(names) < 2:
        yield from map(one, names)
        return
    with ThreadPoolExecutor(max_workers=threads, thread_name_prefix="harvib-read") as pool:
        yield from pool.map(one, names)


def _text(value) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return str(value.item())
    return value if isinstance(value, str) else str(value)
