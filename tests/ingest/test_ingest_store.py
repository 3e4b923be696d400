"""The campaign store: layout of docs/ingest_and_store.md, bit-exact round trips, idempotence, names, lock, atomicity."""

from __future__ import annotations

import glob
import hashlib
import os
import subprocess
import sys
import textwrap
import time
from datetime import datetime

import h5py
import numpy as np
import pytest
from ingest_helpers import START, xyz_channels

import harvib
from harvib.base.errors import HarvibError
from ingest import Recording, Store, read_file
from ingest.store import core as store_module
from ingest.writers import write_dasylab_asc, write_dhdas_mat, write_dhdas_txt, write_dhdas_uff

pytestmark = pytest.mark.filterwarnings("ignore::ingest.errors.IngestWarning")  # checked via .warnings

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def make_recording(n: int = 1000, seed: int = 0, name: str = "run.txt", **kw) -> Recording:
    chans = xyz_channels(n, seed)
    return Recording(
        fs=1000.0,
        start_time=START,
        channels=tuple(chans),
        raw_header="采样频率：1000Hz\t",
        source_path=f"/field/{name}",
        sha256=hashlib.sha256(f"{name}{seed}".encode()).hexdigest(),
        source_format="dhdas-txt",
        **kw,
    )


def file_digest(path) -> str:
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def test_layout_is_readable_with_plain_h5py(tmp_path):
    store = Store(tmp_path / "c.h5")
    rec = make_recording(warnings=("something odd",))
    result = store.write_recording(rec, position="front frame")
    assert result.name == "run" and not result.skipped
    with h5py.File(tmp_path / "c.h5", "r") as f:
        g = f["recordings/run"]
        assert list(g.keys()) == ["X", "Y", "Z"]
        assert g.attrs["start_time"] == "2025-09-14T10:20:30"
        assert g.attrs["source_file"] == "/field/run.txt" and g.attrs["source_sha256"] == rec.sha256
        assert g.attrs["source_format"] == "dhdas-txt" and g.attrs["raw_header"] == "采样频率：1000Hz\t"
        assert g.attrs["harvib_version"] == harvib.__version__
        ds = g["Z"]
        assert ds.dtype == np.float64 and ds.chunks is not None and ds.compression == "gzip"
        assert ds.attrs["fs"] == 1000.0 and ds.attrs["unit"] == "m/s²" and ds.attrs["axis"] == "Z"
        assert ds.attrs["description"] == "front frame Z"
        np.testing.assert_array_equal(ds[()], rec.channel("Z").data)
        assert "simulations" in f and "optimizations" in f


def test_round_trip_is_bit_exact_for_every_format(tmp_path):
    chans = xyz_channels(2560)
    files = {
        "a.txt": lambda p: write_dhdas_txt(p, chans, 1280.0, START),
        "b.asc": lambda p: write_dasylab_asc(p, chans, 1280.0, START),
        "c.mat": lambda p: write_dhdas_mat(p, chans, 1280.0),
        "d.uff": lambda p: write_dhdas_uff(p, chans, 1280.0, START),
    }
    store = Store(tmp_path / "c.h5")
    for fname, write in files.items():
        write(tmp_path / fname)
        rec = read_file(tmp_path / fname, channels=["X", "Y", "Z"] if fname.endswith(".mat") else None)
        assert rec.sha256 == file_digest(tmp_path / fname)
        name = store.write_recording(rec).name
        back = store.read_recording(name)
        assert back == rec
        for a, b in zip(back.channels, rec.channels, strict=True):
            assert a.data.tobytes() == b.data.tobytes()
    infos = store.list_recordings()
    assert [i.name for i in infos] == ["a", "b", "c", "d"]
    assert {i.source_format for i in infos} == {"dhdas-txt", "dasylab-asc", "dhdas-mat", "uff58"}
    assert all(i.fs == 1280.0 and i.n == 2560 and i.channels == ["X", "Y", "Z"] for i in infos)


