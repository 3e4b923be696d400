"""Every command that writes: a missing output folder is created; a full disk, a read-only or unwritable folder,
a path under a file, a dangling symlink, /proc/self and over-long names end in exit 2 with a message naming the
file and what to do, never a traceback, nothing half-written, the store intact (issues 26 and 29)."""

from __future__ import annotations

import glob
import hashlib
import os
import subprocess
import time
from pathlib import Path

import pytest
from campaign_fixtures import RUNS, build_campaign_store
from needs import ROOT, mount_tmpfs, require
from writing_commands import REC, WRITING_COMMANDS, M

from harvib.cli.main import main


def digest(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return build_campaign_store(tmp_path_factory.mktemp("faults") / "day.h5", runs=RUNS[:2])


def run(capsys, argv):
    rc = main(argv)
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_every_writing_command_creates_a_missing_output_folder(store, tmp_path, capsys):
    """issue 26: calibrate --out/--save, stats --all --csv, spectrum --csv, export, report, ... into missing/a/b/."""
    failed = []
    for label, argv, outputs in WRITING_COMMANDS:
        out = tmp_path / label.replace(" ", "_").replace("-", "") / "missing" / "deeper"
        rc, _, err = run(capsys, argv(store, out))
        missing = [o for o in outputs if not (out / o).is_file()]
        if rc != 0 or missing:
            failed.append((label, rc, missing, err[-300:]))
    assert not failed, failed


@pytest.fixture
def full_disk(tmp_path):
    """A 20 MiB tmpfs holding the store, then filled to the last block (CI runs as root)."""
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    mount_tmpfs(mnt, "size=20m")
    try:
        store = build_campaign_store(mnt / "day.h5", runs=RUNS[:2])
        (mnt / "out").mkdir()
        st = os.statvfs(mnt)
        with open(mnt / "filler", "wb") as fh:
            os.posix_fallocate(fh.fileno(), 0, st.f_bavail * st.f_frsize)
        yield mnt, store
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def _store_state(mnt: Path) -> dict[str, str]:
    """Hashes of the store and its sample files (everything but the filler and the outputs)."""
    return {
        str(p.relative_to(mnt)): digest(p)
        for p in sorted(mnt.rglob("*"))
        if p.is_file() and p.name != "filler" and "out" not in p.relative_to(mnt).parts
    }


STORE_WRITERS = [
    ["meta", "{store}", REC, "--set", "notes=" + "n" * 4000],
    ["rename", "{store}", REC, "renamed"],
    ["relabel", "{store}", REC, "--channel", "Z", "--unit", "g"],
    [
        "ingest",
        str(
            Path(__file__).resolve().parents[2]
            / "sample_data"
            / "campaign"
            / "2025-09-14_field3_run01_frontframe.txt"
        ),
        "--store",
        "{store}",
    ],
    ["delete", "{store}", REC, "--yes"],
    ["compact", "{store}"],
]


def test_full_disk_every_writing_command_exits_2_with_a_message(full_disk, capsys):
    mnt, store = full_disk
    before = _store_state(mnt)
    out = mnt / "out"
    bad = []
    commands = [(label, argv(store, out / label.replace(" ", "_"))) for label, argv, _ in WRITING_COMMANDS]
    commands += [(a[0], [store if x == "{store}" else x for x in a]) for a in STORE_WRITERS]
    for label, argv in commands:
        rc, _, err = run(capsys, argv)
        if label in ("delete", "compact") and rc == 0:
            continue  # deleting and compacting need no new space: a success is right
        if rc != 2 or not ("the file system is full" in err or "No space left" in err) or "Traceback" in err:
            bad.append((label, rc, err[-400:]))
        if label not in ("delete", "compact"):
            assert _store_state(mnt) == before, label
    assert not bad, bad
    written = [p for p in out.rglob("*") if p.is_file()]
    assert not [p for p in written if p.name.startswith(".")], written  # no temporaries left
    assert not [p for p in written if p.suffix in (".csv", ".xlsx", ".pdf", ".toml", ".json", ".mat")], (
        written
    )


def _export(capsys, store, out, *more):
    return run(capsys, ["export", store, REC, "--format", "csv", "--out", str(out), *more])


def test_export_out_as_a_dangling_symlink(store, tmp_path, capsys):
    link = tmp_path / "dangling"
    link.symlink_to(tmp_path / "nowhere")
    rc, _, err = _export(capsys, store, link)
    assert rc == 2 and str(link) in err and "dangling symlink" in err and "Traceback" not in err
    assert not (tmp_path / "nowhere").exists()


def test_export_out_under_a_file(store, tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    rc, _, err = _export(capsys, store, tmp_path / "afile" / "sub")
    assert rc == 2 and "is a file, not a folder" in err and "Traceback" not in err
    assert (tmp_path / "afile").read_text() == "x"


def test_export_out_is_a_file(store, tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    rc, _, err = _export(capsys, store, tmp_path / "afile")
    assert rc == 2 and "afile" in err and "Traceback" not in err


def test_export_to_proc_self(store, capsys):
    rc, _, err = _export(capsys, store, "/proc/self")
    assert rc == 2 and "/proc/self" in err and "Traceback" not in err


def test_export_into_an_unwritable_folder(store, tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir()
    if (
        ROOT
    ):  # root ignores the mode bits: an immutable folder needs chattr, a read-only bind mount is simpler
        res = subprocess.run(["mount", "--bind", "-o", "ro", str(locked), str(locked)], capture_output=True)
        require(res.returncode == 0, f"cannot bind-mount a read-only folder here ({res.stderr!r})")
        subprocess.run(["mount", "-o", "remount,bind,ro", str(locked)], check=False)
    else:
        locked.chmod(0o555)
    try:
        rc, _, err = _export(capsys, store, locked)
        assert rc == 2 and str(locked) in err and "Traceback" not in err
        assert ("read-only" in err) or ("permission denied" in err)
        assert list(locked.iterdir()) == []
    finally:
        if ROOT:
            subprocess.run(["umount", str(locked)], check=False)
        locked.chmod(0o755)


def test_a_recording_name_of_300_characters_exports(tmp_path, capsys):
    """rename accepts long names; the export cuts the file stem and keeps it unique (ENAMETOOLONG before)."""
    store = build_campaign_store(tmp_path / "s.h5")
    long_a, long_b = "é" * 290 + "a", "é" * 290 + "b"
    assert main(["rename", store, REC, long_a]) == 0
    assert main(["rename", store, "day_run02_front", long_b]) == 0
    capsys.readouterr()
    for fmt in ("csv", "xlsx", "mat", "parquet"):
        rc, _, err = run(
            capsys, ["export", store, long_a, long_b, "--format", fmt, "--out", str(tmp_path / fmt)]
        )
        assert rc == 0, err
        names = [p.name for p in (tmp_path / fmt).iterdir()]
        assert all(len(n.encode()) <= 255 for n in names) and len(names) == (5 if fmt == "csv" else 3), names


def test_stale_temporaries_of_a_killed_export_are_removed_and_live_ones_kept(store, tmp_path, capsys):
    import fcntl

    out = tmp_path / "x"
    out.mkdir()
    stale = out / f".{REC}.xlsx.0123456789ab.tmp"
    stale.write_bytes(b"half")
    old = time.time() - 60
    os.utime(stale, (old, old))
    live = out / f".{REC}.csv.ba9876543210.tmp"  # a concurrent writer holds its lock
    live.write_bytes(b"busy")
    os.utime(live, (old, old))
    fresh = out / ".other.csv.aaaaaaaaaaaa.tmp"  # too young to be judged
    fresh.write_bytes(b"new")
    keep = out / ".notes.tmp"  # not ours
    keep.write_text("user file")
    fd = os.open(live, os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        rc, _, err = run(capsys, ["export", store, REC, "--format", "xlsx", "--out", str(out)])
    finally:
        os.close(fd)
    assert rc == 0, err
    assert not stale.exists() and live.exists() and fresh.exists() and keep.read_text() == "user file"
    assert not glob.glob(str(out / f".{REC}.xlsx.*.tmp"))


def test_missing_parent_of_a_single_file_output_is_checked_before_a_long_run(store, tmp_path, capsys):
    """calibrate refuses an --out under a file before fitting (the fit is not lost afterwards)."""
    (tmp_path / "f").write_text("x")
    rc, _, err = run(
        capsys,
        [
            "calibrate",
            M,
            "--store",
            store,
            "--recording",
            REC,
            "--param",
            "k4=1000:8000",
            "--out",
            str(tmp_path / "f" / "u.toml"),
        ],
    )
    assert rc == 2 and "--out" in err and "is a file, not a folder" in err
    assert not [line for line in err.splitlines() if line.startswith("calibrate:")], (
        err
    )  # no fit progress: not run


def test_export_out_through_a_symlink_loop(store, tmp_path, capsys):
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    rc, _, err = _export(capsys, store, tmp_path / "a" / "sub")
    assert rc == 2 and str(tmp_path / "a") in err and "symlink loop" in err and "Traceback" not in err


def test_a_single_file_output_name_of_260_characters_is_a_message(store, tmp_path, capsys):
    name = "s" * 260 + ".csv"
    rc, _, err = run(capsys, ["stats", store, "--all", "--csv", str(tmp_path / name)])
    assert rc == 2 and "--csv" in err and "name is too long" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
