"""The store's summary table (ingest/store/summary.py): every writer keeps it equal to what the recordings say,
a store without it (or changed behind harvib's back) lists and reads as before, and a read that uses it gives
the same recording bit for bit.

"Equal" is checked against the listing computed with the summary switched off (``summary.fresh`` returning
nothing, so every recording is read from its sample file as before the table existed).
"""

from __future__ import annotations

import json
import os
import shutil
from datetime import datetime

import h5py
import numpy as np
import pytest

from harvib.cli.main import main
from ingest import Store
from ingest.recording import Channel, Recording
from ingest.store import summary
from ingest.store.verify import check_store


def _recording(k: int) -> Recording:
    rng = np.random.default_rng(k)
    chans = tuple(
        Channel(name=a, unit="m/s²", axis=a, description=f"frame {a}", data=rng.standard_normal(1500 + k))
        for a in "XYZ"
    )
    return Recording(fs=500.0, start_time=datetime(2025, 9, 14, 8, k), channels=chans, raw_header="hdr",
                     source_path=f"/x/run{k}.txt", sha256=f"{k:064x}", source_format="dhdas-txt")  # fmt: skip


def _live(store: Store, monkeypatch) -> list[dict]:
    """The listing read from every recording (summary off)."""
    with monkeypatch.context() as m:
        m.setattr(summary, "fresh", lambda f, path: {})
        return [i.to_json() for i in store.list_recordings()]


def _cached(store: Store) -> set[str]:
    with h5py.File(store.path, "r") as f:
        return set(summary.fresh(f, store.path))


def _assert_consistent(store: Store, monkeypatch, *, summarised: set[str]) -> None:
    assert _cached(store) == summarised
    assert [i.to_json() for i in store.list_recordings()] == _live(store, monkeypatch)
    names = store.recording_names()
    with monkeypatch.context() as m:
        m.setenv(summary.ENV_SUMMARY, "off")
        live = store.run_metadata(names)
    assert store.run_metadata(names) == live
    report = check_store(store.path)
    assert report.ok and summary.SUMMARY not in report.results, report.results


@pytest.fixture
def store(tmp_path) -> Store:
    s = Store(tmp_path / "c.h5")
    with s.batch() as batch:
        for k in range(3):
            batch.write_recording(_recording(k), f"run{k}")
    return s


def test_every_writer_keeps_the_summary_equal_to_the_recordings(store, monkeypatch):
    names = {"run0", "run1", "run2"}
    _assert_consistent(store, monkeypatch, summarised=names)
    store.set_metadata("run1", point="frame:3.5:0", speed_m_s=0.58, notes="meta --set")
    _assert_consistent(store, monkeypatch, summarised=names)
    assert next(i for i in store.list_recordings() if i.name == "run1").metadata.speed_m_s == 0.58
    store.relabel_channel("run2", "Z", unit="g", name="Zg")
    _assert_consistent(store, monkeypatch, summarised=names)
    assert next(i for i in store.list_recordings() if i.name == "run2").channels == ["X", "Y", "Zg"]
    store.rename_recording("run0", "first")
    names = {"first", "run1", "run2"}
    _assert_consistent(store, monkeypatch, summarised=names)
    store.write_recording(_recording(7), "run7")
    names |= {"run7"}
    _assert_consistent(store, monkeypatch, summarised=names)
    store.delete_recording("run1")
    names -= {"run1"}
    _assert_consistent(store, monkeypatch, summarised=names)
    store.write_run("simulations", "sim", {"x": np.arange(5.0)}, {"fs": 1.0})
    _assert_consistent(store, monkeypatch, summarised=names)
    store.compact()
    _assert_consistent(store, monkeypatch, summarised=names)
    rec = store.read_recording("run2")
    assert rec.channels[2].name == "Zg" and rec.channels[2].unit == "g"


