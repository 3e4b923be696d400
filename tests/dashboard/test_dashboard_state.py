"""Store selection and the upload-ingest helper of dashboard/state.py."""

from dashboard_helpers import write_export

import ingest
from dashboard import state


def test_store_path_from_argv():
    assert state.store_path_from_argv(["--store", "/data/c.h5"]) == "/data/c.h5"
    assert state.store_path_from_argv(["--other", "1"]) is None


def test_ingest_bytes_stores_a_good_export_and_reports_a_bad_one(tmp_path):
    good = tmp_path / "src" / "run_a.txt"
    good.parent.mkdir()
    write_export(good, duration_s=2.0)
    store = tmp_path / "c.h5"
    files = [("run_a.txt", good.read_bytes()), ("broken.txt", b"this is not an export\n1 2 x\n")]
    out = state.ingest_bytes(files, store)
    assert [o.ok for o in out] == [True, False]
    assert out[0].name == "run_a"
    assert "broken.txt" in out[1].message
    rec = ingest.Store(store).read_recording("run_a")
    assert rec.channel_names == ("X", "Y", "Z") and rec.fs == 200.0 and rec.n_samples == 400
    # The same bytes again are a no-op that says so (same SHA-256).
    again = state.ingest_bytes(files[:1], store)
    assert again[0].ok and "already" in again[0].message
    assert [r.name for r in ingest.Store(store).list_recordings()] == ["run_a"]


def test_ingest_bytes_message_does_not_leak_the_temp_folder(tmp_path):
    out = state.ingest_bytes([("empty.mat", b"")], tmp_path / "c.h5")
    assert not out[0].ok
    assert "harvib-upload-" not in out[0].message
