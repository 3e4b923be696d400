"""A damaged- and crafted-store corpus, generated here: every case gets exit 2 with a message naming the store,
the recording and the field, or a marked recording in ``list``; healthy recordings stay visible; the bytes of
a file that a crafted store points at are never returned (unless ``--allow-external``)."""

from __future__ import annotations

import hashlib
import json

import h5py
import numpy as np
import pytest

from harvib.base.errors import HarvibError
from harvib.cli.main import main
from ingest import Channel, Recording, Store
from ingest.store.check import DIGEST, attributes_digest
from ingest.store.files import LINK_TARGET
from ingest.store.verify import check_store

N = 512
SECRET = np.arange(N, dtype="<f8") * 1e6 + 7.25  # the known content of the "local file" a store points at


def _rec(name: str, seed: int) -> Recording:
    rng = np.random.default_rng(seed)
    return Recording(
        fs=1000.0,
        start_time=None,
        source_format="dhdas-txt",
        raw_header="",
        channels=(Channel(name="Z", unit="m/s²", axis="Z", description="", data=rng.normal(size=N)),),
        source_path=f"/field/{name}.txt",
        sha256=hashlib.sha256(name.encode()).hexdigest(),
    )


def _flip_first_chunk(path, dataset: str) -> None:
    with h5py.File(path, "r") as f:
        info = f[dataset].id.get_chunk_info(0)
        holder = f[dataset].file.filename  # the recording's sample file (docs/store.md), or the store itself
    with open(holder, "r+b") as fh:
        fh.seek(info.byte_offset)
        fh.write(b"\xff" * 16)


def _external_storage(f, secret) -> None:
    g = f["recordings/bad"]
    del g["Z"]
    g.create_dataset("Z", shape=(N,), dtype="<f8", external=[(str(secret), 0, h5py.h5f.UNLIMITED)])


def _external_link(f, secret_h5) -> None:
    del f["recordings/bad"]
    f["recordings/bad"] = h5py.ExternalLink(str(secret_h5), "/recordings/good")


def _external_channel_link(f, secret_h5) -> None:
    g = f["recordings/bad"]
    del g["Z"]
    g["Z"] = h5py.ExternalLink(str(secret_h5), "/recordings/good/Z")


def _virtual(f, secret_h5) -> None:
    g = f["recordings/bad"]
    del g["Z"]
    layout = h5py.VirtualLayout(shape=(N,), dtype="<f8")
    layout[:] = h5py.VirtualSource(str(secret_h5), "/recordings/good/Z", shape=(N,))
    g.create_virtual_dataset("Z", layout)


def _attr(key, value):
    def damage(f, _):
        if value is None:
            del f["recordings/bad"].attrs[key]
        else:
            f["recordings/bad"].attrs[key] = value

    return damage


def _dataset_in_place(f, _):
    del f["recordings/bad"]
    f["recordings"].create_dataset("bad", data=np.zeros(4))


# case: (damage, what the message names)
CASES = {
    "fs missing": (_attr("fs", None), "attribute 'fs' (sample rate) is missing"),
    "fs text": (_attr("fs", "fast"), "attribute 'fs': expected a sample rate in Hz, got 'fast'"),
    "fs zero": (_attr("fs", 0.0), "attribute 'fs': expected a positive sample rate in Hz, got 0"),
    "channel_order not JSON": (_attr("channel_order", "[Z"), "attribute 'channel_order' is not JSON"),
    "channel_order names a missing dataset": (
        _attr("channel_order", json.dumps(["Z", "nope"])),
        "attribute 'channel_order': 'nope' is missing",
    ),
    "dataset under /recordings": (_dataset_in_place, "a dataset directly under /recordings"),
    "start_time yesterday": (
        _attr("start_time", "yesterday"),
        "attribute 'start_time': expected an ISO 8601 time",
    ),
    "external storage": (_external_storage, "the data are stored in another file"),
    "external link (recording)": (_external_link, "is an external link to"),
    "external link (channel)": (_external_channel_link, "is an external link to"),
    "virtual dataset": (_virtual, "a virtual dataset reading from"),
    "flipped chunk bytes": (None, "channel 'Z': the samples cannot be read, the file is damaged here"),
}
ERROR_ONLY_WHEN_READ = {
    "flipped chunk bytes"
}  # list shows it (the layout is sound); reading the samples fails


