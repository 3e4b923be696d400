"""Regression corpus of crafted stores and campaign files (issue 29): each ends in exit 2 with a message
naming the file and what to do, or in a correct result; never a traceback, and nothing outside the test's
temporary folder is touched (a sentinel file beside the store is hashed before and after).

Generated here: a bit-flipped index (every object header), wrong metadata types, a non-chunked /history,
a nested name, a NUL in a channel name, campaign.toml with byte 0xff / 5000-deep nesting / 2 MiB of notes /
1000 keys, a sample file declaring (2**40,) samples with no data (a chunk bomb), a /history declaring 2**31
rows, a 60,000-character notes value in an old store (printed cut), and two sessions saving one recording.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import time
import zlib
from pathlib import Path

import h5py
import numpy as np
import pytest
from ingest_helpers import START, xyz_channels

from harvib.base.errors import HarvibError
from harvib.cli.main import main
from ingest import Store
from ingest.store import StaleMetadata, summary
from ingest.store import check as store_check
from ingest.store import read as store_read
from ingest.writers import write_dhdas_txt

READERS = [("list",), ("check",), ("meta", "run01"), ("meta", "run01", "--history")]
WRITERS = [
    ("meta", "run01", "--set", "field=x"),
    ("rename", "run01", "r2"),
    ("relabel", "run01", "--channel", "Z", "--unit", "g"),
    ("delete", "run01", "--yes"),
    ("compact",),
]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    """One ingested store (run01), copied by each test that crafts it."""
    d = tmp_path_factory.mktemp("pristine")
    write_dhdas_txt(d / "run01.txt", xyz_channels(2000, 1), 1000.0, START)
    assert main(["ingest", str(d / "run01.txt"), "--store", str(d / "s.h5")]) == 0
    return d


@pytest.fixture
def store(pristine, tmp_path) -> Path:
    d = tmp_path / "c"
    shutil.copytree(pristine, d)
    (tmp_path / "sentinel.h5").write_bytes(b"beside the store\n" * 64)
    return d / "s.h5"


def sentinel(store: Path) -> str:
    return sha(store.parent.parent / "sentinel.h5")


def expect_message(code: int, err: str, *, names: str) -> None:
    assert code == 2, err
    assert names in err and "Traceback" not in err


def every_command(capsys, store: Path, backup: bytes, commands=(*READERS, *WRITERS)) -> list[tuple[int, str]]:
    """Each command on a fresh copy of the crafted index: (exit code, stderr)."""
    out = []
    for argv in commands:
        store.write_bytes(backup)
        code, _, err = run(capsys, argv[0], store, *argv[1:])
        assert code in (0, 2), (argv, err)
        out.append((code, err))
    return out


# -- a damaged index ------------------------------------------------------------------------------
def test_a_bit_flip_in_any_object_header_is_a_message(store, capsys):
    data = store.read_bytes()
    headers = [m.start() for m in re.finditer(b"OHDR", data)]
    assert len(headers) >= 3
    before = sentinel(store)
    for at in headers:
        flipped = bytearray(data)
        flipped[at + 6] ^= 0x01
        for code, err in every_command(capsys, store, bytes(flipped)):
            expect_message(code, err, names=str(store))
            assert "restore the index from a backup" in err, err  # what to do, for every object
    assert sentinel(store) == before


def test_wrong_metadata_types_name_the_key_and_how_to_set_it(store, capsys):
    for key, value in (("speed_m_s", "fast"), ("point", np.arange(3)), ("field", np.arange(2.0))):
        shutil.copy(store, store.with_suffix(".bak"))
        with h5py.File(store, "r+") as f:
            f["metadata/run01"].attrs[key] = value
        code, _, err = run(capsys, "meta", store, "run01")
        expect_message(code, err, names=f"metadata {key!r}")
        assert f"--set {key}=" in err
        code, out, err = run(capsys, "list", store, "--json")  # listed as damaged, not a crash
        assert code == 0 and "metadata" in json.loads(out)["recordings"][0]["problem"]
        code, out, _ = run(capsys, "check", store, "--json")  # check names it too (it said "ok")
        assert code == 2 and f"metadata {key!r}" in json.loads(out)["results"]["recordings/run01"]
        code, out, err = run(capsys, "meta", store, "run01", "--set", f"{key}=", "--json")  # --set repairs it
        assert code == 0, err
        assert json.loads(out)["metadata"][key] in (None, "")
        shutil.copy(store.with_suffix(".bak"), store)


def test_a_non_chunked_history_is_rewritten_on_the_next_change(store, capsys):
    with h5py.File(store, "r+") as f:
        rows = f["history"][()]
        del f["history"]
        f.create_dataset("history", data=rows)
    code, out, err = run(capsys, "meta", store, "run01", "--set", "field=north", "--history", "--json")
    assert code == 0, err
    history = json.loads(out)["history"]
    assert [h["field"] for h in history] == ["ingested", "quality", "field"] and history[-1]["new"] == "north"
    with h5py.File(store) as f:
        assert f["history"].maxshape == (None,) and f["history"].shape == (len(rows) + 1,)


def test_a_history_that_is_not_a_table_is_a_message(store, capsys):
    with h5py.File(store, "r+") as f:
        del f["history"]
        f["history"] = np.arange(5)
    for code, err in every_command(
        capsys,
        store,
        store.read_bytes(),
        [("meta", "run01", "--history"), ("meta", "run01", "--set", "field=x")],
    ):
        expect_message(code, err, names="/history: expected a table")


def test_a_nested_name_is_not_a_recording(store, capsys):
    with h5py.File(store, "r+") as f:
        f.create_group("recordings/a/b")
    backup = store.read_bytes()
    for argv in (
        ("meta", "a/b"),
        ("rename", "a/b", "x"),
        ("delete", "a/b", "--yes"),
        ("relabel", "a/b", "--channel", "Z", "--unit", "g"),
        ("meta", "a/b", "--set", "field=x"),
    ):
        store.write_bytes(backup)
        code, _, err = run(capsys, argv[0], store, *argv[1:])
        expect_message(code, err, names="no recording 'a/b'")
    code, out, _ = run(capsys, "meta", store, "a")  # the group "a" itself is a damaged recording
    assert code == 2
    assert run(capsys, "delete", store, "a", "--yes")[0] == 0  # and can be deleted
    assert [r.name for r in Store(store).list_recordings()] == ["run01"]


# -- bounded work ---------------------------------------------------------------------------------
def _craft_sample(store: Path, mutate) -> Path:
    """Rewrite run01's sample file with ``mutate(group)`` and a digest that matches (as a crafter would)."""
    with h5py.File(store) as f:
        sample = store.parent / f["recordings"].get("run01", getlink=True).filename
    with h5py.File(sample, "r+") as f:
        g = f["recording"]
        mutate(g)
        g.attrs[store_check.DIGEST] = store_check.attributes_digest(g, json.loads(g.attrs["channel_order"]))
    return sample


