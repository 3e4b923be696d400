"""The fast read path (ingest/store/read.py) returns exactly what HDF5 itself decodes, and says so when not.

Cross-checked against ``ds[()]`` (HDF5's own shuffle + deflate) on datasets written with several chunk
sizes (one chunk, many, a partial last chunk), dtypes and pipelines; a flipped byte inside a compressed
chunk must give StoreDamaged naming the channel, as the HDF5 path does.
"""

from __future__ import annotations

from datetime import datetime

import h5py
import numpy as np
import pytest

from ingest import Store
from ingest.recording import Channel, Recording
from ingest.store import read as store_read
from ingest.store.check import StoreDamaged


@pytest.mark.parametrize(
    "n, chunk, dtype, shuffle, compression",
    [
        (30_000, 30_000, "<f8", True, "gzip"),  # the store's own layout: one chunk
        (100_001, 4096, "<f8", True, "gzip"),  # many chunks, a partial last one
        (5_000, 1000, ">f8", True, "gzip"),  # big-endian in the file
        (7_777, 500, "<f4", True, "gzip"),
        (3_000, 256, "<i2", False, "gzip"),  # deflate without shuffle
        (3_000, None, "<f8", False, None),  # contiguous: HDF5 reads it
    ],
)
def test_samples_equal_hdf5_bit_for_bit(tmp_path, n, chunk, dtype, shuffle, compression):
    rng = np.random.default_rng(n)
    data = (rng.standard_normal(n) * 1000).astype(dtype)
    with h5py.File(tmp_path / "s.h5", "w") as f:
        ds = f.create_dataset(
            "x", data=data, chunks=(chunk,) if chunk else None, compression=compression, shuffle=shuffle
        )
        got, want = store_read.samples(ds, "where"), ds[()]
    assert got.dtype == want.dtype and got.tobytes() == want.tobytes() and got.tobytes() == data.tobytes()


def test_another_filter_is_refused_not_decoded(tmp_path):
    """LZF returns a chunk that decodes short as uninitialised memory, silently: a filter harvib does not write
    is refused (named), not read."""
    with h5py.File(tmp_path / "s.h5", "w") as f:
        a = f.create_dataset("a", data=np.arange(125.0), chunks=(125,), compression="lzf")
        _, short = a.id.read_direct_chunk((0,))
        b = f.create_dataset("b", shape=(1 << 16,), dtype="f8", chunks=(1 << 16,), compression="lzf")
        b.id.write_direct_chunk((0,), short)  # 1000 bytes for a chunk of 512 KiB
        assert b[()].shape == (1 << 16,)  # HDF5 itself reads it without a word
        for ds in (a, b):
            with pytest.raises(
                StoreDamaged, match=r"compressed with lzf \(id 32000\), a filter harvib does not"
            ):
                store_read.samples(ds, "where")


def test_fast_path_is_taken_for_the_stores_layout(tmp_path):
    with h5py.File(tmp_path / "s.h5", "w") as f:
        ds = f.create_dataset("x", data=np.arange(10.0), chunks=(4,), compression="gzip", shuffle=True)
        assert store_read._fast_plan(ds) == (True, [(0, 4), (4, 4), (8, 4)])
        lzf = f.create_dataset("y", data=np.arange(10.0), chunks=(4,), compression="lzf")
        assert store_read._fast_plan(lzf) is None


