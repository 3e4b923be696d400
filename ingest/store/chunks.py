"""Deflate chunks decoded with a bound (docs/store.md, "Bounded work"): what the fast read path inflates itself
(``ingest.store.read``) and what is checked before HDF5 is let decode a chunk (``ingest.store.check.read_samples``).

HDF5 2.0 trusts a deflate chunk to inflate to its chunk's size: one that inflates short (a crafted chunk, a
valid zlib stream of too few bytes) is read as uninitialised memory when small and crashes the process
(SIGSEGV) when a few MiB, before any error is raised. So before HDF5 decodes a dataset whose pipeline
holds deflate, every chunk is inflated here, at most its size plus one byte, and must give exactly its size;
a dataset with any other filter is not decoded at all.
"""

from __future__ import annotations

import math

import h5py
import numpy as np

try:  # ISA-L's inflate: same zlib stream, about twice as fast (docs/dependencies.md); zlib otherwise
    from isal import isal_zlib as _inflate_module
except ImportError:  # pragma: no cover - isal is a dependency; kept working without it
    import zlib as _inflate_module

SHUFFLE, DEFLATE, FLETCHER32 = h5py.h5z.FILTER_SHUFFLE, h5py.h5z.FILTER_DEFLATE, h5py.h5z.FILTER_FLETCHER32
VLEN_DISK_BYTES = 16  # a variable-length value in a chunk: length (4), global heap address (8), index (4)


def inflate_exact(raw: bytes, n_bytes: int, label: str) -> tuple[bytes, str | None]:
    """(``raw`` inflated, None), or (b"", what is wrong) unless it inflates to exactly ``n_bytes``: never more than
    ``n_bytes + 1`` bytes are produced, so a crafted chunk cannot inflate to gigabytes (RFC 1950's Adler-32
    is checked by the inflater)."""
    try:
        inflater = _inflate_module.decompressobj()
        plain = inflater.decompress(raw, n_bytes + 1)  # releases the GIL: reading threads overlap here
    except Exception as exc:  # zlib.error / isal_zlib.error: a flipped byte or a bad Adler-32
        return b"", f"{label}: {exc}"
    if len(plain) != n_bytes or not inflater.eof:  # too long, or the stream cut short
        return b"", f"{label} inflates to {len(plain)} bytes, expected {n_bytes}"
    return plain, None


def disk_itemsize(dtype: np.dtype) -> int:
    """The bytes one value takes in a chunk (a variable-length string or sequence: ``VLEN_DISK_BYTES``)."""
    if dtype.names:
        return sum(disk_itemsize(dtype[k]) for k in dtype.names)
    if dtype.kind == "O":
        return VLEN_DISK_BYTES
    return dtype.itemsize


def problem(ds: h5py.Dataset) -> str | None:
    """What is wrong with a chunk of ``ds`` that HDF5 would decode unsafely, or None. A pipeline holding a filter
    other than shuffle, deflate and Fletcher-32 is refused whole: harvib never writes one, and its chunks cannot
    be checked here (LZF, for one, returns a short chunk's missing bytes as whatever memory held)."""
    if ds.chunks is None:
        return None
    dcpl = ds.id.get_create_plist()
    filters = [dcpl.get_filter(i)[0] for i in range(dcpl.get_nfilters())]
    other = [f for f in filters if f not in (SHUFFLE, DEFLATE, FLETCHER32)]
    if other:
        names = ", ".join(_filter_name(dcpl, filters.index(f)) for f in other)
        return (f"compressed with {names}, a filter harvib does not write (only shuffle, deflate, Fletcher-32): "
                "its chunks cannot be checked before they are decoded, so it is not read")  # fmt: skip
    if DEFLATE not in filters:
        return None
    n_bytes = math.prod(ds.chunks) * disk_itemsize(ds.dtype)
    for i in range(ds.id.get_num_chunks()):
        offset = ds.id.get_chunk_info(i).chunk_offset
        mask, raw = ds.id.read_direct_chunk(offset)
        label = f"chunk at sample {offset[0]}" if len(offset) == 1 else f"chunk at {offset}"
        for j in reversed(range(len(filters))):  # the read order: the last filter written is undone first
            if mask & (1 << j):
                continue  # this filter was skipped for this chunk
            if filters[j] == FLETCHER32:
                raw = raw[:-4]
            elif filters[j] == DEFLATE:
                raw, bad = inflate_exact(raw, n_bytes, label)
                if bad:
                    return bad
        if len(raw) != n_bytes:
            return f"{label} holds {len(raw)} bytes, expected {n_bytes}"
    return None


def _filter_name(dcpl, i: int) -> str:
    code, _, _, name = dcpl.get_filter(i)
    text = name.decode("utf-8", "replace") if isinstance(name, bytes) else str(name)
    return f"{text.strip() or 'filter'} (id {code})"