def test_a_chunk_bomb_is_refused_before_anything_is_allocated(store, capsys):
    def bomb(g):
        for key in json.loads(g.attrs["channel_order"]):
            attrs = dict(g[key].attrs)
            del g[key]
            ds = g.create_dataset(key, shape=(2**40,), dtype="f8", chunks=(1 << 16,), compression="gzip")
            ds.attrs.update(attrs)

    sample = _craft_sample(store, bomb)
    assert sample.stat().st_size < 1 << 20
    rec = Store(store).list_recordings()[0]
    assert "declares shape (1099511627776,)" in rec.problem and "chunks" in rec.problem
    for argv in (("check",), ("meta", "run01")):
        code, out, err = run(capsys, argv[0], store, *argv[1:])
        assert code in (1, 2) and "Traceback" not in err  # check: exit 1 = problems found, listed
        assert "declares shape (1099511627776,)" in out + err
    with pytest.raises(HarvibError, match=r"only 0 of its 16777216 chunks"):
        Store(store).read_recording("run01")


def _replace_channels(g, make):
    """Each channel of ``g`` replaced by ``make(group, key)`` with its attributes kept."""
    for key in json.loads(g.attrs["channel_order"]):
        attrs = dict(g[key].attrs)
        del g[key]
        make(g, key).attrs.update(attrs)