def test_the_cli_writers_keep_it_too(store, monkeypatch, capsys):
    for argv in (["meta", store.path, "run0", "--set", "field=north"],
                 ["relabel", store.path, "run0", "--channel", "X", "--unit", "g"]):  # fmt: skip
        assert main(argv) == 0, capsys.readouterr().err
        _assert_consistent(store, monkeypatch, summarised={"run0", "run1", "run2"})


def test_an_old_store_without_it_lists_and_reads_as_before(store, monkeypatch):
    want = _live(store, monkeypatch)
    recs = [store.read_recording(n) for n in store.recording_names()]
    with h5py.File(store.path, "r+") as f:  # a store written before the summary existed
        del f[summary.SUMMARY]
    assert _cached(store) == set()
    assert [i.to_json() for i in store.list_recordings()] == want
    assert list(store.map_recordings(store.recording_names(), lambda n, r: r)) == recs
    assert check_store(store.path).ok
    store.set_metadata("run0", notes="the first write builds it")
    _assert_consistent(store, monkeypatch, summarised={"run0", "run1", "run2"})


def test_a_change_behind_harvibs_back_is_seen(store, monkeypatch):
    with h5py.File(store.path, "r+") as f:  # h5py or MATLAB, not harvib: the index's time changes
        f["metadata/run1"].attrs["field"] = "changed by hand"
    assert _cached(store) == set()  # the table is not trusted any more
    (run1,) = [i for i in store.list_recordings() if i.name == "run1"]
    assert run1.metadata.field == "changed by hand"
    store.set_metadata("run2", notes="x")  # the next write rebuilds it
    _assert_consistent(store, monkeypatch, summarised={"run0", "run1", "run2"})


def test_a_changed_or_missing_sample_file_is_read_again(store, monkeypatch, tmp_path):
    link = h5py.File(store.path, "r")["recordings"].get("run1", getlink=True).filename
    sample = os.path.join(os.path.dirname(store.path), link)
    st = os.stat(sample)
    os.utime(sample, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))  # "changed": read again
    assert _cached(store) == {"run0", "run2"}
    assert [i.to_json() for i in store.list_recordings()] == _live(store, monkeypatch)
    shutil.move(sample, tmp_path / "away.h5")
    (run1,) = [i for i in store.list_recordings() if i.name == "run1"]
    assert "is a sample file that cannot be opened" in run1.problem  # named as without the table


def test_reads_with_the_summary_equal_reads_without_bit_for_bit(store, monkeypatch):
    names = store.recording_names()
    fast = list(store.map_recordings(names, lambda n, r: r))
    with monkeypatch.context() as m:
        m.setattr(summary, "fresh", lambda f, path: {})
        slow = list(store.map_recordings(names, lambda n, r: r))
    assert fast == slow  # Recording equality: every sample, label and attribute
    assert fast[0].channels[0].data.tobytes() == _recording(0).channels[0].data.tobytes()


def test_a_crafted_summary_is_not_believed_by_a_read(store, monkeypatch):
    """An entry whose attributes differ from the sample file's (their SHA-256 in the file is another) is not
    used: the read takes the file's attributes, and ``harvib check`` names the entry."""
    with h5py.File(store.path, "r") as f:
        rows = f[summary.SUMMARY][()]
    entries = [(r["name"].decode(), json.loads(r["entry"])) for r in rows]
    entries[0][1]["attrs"]["fs"] = 1000.0  # a wrong sample rate
    with h5py.File(store.path, "r+") as f:
        stamp = int(f[summary.SUMMARY].attrs[summary.MTIME_ATTR])
        summary.save(f, [(n, json.dumps(e)) for n, e in entries], stamp)
    os.utime(store.path, ns=(stamp, stamp))  # made to look current
    assert "run0" in _cached(store)
    assert store.read_recording("run0").fs == 500.0
    (rec,) = list(store.map_recordings(["run0"], lambda n, r: r))
    assert rec.fs == 500.0
    report = check_store(store.path)
    assert not report.ok and "recording 'run0' differs" in report.results[summary.SUMMARY]
