"""Validation of what the store reader reads, and ``harvib check STORE`` (every recording, every chunk).

A store may come from someone else, so nothing read from it is trusted:
- each recording is a group under ``/recordings`` with a positive finite ``fs`` (Hz), a JSON
  ``channel_order`` naming 1-D numeric datasets of one length, an ISO 8601 ``start_time`` (or empty) and a
  JSON list of ``warnings``; a damaged one gives ``StoreDamaged`` naming the store, the recording and the field;
- data stored outside the file -- an external link, a dataset with HDF5 external storage, a virtual dataset
  whose sources are in another file -- is refused unless ``allow_external``: a crafted store could
  otherwise make harvib read any local file (``/etc/passwd``) as samples;
- a recording written since the checksum was added carries ``attributes_sha256``, the SHA-256 of its attributes and its
  channels' (fs, units, names, shapes; :func:`attributes_digest`): a flipped bit in an attribute is found
  as surely as one in the samples, which zlib's Adler-32 closes every chunk of (RFC 1950).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from datetime import datetime

import h5py
import numpy as np

from harvib.base.errors import HarvibError
from ingest.store import chunks
from ingest.store.files import DATA_SUFFIX, LINK_TARGET, SAMPLE_NAME

RUN_GROUPS = ("simulations", "optimizations")
EXTERNAL_HINT = "refused: data outside the store file is read only with --allow-external"


class StoreDamaged(HarvibError):
    """A recording or run in the store is damaged or crafted: the message names store, recording and field."""


# what h5py and numpy raise on a damaged or crafted index (a checksum error, a wrong type, an odd link)
INDEX_ERRORS = (OSError, RuntimeError, KeyError, ValueError, TypeError, MemoryError)


def index_damaged(path: str, exc: BaseException) -> StoreDamaged:
    """The message for an index that h5py cannot read or that holds what harvib never writes."""
    detail = str(exc).strip() or type(exc).__name__
    return StoreDamaged(
        f"{path}: the store's index cannot be read: {detail[:300]} (the file is damaged, or was not "
        f"written by harvib); nothing was changed. Run harvib check {path} to see which recordings are "
        "affected, and restore the index from a backup (the sample files beside it are separate)"
    )


@contextlib.contextmanager
def damage_as_message(path: str) -> Iterator[None]:
    """Inside: an error of h5py on a damaged index becomes ``StoreDamaged`` naming ``path`` (no traceback)."""
    try:
        yield
    except HarvibError:
        raise
    except INDEX_ERRORS as exc:
        raise index_damaged(path, exc) from None


def _text(value) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _text(value[()])
    return value if isinstance(value, str) else str(value)


def child(group: h5py.Group, name: str, where: str, *, allow_external: bool, own: str | None = None):
    """``group[name]`` after checking its link: an external link is refused (unless it is one of the store's
    own sample files, ``own`` being the store's path); a dangling link is a message."""
    link = group.get(name, getlink=True)
    if link is None:
        raise StoreDamaged(f"{where}: {name!r} is missing")
    if isinstance(link, h5py.ExternalLink) and not allow_external and not (own and is_own_sample(own, link)):
        raise StoreDamaged(
            f"{where}: {name!r} is an external link to {link.filename}:{link.path} ({EXTERNAL_HINT})"
        )
    try:
        return group[name]
    except (KeyError, OSError) as exc:
        if isinstance(link, h5py.ExternalLink) and own and is_own_sample(own, link):
            raise StoreDamaged(
                f"{where}: {name!r} is a sample file that cannot be opened, {link.filename} (keep the "
                "store's .d folder beside it)"
            ) from None
        if isinstance(link, h5py.HardLink):  # an object of the index itself: a flipped bit (a bad checksum)
            raise StoreDamaged(
                f"{where}: {name!r} cannot be read ({exc}): the index is damaged; nothing was changed. Run "
                "harvib check on the store to see what is affected, and restore the index from a backup (the "
                "sample files beside it are separate)"
            ) from None
        raise StoreDamaged(f"{where}: {name!r} is a link that cannot be followed ({exc})") from None


def is_own_sample(store_path: str, link: h5py.ExternalLink) -> bool:
    """True for a link of layout 2 (docs/store.md): ``<store>.d/<16 hex>.h5:/recording``, not a symlink."""
    folder = os.path.basename(store_path) + DATA_SUFFIX
    head, _, tail = link.filename.partition("/")
    if link.path != LINK_TARGET or head != folder or not SAMPLE_NAME.fullmatch(tail):
        return False
    return not os.path.islink(os.path.join(os.path.dirname(store_path), link.filename))


def check_storage(ds: h5py.Dataset, where: str, *, allow_external: bool) -> None:
    """Refuse a dataset whose bytes live outside the store file (external storage, outside virtual sources)."""
    if allow_external:
        return
    external = ds.external
    if external:
        files = ", ".join(_text(e[0]) for e in external)
        raise StoreDamaged(f"{where}: the data are stored in another file ({files}) ({EXTERNAL_HINT})")
    if ds.is_virtual:
        outside = sorted({s.file_name for s in ds.virtual_sources() if s.file_name != "."})
        if outside:
            raise StoreDamaged(
                f"{where}: a virtual dataset reading from {', '.join(outside)} ({EXTERNAL_HINT})"
            )


def check_top(f: h5py.File, path: str, *, allow_external: bool) -> None:
    """The file is a harvib store: ``/recordings`` is a group in this file."""
    if f.get("recordings", getlink=True) is None:
        raise HarvibError(f"{path}: an HDF5 file but not a harvib store (no /recordings group)")
    for top in ("recordings", *RUN_GROUPS):
        if top in f.keys() and not isinstance(child(f, top, path, allow_external=allow_external), h5py.Group):
            raise StoreDamaged(f"{path}: /{top} is not a group")


@dataclass(frozen=True)
class RecordingLayout:
    """A validated recording group: fs (Hz), dataset keys in channel order, sample count, start time."""

    fs: float
    keys: tuple[str, ...]
    n: int
    start: datetime | None
    warnings: tuple[str, ...] = field(default_factory=tuple)
    # the attributes as read for the checks (each read once: an HDF5 attribute read costs tens of µs)
    attrs: dict = field(default_factory=dict, compare=False, repr=False)
    channel_attrs: dict = field(
        default_factory=dict, compare=False, repr=False
    )  # dataset key -> its attributes
    datasets: dict = field(default_factory=dict, compare=False, repr=False)  # dataset key -> its open dataset


def recording(
    f: h5py.File, path: str, name: str, *, allow_external: bool, known: tuple[dict, dict] | None = None
) -> tuple[h5py.Group, RecordingLayout]:
    """The group of recording ``name`` and its validated layout, or ``StoreDamaged`` saying what is wrong
    (``known``: see :func:`group_layout`)."""
    where = f"{path}: recording {name!r}"
    try:
        g = child(f["recordings"], name, f"{path}: /recordings", allow_external=allow_external, own=path)
    except StoreDamaged as exc:
        raise StoreDamaged(str(exc).replace(f"{path}: /recordings: {name!r}", f"{where}:", 1)) from None
    return g, group_layout(g, where, allow_external=allow_external, known=known)


def group_layout(
    g, where: str, *, allow_external: bool, known: tuple[dict, dict] | None = None
) -> RecordingLayout:
    """The validated layout of a recording group ``g``. ``known``: (group attributes, {dataset key: its
    attributes}) as the store's summary holds them (``ingest.store.summary``): then the file's attributes are
    not read but for the checksum ``attributes_sha256``, and the known values are used when their checksum
    is the file's (with the datasets' shapes and types as they are); without a checksum, or another one,
    everything is read from the file as without ``known``."""
    if not isinstance(g, h5py.Group):
        raise StoreDamaged(f"{where}: a dataset directly under /recordings, not a recording group")
    file_bytes = h5py.h5i.get_file_id(g.id).get_filesize()
    if known is not None:
        try:
            layout = _known_layout(g, where, known, file_bytes, allow_external)
        except StoreDamaged:  # a crafted summary entry (or damage the full checks name from the file itself)
            layout = None
        if layout is not None:
            return layout
    check_attributes(g, where, file_bytes)
    ga = dict(g.attrs.items())
    fs, keys = sample_rate(ga, where), _channel_order(ga, where)
    datasets, n = _datasets(g, keys, where, file_bytes, allow_external=allow_external, attributes=True)
    start, warnings = start_time(ga, where), _warnings(ga, where)
    channel_attrs = {key: dict(ds.attrs.items()) for key, ds in datasets.items()}
    stored = ga.get(DIGEST)  # last: a field that is wrong on its face is named above
    if stored is not None and _text(stored) != _digest(
        ga, [(k, channel_attrs[k], datasets[k]) for k in keys]
    ):
        raise StoreDamaged(
            f"{where}: its attributes (sample rate, units, channel names) do not match the checksum "
            f"written with them ({DIGEST}): the file is damaged"
        )
    return RecordingLayout(fs, tuple(keys), n, start, warnings, ga, channel_attrs, datasets)


def _known_layout(g, where: str, known, file_bytes: int, allow_external: bool) -> RecordingLayout | None:
    """:func:`group_layout` from attributes known already, or None when their checksum is not the file's."""
    ga, channel_attrs = known
    if DIGEST not in g.attrs:
        return None
    aid = g.attrs.get_id(DIGEST)
    if math.prod(aid.shape or (0,)) * max(aid.dtype.itemsize, 1) > file_bytes:
        return None  # let the full checks name it
    fs, keys = sample_rate(ga, where), _channel_order(ga, where)
    if any(k not in channel_attrs for k in keys):
        return None
    datasets, n = _datasets(g, keys, where, file_bytes, allow_external=allow_external, attributes=False)
    if _text(g.attrs[DIGEST]) != _digest(ga, [(k, channel_attrs[k], datasets[k]) for k in keys]):
        return None
    channel_attrs = {k: channel_attrs[k] for k in keys}
    return RecordingLayout(
        fs, tuple(keys), n, start_time(ga, where), _warnings(ga, where), ga, channel_attrs, datasets
    )


def _channel_order(ga: dict, where: str) -> list[str]:
    raw_order = ga.get("channel_order")
    if raw_order is None:
        raise StoreDamaged(f"{where}: attribute 'channel_order' is missing")
    try:
        keys = json.loads(_text(raw_order))
    except (json.JSONDecodeError, RecursionError):
        raise StoreDamaged(
            f"{where}: attribute 'channel_order' is not JSON ({_text(raw_order)[:60]!r})"
        ) from None
    if not isinstance(keys, list) or not keys or not all(isinstance(k, str) for k in keys):
        raise StoreDamaged(f"{where}: attribute 'channel_order': expected a JSON list of dataset names")
    return keys


def _datasets(g, keys, where: str, file_bytes: int, *, allow_external: bool, attributes: bool):
    """({key: dataset}, sample count): each channel a 1-D numeric dataset stored in the file, all one length
    (``attributes``: their attributes' sizes checked too)."""
    n = None
    datasets = {}
    for key in keys:
        ds = datasets[key] = child(
            g, key, f"{where}: attribute 'channel_order'", allow_external=allow_external
        )
        cwhere = f"{where}: channel {key!r}"
        if not isinstance(ds, h5py.Dataset):
            raise StoreDamaged(f"{cwhere}: a group, expected a dataset of samples")
        if ds.ndim != 1 or ds.dtype.kind not in "fiu":
            raise StoreDamaged(f"{cwhere}: expected 1-D numbers, got shape {ds.shape} of {ds.dtype}")
        check_storage(ds, cwhere, allow_external=allow_external)
        check_extent(ds, cwhere)
        if attributes:
            check_attributes(
                ds, cwhere, file_bytes if ds.id.fileno == g.id.fileno else None
            )  # else a sample file
        if n is not None and ds.shape[0] != n:
            raise StoreDamaged(f"{cwhere}: {ds.shape[0]} samples, the other channels have {n}")
        n = ds.shape[0]
    return datasets, int(n or 0)


def _warnings(ga: dict, where: str) -> tuple[str, ...]:
    try:
        warnings = json.loads(_text(ga.get("warnings", "[]")))
    except (json.JSONDecodeError, RecursionError):
        raise StoreDamaged(f"{where}: attribute 'warnings' is not JSON") from None
    if not isinstance(warnings, list):
        raise StoreDamaged(f"{where}: attribute 'warnings': expected a JSON list")
    return tuple(str(w) for w in warnings)


DIGEST = "attributes_sha256"


def attributes_digest(g: h5py.Group, keys) -> str:
    """SHA-256 of a recording group's attributes (all but the digest) and, per channel in ``keys`` order, its
    dataset's attributes, shape and dtype, as canonical JSON (sorted keys; floats by repr, exact)."""
    return _digest(dict(g.attrs.items()), [(k, dict(g[k].attrs.items()), g[k]) for k in keys])


def plain(value):
    """An attribute's value as plain Python (text, numbers, lists), as the checksum and the summary hold it."""
    if isinstance(value, bytes):
        return value.decode("utf-8", "surrogateescape")
    return np.asarray(value).tolist() if isinstance(value, (np.ndarray, np.generic)) else value


def plain_attributes(values: dict) -> dict:
    """All attributes but the checksum, sorted by name, as :func:`plain` values."""
    return {k: plain(v) for k, v in sorted(values.items()) if k != DIGEST}


def _digest(group_attrs: dict, channels) -> str:
    """:func:`attributes_digest` of attributes read already: ``channels`` is (key, attributes, dataset) in order."""
    attrs = plain_attributes

    content = {"group": attrs(group_attrs), "channels": [{"key": k, "attrs": attrs(a), "shape": list(ds.shape),
                                                          "dtype": ds.dtype.str} for k, a, ds in channels]}  # fmt: skip
    return hashlib.sha256(json.dumps(content, sort_keys=True, ensure_ascii=True).encode()).hexdigest()


def sample_rate(attrs: dict, where: str) -> float:
    """The recording's ``fs`` attribute (Hz), checked."""
    raw = attrs.get("fs")
    if raw is None:
        raise StoreDamaged(f"{where}: attribute 'fs' (sample rate) is missing")
    try:
        fs = float(np.asarray(raw).item())
    except (TypeError, ValueError):
        raise StoreDamaged(
            f"{where}: attribute 'fs': expected a sample rate in Hz, got {_text(raw)[:40]!r}"
        ) from None
    if not math.isfinite(fs) or fs <= 0:
        raise StoreDamaged(f"{where}: attribute 'fs': expected a positive sample rate in Hz, got {fs:g}")
    return fs


def start_time(attrs: dict, where: str) -> datetime | None:
    """The recording's ``start_time`` attribute, checked (None when empty)."""
    text = _text(attrs.get("start_time", ""))
    if not text:
        return None
    try:
        return datetime.fromisoformat(text)
    except ValueError:
        raise StoreDamaged(
            f"{where}: attribute 'start_time': expected an ISO 8601 time, got {text[:40]!r}"
        ) from None


DEFLATE_MAX_RATIO = (
    1032  # deflate (RFC 1951) never inflates more than ~1032:1, shuffle does not change the size
)


def check_extent(ds: h5py.Dataset, where: str) -> None:
    """Refuse a dataset whose declared shape the file does not hold, before anything is allocated.

    HDF5 reads an unwritten chunk (or unallocated contiguous storage) as its fill value, so a few bytes can
    declare shape (2**40,) and make a reader allocate 8 TiB. harvib writes every chunk of every dataset, so a
    dataset must have all ``prod(ceil(shape / chunks))`` chunks stored (contiguous: all its bytes), and its
    bytes may not exceed the stored ones by more than deflate's maximum ratio (a chunk never inflates more:
    one chunk of 2 GiB declared in 20 stored bytes is refused here, not allocated)."""
    shape, chunks = ds.shape, ds.chunks
    n_bytes = math.prod(shape) * ds.dtype.itemsize  # Python ints: no overflow
    if n_bytes == 0 or ds.is_virtual or ds.external:  # stored elsewhere: read only with allow_external
        return
    stored = ds.id.get_storage_size()
    if chunks is None:
        if stored < n_bytes:
            raise StoreDamaged(
                f"{where}: declares shape {ds.shape} ({n_bytes} bytes) but the file holds {stored} "
                "bytes of it: damaged or crafted, not read"
            )
        return
    expected = math.prod(-(-s // c) for s, c in zip(shape, chunks, strict=True))
    have = ds.id.get_num_chunks()
    if have < expected or n_bytes > DEFLATE_MAX_RATIO * stored:
        raise StoreDamaged(
            f"{where}: declares shape {ds.shape} ({n_bytes} bytes) but only {have} of its {expected} "
            f"chunks ({stored} bytes) are stored: damaged or crafted, not read"
        )


def check_attributes(obj, where: str, file_bytes: int | None = None) -> None:
    """Refuse an object whose attributes declare more bytes than its whole file holds, before any is read
    (h5py allocates what the dataspace declares; a text attribute's entries count 16 bytes each).
    ``file_bytes``: the size of the object's file, when the caller has it (one query per recording)."""
    if file_bytes is None:
        file_bytes = obj.file.id.get_filesize()
    for name in obj.attrs:
        aid = obj.attrs.get_id(name)
        declared = math.prod(aid.shape or (0,)) * max(aid.dtype.itemsize, 1)  # Python ints: no overflow
        if declared > file_bytes or aid.get_storage_size() > file_bytes:
            raise StoreDamaged(
                f"{where}: attribute {_text(name)!r} declares shape {aid.shape} of {aid.dtype} "
                f"({declared} bytes), more than the {file_bytes} bytes of its file: damaged or "
                "crafted, not read"
            )


def check_chunks(ds: h5py.Dataset, where: str) -> None:
    """Refuse a dataset with a deflate chunk that does not inflate to its size, before HDF5 decodes it
    (HDF5 2.0 reads such a chunk as uninitialised memory, or crashes: ``ingest.store.chunks``)."""
    try:
        bad = chunks.problem(ds)
    except (OSError, RuntimeError, ValueError) as exc:
        bad = str(exc)
    if bad:
        raise StoreDamaged(f"{where}: the samples cannot be read, the file is damaged here ({bad})")


def read_samples(ds: h5py.Dataset, where: str, part: slice | None = None) -> np.ndarray:
    """All samples of a validated dataset (or its ``part``); an undecodable chunk (flipped bytes, a short one)
    is a message."""
    check_chunks(ds, where)
    try:
        return ds[()] if part is None else ds[part]
    except (OSError, RuntimeError, ValueError) as exc:
        raise StoreDamaged(f"{where}: the samples cannot be read, the file is damaged here ({exc})") from None


def run_group(f: h5py.File, path: str, kind: str, name: str, *, allow_external: bool) -> h5py.Group:
    """A run group whose datasets are all stored in the file (checked before any is read)."""
    where = f"{path}: /{kind}/{name}"
    g = child(f[kind], name, f"{path}: /{kind}", allow_external=allow_external)
    if not isinstance(g, h5py.Group):
        raise StoreDamaged(f"{where}: expected a run group, got a dataset")
    for key in g.keys():
        ds = child(g, key, where, allow_external=allow_external)
        if isinstance(ds, h5py.Dataset):
            check_storage(ds, f"{where}/{key}", allow_external=allow_external)
            check_extent(ds, f"{where}/{key}")
    return g