def test_one_chunk_of_2_gib_declared_in_a_few_bytes_is_refused_before_it_is_read(store, capsys):
    """The bound was deflate's ratio *plus one chunk*: one 2 GiB chunk held in 20 bytes passed it, and
    ``harvib check`` (HDF5 decoding a short chunk) died of SIGSEGV."""
    n = 2**28

    def one_chunk(g, key):
        ds = g.create_dataset(key, shape=(n,), dtype="f8", chunks=(n,), compression="gzip", shuffle=True)
        ds.id.write_direct_chunk((0,), zlib.compress(b"\0" * 1000))
        return ds

    _craft_sample(store, lambda g: _replace_channels(g, one_chunk))
    before = sentinel(store)
    for argv in (("check",), ("stats", "run01"), ("stats", "--all"), ("export", "run01", "--format", "csv",
                 "--out", store.parent / "o")):  # fmt: skip
        code, out, err = run(capsys, argv[0], store, *argv[1:])
        assert code == 2 and "Traceback" not in err, (argv, err)
        assert "declares shape (268435456,) (2147483648 bytes) but only 1 of its 1 chunks" in out + err
    assert sentinel(store) == before


def test_the_most_compressible_recording_is_within_the_bound(tmp_path):
    """All zeros deflate at about 900:1 (under deflate's 1032:1, the bound without slack): still read."""
    from ingest.recording import Channel, Recording

    zeros = [Channel(name=a, unit="g", axis=a, description="", data=np.zeros(300_000)) for a in "XYZ"]
    store = Store(tmp_path / "z.h5")
    store.write_recording(Recording(fs=1000.0, start_time=START, channels=tuple(zeros), raw_header="",
                                    source_path="z.txt", sha256="0" * 64, source_format="dhdas-txt"))  # fmt: skip
    (info,) = store.list_recordings()
    assert info.problem == ""
    assert not Store(tmp_path / "z.h5").read_recording(info.name).channels[0].data.any()
    with h5py.File(tmp_path / "z.h5") as f:
        ds = f["recordings"][info.name]["X"]
        assert 800 < ds.size * 8 / ds.id.get_storage_size() < store_check.DEFLATE_MAX_RATIO


@pytest.mark.parametrize("pipeline", ["shuffle+deflate", "deflate+fletcher32", "skipped-shuffle"])
def test_a_chunk_that_inflates_short_is_refused_before_hdf5_decodes_it(tmp_path, pipeline):
    """HDF5 2.0 reads a deflate chunk inflating to fewer bytes than its size as uninitialised memory (8 KB)
    or crashes (8 MiB): the fast path and the HDF5 path (other pipelines, ``harvib check``, runs) refuse it."""
    n = 1 << 20  # 8 MiB chunk: SIGSEGV in HDF5 itself
    stream = zlib.compress(b"\0" * 1000)
    with h5py.File(tmp_path / "s.h5", "w") as f:
        ds = f.create_dataset("x", shape=(n,), dtype="f8", chunks=(n,), compression="gzip",
                              shuffle=pipeline != "deflate+fletcher32", fletcher32=pipeline == "deflate+fletcher32")  # fmt: skip
        if pipeline == "deflate+fletcher32":
            ds.id.write_direct_chunk((0,), stream + b"\0" * 4)
        else:  # filter mask bit 0: the shuffle was skipped for this chunk, so the HDF5 path decodes it
            ds.id.write_direct_chunk((0,), stream, filter_mask=int(pipeline == "skipped-shuffle"))
    with h5py.File(tmp_path / "s.h5") as f:
        for read in (store_read.samples, store_check.read_samples):
            with pytest.raises(store_check.StoreDamaged, match="chunk at sample 0 inflates to 1000 bytes, "
                               "expected 8388608"):  # fmt: skip
                read(f["x"], "where")


