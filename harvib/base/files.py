"""Writing an output file so that a failure never leaves it half-written.

The new content goes to a fresh hidden file beside the target, created with ``O_EXCL`` and
``O_NOFOLLOW`` (never an existing file or a planted symlink) and mode 0666 less the umask, as
``open()`` gives; ``os.umask()`` is not used, because it changes the mask process-wide and the
dashboard is threaded. On success the file is fsynced and renamed over the target (``os.replace``,
atomic on POSIX); on any failure it is removed and the target is left as it was.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

_CREATE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)


@contextlib.contextmanager
def replaced_atomically(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a new empty temporary path beside ``path``; write it in the block, and it replaces ``path``.

    OSError (missing folder, full disk, no permission) propagates; callers turn it into their own error."""
    out = Path(path)
    tmp = out.with_name(f".{out.name}.{secrets.token_hex(6)}.tmp")
    os.close(os.open(tmp, _CREATE, 0o666))
    try:
        yield tmp
        fsync_file(tmp)
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_atomically(path: str | os.PathLike, data: bytes | str) -> Path:
    """Write ``data`` (str as UTF-8) to ``path`` through :func:`replaced_atomically`; returns the path."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    with replaced_atomically(path) as tmp:
        tmp.write_bytes(raw)
    return Path(path)


def fsync_file(path: str | os.PathLike) -> None:
    """Flush a written file's bytes to the disk."""
    with open(path, "rb+") as fh:
        os.fsync(fh.fileno())


def fsync_dir(path: str | os.PathLike) -> None:
    """Flush a folder's entries (a rename into it) to the disk; a folder that cannot be opened is skipped."""
    with contextlib.suppress(OSError):
        dir_fd = os.open(path or ".", os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