def test_round_trip_keeps_nan_bits_and_odd_names(tmp_path):
    data = np.array([np.nan, -0.0, 1e-300, np.inf])
    from ingest import Channel

    rec = Recording(
        fs=65536.0,
        start_time=datetime(2016, 4, 18, 13, 49, 58, 123456),
        channels=(
            Channel(name="a/b", unit="", axis="", description="", data=data),
            Channel(name="Z向", unit="g", axis="Z", description="d", data=-data),
        ),
        raw_header="",
        source_path="x.uff",
        sha256="0" * 64,
        source_format="uff58",
    )
    store = Store(tmp_path / "c.h5")
    assert store.read_recording(store.write_recording(rec, name=".hidden/x").name) == rec


def test_same_sha256_is_a_no_op_that_says_so(tmp_path):
    store = Store(tmp_path / "c.h5")
    rec = make_recording()
    store.write_recording(rec)
    before = file_digest(tmp_path / "c.h5")
    again = store.write_recording(rec, name="other")
    assert again.skipped and again.name == "run" and "already in the store" in again.message
    assert file_digest(tmp_path / "c.h5") == before


def test_name_collisions_get_a_suffix(tmp_path):
    store = Store(tmp_path / "c.h5")
    names = [store.write_recording(make_recording(seed=k)).name for k in range(3)]
    assert names == ["run", "run_2", "run_3"]
    store.delete_recording("run_2")
    assert [i.name for i in store.list_recordings()] == ["run", "run_3"]
    assert store.read_recording("run_3") == make_recording(seed=2)
    with pytest.raises(HarvibError, match="no recording 'run_2'"):
        store.read_recording("run_2")


def test_runs_for_simulations_and_optimizations(tmp_path):
    store = Store(tmp_path / "c.h5")
    arrays = {
        "t": np.arange(2000) / 1000.0,
        "x1": np.sin(np.arange(2000.0)),
        "dof": np.array(["x1", "alpha"]),
    }
    attrs = {"model_toml": "[bodies]\n", "seed": 7, "fs": 1000.0, "internal_sources": True}
    assert store.write_run("simulations", "sim", arrays, attrs) == "sim"
    assert store.write_run("simulations", "sim", arrays, attrs) == "sim_2"
    assert store.write_run("simulations", "sim", {"t": np.zeros(3)}, attrs, overwrite=True) == "sim"
    got, got_attrs = store.read_run("simulations", "sim_2")
    np.testing.assert_array_equal(got["x1"], arrays["x1"])
    assert list(got["dof"]) == ["x1", "alpha"]
    assert (
        got_attrs["seed"] == 7
        and got_attrs["internal_sources"] is True
        and got_attrs["model_toml"] == "[bodies]\n"
    )
    assert store.read_run("simulations", "sim")[0]["t"].shape == (3,)
    assert (
        sorted(store.list_runs("simulations")) == ["sim", "sim_2"] and store.list_runs("optimizations") == []
    )
    with pytest.raises(HarvibError, match="run kind"):
        store.list_runs("nonsense")


def test_missing_or_foreign_files_are_refused(tmp_path):
    with pytest.raises(HarvibError, match="no such store"):
        Store(tmp_path / "none.h5", create=False)
    (tmp_path / "junk.h5").write_bytes(b"not hdf5")
    with pytest.raises(HarvibError, match="not a readable HDF5 store"):
        Store(tmp_path / "junk.h5")


def test_a_failed_write_leaves_the_store_unchanged(tmp_path, monkeypatch):
    store = Store(tmp_path / "c.h5")
    store.write_recording(make_recording())
    before = file_digest(tmp_path / "c.h5")
    real = store_module._write_recording_group

    def half_then_fail(parent, name, rec, position):
        real(parent, name, rec, position)
        raise KeyboardInterrupt  # Ctrl-C after the data went in, before the commit

    monkeypatch.setattr(store_module, "_write_recording_group", half_then_fail)
    with pytest.raises(KeyboardInterrupt):
        store.write_recording(make_recording(seed=5))
    assert file_digest(tmp_path / "c.h5") == before
    assert not glob.glob(str(tmp_path / ".c.h5.tmp-*"))
    assert [i.name for i in store.list_recordings()] == ["run"]


