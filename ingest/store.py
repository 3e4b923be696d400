"""The campaign store: one HDF5 file per campaign, layout of docs/ingest_and_store.md, readable with plain h5py.

Every change is copy-on-write: the store is copied to a hidden temporary file next to it, the
change is written and flushed there, and ``os.replace`` swaps it in. A crash, Ctrl-C or kill -9
at any moment leaves either the old or the new store, never a half-written one. An OS lock on
``<store>.lock`` (``ingest.lock``) keeps a second writer out with a clear message; it dies with its
process and its file is removed when the writer ends. A temporary copy left by a killed writer is
removed by the next writer, which says so (``Store.notes``). An OS error while writing (full disk,
read-only folder or store) becomes a ``StoreWriteError`` naming the store; the old store is kept.
Reads are validated by ``ingest.store_check``: a damaged recording gives a message naming the store,
the recording and the field, and data stored outside the file is refused unless ``allow_external``.
"""

from __future__ import annotations

import contextlib
import errno
import glob
import json
import os
import re
import secrets
import shutil
from collections.abc import Iterator
from dataclasses import dataclass

import h5py
import numpy as np

import harvib
from harvib.base.errors import HarvibError
from ingest import lock as lock_module
from ingest import store_check
from ingest.recording import Channel, Recording

LAYOUT_VERSION = 1
RUN_KINDS = {"simulations": "simulations", "simulation": "simulations", "optimizations": "optimizations",
             "optimization": "optimizations"}
_STR = h5py.string_dtype("utf-8")
ENV_ALLOW_EXTERNAL = "HARVIB_ALLOW_EXTERNAL"  # "1": read data stored outside the file (``--allow-external``)
_WRITE_ERRNOS = {errno.ENOSPC: "the file system is full", errno.EDQUOT: "the disk quota is exceeded",
                 errno.EROFS: "the file system is read-only", errno.EACCES: "permission denied",
                 errno.EPERM: "operation not permitted", errno.EFBIG: "the file is too large for this file system"}


class StoreWriteError(HarvibError):
    """The OS refused a write to the store (full disk, read-only folder, permissions); the store is unchanged."""


@dataclass(frozen=True)
class WriteResult:
    """What a write did: the store name used, whether it was skipped (same SHA-256 already there)."""

    name: str
    skipped: bool
    message: str


@dataclass(frozen=True)
class RecordingInfo:
    """One line of ``harvib list``: a recording's name, fs (Hz), sample count, start, channels, source."""

    name: str
    fs: float
    n: int
    start: str
    channels: list[str]
    source: str
    sha256: str
    source_format: str
    position: str = ""
    problem: str = ""  # non-empty: the recording is damaged (what ``read_recording`` would refuse)

    def to_json(self) -> dict:
        return {"name": self.name, "fs": self.fs, "n": self.n, "start": self.start, "channels": self.channels,
                "source": self.source, "sha256": self.sha256, "source_format": self.source_format,
                "position": self.position, "problem": self.problem}


def _clean_name(name: str) -> str:
    """An HDF5 link name: no '/', not '.' or empty, no leading dot (hidden temp names start with '.')."""
    name = name.replace("/", "_").replace("\\", "_").strip()
    name = re.sub(r"^\.+", "_", name)
    return name or "recording"


def _free_name(base: str, taken: set[str]) -> str:
    """``base``, or ``base_2``, ``base_3`` … when it is taken."""
    final, k = base, 2
    while final in taken:
        final = f"{base}_{k}"
        k += 1
    return final


def _attr(value):
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