def test_every_chunk_inflating_to_64_mib_is_refused_at_its_size_plus_one_byte(store, capsys):
    """64 chunks of 64 KiB each a zlib stream of 64 MiB of zeros: ``harvib check`` inflated all (38 s)."""
    c = 1 << 13
    raw = zlib.compress(b"\0" * (64 << 20), 9)

    def zeros(g, key):
        ds = g.create_dataset(key, shape=(64 * c,), dtype="f8", chunks=(c,), compression="gzip", shuffle=True)
        for i in range(64):
            ds.id.write_direct_chunk((i * c,), raw)
        return ds

    _craft_sample(store, lambda g: _replace_channels(g, zeros))
    t0 = time.perf_counter()
    code, out, err = run(capsys, "check", store)
    assert code == 2 and "chunk at sample 0 inflates to 65537 bytes, expected 65536" in out + err
    assert time.perf_counter() - t0 < 5


def test_a_compressed_history_with_a_short_chunk_is_a_message(store, capsys):
    """harvib writes /history unfiltered; a crafted deflate one whose chunk inflates short is refused."""
    from ingest.store import metadata as store_metadata

    with h5py.File(store, "r+") as f:
        rows = f["history"][()]
        del f["history"]
        ds = f.create_dataset("history", data=rows, maxshape=(None,), chunks=(64,), compression="gzip")
        assert store_metadata.read_history(f)  # a genuine compressed one is read (its disk size is right)
        ds.id.write_direct_chunk((0,), zlib.compress(b"\0" * 100))
    for argv in (("meta", "run01", "--history"), ("meta", "run01", "--set", "field=x")):
        code, _, err = run(capsys, argv[0], store, *argv[1:])
        expect_message(code, err, names="/history: the samples cannot be read")


def _craft_summary(store: Path, mutate) -> None:
    """Rewrite run01's /summary entry with ``mutate(entry)`` and stamp the index's time back (as a crafter can)."""
    with h5py.File(store, "r+") as f:
        ds = f["summary"]
        name, text = ds[0]
        entry = json.loads(text)
        mutate(entry)
        ds[0] = (name, json.dumps(entry))
        stamp = int(ds.attrs["index_mtime_ns"])
    os.utime(store, ns=(stamp, stamp))
    with h5py.File(store) as f:  # the table is current: readers would use it
        assert "run01" in summary.load(f, str(store))


@pytest.mark.parametrize(
    "mutate",
    [
        lambda e: e["metadata"].update(speed_m_s="fast", point=[0, 1, 2]),  # list, meta: TypeError/ValueError
        lambda e: e["labels"][0].update(name=["a"], sensitivity="x"),
        lambda e: e["attrs"].update(fs="nan"),  # named the (sound) sample file as damaged
        lambda e: e.update(n=True),
    ],
    ids=["metadata-types", "label-types", "fs-nan", "n-bool"],
)
def test_a_crafted_summary_entry_is_not_used(store, capsys, mutate):
    """/summary is trusted while the index's time is its stamp, and anyone can set a time: an entry of the wrong
    types is ignored and the recording read from its files."""
    _craft_summary(store, mutate)
    with h5py.File(store) as f:
        assert summary.fresh(f, str(store)) == {}
    code, out, err = run(capsys, "list", store, "--json")
    assert code == 0, err
    (rec,) = json.loads(out)["recordings"]
    assert rec["problem"] == "" and rec["fs"] == 1000.0 and rec["channels"] == ["X", "Y", "Z"]
    for argv in (("meta", "run01"), ("stats", "--all")):
        code, _, err = run(capsys, argv[0], store, *argv[1:])
        assert code == 0, (argv, err)


def test_a_contiguous_dataset_without_its_bytes_is_refused(store):
    def unwritten(g):
        key = json.loads(g.attrs["channel_order"])[0]
        attrs = dict(g[key].attrs)
        del g[key]
        g.create_dataset(key, shape=(2000,), dtype="f8").attrs.update(attrs)

    _craft_sample(store, unwritten)
    with pytest.raises(
        HarvibError, match=r"declares shape \(2000,\) \(16000 bytes\) but the file holds 0 bytes"
    ):
        Store(store).read_recording("run01")