def test_permissions_follow_the_umask_then_the_store(tmp_path):
    """A new store gets 0666 less the umask (as open() gives); a commit keeps the store's own mode."""
    old = os.umask(0o027)
    try:
        store = Store(tmp_path / "c.h5")
    finally:
        os.umask(old)
    path = tmp_path / "c.h5"
    assert path.stat().st_mode & 0o777 == 0o640
    path.chmod(0o604)
    store.write_recording(make_recording())
    assert path.stat().st_mode & 0o777 == 0o604


def test_discard_if_empty_removes_only_an_empty_store_and_its_lock(tmp_path):
    empty, full = Store(tmp_path / "e.h5"), Store(tmp_path / "f.h5")
    full.write_recording(make_recording())
    assert full.discard_if_empty() is False and (tmp_path / "f.h5").exists()
    assert empty.discard_if_empty() is True
    assert not (tmp_path / "e.h5").exists() and not (tmp_path / "e.h5.lock").exists()


def _python(code: str) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=REPO + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(code)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=REPO,
    )


def test_a_second_writer_gets_a_clear_message(tmp_path):
    path = tmp_path / "c.h5"
    store = Store(path)
    holder = _python(f"""
        import time
        from filelock import FileLock
        with FileLock({str(path) + ".lock"!r}):
            print("locked", flush=True)
            time.sleep(30)
    """)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(HarvibError, match="another process is writing this store"):
            store.write_recording(make_recording())
    finally:
        holder.kill()
        holder.wait()
    assert store.list_recordings() == []
    store.write_recording(make_recording())  # the lock is free again
    assert len(store.list_recordings()) == 1


WRITER = """
    import hashlib, sys
    import numpy as np
    from ingest import Channel, Recording, Store
    from ingest.store import core as store_module
    real = store_module._write_recording_group
    def announced(*args):  # say when the data starts going into the temporary copy
        print("writing", flush=True)
        real(*args)
    store_module._write_recording_group = announced
    store = Store(sys.argv[1])
    rng = np.random.default_rng(0)
    for k in range(1000):
        data = [rng.normal(size=200_000) for _ in range(3)]
        rec = Recording(fs=1000.0, start_time=None, source_format="dhdas-txt", raw_header="",
            channels=tuple(Channel(name=a, unit="g", axis=a, description="", data=d) for a, d in zip("XYZ", data)),
            source_path=f"r{k:03d}.txt", sha256=hashlib.sha256(str(k).encode()).hexdigest())
        print("begin", k, flush=True)
        store.write_recording(rec)
        print("done", k, flush=True)
"""


@pytest.mark.parametrize("delay_s", [0.0, 0.03, 0.12])
def test_kill_9_mid_ingest_leaves_exactly_the_committed_recordings(tmp_path, delay_s):
    path = tmp_path / "c.h5"
    Store(path)
    code = WRITER.replace("sys.argv[1]", repr(str(path)))
    child = _python(code)
    done: list[int] = []
    in_flight = -1
    try:
        while True:
            line = child.stdout.readline().split()
            assert line, child.stderr.read()
            if line[0] == "done":
                done.append(int(line[1]))
            if line[0] == "begin":
                in_flight = int(line[1])
            if line[0] == "writing" and in_flight == 2:
                time.sleep(delay_s)
                child.kill()  # SIGKILL inside the transaction: no cleanup, no atexit, no flush
                break
    finally:
        child.wait()
    done += [int(ln.split()[1]) for ln in child.stdout.read().splitlines() if ln.startswith("done")]
    store = Store(path, create=False)
    names = [i.name for i in store.list_recordings()]
    committed = [f"r{k:03d}" for k in done]
    assert names in (committed, committed + [f"r{len(done):03d}"])  # the last one only if os.replace ran
    rng = np.random.default_rng(0)
    for name in names:  # every recording held is complete and exact
        rec = store.read_recording(name)
        for ch in rec.channels:
            np.testing.assert_array_equal(ch.data, rng.normal(size=200_000))
    if names == committed and len(done) == 2:  # killed inside the commit of r002, before os.replace,
        # so its temporary copy is still there
        assert glob.glob(str(tmp_path / ".c.h5.tmp-*"))
    store.write_recording(make_recording())  # the next writer removes the dead writer's temp file
    assert not glob.glob(str(tmp_path / ".c.h5.tmp-*"))