class Store:
    """A campaign HDF5 store at ``path`` (created empty when missing and ``create``).

    ``notes`` collects what the store cleaned up on the way (a stale temporary copy or lock of a killed
    writer), for the caller to show. ``allow_external`` (default: ``HARVIB_ALLOW_EXTERNAL=1``) lets reads
    follow external links and external or virtual storage, which a crafted store could point anywhere.
    """

    def __init__(self, path, *, create: bool = True, lock_timeout_s: float = 1.0, allow_external: bool | None = None):
        self.path = os.path.abspath(os.fspath(path))
        self.lock_path = self.path + ".lock"
        self.lock_timeout_s = lock_timeout_s
        self.allow_external = (os.environ.get(ENV_ALLOW_EXTERNAL) == "1") if allow_external is None else allow_external
        self.notes: list[str] = []
        if not os.path.exists(self.path):
            if not create:
                raise HarvibError(f"{self.path}: no such store (create it with harvib ingest ... --store)")
            with self._locked():
                if not os.path.exists(self.path):
                    self._create_empty()
        self._check_readable()

    # -- plumbing -------------------------------------------------------------------------------
    def _check_readable(self) -> None:
        try:
            with h5py.File(self.path, "r") as f:
                store_check.check_top(f, self.path, allow_external=self.allow_external)
        except OSError as exc:
            raise HarvibError(f"{self.path}: not a readable HDF5 store ({exc})") from None

    def _write_error(self, exc: OSError, doing: str) -> StoreWriteError:
        reason = _WRITE_ERRNOS.get(exc.errno) or (exc.strerror or str(exc))
        if exc.errno is None and "No space left" in str(exc):
            reason = _WRITE_ERRNOS[errno.ENOSPC]
        where = os.path.dirname(self.path) or "."
        return StoreWriteError(f"{self.path}: cannot write the store ({doing} in {where}: {reason}); "
                               "the store is unchanged")

    @contextlib.contextmanager
    def _locked(self) -> Iterator[None]:
        if os.path.exists(self.path) and not os.stat(self.path).st_mode & 0o222:
            raise StoreWriteError(f"{self.path}: the store is read-only (mode {os.stat(self.path).st_mode & 0o777:04o});"
                                  " make it writable (chmod u+w) to change it; the store is unchanged")
        lock = lock_module.WriterLock(self.lock_path, timeout_s=self.lock_timeout_s, what=self.path)
        try:
            lock.acquire()
        except OSError as exc:
            raise self._write_error(exc, "taking the lock file") from None
        try:
            self.notes += lock.notes
            self._remove_stale_temps()
            yield
        finally:
            lock.release()

    def _temp_pattern(self) -> str:
        d, base = os.path.split(self.path)
        return os.path.join(d, f".{base}.tmp-*")

    def stale_temporaries(self) -> list[str]:
        """Temporary copies left by a writer that died (none while a live writer holds the lock)."""
        if lock_module.is_held(self.lock_path):
            return []
        out = []
        for path in sorted(glob.glob(self._temp_pattern())):
            with contextlib.suppress(OSError):
                out.append(f"{path}: a temporary copy ({os.path.getsize(path) / 1e6:.3g} MB) left by a writer "
                           "that was killed; the next write to the store removes it")
        return out

    def _remove_stale_temps(self) -> None:
        """Temporary files of a writer that died (we hold the lock, so nobody else owns them)."""
        for stale in glob.glob(self._temp_pattern()):
            try:
                size = os.path.getsize(stale)
                os.remove(stale)
            except OSError:
                continue
            self.notes.append(f"{self.path}: removed {os.path.basename(stale)} ({size / 1e6:.3g} MB), a temporary "
                              "copy left by a writer that was killed")

    def _create_empty(self) -> None:
        with self._transaction(copy=False) as f:
            for group in ("recordings", "simulations", "optimizations"):
                f.create_group(group, track_order=True)
            f.attrs["harvib_version"] = harvib.__version__
            f.attrs["harvib_store_layout"] = LAYOUT_VERSION

    @contextlib.contextmanager
    def _transaction(self, copy: bool = True) -> Iterator[h5py.File]:
        """Open a private copy for writing; on success fsync and swap it in, on any failure drop it.

        An OS error on the way (full disk, read-only folder) becomes a ``StoreWriteError``. The copy is
        opened without a chunk cache, so a failed chunk write raises at once, while the file can still be
        closed cleanly, instead of failing later inside HDF5's cleanup (which crashed the process)."""
        d, base = os.path.split(self.path)
        tmp = os.path.join(d, f".{base}.tmp-{os.getpid()}-{secrets.token_hex(6)}")
        step = "creating a temporary copy"
        try:
            # 0666 less the umask, as open() gives a new file (os.umask() would be process-wide: the dashboard is
            # threaded); an existing store's own permissions are applied before the swap
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o666))
            if copy:
                step = "copying the store"
                shutil.copyfile(self.path, tmp)
            step = "writing the temporary copy"
            with h5py.File(tmp, "r+" if copy else "w", track_order=True, rdcc_nbytes=0) as f:
                try:
                    yield f
                    f.flush()
                except OSError as exc:
                    if exc.errno in _WRITE_ERRNOS or "write failed" in str(exc):
                        raise self._write_error(exc, step) from None
                    raise
            step = "syncing the temporary copy"
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
            with contextlib.suppress(FileNotFoundError):
                os.chmod(tmp, os.stat(self.path).st_mode & 0o7777)
            step = "replacing the store"
            os.replace(tmp, self.path)
            with contextlib.suppress(OSError):
                dir_fd = os.open(d or ".", os.O_RDONLY)
                try:
                    os.fsync(dir_fd)
                finally:
                    os.close(dir_fd)
        except BaseException as exc:
            with contextlib.suppress(OSError):
                os.remove(tmp)
            if isinstance(exc, (OSError, RuntimeError)) and not isinstance(exc, HarvibError) and (
                    step != "writing the temporary copy" or "write failed" in str(exc)):
                err = exc if isinstance(exc, OSError) else OSError(None, str(exc))
                raise self._write_error(err, step) from None
            raise

    def _read(self) -> h5py.File:
        return h5py.File(self.path, "r")

    # -- recordings -----------------------------------------------------------------------------
    def write_recording(self, rec: Recording, name: str | None = None, *, position: str | None = None) -> WriteResult:
        """Add a recording under ``name`` (default: the source file's stem; a taken name gets ``_2``, ``_3`` …)."""
        with self._locked():
            with self._read() as f:
                existing = _find_sha(f, rec.sha256)
            if existing is not None:
                return _skipped(rec, existing)
            with self._transaction() as f:
                return _add_recording(f, rec, name, position)

    @contextlib.contextmanager
    def batch(self) -> Iterator[Batch]:
        """Several writes committed together: all of them, or (on any error or kill) none of them."""
        with self._locked(), self._transaction() as f:
            yield Batch(f)

    def list_recordings(self) -> list[RecordingInfo]:
        """Every recording; a damaged one is listed with ``problem`` set and does not hide the healthy ones."""
        out = []
        with self._read() as f:
            for name in f["recordings"].keys():
                try:
                    g, layout = store_check.recording(f, self.path, name, allow_external=self.allow_external)
                except HarvibError as exc:
                    out.append(RecordingInfo(name=name, fs=float("nan"), n=0, start="", channels=[], source="",
                                             sha256="", source_format="", problem=str(exc)))
                    continue
                out.append(
                    RecordingInfo(
                        name=name,
                        fs=layout.fs,
                        n=layout.n,
                        start=layout.start.isoformat() if layout.start else "",
                        channels=[_attr(g[d].attrs.get("name", d)) for d in layout.keys],
                        source=_attr(g.attrs.get("source_file", "")),
                        sha256=_attr(g.attrs.get("source_sha256", "")),
                        source_format=_attr(g.attrs.get("source_format", "")),
                        position=_attr(g.attrs.get("position", "")),
                    )
                )
        return out

    def read_recording(self, name: str) -> Recording:
        """The stored recording, bit-exact as it was written (``StoreDamaged`` if it is damaged)."""
        with self._read() as f:
            if name not in f["recordings"]:
                names = ", ".join(f["recordings"].keys()) or "none"
                raise HarvibError(f"{self.path}: no recording {name!r} (recordings: {names})")
            g, layout = store_check.recording(f, self.path, name, allow_external=self.allow_external)
            channels = []
            for key in layout.keys:
                ds = g[key]
                channels.append(
                    Channel(
                        name=_attr(ds.attrs.get("name", key)),
                        unit=_attr(ds.attrs.get("unit", "")),
                        axis=_attr(ds.attrs.get("axis", "")),
                        description=_attr(ds.attrs.get("description", "")),
                        data=store_check.read_samples(ds, f"{self.path}: recording {name!r}: channel {key!r}"),
                    )
                )
            return Recording(
                fs=layout.fs,
                start_time=layout.start,
                channels=tuple(channels),
                raw_header=_attr(g.attrs.get("raw_header", "")),
                source_path=_attr(g.attrs.get("source_file", "")),
                sha256=_attr(g.attrs.get("source_sha256", "")),
                source_format=_attr(g.attrs.get("source_format", "")),
                warnings=layout.warnings,
            )

    def discard_if_empty(self) -> bool:
        """Remove the store and its lock file if it holds nothing (an ingest that created it and failed).

        The lock file goes only after the store is gone, under the lock; True if the store was removed."""
        with self._locked():
            with self._read() as f:
                if any(len(f[g]) for g in ("recordings", "simulations", "optimizations") if g in f):
                    return False
            os.remove(self.path)
        with contextlib.suppress(OSError):
            if not os.path.exists(self.path):
                os.remove(self.lock_path)
        return True

    def delete_recording(self, name: str) -> None:
        """Remove a recording; the store is rewritten compactly (HDF5 does not shrink in place)."""
        with self._locked():
            with self._read() as f:
                if name not in f["recordings"]:
                    raise HarvibError(f"{self.path}: no recording {name!r} to delete")
            with self._repacked(skip=("recordings", name)):
                pass

    @contextlib.contextmanager
    def _repacked(self, skip: tuple[str, str]) -> Iterator[h5py.File]:
        with self._transaction(copy=False) as new, self._read() as old:
            for key, value in old.attrs.items():
                new.attrs[key] = value
            for top in old:
                group = new.create_group(top, track_order=True)
                for key, value in old[top].attrs.items():
                    group.attrs[key] = value
                for child in old[top]:
                    if (top, child) != skip:
                        old.copy(old[top][child], group, name=child)
            yield new

    # -- simulation and optimisation runs --------------------------------------------------------
    def write_run(
        self, kind: str, name: str, arrays: dict[str, np.ndarray], attrs: dict[str, str | float | int | bool],
        *, overwrite: bool = False,
    ) -> str:
        """Store a run under ``/<kind>/<name>/`` (arrays as datasets, inputs as attributes); returns the name used."""
        group_name = _run_kind(kind)
        base = _clean_name(name)
        with self._locked():
            with self._read() as f:
                taken = set(f[group_name].keys()) if group_name in f and not overwrite else set()
            final = _free_name(base, taken)
            with self._transaction() as f:
                parent = f.require_group(group_name)
                if final in parent:
                    del parent[final]
                g = parent.create_group(final, track_order=True)
                for key, value in attrs.items():
                    if not isinstance(value, (str, float, int, bool, np.generic)):
                        raise HarvibError(f"run attribute {key!r}: expected str, float, int or bool, got {type(value).__name__}")
                    g.attrs[key] = value
                g.attrs["harvib_version"] = harvib.__version__
                for key, arr in arrays.items():
                    arr = np.asarray(arr)
                    kwargs = {}
                    if arr.size >= 1024 and arr.dtype.kind in "fiub":
                        kwargs = {"chunks": True, "compression": "gzip", "compression_opts": 4, "shuffle": True}
                    if arr.dtype.kind == "U":
                        arr = arr.astype(object)
                        kwargs["dtype"] = _STR
                    g.create_dataset(_clean_name(key), data=arr, **kwargs)
        return final

    def read_run(self, kind: str, name: str) -> tuple[dict[str, np.ndarray], dict]:
        group_name = _run_kind(kind)
        with self._read() as f:
            if group_name not in f or name not in f[group_name]:
                have = ", ".join(f[group_name].keys()) if group_name in f else ""
                raise HarvibError(f"{self.path}: no {group_name[:-1]} run {name!r} (runs: {have or 'none'})")
            g = store_check.run_group(f, self.path, group_name, name, allow_external=self.allow_external)
            arrays = {}
            for key, ds in g.items():
                value = store_check.read_samples(ds, f"{self.path}: /{group_name}/{name}/{key}")
                if ds.dtype.kind == "O":
                    value = np.array([v.decode() if isinstance(v, bytes) else v for v in np.ravel(value)]).reshape(
                        ds.shape
                    )
                arrays[key] = value
            return arrays, {k: _attr(v) for k, v in g.attrs.items()}

    def list_runs(self, kind: str) -> list[str]:
        group_name = _run_kind(kind)
        with self._read() as f:
            return list(f[group_name].keys()) if group_name in f else []