@pytest.fixture
def secret(tmp_path):
    """A 'local file' (raw float64) and an HDF5 file holding the same bytes, which a crafted store points at."""
    raw = tmp_path / "secret.bin"
    raw.write_bytes(SECRET.tobytes())
    h5 = tmp_path / "secret.h5"
    with h5py.File(h5, "w") as f:
        f.create_dataset("recordings/good/Z", data=SECRET)
    return raw, h5


def _make(tmp_path, case, secret) -> str:
    path = str(tmp_path / "c.h5")
    store = Store(path)
    store.write_recording(_rec("good", 1), "good")
    store.write_recording(_rec("bad", 2), "bad")
    damage, _ = CASES[case]
    if damage is None:
        _flip_first_chunk(path, "recordings/bad/Z")
    else:
        with h5py.File(path, "r+") as f:
            damage(f, secret[1] if "link" in case or "virtual" in case else secret[0])
            _reseal(f, "bad")
    return path


def _reseal(f, name: str) -> None:
    """Rewrite the attributes' checksum after crafting, as a crafted store would: each case then meets the check
    it is about, not the checksum (test_a_changed_attribute_is_found_by_its_checksum covers that)."""
    g = f["recordings"].get(name)
    if isinstance(g, h5py.Group) and DIGEST in g.attrs:
        try:
            keys = json.loads(g.attrs["channel_order"])
            g.attrs[DIGEST] = attributes_digest(g, keys)
        except (ValueError, KeyError, TypeError, OSError):
            pass  # the case broke channel_order or a channel itself: the reader refuses it before the checksum


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("case", sorted(CASES))
def test_damaged_store_corpus(tmp_path, capsys, secret, case):
    path = _make(tmp_path, case, secret)
    expected = CASES[case][1]
    secret_text = {f"{SECRET[k]:.4g}" for k in (1, 100, 511)}

    code, out, err = _run(capsys, "list", path, "--json")
    assert code == 0, err
    rows = {r["name"]: r for r in json.loads(out)["recordings"]}
    assert rows["good"]["problem"] == "" and rows["good"]["n"] == N  # the healthy one is not hidden
    if case not in ERROR_ONLY_WHEN_READ:
        assert expected in rows["bad"]["problem"] and path in rows["bad"]["problem"]
        assert "'bad'" in rows["bad"]["problem"]
        code, out, _ = _run(capsys, "list", path)
        assert code == 0 and "DAMAGED" in out and expected in out

    code, out, err = _run(capsys, "stats", path, "bad")
    assert code == 2 and out == "" and f"{path}: recording 'bad'" in err and expected in err, err
    assert not any(s in err for s in secret_text)
    code, out, err = _run(capsys, "stats", path, "good", "--json")
    assert code == 0, err

    code, out, err = _run(capsys, "check", path)
    assert (
        code == 2
        and "DAMAGED  recordings/bad" in out
        and "ok       recordings/good" in out
        and expected in out
    )

    with pytest.raises(HarvibError, match="recording 'bad'"):
        Store(path, create=False).read_recording("bad")


@pytest.mark.parametrize("case", ["external storage", "external link (channel)", "virtual dataset"])
def test_allow_external_reads_what_the_crafted_store_points_at(tmp_path, capsys, secret, case):
    """The refusal above is what keeps the bytes out: with --allow-external they are read, as the user asked."""
    path = _make(tmp_path, case, secret)
    np.testing.assert_array_equal(
        Store(path, create=False, allow_external=True).read_recording("bad").channel("Z").data, SECRET
    )
    code, out, err = _run(capsys, "--allow-external", "stats", path, "bad", "--json")
    assert code == 0, err


def test_a_damaged_recording_does_not_block_an_ingest(tmp_path, secret):
    path = _make(tmp_path, "fs text", secret)
    store = Store(path)
    store.write_recording(_rec("new", 3), "new")
    assert [i.name for i in store.list_recordings()] == ["good", "bad", "new"]


