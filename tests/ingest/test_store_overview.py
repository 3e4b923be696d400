"""A long record's overview (ingest/store/overview.py, docs/store.md): written with its samples, equal to what a
full read gives, checked by ``harvib check``; a sample-free header and window reads of the samples."""

from __future__ import annotations

import hashlib
import os

import h5py
import numpy as np
import pytest

from harvib.base.errors import HarvibError
from harvib.base.samples import minmax_indices
from ingest import Recording, Store
from ingest.recording import Channel
from ingest.store import overview
from ingest.store.verify import check_store
from toolkit.signals import moments_stats, time_stats

SHORT = 40_000  # the overview's threshold is lowered to this in most tests (writing 2^20 samples costs ~1 s)


def _rec(n: int, seed: int = 3, channels: str = "XZ", fs: float = 1000.0) -> Recording:
    rng = np.random.default_rng(seed)
    chans = []
    for a in channels:
        x = rng.standard_normal(n) + 0.2
        x[n // 3] = 30.0  # one shock
        chans.append(Channel(name=f"acc {a}", unit="m/s²", axis=a, description="frame", data=x))
    return Recording(
        fs=fs,
        start_time=None,
        channels=tuple(chans),
        raw_header="",
        source_path=f"/field/long{seed}.csv",
        sha256=hashlib.sha256(f"{n}{seed}".encode()).hexdigest(),
        source_format="csv",
    )


@pytest.fixture
def low_threshold(monkeypatch):
    monkeypatch.setattr(overview, "OVERVIEW_MIN_SAMPLES", SHORT)


def _sample_file(path: str, name: str) -> str:
    with h5py.File(path, "r") as f:
        return f[f"recordings/{name}"].file.filename


def test_the_overview_is_what_a_full_read_gives_bit_for_bit(tmp_path, low_threshold):
    path = str(tmp_path / "c.h5")
    rec = _rec(SHORT + 1234)
    Store(path).write_recording(rec, name="long")
    store = Store(path, create=False)
    ov = store.overview("long")
    assert list(ov) == ["acc X", "acc Z"]
    read = store.read_recording("long")
    for c in read.channels:
        idx = minmax_indices(c.data, overview.OVERVIEW_POINTS)
        np.testing.assert_array_equal(ov[c.name].index, idx)
        np.testing.assert_array_equal(ov[c.name].value, c.data[idx])
        assert c.data[n_shock := (SHORT + 1234) // 3] == 30.0 and n_shock in ov[c.name].index
        # the two routes to the statistics of the whole record: from its samples and from its stored moments
        assert moments_stats(ov[c.name].moments, read.fs, unit=c.unit) == time_stats(
            c.data, read.fs, unit=c.unit
        )
    assert check_store(path).ok


def test_a_short_record_has_none_and_the_threshold_is_the_documented_one(tmp_path):
    path = str(tmp_path / "c.h5")
    store = Store(path)
    store.write_recording(_rec(overview.OVERVIEW_MIN_SAMPLES - 1, seed=1, channels="Z"), name="short")
    store.write_recording(_rec(overview.OVERVIEW_MIN_SAMPLES, seed=2, channels="Z"), name="long")
    assert overview.OVERVIEW_MIN_SAMPLES == 1 << 20  # docs/store.md states it
    assert store.overview("short") == {}
    with h5py.File(_sample_file(path, "short"), "r") as f:
        assert list(f) == ["recording"]  # nothing beside the samples
    assert list(store.overview("long")) == ["acc Z"]


def test_the_header_is_the_recording_without_samples(tmp_path, low_threshold):
    path = str(tmp_path / "c.h5")
    rec = _rec(5000, channels="XYZ")
    Store(path).write_recording(rec, name="run")
    hdr = Store(path, create=False).recording_header("run")
    assert hdr == rec.header() and hdr.n_samples == 5000 and hdr.duration_s == 5.0
    assert hdr.channel("y").name == "acc Y" and hdr.channel_names == rec.channel_names
    with pytest.raises(HarvibError, match="no channel 'W'"):
        hdr.channel("W")


@pytest.mark.parametrize("read_path", ["fast", "hdf5"])
def test_a_window_read_is_the_slice_of_a_full_read(tmp_path, monkeypatch, read_path):
    if read_path == "hdf5":
        monkeypatch.setenv("HARVIB_READ_PATH", "hdf5")
    path = str(tmp_path / "c.h5")
    n = 3 * 65536 + 17  # four chunks of 2^16 samples, the last one short
    rec = _rec(n, channels="Z")
    Store(path).write_recording(rec, name="run")
    store = Store(path, create=False)
    z = rec.channel("Z").data
    for start, stop in [
        (0, n),
        (0, 1),
        (65535, 65537),
        (65536, 131072),
        (70_000, 200_000),
        (n - 3, n),
        (5, None),
    ]:
        np.testing.assert_array_equal(store.read_samples("run", "Z", start, stop), z[start:stop])
    assert store.read_samples("run", "acc Z", n, n).size == 0
    with pytest.raises(HarvibError, match="start must be a sample index"):
        store.read_samples("run", "Z", 1.5, 10)
    with pytest.raises(HarvibError, match="no channel 'Q'"):
        store.read_samples("run", "Q", 0, 10)
    with pytest.raises(HarvibError, match="no recording|not in the store|unknown"):
        store.read_samples("nope", "Z", 0, 10)


@pytest.mark.parametrize(
    "damage",
    ["value shifted", "moments of another length", "moments not JSON", "index chunked", "too many points"],
)
def test_a_damaged_overview_is_not_used_and_check_names_it(tmp_path, low_threshold, damage):
    path = str(tmp_path / "c.h5")
    Store(path).write_recording(_rec(SHORT + 10, channels="Z"), name="long")
    with h5py.File(_sample_file(path, "long"), "r+") as f:
        g = f["overview/Z" if "overview/Z" in f else f"overview/{list(f['overview'])[0]}"]
        if damage == "value shifted":
            g["value"][5] += 1.0
        elif damage == "moments of another length":
            g.attrs["moments"] = g.attrs["moments"].replace(f'"n": {SHORT + 10}', f'"n": {SHORT + 11}')
        elif damage == "moments not JSON":
            g.attrs["moments"] = "{"
        else:
            data = g["index"][()]
            del g["index"]
            if damage == "index chunked":
                g.create_dataset("index", data=data, chunks=(100,), compression="gzip")
            else:
                g.create_dataset("index", data=np.arange(overview.OVERVIEW_POINTS + 2))
    store = Store(path, create=False)
    report = check_store(path)
    assert not report.ok and "overview" in report.results["recordings/long"]
    if damage == "value shifted":  # well-formed, so only the check against the samples finds it
        assert "does not match its samples" in report.results["recordings/long"]
    else:
        assert store.overview("long") == {}  # a reader then reads the samples
    assert store.read_recording("long").channel("Z").data.size == SHORT + 10  # the samples are untouched


def test_compact_gives_a_long_recording_of_an_older_store_its_overview(tmp_path, monkeypatch, capsys):
    from harvib.cli.main import main

    path = str(tmp_path / "c.h5")
    monkeypatch.setattr(overview, "OVERVIEW_MIN_SAMPLES", 10**12)  # written as before overviews existed
    store = Store(path)
    store.write_recording(_rec(SHORT + 5), name="long")
    store.write_recording(_rec(500, seed=4), name="short")
    old_file = _sample_file(path, "long")
    before = store.read_recording("long")
    assert store.overview("long") == {}
    monkeypatch.setattr(overview, "OVERVIEW_MIN_SAMPLES", SHORT)
    assert main(["compact", path]) == 0
    assert "1 long recording(s) given an overview" in capsys.readouterr().err
    store = Store(path, create=False)
    assert list(store.overview("long")) == ["acc X", "acc Z"] and store.overview("short") == {}
    assert store.read_recording("long") == before  # the samples and attributes as they were
    assert _sample_file(path, "long") != old_file and not os.path.exists(old_file)
    assert check_store(path).ok
    assert main(["compact", path]) == 0 and "given an overview" not in capsys.readouterr().err  # once