def test_a_history_declaring_2_31_rows_is_refused_not_allocated(store, capsys):
    with h5py.File(store, "r+") as f:
        f["history"].resize((2**31,))
    assert store.stat().st_size < 1 << 20
    for argv in (("meta", "run01", "--history"), ("meta", "run01", "--set", "field=x")):
        code, _, err = run(capsys, argv[0], store, *argv[1:])
        expect_message(code, err, names="/history: declares shape (2147483648,)")
    code, out, _ = run(capsys, "check", store, "--json")  # check said every recording was sound, exit 0
    assert code == 2 and "/history: declares shape (2147483648,)" in json.loads(out)["results"]["history"]


def test_the_history_is_read_in_pages_and_follows_renames(store, capsys, monkeypatch):
    from ingest.store import metadata as store_metadata

    monkeypatch.setattr(store_metadata, "HISTORY_PAGE_ROWS", 3)  # many pages for a few rows
    for k in range(7):
        assert run(capsys, "meta", store, "run01", "--set", f"field=f{k}")[0] == 0
    assert run(capsys, "rename", store, "run01", "first")[0] == 0
    assert run(capsys, "meta", store, "first", "--set", "condition=dry")[0] == 0
    got = Store(store).metadata_history("first")
    assert [h["field"] for h in got] == ["ingested", "quality", *["field"] * 7, "name", "condition"]
    assert [h["new"] for h in got if h["field"] == "field"] == [f"f{k}" for k in range(7)]
    with h5py.File(store) as f:
        assert store_metadata.read_history(f) == list(
            reversed(list(store_metadata.iter_history(f, reverse=True)))
        )


def test_metadata_is_bounded_at_write_time(store, capsys):
    before = sha(store)
    for argv, message in (
        (("--set", "notes=" + "n" * 20000), "more than the 16384"),
        (("--set", "k" * 65 + "=1"), "at most 64"),
        (("--set", "notes=a\0b"), "NUL"),
        (("--set", "unit.Z=" + "u" * 300), "more than the 256"),
        ([f"--set=k{i}=v" for i in range(65)], "more than the 64 a recording may have"),
    ):
        code, _, err = run(capsys, "meta", store, "run01", *argv)
        expect_message(code, err, names=message)
    assert sha(store) == before


def test_an_old_store_with_more_keys_than_the_bound_may_shrink_but_not_grow(store, capsys, monkeypatch):
    with h5py.File(store, "r+") as f:  # written before the bounds existed
        for k in range(300):
            f["metadata/run01"].attrs[f"k{k}"] = "v"
    from h5py._hl.attrs import AttributeManager

    written = []
    real_set, real_del = AttributeManager.__setitem__, AttributeManager.__delitem__

    def spy(real, op):
        def call(self, key, *value):
            if h5py.h5i.get_name(self._id) == b"/metadata/run01":
                written.append((op, key))
            return real(self, key, *value)

        return call

    monkeypatch.setattr(AttributeManager, "__setitem__", spy(real_set, "set"))
    monkeypatch.setattr(AttributeManager, "__delitem__", spy(real_del, "del"))
    assert run(capsys, "meta", store, "run01", "--set", "field=x")[0] == 0  # was refused: 300 > 64
    assert written == [("set", "field")]  # not all 300 deleted and written again (minutes for 3,000)
    monkeypatch.undo()
    assert run(capsys, "meta", store, "run01", "--set", "k0=")[0] == 0
    code, _, err = run(capsys, "meta", store, "run01", "--set", "new=1")
    expect_message(code, err, names="more than the 64 a recording may have")
    md = Store(store).recording_metadata("run01")
    assert md.field == "x" and "k0" not in md.extra and "k1" in md.extra and "new" not in md.extra


def test_a_long_value_of_an_old_store_is_printed_cut(store, capsys):
    with h5py.File(store, "r+") as f:  # written before the bounds existed
        f["metadata/run01"].attrs["notes"] = "x" * 60000
        for k in range(300):
            f["metadata/run01"].attrs[f"k{k}"] = "y" * 1000
    code, out, err = run(capsys, "meta", store, "run01")
    assert code == 0, err
    assert "(60000 characters; --json for all)" in out
    assert max(len(line) for line in out.splitlines()) < 250 and len(out) < 100_000
    code, out, _ = run(capsys, "meta", store, "run01", "--json")
    assert code == 0 and len(json.loads(out)["metadata"]["notes"]) == 60000