def test_check_a_sound_store(tmp_path, capsys):
    path = str(tmp_path / "c.h5")
    Store(path).write_recording(_rec("good", 1), "good")
    report = check_store(path)
    assert report.ok and report.results == {"recordings/good": "ok"}
    code, out, _ = _run(capsys, "check", path, "--json")
    assert code == 0 and json.loads(out)["ok"] is True


def test_an_external_link_in_place_of_recordings_is_refused(tmp_path, capsys, secret):
    path = str(tmp_path / "c.h5")
    with h5py.File(path, "w") as f:
        f["recordings"] = h5py.ExternalLink(str(secret[1]), "/recordings")
    code, _, err = _run(capsys, "list", path)
    assert code == 2 and "'recordings' is an external link" in err


@pytest.mark.parametrize("where", [0.0, 0.37, 0.5, 0.93, 1.0])
def test_a_single_flipped_bit_in_the_samples_is_found(tmp_path, capsys, where):
    """The samples are deflate-compressed chunks and zlib ends each with an Adler-32 of the decoded bytes
    (RFC 1950 section 2.2): one flipped bit anywhere in a chunk is a read error, never silent wrong samples."""
    path = str(tmp_path / "c.h5")
    Store(path).write_recording(_rec("good", 1), "good")
    with h5py.File(path, "r") as f:
        info = f["recordings/good/Z"].id.get_chunk_info(0)
        holder = f["recordings/good/Z"].file.filename
    offset = info.byte_offset + min(int(where * info.size), info.size - 1)
    with open(holder, "r+b") as fh:
        fh.seek(offset)
        byte = fh.read(1)[0]
        fh.seek(offset)
        fh.write(bytes([byte ^ 0x10]))
    report = check_store(path)
    assert not report.ok and "channel 'Z'" in report.results["recordings/good"]
    with pytest.raises(HarvibError, match="recording 'good': channel 'Z'"):
        Store(path, create=False).read_recording("good")
    code, out, err = _run(capsys, "check", path)
    assert code == 2 and "channel 'Z'" in out + err


@pytest.mark.parametrize("change", ["group fs", "channel unit", "raw bit of fs"])
def test_a_changed_attribute_is_found_by_its_checksum(tmp_path, capsys, change):
    """The attributes carry a SHA-256 written with them (store_check.attributes_digest): a sample rate or a unit
    changed behind harvib's back, even by one bit in the file, is a damaged recording, never a silent one."""
    import struct

    path = str(tmp_path / "c.h5")
    Store(path).write_recording(_rec("good", 1), "good")
    with h5py.File(path, "r") as f:
        holder = f["recordings/good/Z"].file.filename
    if change == "raw bit of fs":
        data = bytearray(open(holder, "rb").read())
        at = data.find(struct.pack("<d", 1000.0))
        assert at > 0
        data[at + 6] ^= 0x01  # 1000.0 -> 1000.0000000000001-ish: a value that still looks plausible
        open(holder, "wb").write(bytes(data))
    else:
        with h5py.File(holder, "r+") as f:
            g = f[LINK_TARGET]  # the recording's group in its sample file (docs/store.md)
            if change == "group fs":
                g.attrs["fs"] = 1024.0
            else:
                g["Z"].attrs["unit"] = "g"
    with pytest.raises(HarvibError, match="recording 'good'.*(checksum|damaged)"):
        Store(path, create=False).read_recording("good")
    report = check_store(path)
    assert not report.ok
    code, out, err = _run(capsys, "check", path)
    assert code == 2 and "recording 'good'" in out + err


def test_the_digest_is_over_every_attribute_and_stays_through_compact(tmp_path):
    path = str(tmp_path / "c.h5")
    store = Store(path)
    store.write_recording(_rec("good", 1), "good")
    store.write_recording(_rec("other", 2), "other")
    store.delete_recording("other")
    store.compact()  # the sample file is kept, its attributes unchanged: the digest still holds
    assert check_store(path).ok and store.read_recording("good").fs == 1000.0
    with h5py.File(path, "r") as f:
        g = f["recordings/good"]
        assert len(g.attrs[DIGEST]) == 64 and attributes_digest(g, ["Z"]) == g.attrs[DIGEST]
        assert attributes_digest(g, ["Z"]) != attributes_digest(f["recordings/good"], [])  # channels count
