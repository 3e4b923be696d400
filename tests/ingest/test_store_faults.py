"""Faults while writing the store: full disk, read-only folder/mount/store, locks across users, kill -9.

Each fault gets exit 2, a message naming the store and the problem, no traceback, no segfault, the store
unchanged, and no temporary copy or lock file left behind. The full-disk and read-only-mount cases mount
a small tmpfs and so need root (CI runs as root); the other-user cases drop to ``nobody`` in the child.
"""

from __future__ import annotations

import glob
import hashlib
import os
import pwd
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from needs import mount_tmpfs, require_root

from harvib.base.errors import HarvibError
from ingest import Store
from ingest.store.lock import WriterLock, is_held

REPO = Path(__file__).resolve().parents[2]
CAMPAIGN = REPO / "sample_data" / "campaign"
RUN01 = CAMPAIGN / "2025-09-14_field3_run01_frontframe.txt"
needs_root = pytest.mark.usefixtures("root")


@pytest.fixture
def root():
    require_root("mounting a tmpfs and switching users")  # skipped off CI, failed in CI


def digest(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _as_nobody() -> list[str]:
    """``setpriv`` to nobody (no capabilities left: checked by the refusals the tests expect)."""
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        pytest.fail("setpriv (util-linux) is needed to run a child as nobody")
    ids = pwd.getpwnam("nobody")
    return [setpriv, f"--reuid={ids.pw_uid}", f"--regid={ids.pw_gid}", "--clear-groups"]


# What a child needs to import harvib: the modules `harvib ingest` and `harvib list` load, by top-level name.
_IMPORTED = """
import os, sys, sysconfig, tempfile
from harvib.cli.main import main
d = tempfile.mkdtemp()
import contextlib, io
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    main(["ingest", sys.argv[1], "--store", os.path.join(d, "c.h5")]); main(["list", os.path.join(d, "c.h5")])
site = sysconfig.get_paths()["purelib"]
print("\\n".join(sorted({m.split(".")[0] for m, mod in list(sys.modules.items())
                         if (getattr(mod, "__file__", None) or "").startswith(site)})))
"""
_READABLE: list[str] = []


def _nobody_can_read(path: Path) -> bool:
    return subprocess.run([*_as_nobody(), "test", "-r", str(path)], capture_output=True).returncode == 0


def nobody_pythonpath() -> str:
    """PYTHONPATH for a child run as ``nobody``: the checkout when nobody can read it and the venv, else (a fresh
    clone under a 0700 folder such as a home or ``mktemp -d``) a world-readable copy of the packages and of the
    third-party modules the commands import, made once per session and removed at exit."""
    import atexit
    import sysconfig

    site = Path(sysconfig.get_paths()["purelib"])
    if _nobody_can_read(REPO / "ingest" / "__init__.py") and _nobody_can_read(site):
        return str(REPO)
    if not _READABLE:
        top = Path(tempfile.mkdtemp(prefix="harvib-nobody-"))
        atexit.register(shutil.rmtree, top, True)
        out = subprocess.run(
            [sys.executable, "-c", _IMPORTED, str(RUN01)],
            capture_output=True,
            text=True,
            env=dict(os.environ, PYTHONPATH=str(REPO)),
            check=True,
        ).stdout.split()
        for name in ("harvib", "ingest", "toolkit", "sample_data"):
            shutil.copytree(REPO / name, top / name, ignore=shutil.ignore_patterns("__pycache__"))
        for name in out:
            for src in [site / name, site / f"{name}.py", *site.glob(f"{name}.libs")]:
                if src.is_dir():
                    shutil.copytree(src, top / src.name, ignore=shutil.ignore_patterns("__pycache__"))
                elif src.exists():
                    shutil.copy2(src, top / src.name)
        for root, _dirs, files in os.walk(top):
            os.chmod(root, 0o755)
            for f in files:
                os.chmod(
                    os.path.join(root, f), 0o644 if not os.access(os.path.join(root, f), os.X_OK) else 0o755
                )
        _READABLE.append(str(top))
    return _READABLE[0]


def harvib(*argv, user: str | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run the CLI in a child process (a segfault shows as rc -11), optionally as ``nobody``."""
    path = nobody_pythonpath() if user == "nobody" else str(REPO)
    env = dict(os.environ, PYTHONPATH=path, HOME=tempfile.gettempdir())
    if path != str(REPO):  # files of the checkout (the sample exports) from the readable copy
        argv = tuple(
            path + str(a)[len(str(REPO)) :] if str(a).startswith(str(REPO) + os.sep) else a for a in argv
        )
    prefix = _as_nobody() if user == "nobody" else []
    return subprocess.run(
        [*prefix, sys.executable, "-m", "harvib.cli.main", *map(str, argv)],
        capture_output=True,
        text=True,
        env=env,
        cwd=tempfile.gettempdir(),
        timeout=timeout,
    )


def assert_clean_refusal(res: subprocess.CompletedProcess, store: Path, before: str, *words: str) -> None:
    assert res.returncode == 2, (res.returncode, res.stderr[-2000:])
    assert "Traceback" not in res.stderr and "Segmentation" not in res.stderr, res.stderr[-2000:]
    assert str(store) in res.stderr and "the store is unchanged" in res.stderr, res.stderr
    for w in words:
        assert w in res.stderr, res.stderr
    assert digest(store) == before
    assert not glob.glob(str(store.parent / f".{store.name}.tmp-*"))
    assert not Path(str(store) + ".lock").exists()


@pytest.fixture
def shared_dir():
    """A folder outside pytest's private (0700) tmp tree, so that ``nobody`` can reach it."""
    d = Path(tempfile.mkdtemp(prefix="harvib-faults-"))
    d.chmod(0o755)
    try:
        yield d
    finally:
        shutil.rmtree(d, ignore_errors=True)


@pytest.fixture
def tmpfs(shared_dir):
    mnt = shared_dir / "mnt"
    mnt.mkdir()
    mount_tmpfs(mnt, "size=1m,mode=0777")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def _small_store(path: Path) -> str:
    import warnings

    from ingest import read_file

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        Store(path).write_recording(read_file(CAMPAIGN / "2025-09-14_field3_run03_frontframe_X.txt"))
    return digest(path)


@needs_root
def test_full_disk_is_a_message_not_a_segfault(tmpfs):
    store = tmpfs / "c.h5"
    before = _small_store(store)
    res = harvib(
        "ingest", CAMPAIGN / "2025-09-14_field3_run04_frontframe.txt", "--store", store
    )  # 2 MB > 1 MB
    assert_clean_refusal(res, store, before, "the file system is full")
    assert harvib("list", store).returncode == 0


@needs_root
def test_read_only_mount(tmpfs):
    store = tmpfs / "c.h5"
    before = _small_store(store)
    subprocess.run(["mount", "-o", "remount,ro", str(tmpfs)], check=True)
    res = harvib("ingest", RUN01, "--store", store)
    assert_clean_refusal(res, store, before, "read-only")


@needs_root
def test_read_only_folder_for_another_user(shared_dir):
    store = shared_dir / "c.h5"  # the folder is 0755 root: nobody may read the store, not write next to it
    before = _small_store(store)
    res = harvib("ingest", RUN01, "--store", store, user="nobody")
    assert_clean_refusal(res, store, before, "permission denied")
    assert harvib("list", store, user="nobody").returncode == 0  # reading still works


@needs_root
@pytest.mark.parametrize("user", ["nobody", None])
def test_read_only_store(shared_dir, user):
    shared_dir.chmod(0o777)  # the folder is writable: only the store's own mode says no (also to root)
    store = shared_dir / "c.h5"
    before = _small_store(store)
    store.chmod(0o444)
    res = harvib("ingest", RUN01, "--store", store, user=user)
    assert_clean_refusal(res, store, before, "the store is read-only (mode 0444)")


HOLDER = """
import sys, time
from ingest.store.lock import WriterLock
lock = WriterLock(sys.argv[1], timeout_s=1, what="test")
lock.acquire()
print("locked", flush=True)
time.sleep(60)
"""


@needs_root
def test_a_lock_taken_by_one_user_is_respected_then_taken_over_by_another(shared_dir):
    os.umask(old := os.umask(0o022))
    shared_dir.chmod(0o777)
    store = shared_dir / "c.h5"
    before = _small_store(store)
    lock = Path(str(store) + ".lock")
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(lock)],
        stdout=subprocess.PIPE,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        assert lock.stat().st_mode & 0o777 == 0o666 & ~old and lock.stat().st_uid == 0
        busy = harvib("ingest", RUN01, "--store", store, user="nobody")
        assert busy.returncode == 2 and "Traceback" not in busy.stderr
        assert (
            f"another process is writing this store (lock {lock} is held by process {holder.pid})"
            in busy.stderr
        )
        assert digest(store) == before
    finally:
        holder.send_signal(signal.SIGKILL)  # dies holding it: root's lock file stays behind
        holder.wait()
    assert lock.exists() and not is_held(str(lock))
    res = harvib("ingest", RUN01, "--store", store, user="nobody")
    assert res.returncode == 0, res.stderr
    assert f"reused the lock file left by process {holder.pid}" in res.stderr
    assert not lock.exists() and digest(store) != before


def test_lock_file_mode_is_0666_less_the_umask_and_goes_when_released(tmp_path):
    old = os.umask(0o002)
    try:
        with WriterLock(str(tmp_path / "x.lock"), timeout_s=0.1, what="x"):
            assert (tmp_path / "x.lock").stat().st_mode & 0o777 == 0o664
            assert is_held(str(tmp_path / "x.lock"))
    finally:
        os.umask(old)
    assert not (tmp_path / "x.lock").exists() and not is_held(str(tmp_path / "x.lock"))


def test_a_waiter_never_shares_the_lock_with_a_holder_that_removed_the_file(tmp_path):
    """The holder unlinks the file on release; whoever gets the lock then holds the file at the path."""
    path = str(tmp_path / "x.lock")
    first = WriterLock(path, timeout_s=0.1, what="x")
    first.acquire()
    with pytest.raises(HarvibError, match="another process is writing"):
        WriterLock(path, timeout_s=0.1, what="x").acquire()
    first.release()
    second, third = WriterLock(path, timeout_s=0.1, what="x"), WriterLock(path, timeout_s=0.1, what="x")
    second.acquire()
    with pytest.raises(HarvibError, match="another process is writing"):
        third.acquire()
    second.release()
    assert not os.path.exists(path)


def test_kill_9_mid_ingest_then_the_next_ingest_cleans_up_and_says_so(tmp_path):
    store = tmp_path / "c.h5"
    Store(store)
    env = dict(os.environ, PYTHONPATH=str(REPO))
    child = subprocess.Popen(
        [sys.executable, "-m", "harvib.cli.main", "ingest", str(CAMPAIGN), "--store", str(store)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
    )
    deadline = time.monotonic() + 60
    while (
        not glob.glob(str(tmp_path / ".c.h5.tmp-*")) and child.poll() is None and time.monotonic() < deadline
    ):
        time.sleep(0.005)
    child.kill()
    child.wait()
    temps = glob.glob(str(tmp_path / ".c.h5.tmp-*"))
    assert temps and Path(str(store) + ".lock").exists()  # killed inside the batch: both are left behind
    listing = harvib("list", store)
    assert listing.returncode == 0 and f"{temps[0]}: a temporary copy" in listing.stdout, listing
    res = harvib("ingest", RUN01, "--store", store)
    assert res.returncode == 0, res.stderr
    assert f"removed {os.path.basename(temps[0])}" in res.stderr
    assert f"reused the lock file left by process {child.pid}" in res.stderr
    assert not glob.glob(str(tmp_path / ".c.h5.tmp-*")) and not Path(str(store) + ".lock").exists()
    assert [i.name for i in Store(store, create=False).list_recordings()] == [
        "2025-09-14_field3_run01_frontframe"
    ]