class Batch:
    """Writes inside ``Store.batch()``: same rules as ``Store.write_recording``, one commit at the end."""

    def __init__(self, f: h5py.File):
        self._f = f

    def write_recording(self, rec: Recording, name: str | None = None, *, position: str | None = None) -> WriteResult:
        existing = _find_sha(self._f, rec.sha256)
        if existing is not None:
            return _skipped(rec, existing)
        return _add_recording(self._f, rec, name, position)


def _find_sha(f: h5py.File, sha256: str) -> str | None:
    recordings = f["recordings"]
    for existing in recordings.keys():
        if not isinstance(recordings.get(existing, getlink=True), h5py.HardLink):
            continue  # never follow a link (it could point outside the file) to compare a checksum
        if _attr(recordings[existing].attrs.get("source_sha256", "")) == sha256:
            return existing
    return None


def _skipped(rec: Recording, existing: str) -> WriteResult:
    return WriteResult(
        existing, True,
        f"{os.path.basename(rec.source_path)}: already in the store as {existing!r} (same SHA-256); nothing written",
    )


def _add_recording(f: h5py.File, rec: Recording, name: str | None, position: str | None) -> WriteResult:
    base = _clean_name(name or os.path.splitext(os.path.basename(rec.source_path))[0])
    final = _free_name(base, set(f["recordings"].keys()))
    _write_recording_group(f["recordings"], final, rec, position)
    note = f" (name {base!r} was taken)" if final != base else ""
    return WriteResult(final, False, f"{os.path.basename(rec.source_path)}: stored as {final!r}{note}")


