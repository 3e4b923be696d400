"""The store's writer lock: an OS lock (``flock``) on ``<store>.lock`` that dies with its process.

- The kernel drops the lock when the holder exits, also on kill -9, so a lock from a dead process never
  blocks the next writer; its leftover file is reused and the reuse is reported.
- The file is created 0666 less the umask, and a file another user left is locked through a read-only
  descriptor (``flock`` needs no write access), so every user who may write the store can take the lock.
- The holder records its PID in the file (for the "held by process N" message) and removes the file when
  it releases the lock. A waiter that locked a file which was meanwhile removed or replaced retries on the
  file now at the path, so removal never lets two writers in.

Inside one process, :data:`INDEX_LOCK` keeps threads from opening or closing an index while another reads it.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import threading
import time
from collections.abc import Iterator

from harvib.base.errors import HarvibError

_POLL_S = 0.05

# One thread reading the summary's variable-length strings while another opened or closed its own h5py.File of
# the same index (a campaign's recordings mapped over a thread pool, each task opening the store) crashed the
# process with SIGSEGV inside h5py's Dataset.__getitem__: HDF5 shares one file structure between the handles,
# and h5py's own lock is not held over the whole read. Opening and closing an index for reading
# (``Store._read``) and the summary read (``summary.load``) take INDEX_LOCK (tests/ingest/test_store_threads.py).
INDEX_LOCK = threading.RLock()


class LockBusy(HarvibError):
    """Another live process holds the lock."""


def _open(path: str) -> tuple[int, bool]:
    """A descriptor on the lock file (created when missing) and whether it is writable."""
    flags = os.O_CLOEXEC | getattr(os, "O_NOFOLLOW", 0)
    try:
        return os.open(path, os.O_RDWR | os.O_CREAT | flags, 0o666), True
    except PermissionError as denied:
        # another user's lock file in a folder we may write: flock works on a read-only descriptor
        try:
            return os.open(path, os.O_RDONLY | flags), False
        except FileNotFoundError:
            raise denied from None  # no file, and we may not create one: the folder is not writable


def _read_pid(fd: int) -> int | None:
    try:
        text = os.pread(fd, 64, 0).decode("ascii", "replace").strip()
        return int(text) if text else None
    except (OSError, ValueError):
        return None


def pid_alive(pid: int) -> bool:
    """True if a process with this PID exists (it may belong to another user)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return pid > 0


class WriterLock:
    """Exclusive lock on ``path`` (``with WriterLock(p, timeout_s=1.0, what=store) as lock: lock.notes``)."""

    def __init__(self, path: str, *, timeout_s: float, what: str):
        self.path, self.timeout_s, self.what = path, timeout_s, what
        self.notes: list[str] = []
        self._fd: int | None = None

    def acquire(self) -> None:
        deadline = time.monotonic() + self.timeout_s
        while True:
            fd, writable = _open(self.path)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read_pid(fd)
                os.close(fd)
                if time.monotonic() >= deadline:
                    who = f" by process {holder}" if holder else ""
                    raise LockBusy(
                        f"{self.what}: another process is writing this store (lock {self.path} is "
                        f"held{who}); wait for it to finish and try again"
                    ) from None
                time.sleep(_POLL_S)
                continue
            except BaseException:
                os.close(fd)
                raise
            if self._still_at_path(fd):
                break
            os.close(fd)  # the holder we waited for removed (or replaced) the file: lock the one there now
        self._fd = fd
        old = _read_pid(fd)
        if old is not None and old != os.getpid():
            self.notes.append(
                f"{self.what}: reused the lock file left by process {old}, which is no longer "
                "running; it is removed when this command ends"
            )
        if writable:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, 0)
                os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)

    def _still_at_path(self, fd: int) -> bool:
        try:
            here = os.stat(self.path, follow_symlinks=False)
        except FileNotFoundError:
            return False
        mine = os.fstat(fd)
        return (here.st_ino, here.st_dev) == (mine.st_ino, mine.st_dev)

    def release(self) -> None:
        """Remove the file while still holding the lock, then drop the lock."""
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.path)
        os.close(self._fd)
        self._fd = None

    def __enter__(self) -> WriterLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def is_held(path: str) -> bool:
    """True if a live process holds the lock at ``path`` (creates nothing, takes nothing for long)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
    except OSError as exc:
        return exc.errno not in (errno.ENOENT, errno.ENOTDIR)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)
    return False


@contextlib.contextmanager
def locked(path: str, *, timeout_s: float, what: str) -> Iterator[WriterLock]:
    """Hold the writer lock for the duration of the ``with`` block."""
    lock = WriterLock(path, timeout_s=timeout_s, what=what)
    lock.acquire()
    try:
        yield lock
    finally:
        lock.release()