def test_flipped_byte_in_a_chunk_is_store_damaged(tmp_path):
    path = tmp_path / "s.h5"
    data = np.sin(np.arange(50_000) / 7.0)
    with h5py.File(path, "w") as f:
        ds = f.create_dataset("x", data=data, chunks=(50_000,), compression="gzip", shuffle=True)
        offset, size = ds.id.get_chunk_info(0).byte_offset, ds.id.get_chunk_info(0).size
    raw = bytearray(path.read_bytes())
    raw[offset + size // 2] ^= 0xFF
    path.write_bytes(bytes(raw))
    with h5py.File(path, "r") as f:
        with pytest.raises(StoreDamaged, match="channel X: the samples cannot be read, the file is damaged"):
            store_read.samples(f["x"], "channel X")
        with pytest.raises(OSError):  # HDF5's own path agrees that the chunk is bad
            f["x"][()]


@pytest.mark.parametrize("payload", ["bomb", "cut"])
def test_a_chunk_that_inflates_past_its_size_or_stops_short_is_store_damaged_without_inflating_it(
    tmp_path, payload
):
    """A crafted raw chunk (``write_direct_chunk``): 64 MiB of zeros in a 4-sample chunk (a deflate bomb of
    64 KiB), or a deflate stream cut short. The read inflates at most the chunk's 32 bytes + 1 and names the
    channel; it never holds the 64 MiB (tracemalloc's peak)."""
    import tracemalloc
    import zlib

    whole = zlib.compress(b"\0" * (64 << 20)) if payload == "bomb" else zlib.compress(bytes(range(32)))[:-5]
    with h5py.File(tmp_path / "s.h5", "w") as f:
        ds = f.create_dataset("x", shape=(4,), dtype="<f8", chunks=(4,), compression="gzip", shuffle=False)
        ds.id.write_direct_chunk((0,), whole)
        tracemalloc.start()
        try:
            with pytest.raises(
                StoreDamaged, match="channel X: the samples cannot be read, the file is damaged"
            ):
                store_read.samples(ds, "channel X")
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
    assert peak < 8 << 20


def _recording(k: int) -> Recording:
    rng = np.random.default_rng(k)
    chans = tuple(
        Channel(name=a, unit="m/s²", axis=a, description="", data=rng.standard_normal(2000 + k))
        for a in "XYZ"
    )
    return Recording(
        fs=500.0,
        start_time=datetime(2025, 9, 14, 8, k),
        channels=chans,
        raw_header="h",
        source_path=f"/x/run{k}.txt",
        sha256=f"{k:064x}",
        source_format="dhdas-txt",
    )


def test_map_recordings_in_threads_equals_one_at_a_time(tmp_path, monkeypatch):
    store = Store(tmp_path / "c.h5")
    with store.batch() as batch:
        for k in range(6):
            batch.write_recording(_recording(k), f"run{k}")
    names = store.recording_names()
    assert names == [f"run{k}" for k in range(6)]

    def fingerprint(name, rec):
        return name, rec.fs, rec.start_time, [(c.name, c.unit, c.data.tobytes()) for c in rec.channels]

    threaded = list(store.map_recordings(names[::-1], fingerprint, threads=3))
    monkeypatch.setenv(store_read.ENV_READ_PATH, "hdf5")  # the old path: HDF5 decodes every chunk
    serial = [fingerprint(n, store.read_recording(n)) for n in names[::-1]]
    assert threaded == serial
    assert threaded[0][3][0][2] == _recording(5).channels[0].data.tobytes()


def test_map_recordings_names_a_missing_recording(tmp_path):
    store = Store(tmp_path / "c.h5")
    store.write_recording(_recording(0), "run0")
    with pytest.raises(Exception, match="no recording 'nope'"):
        list(store.map_recordings(["run0", "nope"], lambda name, rec: name))


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(chunks=(256,), compression="gzip", shuffle=True, fletcher32=True),  # a checksum filter too
        dict(chunks=(256,)),  # chunked, no filter at all
        dict(chunks=(256,), compression="gzip", compression_opts=9, shuffle=True, scaleoffset=None),
    ],
)
def test_other_pipelines_fall_back_to_hdf5_and_equal_it(tmp_path, kwargs):
    data = np.random.default_rng(3).standard_normal(3_001)  # a partial last chunk
    with h5py.File(tmp_path / "s.h5", "w") as f:
        ds = f.create_dataset("x", data=data, **kwargs)
        plain = kwargs.get("compression") == "gzip" and not kwargs.get("fletcher32")
        assert (store_read._fast_plan(ds) is not None) == plain  # fletcher32 or no filter: HDF5 reads it
        got = store_read.samples(ds, "where")
    assert got.tobytes() == data.tobytes()