def _run_kind(kind: str) -> str:
    try:
        return RUN_KINDS[kind]
    except KeyError:
        raise HarvibError(f"run kind {kind!r}: expected 'simulations' or 'optimizations'") from None


def _write_recording_group(parent: h5py.Group, name: str, rec: Recording, position: str | None) -> None:
    """``/recordings/<name>/<channel>`` datasets (chunked, gzip) with fs/unit/axis/description attributes."""
    g = parent.create_group(name, track_order=True)
    g.attrs["fs"] = rec.fs
    g.attrs["start_time"] = rec.start_time.isoformat() if rec.start_time is not None else ""
    g.attrs["source_file"] = rec.source_path
    g.attrs["source_sha256"] = rec.sha256
    g.attrs["source_format"] = rec.source_format
    g.attrs["raw_header"] = rec.raw_header
    g.attrs["harvib_version"] = harvib.__version__
    g.attrs["warnings"] = json.dumps(list(rec.warnings), ensure_ascii=False)
    g.attrs["position"] = position or ""
    keys = []
    for ch in rec.channels:
        key = _clean_name(ch.name)
        while key in keys:
            key += "_"
        keys.append(key)
        n = ch.data.size
        ds = g.create_dataset(
            key, data=ch.data, dtype=np.float64, chunks=(min(n, 1 << 16),) if n else None,
            compression="gzip" if n else None, compression_opts=4 if n else None, shuffle=bool(n),
        )
        ds.attrs["fs"] = rec.fs
        ds.attrs["unit"] = ch.unit
        ds.attrs["axis"] = ch.axis
        ds.attrs["description"] = ch.description
        ds.attrs["name"] = ch.name
    g.attrs["channel_order"] = json.dumps(keys, ensure_ascii=False)
