"""The files of a store on disk (docs/store.md): the index ``<store>.h5`` and one sample file per recording in
``<store>.h5.d/``, linked from ``/recordings/<name>`` by an HDF5 external link; temp files, fsync, orphans.

A sample file is written once under a temporary name, fsynced and renamed into the data folder before the
index that links it is committed; it is never changed afterwards, so it cannot be half-written. A file in
the data folder that the committed index does not link (a writer died between the two renames, or a delete
removed its link) is an orphan and is removed by the next writer.

The store removes only what it made (docs/store.md, "What the store touches"): a regular file named
``<16 hex digits>.h5`` directly inside its own data folder, reached without a symlink (``own_sample_path``);
a data folder that is a symlink is refused for writing (``check_data_dir``), so a crafted store or a
symlinked folder can never make a writer delete a file elsewhere.
"""

from __future__ import annotations

import contextlib
import glob
import os
import re
import secrets
import stat

import h5py

from harvib.base.errors import HarvibError
from harvib.base.files import fsync_dir, fsync_file

DATA_SUFFIX = ".d"
DATA_EXT = ".h5"
LINK_TARGET = "/recording"  # the group inside a sample file that /recordings/<name> links to
IN_FLIGHT: set[str] = set()  # temp and sample files of this process's open commits: never swept as leftovers
SAMPLE_NAME = re.compile(r"[0-9a-f]{16}" + re.escape(DATA_EXT))  # the names new_data_name gives


def data_dir(store_path: str) -> str:
    return store_path + DATA_SUFFIX


def temp_path(store_path: str) -> str:
    """A new hidden temporary name next to the store, ``.<store>.tmp-<random>`` (removed if a writer dies)."""
    d, base = os.path.split(store_path)
    return os.path.join(d, f".{base}.tmp-{secrets.token_hex(8)}")


def temp_pattern(store_path: str) -> str:
    d, base = os.path.split(store_path)
    return os.path.join(d, f".{base}.tmp-*")


def create_private(tmp: str, like: str) -> None:
    """Create ``tmp`` with 0666 less the umask (as open() does, no process-wide os.umask round trip); when
    ``like`` exists, give it that file's permissions."""
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    IN_FLIGHT.add(os.path.normpath(tmp))
    with contextlib.suppress(FileNotFoundError):
        os.chmod(tmp, os.stat(like).st_mode & 0o7777)


def new_data_name(store_path: str) -> str:
    """A free sample-file name, relative to the store's folder (``c.h5.d/<random>.h5``, as the link holds it)."""
    folder = data_dir(store_path)
    while True:
        name = secrets.token_hex(8) + DATA_EXT
        if not os.path.exists(os.path.join(folder, name)):
            return os.path.join(os.path.basename(folder), name)


def publish(tmp: str, store_path: str, relative: str) -> str:
    """fsync ``tmp`` and rename it to ``relative`` (under the store's folder); returns the absolute path."""
    fsync_file(tmp)
    final = os.path.normpath(os.path.join(os.path.dirname(store_path), relative))
    folder = os.path.dirname(final)
    if not os.path.isdir(folder):  # who may write the store's folder may write its data folder (as replacing
        os.makedirs(folder, exist_ok=True)  # the index in that folder is how a store is written)
        with contextlib.suppress(OSError):
            os.chmod(folder, os.stat(os.path.dirname(folder)).st_mode & 0o7777)
    IN_FLIGHT.add(final)
    os.replace(tmp, final)
    IN_FLIGHT.discard(os.path.normpath(tmp))
    fsync_dir(os.path.dirname(final))
    return final


def linked_files(f: h5py.File, store_path: str) -> set[str]:
    """Absolute paths of the sample files the index ``f`` links."""
    out = set()
    if "recordings" not in f:
        return out
    for name in f["recordings"]:
        link = f["recordings"].get(name, getlink=True)
        if isinstance(link, h5py.ExternalLink):
            out.add(os.path.normpath(os.path.join(os.path.dirname(store_path), link.filename)))
    return out


def check_data_dir(store_path: str) -> None:
    """Refuse to write a store whose data folder is a symlink or not a folder (reading it stays allowed):
    a writer removes orphan sample files there, and must never do so in a folder the store does not own."""
    folder = data_dir(store_path)
    try:
        st = os.lstat(folder)
    except FileNotFoundError:
        return
    if stat.S_ISLNK(st.st_mode):
        raise HarvibError(
            f"{store_path}: its data folder {folder} is a symlink (to {os.readlink(folder)}): refused "
            "for writing, as a writer removes files there; replace the symlink with the folder itself "
            "(mv) to change the store (reading it works as it is); the store is unchanged"
        )
    if not stat.S_ISDIR(st.st_mode):
        raise HarvibError(
            f"{store_path}: {folder} should be the store's data folder but is not a folder; move it "
            "away to change the store; the store is unchanged"
        )


def own_sample_path(store_path: str, filename: str) -> str | None:
    """The absolute path of the store's own sample file that an external link's ``filename`` names, or None.

    Own means: ``<store>.d/<16 hex digits>.h5`` relative to the store's folder (the form ``new_data_name``
    writes), the data folder a real folder (not a symlink), and the file a regular file (not a symlink),
    which resolves to the same place (so no path component escapes the store's folder)."""
    folder = data_dir(store_path)
    parts = filename.split("/")
    if len(parts) != 2 or parts[0] != os.path.basename(folder) or not SAMPLE_NAME.fullmatch(parts[1]):
        return None
    path = os.path.join(folder, parts[1])
    try:
        if not stat.S_ISDIR(os.lstat(folder).st_mode) or not stat.S_ISREG(os.lstat(path).st_mode):
            return None
    except OSError:
        return None
    if os.path.realpath(path) != os.path.join(os.path.realpath(folder), parts[1]):
        return None
    return path


def remove_own(store_path: str, path: str) -> bool:
    """Remove ``path`` if it is (still) one of the store's own sample files; True if removed (call under the lock)."""
    folder = data_dir(store_path)
    if (
        os.path.dirname(path) != folder
        or own_sample_path(store_path, f"{os.path.basename(folder)}/{os.path.basename(path)}") != path
    ):
        return False
    try:
        os.remove(path)
    except OSError:
        return False
    return True


def remove_orphans(store_path: str, keep: set[str]) -> None:
    """Remove the store's own sample files (``own_sample_path``) that are not in ``keep`` (call under the lock);
    any other file in the data folder, and everything behind a symlink, is left alone."""
    folder = data_dir(store_path)
    try:
        if not stat.S_ISDIR(os.lstat(folder).st_mode):
            return
        names = os.listdir(folder)
    except OSError:
        return
    for name in names:
        path = os.path.join(folder, name)
        if SAMPLE_NAME.fullmatch(name) and os.path.normpath(path) not in keep | IN_FLIGHT:
            remove_own(store_path, path)


def size_bytes(store_path: str) -> int:
    """The bytes the store takes on disk: its index plus its data folder."""
    total = os.path.getsize(store_path) if os.path.exists(store_path) else 0
    for path in glob.glob(os.path.join(data_dir(store_path), "*")):
        with contextlib.suppress(OSError):
            total += os.path.getsize(path)
    return total