# -- odd input at ingest --------------------------------------------------------------------------
def test_a_nul_in_a_channel_name_is_replaced_with_a_warning(tmp_path, capsys):
    write_dhdas_txt(tmp_path / "run.txt", xyz_channels(500, 1), 1000.0, START)
    raw = (tmp_path / "run.txt").read_bytes()
    (tmp_path / "run.txt").write_bytes(raw.replace(b"X [m", b"X\0q [m", 1))
    code, out, err = run(capsys, "ingest", tmp_path / "run.txt", "--store", tmp_path / "s.h5")
    assert code == 0, err
    assert "NUL characters (not storable in HDF5) replaced by U+FFFD in channel name 'X\ufffdq'" in out + err
    rec = Store(tmp_path / "s.h5").read_recording("run")
    assert [c.name for c in rec.channels] == ["X\ufffdq", "Y", "Z"]
    assert np.array_equal(rec.channels[0].data, xyz_channels(500, 1)[0].data)


@pytest.mark.parametrize(
    "toml, message",
    [
        (b'[defaults]\nfield = "\xff"\n', "line 2: byte 0xff is not UTF-8"),
        (b"[defaults]\nx = " + b"[" * 5000 + b"]" * 5000 + b"\n", "nested too deep"),
        (b'[defaults]\nnotes = "' + b"n" * (2 << 20) + b'"\n', "larger than 1 MiB"),
        (b'[defaults]\nnotes = "' + b"n" * 20000 + b'"\n', "more than the 16384"),
        (
            b"[defaults]\n" + b"".join(b'k%d = "v"\n' % i for i in range(1000)),
            "more than the 64 a recording may have",
        ),
    ],
    ids=["0xff", "deep", "2MiB", "long-notes", "1000-keys"],
)
def test_a_hostile_campaign_file_is_a_message(tmp_path, capsys, toml, message):
    write_dhdas_txt(tmp_path / "run.txt", xyz_channels(500, 1), 1000.0, START)
    (tmp_path / "campaign.toml").write_bytes(toml)
    code, _, err = run(capsys, "ingest", tmp_path / "run.txt", "--store", tmp_path / "s.h5")
    assert code == 2 and message in err and "Traceback" not in err
    assert not (tmp_path / "s.h5").exists()  # the store this ingest would have created is not left


# -- two writers from stale views -----------------------------------------------------------------
def test_a_save_based_on_a_stale_revision_is_refused(store):
    a, b = Store(store), Store(store)
    seen = a.metadata_revision("run01")
    assert b.metadata_revision("run01") == seen
    _, new = a.set_metadata_checked("run01", seen, notes="from A")
    assert new != seen and new == b.metadata_revision("run01")
    with pytest.raises(StaleMetadata, match="changed by another session or command"):
        b.set_metadata_checked("run01", seen, notes="from B")
    assert Store(store).recording_metadata("run01").notes == "from A"
    b.set_metadata_checked("run01", new, notes="from B")  # on the current view it is saved
    assert Store(store).recording_metadata("run01").notes == "from B"
    a.relabel_channel("run01", "Z", unit="g")  # a channel label is part of the revision too
    with pytest.raises(StaleMetadata):
        b.set_metadata_checked("run01", new, notes="again")
    b.set_metadata("run01", notes="plain set_metadata keeps working")


def test_an_attribute_declaring_2_40_entries_is_a_message(store, capsys):
    """An attribute of 1234 numbers whose dataspace is patched to 2**40 in the bytes of the file."""
    import struct

    with h5py.File(store, "r+") as f:
        f["metadata/run01"].attrs["marker"] = np.zeros(1234)
    data = store.read_bytes()
    hits = [m.start() for m in re.finditer(re.escape(struct.pack("<Q", 1234)), data)]
    assert hits
    before = sentinel(store)
    refused = 0
    for at in hits:
        patched = bytearray(data)
        patched[at : at + 8] = struct.pack("<Q", 2**40)
        for code, err in every_command(capsys, store, bytes(patched), [("meta", "run01"), ("list",)]):
            refused += code == 2 and str(store) in err
    assert refused >= 1 and sentinel(store) == before
