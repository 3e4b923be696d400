"""The campaign store: an HDF5 index file per campaign plus one sample file per recording, readable with
plain h5py through the index's external links (layout and commit design: docs/store.md).

Every change commits by copy-on-write of the *index* (small: links, metadata, history, simulation and
optimisation runs): it is copied to a hidden temporary file, changed and fsynced there, and ``os.replace``
swaps it in. A recording's samples go to their own file, written once and renamed into ``<store>.d/``
before the index that links them is committed. A crash, Ctrl-C or kill -9 at any moment leaves either the
old or the new store, never a half-written one, and a metadata change costs the same whatever the size of
the recordings. An OS lock on ``<store>.lock`` (``ingest.store.lock``) keeps a second writer out with a clear
message; it dies with its process and its file is removed when the writer ends. A temporary copy left by a
killed writer is removed by the next writer, which says so (``Store.notes``). An OS error while writing
(full disk, read-only folder or store) becomes a ``StoreWriteError`` naming the store; the old store is kept.
Reads are validated by ``ingest.store.check``: a damaged recording gives a message naming the store,
the recording and the field, and data stored outside the file is refused unless ``allow_external`` (the
store's own sample files excepted).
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
import stat
from collections.abc import Iterator
from dataclasses import dataclass, field

import h5py
import numpy as np

import harvib
from harvib.base.errors import HarvibError
from harvib.base.files import fsync_dir, fsync_file
from ingest.metadata import (
    CHANNEL_POINT_PREFIX,
    KNOWN_KEYS,
    RunMetadata,
    check_channel_point_keys,
    check_channel_value,
    split_changes,
    without_nul,
)
from ingest.recording import Recording, RecordingHeader
from ingest.store import check as store_check
from ingest.store import files, overview, summary
from ingest.store import lock as lock_module
from ingest.store import metadata as smeta
from ingest.store import read as store_read

LAYOUT_VERSION = 2  # 1: recordings inline in the one file (still read; `compact` moves them out)
RUN_KINDS = {
    "simulations": "simulations",
    "simulation": "simulations",
    "optimizations": "optimizations",
    "optimization": "optimizations",
}
_STR = h5py.string_dtype("utf-8")
ENV_ALLOW_EXTERNAL = "HARVIB_ALLOW_EXTERNAL"  # "1": read data stored outside the file (``--allow-external``)
_WRITE_ERRNOS = {
    errno.ENOSPC: "the file system is full",
    errno.EDQUOT: "the disk quota is exceeded",
    errno.EROFS: "the file system is read-only",
    errno.EACCES: "permission denied",
    errno.EPERM: "operation not permitted",
    errno.EFBIG: "the file is too large for this file system",
}


class StoreWriteError(HarvibError):
    """The OS refused a write to the store (full disk, read-only folder, permissions); the store is unchanged."""


class StaleMetadata(HarvibError):
    """A metadata write based on a revision that another writer has changed since (nothing was saved)."""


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
    metadata: RunMetadata = field(default_factory=RunMetadata)
    channel_labels: tuple[dict, ...] = ()  # per channel: name, unit, axis, sensitivity (None unset)

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "fs": self.fs,
            "n": self.n,
            "start": self.start,
            "channels": self.channels,
            "source": self.source,
            "sha256": self.sha256,
            "source_format": self.source_format,
            "position": self.position,
            "problem": self.problem,
            "metadata": self.metadata.to_json(),
            "channel_labels": [dict(c) for c in self.channel_labels],
        }


def _info(
    path: str, name: str, ga: dict, n: int, labels: tuple[dict, ...], metadata: RunMetadata
) -> RecordingInfo:
    """The ``harvib list`` line of a recording from its group's attributes (validated or summarised)."""
    where = f"{path}: recording {name!r}"
    start = store_check.start_time(ga, where)
    return RecordingInfo(
        name=name,
        fs=store_check.sample_rate(ga, where),
        n=n,
        start=start.isoformat() if start else "",
        channels=[c["name"] for c in labels],
        source=_attr(ga.get("source_file", "")),
        sha256=_attr(ga.get("source_sha256", "")),
        source_format=_attr(ga.get("source_format", "")),
        position=_attr(ga.get("position", "")),
        metadata=metadata,
        channel_labels=labels,
    )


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

    def __init__(
        self, path, *, create: bool = True, lock_timeout_s: float = 1.0, allow_external: bool | None = None
    ):
        self.path = os.path.abspath(os.fspath(path))
        self.lock_path = self.path + ".lock"
        self.lock_timeout_s = lock_timeout_s
        self.allow_external = (
            (os.environ.get(ENV_ALLOW_EXTERNAL) == "1") if allow_external is None else allow_external
        )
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
            f = h5py.File(self.path, "r")
        except OSError as exc:
            raise HarvibError(f"{self.path}: not a readable HDF5 store ({exc})") from None
        with f, store_check.damage_as_message(self.path):
            store_check.check_top(f, self.path, allow_external=self.allow_external)

    def _write_error(self, exc: OSError, doing: str) -> StoreWriteError:
        reason = _WRITE_ERRNOS.get(exc.errno) or (exc.strerror or str(exc))
        if exc.errno is None and "No space left" in str(exc):
            reason = _WRITE_ERRNOS[errno.ENOSPC]
        where = os.path.dirname(self.path) or "."
        return StoreWriteError(
            f"{self.path}: cannot write the store ({doing} in {where}: {reason}); the store is unchanged"
        )

    @contextlib.contextmanager
    def _locked(self) -> Iterator[None]:
        if os.path.exists(self.path) and not os.stat(self.path).st_mode & 0o222:
            raise StoreWriteError(
                f"{self.path}: the store is read-only (mode {os.stat(self.path).st_mode & 0o777:04o});"
                " make it writable (chmod u+w) to change it; the store is unchanged"
            )
        files.check_data_dir(self.path)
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
        return files.temp_pattern(self.path)

    def stale_temporaries(self) -> list[str]:
        """Temporary copies left by a writer that died (none while a live writer holds the lock)."""
        if lock_module.is_held(self.lock_path):
            return []
        out = []
        for path in sorted(glob.glob(self._temp_pattern())):
            with contextlib.suppress(OSError):
                out.append(
                    f"{path}: a temporary copy ({os.path.getsize(path) / 1e6:.3g} MB) left by a writer "
                    "that was killed; the next write to the store removes it"
                )
        return out

    def _remove_stale_temps(self) -> None:
        """Temporary files of a writer that died and sample files no index links (we hold the lock, so
        nobody else owns them)."""
        for stale in glob.glob(self._temp_pattern()):
            if os.path.normpath(stale) in files.IN_FLIGHT:
                continue
            try:
                st = os.lstat(stale)
                if not stat.S_ISREG(
                    st.st_mode
                ):  # only a file a writer made (a symlink or folder is not ours)
                    continue
                size = st.st_size
                os.remove(stale)
            except OSError:
                continue
            self.notes.append(
                f"{self.path}: removed {os.path.basename(stale)} ({size / 1e6:.3g} MB), a temporary "
                "copy left by a writer that was killed"
            )
        if os.path.isdir(files.data_dir(self.path)) and os.path.exists(self.path):
            try:
                with self._read() as f:
                    keep = files.linked_files(f, self.path)
            except (OSError, HarvibError):  # an index we cannot read: delete nothing
                return
            files.remove_orphans(self.path, keep)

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
            files.IN_FLIGHT.add(os.path.normpath(tmp))
            if copy:
                step = "copying the store"
                shutil.copyfile(self.path, tmp)
            step = "writing the temporary copy"
            with h5py.File(tmp, "r+" if copy else "w", track_order=True, rdcc_nbytes=0) as f:
                try:
                    before, rows0 = self._summary_before(f) if copy else (None, 0)
                    yield f
                    stamp = self._update_summary(f, before, rows0)
                    f.flush()
                except OSError as exc:
                    if exc.errno in _WRITE_ERRNOS or "write failed" in str(exc):
                        raise self._write_error(exc, step) from None
                    raise
            step = "syncing the temporary copy"
            fsync_file(tmp)
            os.utime(tmp, ns=(stamp, stamp))  # the time the summary was stamped with (ingest.store.summary)
            with contextlib.suppress(FileNotFoundError):
                os.chmod(tmp, os.stat(self.path).st_mode & 0o7777)
            step = "replacing the store"
            os.replace(tmp, self.path)
            fsync_dir(d)
        except BaseException as exc:
            with contextlib.suppress(OSError):
                os.remove(tmp)
            if isinstance(exc, store_check.StoreDamaged) and tmp in str(exc):  # name the store, not its copy
                raise store_check.StoreDamaged(str(exc).replace(tmp, self.path)) from None
            if isinstance(exc, HarvibError):
                raise
            if isinstance(exc, (OSError, RuntimeError)) and (
                step != "writing the temporary copy" or "write failed" in str(exc) or _disk_full(d)
            ):
                err = exc if isinstance(exc, OSError) else OSError(None, str(exc))
                raise self._write_error(err, step) from None
            if (
                step == "writing the temporary copy"
                and isinstance(exc, store_check.INDEX_ERRORS)
                and _in_h5py(exc)
            ):
                raise store_check.index_damaged(
                    self.path, exc
                ) from None  # a damaged index, read to change it
            raise
        finally:
            files.IN_FLIGHT.discard(os.path.normpath(tmp))

    def _summary_before(self, f: h5py.File) -> tuple[dict[str, str] | None, int]:
        """The summary of the index copied into ``f`` (None when not current) and its history's length."""
        try:
            return summary.load(f, self.path), smeta.history_length(f)
        except (HarvibError, *store_check.INDEX_ERRORS):
            return None, 0

    def _update_summary(self, f: h5py.File, before: dict[str, str] | None, rows0: int) -> int:
        """The summary of the write copy ``f`` brought up to date: the recordings named by the history rows this
        commit appended read again (all of them when the summary was not current); returns the modification
        time to give the new index (``ingest.store.summary.update``)."""
        try:
            changed = summary.touched(smeta.history_since(f, rows0))
        except (HarvibError, *store_check.INDEX_ERRORS):
            before, changed = None, set()
        return summary.update(f, self.path, before, changed, allow_external=self.allow_external)

    @contextlib.contextmanager
    def _commit(self, copy: bool = True) -> Iterator[_Commit]:
        """An index transaction that may add sample files; if it fails, the files it published go too."""
        commit = _Commit(self)
        try:
            with self._transaction(copy=copy) as f:
                commit.f = f
                yield commit
        except BaseException:
            for path in commit.published:
                with contextlib.suppress(OSError):
                    os.remove(path)
            raise
        finally:
            files.IN_FLIGHT.difference_update(commit.published)

    @contextlib.contextmanager
    def _read(self) -> Iterator[h5py.File]:
        """The committed index, read-only; what h5py raises on a damaged one becomes ``StoreDamaged``. Opened
        and closed under ``lock_module.INDEX_LOCK`` (another thread's summary read must not overlap either)."""
        with store_check.damage_as_message(self.path):
            with lock_module.INDEX_LOCK:
                f = h5py.File(self.path, "r")
            try:
                yield f
            finally:
                with lock_module.INDEX_LOCK:
                    f.close()

    # -- recordings -----------------------------------------------------------------------------
    def write_recording(
        self,
        rec: Recording,
        name: str | None = None,
        *,
        position: str | None = None,
        metadata: RunMetadata | None = None,
    ) -> WriteResult:
        """Add a recording under ``name`` (default: the source file's stem; a taken name gets ``_2``, ``_3`` …)
        with its run ``metadata``."""
        with self._locked():
            with self._read() as f:
                existing = _find_sha(f, rec.sha256, self.path)
            if existing is not None:
                return _skipped(rec, existing)
            with self._commit() as commit:
                return commit.add(rec, name, position, metadata)

    @contextlib.contextmanager
    def batch(self) -> Iterator[Batch]:
        """Several writes committed together: all of them, or (on any error or kill) none of them."""
        with self._locked(), self._commit() as commit:
            yield Batch(commit)

    def size_bytes(self) -> int:
        """Bytes on disk: the index file plus the sample files."""
        return files.size_bytes(self.path)

    def list_recordings(self, progress=None) -> list[RecordingInfo]:
        """Every recording; a damaged one is listed with ``problem`` set and does not hide the healthy ones. What
        the store's summary holds (``ingest.store.summary``) is not read from the sample files again.
        ``progress(i, n, name)`` is called after each recording read from its sample file (n: how many are)."""
        out = []
        with self._read() as f:
            cached = summary.fresh(f, self.path)
            names = list(f["recordings"].keys())
            n_live, i_live = sum(name not in cached for name in names), 0
            for name in names:
                e = cached.get(name)
                if e is None and progress is not None:
                    i_live += 1
                    progress(i_live, n_live, name)
                try:
                    if e is not None:
                        out.append(_info(self.path, name, e.attrs, e.n, tuple(e.labels), e.metadata))
                        continue
                    g, layout = store_check.recording(f, self.path, name, allow_external=self.allow_external)
                    labels = tuple(
                        smeta.channel_labels(f, name, k, layout.channel_attrs[k]) for k in layout.keys
                    )
                    metadata = smeta.read_run_metadata(f, name)
                    out.append(_info(self.path, name, layout.attrs, layout.n, labels, metadata))
                except (HarvibError, *store_check.INDEX_ERRORS) as exc:
                    problem = (
                        str(exc)
                        if isinstance(exc, HarvibError)
                        else str(store_check.index_damaged(self.path, exc))
                    )
                    out.append(
                        RecordingInfo(
                            name=name,
                            fs=float("nan"),
                            n=0,
                            start="",
                            channels=[],
                            source="",
                            sha256="",
                            source_format="",
                            problem=problem,
                        )
                    )
        return out

    def read_recording(self, name: str) -> Recording:
        """The stored recording, bit-exact as it was written (``StoreDamaged`` if it is damaged)."""
        with self._read() as f:
            self._require(f, name)
            return store_read.recording(f, self.path, name, allow_external=self.allow_external)

    def recording_header(self, name: str) -> RecordingHeader:
        """The stored recording without its samples (fs, length, channel labels, source), validated as
        :meth:`read_recording` validates it: what a viewer needs before it reads any sample."""
        with self._read() as f:
            self._require(f, name)
            return store_read.header(f, self.path, name, allow_external=self.allow_external)

    def read_samples(self, name: str, channel: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Samples ``start:stop`` of one channel (its name or its axis X/Y/Z), bit-exact as
        ``read_recording(name).channel(channel).data[start:stop]``; only the chunks holding them are read."""
        for label, value in (("start", start), ("stop", stop)):
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, np.integer))):
                raise HarvibError(
                    f"{self.path}: recording {name!r}: {label} must be a sample index, got {value!r}"
                )
        with self._read() as f:
            self._require(f, name)
            return store_read.channel_samples(
                f, self.path, name, channel, int(start), None if stop is None else int(stop),
                allow_external=self.allow_external,
            )  # fmt: skip

    def overview(self, name: str) -> dict[str, overview.ChannelOverview]:
        """The overviews stored with a long recording's channels (``ingest.store.overview``: the min/max plot
        and the moments of the whole record), by channel name; empty for a short one or an older store."""
        with self._read() as f:
            self._require(f, name)
            return store_read.overviews(f, self.path, name, allow_external=self.allow_external)

    def recording_names(self) -> list[str]:
        """The recordings' names, in store order (the index only: no sample file is opened)."""
        with self._read() as f:
            return list(f["recordings"].keys())

    def map_recordings(self, names, func, *, threads: int | None = None) -> Iterator:
        """``func(name, read_recording(name))`` for each of ``names``, in order, over one open index and ``threads``
        reading threads (default: ``ingest.store.read.default_threads``, 1)."""
        names = list(names)
        with self._read() as f:
            for name in names:
                self._require(f, name)
            cached = summary.fresh(f, self.path)
            yield from store_read.map_recordings(f, self.path, names, func, allow_external=self.allow_external,
                                                 threads=threads, summaries=cached)  # fmt: skip

    def _group(self, f: h5py.File, name: str) -> h5py.Group:
        """Recording ``name``'s group, validated by ``store_check`` (a missing sample file is named)."""
        self._require(f, name)
        return store_check.recording(f, self.path, name, allow_external=self.allow_external)[0]

    def _require(self, f: h5py.File, name: str) -> None:
        """Recording ``name`` is in the index ``f`` (its link is not followed: inside a write transaction that
        would open the sample file writable, and sample files are never changed)."""
        if not _is_member(f, name):
            names = ", ".join(f["recordings"].keys()) or "none"
            raise HarvibError(f"{self.path}: no recording {name!r} (recordings: {names})")

    def require_recording(self, name: str) -> None:
        """``HarvibError`` naming the recordings there unless ``name`` is one (nothing of it is read)."""
        with self._read() as f:
            self._require(f, name)

    # -- metadata and housekeeping (each change one commit, recorded in /history) -----------------
    def recording_metadata(self, name: str) -> RunMetadata:
        with self._read() as f:
            self._require(f, name)
            return smeta.read_run_metadata(f, name)

    def run_metadata(self, names) -> dict[str, RunMetadata]:
        """The run metadata of each of ``names`` in one open of the index (no sample file is opened; the store's
        summary table holds it for the recordings it covers)."""
        with self._read() as f:
            cached = summary.fresh(f, self.path)
            return {
                name: cached[name].metadata if name in cached else smeta.read_run_metadata(f, name)
                for name in names
            }

    def metadata_history(self, name: str) -> list[dict]:
        """The changes of recording ``name`` (following its renames), oldest first: time_utc, field, old, new."""
        with self._read() as f:
            self._require(f, name)
            return smeta.history_of(
                smeta.iter_history(f, path=self.path, reverse=True), name, newest_first=True
            )

    def deleted_history(self, name: str) -> list[dict]:
        """The history of the recording last deleted under ``name`` (ingested ... deleted), [] when none was."""
        with self._read() as f:
            rows = smeta.read_history(f)
        ends = [i for i, r in enumerate(rows) if r["recording"] == name and r["field"] == "deleted"]
        if not ends:
            return []
        end = rows[ends[-1]]
        return [
            *smeta.history_of(rows[: ends[-1]], name),
            {k: end[k] for k in ("time_utc", "field", "old", "new")},
        ]

    def set_metadata(self, name: str, /, **changes) -> RunMetadata:
        """Change run metadata (``point=``, ``speed_m_s=``, ``field=`` …, '' or None unsets) and channel labels
        (``**{"unit.Z": "g", "sensitivity.Z": 10.2}``) in one commit; returns the new run metadata."""
        return self._set_metadata(name, changes, None)[0]

    def metadata_revision(self, name: str) -> str:
        """The revision of recording ``name``'s metadata and channel labels, for ``set_metadata_checked``."""
        with self._read() as f:
            self._require(f, name)
            return smeta.revision(f, name)

    def set_metadata_checked(self, name: str, revision: str, /, **changes) -> tuple[RunMetadata, str]:
        """``set_metadata``, refused with ``StaleMetadata`` when the metadata is no longer at ``revision`` (what
        the caller showed: another session or command changed it since); returns (metadata, new revision)."""
        return self._set_metadata(name, changes, revision)

    def _set_metadata(self, name: str, changes: dict, revision: str | None) -> tuple[RunMetadata, str]:
        run, per_channel = split_changes(changes)
        with self._locked(), self._transaction() as f:
            self._require(f, name)
            if revision is not None and smeta.revision(f, name) != revision:
                raise StaleMetadata(
                    f"{self.path}: recording {name!r}: its metadata was changed by another session or command "
                    "since it was shown here; nothing was saved. Reload to see the change, then save again"
                )
            rows = self._apply_metadata(f, name, run)
            for channel, labels in per_channel.items():
                rows += self._apply_labels(f, name, channel, labels)
            self._check_channel_points(f, name, run)
            smeta.append_history(f, rows)
            return smeta.read_run_metadata(f, name, path=self.path), smeta.revision(f, name)

    def relabel_channel(self, recording: str, channel: str, /, **labels) -> None:
        """Change a channel's ``name``, ``unit``, ``axis`` or ``sensitivity`` (found by name or by axis)."""
        with self._locked(), self._transaction() as f:
            smeta.append_history(f, self._apply_labels(f, recording, channel, labels))

    def rename_recording(self, name: str, new: str) -> str:
        """Give recording ``name`` the name ``new`` (refused when taken); returns the name used."""
        final = _clean_name(new)
        with self._locked(), self._transaction() as f:
            self._require(f, name)
            if final in f["recordings"]:
                raise HarvibError(f"{self.path}: a recording {final!r} exists already; choose another name")
            f["recordings"].move(name, final)
            smeta.move_metadata(f, name, final)
            smeta.append_history(f, [(final, "name", name, final)])
        return final

    def _apply_metadata(self, f: h5py.File, name: str, run: dict) -> list[tuple[str, str, str, str]]:
        self._require(f, name)
        old = smeta.read_run_metadata(f, name, path=self.path, replacing=frozenset(run))
        new = old.with_changes(run)
        rows = [(name, k, old.value(k), new.value(k)) for k in run if old.value(k) != new.value(k)]
        if rows or run or f.get(f"{smeta.META}/{name}") is None:  # a damaged value set to what it reads as
            smeta.write_run_metadata(f, name, new)
        return rows

    def _check_channel_points(self, f: h5py.File, name: str, run: dict) -> None:
        """``point.<CHANNEL>`` must name a channel of the recording (as labelled in this commit), else nothing is
        saved (``ingest.metadata.check_channel_point_keys``)."""
        if not any(k.startswith(CHANNEL_POINT_PREFIX) for k in run):
            return
        with self._read() as ro:
            g = self._group(ro, name)
            order = json.loads(_attr(g.attrs["channel_order"]))
            labels = [smeta.channel_labels(f, name, k, g[k]) for k in order]
        check_channel_point_keys(
            run, [(c["name"], c["axis"]) for c in labels], f"{self.path}: recording {name!r}"
        )

    def _apply_labels(
        self, f: h5py.File, name: str, channel: str, labels: dict
    ) -> list[tuple[str, str, str, str]]:
        self._require(f, name)
        with self._read() as ro:  # the committed store, read-only: the sample file is opened read-only
            g = self._group(ro, name)
            order = json.loads(_attr(g.attrs["channel_order"]))
            current = {k: smeta.channel_labels(f, name, k, g[k]) for k in order}  # labels as changed so far
        key = _channel_key(current, channel)
        if key is None:
            have = ", ".join(c["name"] for c in current.values())
            raise HarvibError(
                f"{self.path}: recording {name!r} has no channel {channel!r} (channels: {have})"
            )
        old = current[key]
        new = dict(old)
        for label, value in labels.items():
            new[label] = check_channel_value(label, value, old["name"])
        if new["name"] != old["name"] and any(
            c["name"] == new["name"] for k, c in current.items() if k != key
        ):
            raise HarvibError(f"{self.path}: recording {name!r} has a channel {new['name']!r} already")
        rows = [
            (name, f"channel.{old['name']}.{label}", _label_text(old[label]), _label_text(new[label]))
            for label in labels
            if old[label] != new[label]
        ]
        if rows:
            smeta.write_channel_labels(f, name, key, new)
        return rows

    def discard_if_empty(self) -> bool:
        """Remove the store and its lock file if it holds nothing (an ingest that created it and failed).

        The lock file goes only after the store is gone, under the lock; True if the store was removed."""
        with self._locked():
            with self._read() as f:
                if any(len(f[g]) for g in ("recordings", "simulations", "optimizations") if g in f):
                    return False
            os.remove(self.path)
            files.remove_orphans(self.path, set())
            with contextlib.suppress(OSError):
                os.rmdir(files.data_dir(self.path))
        with contextlib.suppress(OSError):
            if not os.path.exists(self.path):
                os.remove(self.lock_path)
        return True

    def delete_recording(self, name: str) -> None:
        """Remove a recording: its link and metadata leave the index (one commit, in the history), then its
        sample file is removed, so the store shrinks at once. A recording held inline by a layout-1 store
        leaves free space in the index that ``compact`` gives back."""
        with self._locked():
            with self._commit() as commit:
                f = commit.f
                self._require(f, name)
                link = f["recordings"].get(name, getlink=True)
                del f["recordings"][name]
                smeta.drop_metadata(f, name)
                smeta.append_history(f, [(name, "deleted", name, "")])
            if isinstance(link, h5py.ExternalLink):
                own = files.own_sample_path(self.path, link.filename)
                with self._read() as f:
                    still_linked = own in files.linked_files(f, self.path)  # another name links it: keep it
                if own is None or (not still_linked and not files.remove_own(self.path, own)):
                    self.notes.append(
                        f"{self.path}: recording {name!r} was a link to {link.filename}:{link.path}, "
                        "not one of the store's own sample files: only the link was removed, that "
                        "file was not touched"
                    )

    def compact(self) -> tuple[int, int]:
        """Rewrite the index without the free space that deletes and commits left in it, move recordings
        held inline (layout 1) into sample files of their own, and give a long recording stored before
        overviews existed a new sample file with one (``ingest.store.overview``; the old file goes once the
        commit is in); returns the store's bytes (before, after)."""
        with self._locked():
            before = self.size_bytes()
            replaced: list[str] = []
            with self._commit(copy=False) as commit, self._read() as old:
                new = commit.f
                for key, value in old.attrs.items():
                    new.attrs[key] = value
                new.attrs["harvib_store_layout"] = LAYOUT_VERSION
                for top in old:
                    if old.get(top, getclass=True) is h5py.Dataset:
                        old.copy(old[top], new, name=top)
                        continue
                    group = new.create_group(top, track_order=True)
                    for key, value in old[top].attrs.items():
                        group.attrs[key] = value
                    for child in old[top]:
                        link = old[top].get(child, getlink=True)
                        if top == "recordings" and isinstance(link, h5py.ExternalLink):
                            own = files.own_sample_path(self.path, link.filename)
                            if own is not None and commit.with_overview(old, child):
                                replaced.append(own)  # its copy, with an overview, is linked now
                            else:
                                group[child] = h5py.ExternalLink(link.filename, link.path)
                        elif top == "recordings":
                            commit.move_out(old[top][child], child)
                        else:
                            old.copy(old[top][child], group, name=child)
            with self._read() as f:
                linked = files.linked_files(f, self.path)
            for path in replaced:
                if path not in linked:
                    files.remove_own(self.path, path)
            if replaced:
                self.notes.append(f"{self.path}: {len(replaced)} long recording(s) given an overview (a new "
                                  "sample file each, docs/store.md): their first view reads no samples")  # fmt: skip
            self._remove_stale_temps()
            return before, self.size_bytes()

    # -- simulation and optimisation runs --------------------------------------------------------
    def write_run(
        self,
        kind: str,
        name: str,
        arrays: dict[str, np.ndarray],
        attrs: dict[str, str | float | int | bool],
        *,
        overwrite: bool = False,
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
                        raise HarvibError(
                            f"run attribute {key!r}: expected str, float, int or bool, got {type(value).__name__}"
                        )
                    g.attrs[key] = value
                g.attrs["harvib_version"] = harvib.__version__
                for key, arr in arrays.items():
                    arr = np.asarray(arr)
                    kwargs = {}
                    if arr.size >= 1024 and arr.dtype.kind in "fiub":
                        kwargs = {
                            "chunks": True,
                            "compression": "gzip",
                            "compression_opts": 4,
                            "shuffle": True,
                        }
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
                    value = np.array(
                        [v.decode() if isinstance(v, bytes) else v for v in np.ravel(value)]
                    ).reshape(ds.shape)
                arrays[key] = value
            return arrays, {k: _attr(v) for k, v in g.attrs.items()}

    def list_runs(self, kind: str) -> list[str]:
        group_name = _run_kind(kind)
        with self._read() as f:
            return list(f[group_name].keys()) if group_name in f else []


class _Commit:
    """One index transaction: its open index ``f``, and the sample files it has published so far."""

    def __init__(self, store: Store):
        self.store = store
        self.f: h5py.File | None = None
        self.published: list[str] = []
        self._shas: dict[str, str] | None = None

    def find_sha(self, sha256: str) -> str | None:
        if self._shas is None:  # read once: each recording's attributes live in its own file
            with self.store._read() as ro:  # read-only: never open a sample file writable
                self._shas = _stored_shas(ro, self.store.path)
        return self._shas.get(sha256)

    def add(
        self, rec: Recording, name: str | None, position: str | None, metadata: RunMetadata | None
    ) -> WriteResult:
        """Write ``rec`` to a new sample file, publish it, and link it from the index under a free name."""
        f = self.f
        rec, replaced = without_nul(rec)  # an API caller's recording (the CLI's is clean already)
        base = _clean_name(name or os.path.splitext(os.path.basename(rec.source_path))[0])
        final = _free_name(base, set(f["recordings"].keys()))
        self._sample_file(
            final, lambda data: _write_recording_group(data, files.LINK_TARGET.strip("/"), rec, position)
        )
        _record_new(f, final, rec, metadata)
        if self._shas is not None:
            self._shas.setdefault(rec.sha256, final)
        note = f" (name {base!r} was taken)" if final != base else ""
        note += f"; {replaced}" if replaced else ""
        return WriteResult(final, False, f"{os.path.basename(rec.source_path)}: stored as {final!r}{note}")

    def move_out(self, group: h5py.Group, name: str) -> None:
        """Copy a recording held inline (layout 1) into a sample file of its own, linked as ``name``."""
        self._sample_file(name, lambda data: group.file.copy(group, data, name=files.LINK_TARGET.strip("/")))

    def with_overview(self, old: h5py.File, name: str) -> bool:
        """Copy an own sample file's recording that lacks the overview a long record gets into a new sample
        file, with it, linked as ``name``; False (nothing done) when it has one, is short, or is damaged
        (``harvib check`` names that)."""
        path = self.store.path
        try:
            g, layout = store_check.recording(old, path, name, allow_external=False)
            if not overview.lacking(g.file, layout.keys, layout.n):
                return False
            where = f"{path}: recording {name!r}"

            def fill(data: h5py.File) -> None:
                g.file.copy(g, data, name=files.LINK_TARGET.strip("/"))
                overview.write(data, list(layout.keys), layout.n,
                               lambda k: store_read.samples(layout.datasets[k], f"{where}: channel {k!r}"))  # fmt: skip

            self._sample_file(name, fill)
        except store_check.StoreDamaged:  # a damaged chunk: left as it is (the temporary file is gone)
            return False
        return True

    def _sample_file(self, name: str, fill) -> None:
        path = self.store.path
        relative = files.new_data_name(path)
        tmp = files.temp_path(path)
        step = "creating a sample file"
        try:
            files.create_private(tmp, path)
            step = "writing a sample file"
            # no chunk cache: a failed chunk write (full disk) raises here, not in HDF5's cleanup (a segfault)
            with h5py.File(tmp, "w", track_order=True, rdcc_nbytes=0) as data:
                fill(data)
            step = "syncing a sample file"
            self.published.append(files.publish(tmp, path, relative))
        except BaseException as exc:
            with contextlib.suppress(OSError):
                os.remove(tmp)
            files.IN_FLIGHT.discard(os.path.normpath(tmp))
            if isinstance(exc, (OSError, RuntimeError)) and not isinstance(exc, HarvibError):
                raise self.store._write_error(
                    exc if isinstance(exc, OSError) else OSError(None, str(exc)), step
                ) from None
            raise
        self.f["recordings"][name] = h5py.ExternalLink(relative, files.LINK_TARGET)


class Batch:
    """Writes inside ``Store.batch()``: same rules as ``Store.write_recording``, one commit at the end."""

    def __init__(self, commit: _Commit):
        self._commit = commit

    def write_recording(
        self,
        rec: Recording,
        name: str | None = None,
        *,
        position: str | None = None,
        metadata: RunMetadata | None = None,
    ) -> WriteResult:
        existing = self._commit.find_sha(rec.sha256)
        if existing is not None:
            return _skipped(rec, existing)
        return self._commit.add(rec, name, position, metadata)


def _is_member(f: h5py.File, name) -> bool:
    """True if ``name`` is a link directly in ``/recordings`` (``a/b`` is a path, not a recording name)."""
    return (
        isinstance(name, str)
        and bool(name)
        and "/" not in name
        and "\0" not in name
        and f["recordings"].get(name, getlink=True) is not None
    )  # the link alone: no sample file opened


def _in_h5py(exc: BaseException) -> bool:
    """True if ``exc`` was raised inside h5py (reading the index), not by the caller's code in a transaction."""
    tb = exc.__traceback__
    while tb is not None:
        if "h5py" in tb.tb_frame.f_code.co_filename.replace("\\", "/").split("/"):  # a .py or a Cython .pyx
            return True
        tb = tb.tb_next
    return False


def _disk_full(folder: str) -> bool:
    """True when the file system of ``folder`` has (almost) no space left: HDF5 then fails with odd messages."""
    try:
        st = os.statvfs(folder)
    except OSError:
        return False
    return st.f_bavail * st.f_frsize < (1 << 20)


def _channel_key(labels: dict[str, dict], channel: str) -> str | None:
    """The dataset key of ``channel``: by current name, else the only channel on that axis."""
    for key, c in labels.items():
        if c["name"] == channel:
            return key
    on_axis = [key for key, c in labels.items() if c["axis"] and c["axis"] == channel.upper()]
    return on_axis[0] if len(on_axis) == 1 else None


def _label_text(value) -> str:
    return "" if value is None else str(value)


def _stored_shas(f: h5py.File, path: str) -> dict[str, str]:
    """source SHA-256 -> recording name, over the recordings held inline or in the store's own sample files."""
    recordings = f["recordings"]
    out: dict[str, str] = {}
    for existing in recordings.keys():
        link = recordings.get(existing, getlink=True)
        if not (
            isinstance(link, h5py.HardLink)
            or (isinstance(link, h5py.ExternalLink) and store_check.is_own_sample(path, link))
        ):
            continue  # never follow a foreign link (it could point outside the store) to compare a checksum
        with contextlib.suppress(KeyError, OSError):
            out.setdefault(_attr(recordings[existing].attrs.get("source_sha256", "")), existing)
    return out


def _find_sha(f: h5py.File, sha256: str, path: str) -> str | None:
    return _stored_shas(f, path).get(sha256)


def _skipped(rec: Recording, existing: str) -> WriteResult:
    return WriteResult(
        existing,
        True,
        f"{os.path.basename(rec.source_path)}: already in the store as {existing!r} (same SHA-256); nothing written",
    )


def _record_new(f: h5py.File, final: str, rec: Recording, metadata: RunMetadata | None) -> None:
    """The new recording's run metadata and its history rows (ingested, then each key set)."""
    metadata = metadata or RunMetadata()
    smeta.write_run_metadata(f, final, metadata)
    keys = [*KNOWN_KEYS, *sorted(metadata.extra)]
    from ingest.join import join_note

    joined = [(final, "joined", "", note) for note in [join_note(rec)] if note]  # the parts of a split export
    smeta.append_history(
        f,
        [(final, "ingested", "", rec.sha256), *joined]
        + [(final, k, "", metadata.value(k)) for k in keys if metadata.value(k) != ""],
    )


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
            key,
            data=ch.data,
            dtype=np.float64,
            chunks=(min(n, 1 << 16),) if n else None,
            compression="gzip" if n else None,
            compression_opts=4 if n else None,
            shuffle=bool(n),
        )
        ds.attrs["fs"] = rec.fs
        ds.attrs["unit"] = ch.unit
        ds.attrs["axis"] = ch.axis
        ds.attrs["description"] = ch.description
        ds.attrs["name"] = ch.name
        ds.attrs["sensitivity"] = np.nan if ch.sensitivity is None else ch.sensitivity
    g.attrs["channel_order"] = json.dumps(keys, ensure_ascii=False)
    g.attrs[store_check.DIGEST] = store_check.attributes_digest(g, keys)  # the last attribute written
    by_key = dict(zip(keys, rec.channels, strict=True))
    overview.write(parent, keys, rec.n_samples, lambda k: by_key[k].data)  # a long record's plot and moments
