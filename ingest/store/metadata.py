"""Run metadata, channel labels and the change history inside a store's index file (layout: docs/store.md).

- ``/metadata/<rec>``: attributes ``point`` (str, '' unset), ``speed_m_s`` (float, NaN unset), ``field``,
  ``condition``, ``notes`` and any other key (str);
- ``/metadata/<rec>/channels/<key>``: the channel's current ``name``, ``unit``, ``axis``, ``sensitivity``
  (NaN unset), ``<key>`` being its dataset's name in ``/recordings/<rec>``;
- ``/history``: one row per change, (time_utc, recording, field, old, new), all text.

Stores written before metadata existed have none of these: a recording without ``/metadata/<rec>`` has
empty metadata and the labels its datasets carry.

Nothing read is trusted: a value of the wrong type (``speed_m_s = "fast"``, an array for ``point``) is a
``StoreDamaged`` naming the store, the recording and the key, and how to set it again (a ``--set`` of that
key replaces it); ``/history`` must be a table of the five text columns whose declared rows the file holds,
and it is read in pages of ``HISTORY_PAGE_ROWS``.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterator
from datetime import datetime, timezone

import h5py
import numpy as np

from harvib.base.errors import HarvibError
from ingest.metadata import KNOWN_KEYS, RunMetadata, check_point
from ingest.store import check as store_check

META = "metadata"
HISTORY = "history"
_STR = h5py.string_dtype("utf-8")
HISTORY_DTYPE = np.dtype([(k, _STR) for k in ("time_utc", "recording", "field", "old", "new")])
HISTORY_PAGE_ROWS = 4096


def _text(value) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        value = value.item()
    return "" if value is None else str(value)


def _number(value) -> float | None:
    if value is None:
        return None
    value = float(value.item() if isinstance(value, np.generic) else value)
    return None if math.isnan(value) else value


def _scalar(value):
    """A scalar attribute value as Python (0-d arrays unwrapped), or the array itself."""
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    return value.item() if isinstance(value, np.generic) and not isinstance(value, np.bytes_) else value


def checked_value(key: str, value, where: str, replacing: frozenset):
    """The value of metadata ``key`` if its type is what harvib writes; else ``StoreDamaged`` (None when the key is
    being replaced, so a ``--set`` of it repairs it)."""
    value = _scalar(value)
    try:
        if key == "speed_m_s":
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError("expected a speed in m/s (a number)")
            return _number(value)
        if not isinstance(value, (str, bytes)):
            raise ValueError("expected text")
        text = _text(value)
        if key == "point" and text:
            check_point(text)
        return text
    except (ValueError, HarvibError, UnicodeDecodeError) as exc:
        if key in replacing:
            return None
        shown = repr(value)[:60]
        reason = (
            exc
            if isinstance(exc, ValueError) and not isinstance(exc, UnicodeDecodeError)
            else "expected text"
        )
        if key == "point":
            reason = "expected BODY:LONGITUDINAL_M:LATERAL_M"
        raise store_check.StoreDamaged(
            f"{where}: metadata {key!r} is {shown}, {reason} (the index is damaged or crafted); set it again with "
            f"harvib meta STORE REC --set {key}=VALUE, or unset it with --set {key}="
        ) from None


def read_run_metadata(
    f: h5py.File, rec: str, *, path: str | None = None, replacing: frozenset = frozenset()
) -> RunMetadata:
    """The run metadata of ``rec`` (``path`` names the store in messages; keys in ``replacing`` may be damaged)."""
    g = f.get(f"{META}/{rec}")
    if g is None:
        return RunMetadata()
    where = f"{path or f.filename}: recording {rec!r}"
    if not isinstance(g, h5py.Group):
        raise store_check.StoreDamaged(
            f"{where}: /{META}/{rec} is not a group (the index is damaged or crafted)"
        )
    store_check.check_attributes(g, where)
    attrs = {k: checked_value(k, v, where, replacing) for k, v in g.attrs.items()}
    point = attrs.pop("point", None) or None
    speed = attrs.pop("speed_m_s", None)
    known = {k: attrs.pop(k, None) or "" for k in ("field", "condition", "notes")}
    return RunMetadata(
        point=point, speed_m_s=speed, **known, extra={k: v for k, v in sorted(attrs.items()) if v is not None}
    )


def write_run_metadata(f: h5py.File, rec: str, md: RunMetadata) -> None:
    """Make ``/metadata/<rec>``'s attributes ``md``, writing only what differs: HDF5 deletes and writes
    attributes one at a time, and rewriting all of an old store's 3,000 took minutes for one ``--set``."""
    g = f.require_group(META).require_group(rec)
    new = {"point": md.point or "", "speed_m_s": np.nan if md.speed_m_s is None else float(md.speed_m_s)}
    new |= {key: getattr(md, key) for key in ("field", "condition", "notes")}
    new |= {key: value for key, value in md.extra.items() if key not in KNOWN_KEYS}
    for key in list(g.attrs):
        if key not in new:
            del g.attrs[key]
    for key, value in new.items():
        if key not in g.attrs or not _same(g.attrs[key], value):
            g.attrs[key] = value


def _same(stored, value) -> bool:
    """True when attribute value ``stored`` is ``value`` with the type harvib writes (NaN equal to NaN)."""
    stored = _scalar(stored)
    if isinstance(value, float):
        return isinstance(stored, float) and (stored == value or (math.isnan(stored) and math.isnan(value)))
    return isinstance(stored, str) and stored == value


def revision(f: h5py.File, rec: str) -> str:
    """A digest of ``rec``'s run metadata and channel labels in the index (``/metadata/<rec>`` and its
    ``channels/<key>``): a writer that read an older revision is refused (``Store.set_metadata_checked``)."""
    digest = hashlib.sha256()
    g = f.get(f"{META}/{rec}")
    groups = [g] if isinstance(g, h5py.Group) else []
    channels = g.get("channels") if groups else None
    if isinstance(channels, h5py.Group):
        groups += [channels[k] for k in sorted(channels) if isinstance(channels.get(k), h5py.Group)]
    for group in groups:
        for key in sorted(group.attrs):
            digest.update(json.dumps([group.name[len(g.name) :], key, repr(group.attrs[key])]).encode())
    return digest.hexdigest()[:16]


def channel_labels(f: h5py.File, rec: str, key: str, ds) -> dict:
    """The channel's current labels: the index's when set, else the ones its dataset (or the mapping of its
    attributes, read already) was written with."""
    written = ds.attrs if isinstance(ds, h5py.Dataset) else ds
    labels = {
        "name": _text(written.get("name", key)),
        "unit": _text(written.get("unit", "")),
        "axis": _text(written.get("axis", "")),
        "sensitivity": _number(written.get("sensitivity", None)),
    }
    g = f.get(f"{META}/{rec}/channels/{key}")
    if g is not None:
        for name in ("name", "unit", "axis"):
            if name in g.attrs:
                labels[name] = _text(g.attrs[name])
        if "sensitivity" in g.attrs:
            labels["sensitivity"] = _number(g.attrs["sensitivity"])
    return labels


def write_channel_labels(f: h5py.File, rec: str, key: str, labels: dict) -> None:
    g = f.require_group(META).require_group(rec).require_group("channels").require_group(key)
    for name in ("name", "unit", "axis"):
        g.attrs[name] = labels[name]
    g.attrs["sensitivity"] = np.nan if labels.get("sensitivity") is None else float(labels["sensitivity"])


def utc_now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds").replace("+00:00", "Z")


def append_history(f: h5py.File, rows: list[tuple[str, str, str, str]], time_utc: str | None = None) -> None:
    """Append (recording, field, old, new) rows stamped with one UTC time."""
    if not rows:
        return
    stamp = time_utc or utc_now()
    new = np.array([(stamp, *map(_text, r)) for r in rows], dtype=HISTORY_DTYPE)
    if HISTORY not in f:
        f.create_dataset(HISTORY, data=new, maxshape=(None,), chunks=(64,))
        return
    ds = _history(f)
    n = ds.shape[0]
    if ds.maxshape != (None,) or ds.dtype != HISTORY_DTYPE:  # not appendable: rewrite it as harvib writes it
        old = np.array(
            [tuple(r[k] for k in HISTORY_DTYPE.names) for r in iter_history(f)], dtype=HISTORY_DTYPE
        )
        del f[HISTORY]
        f.create_dataset(HISTORY, data=np.concatenate([old, new]), maxshape=(None,), chunks=(64,))
        return
    ds.resize((n + len(new),))
    ds[n:] = new


def _history(f: h5py.File, path: str | None = None) -> h5py.Dataset:
    """``/history`` checked to be a 1-D table with the five columns, whose declared rows the file holds."""
    where = f"{path or f.filename}: /{HISTORY}"
    ds = store_check.child(f, HISTORY, path or f.filename, allow_external=False)
    if (
        not isinstance(ds, h5py.Dataset)
        or ds.ndim != 1
        or ds.dtype.names is None
        or any(k not in ds.dtype.names or ds.dtype[k].kind not in "OSU" for k in HISTORY_DTYPE.names)
    ):
        shape = getattr(ds, "shape", "a group")
        raise store_check.StoreDamaged(
            f"{where}: expected a table of (time_utc, recording, field, old, new) text rows, got {shape} of "
            f"{getattr(ds, 'dtype', '')} (the index is damaged or crafted); restore the index from a backup"
        )
    store_check.check_extent(ds, where)
    store_check.check_chunks(ds, where)  # harvib writes it unfiltered: only a crafted one is inflated here
    return ds


def iter_history(f: h5py.File, *, path: str | None = None, reverse: bool = False) -> Iterator[dict]:
    """The history rows as dicts, oldest first (``reverse``: newest first), read ``HISTORY_PAGE_ROWS`` at a time."""
    if f.get(HISTORY, getlink=True) is None:
        return
    ds = _history(f, path)
    starts = range(0, ds.shape[0], HISTORY_PAGE_ROWS)
    for start in reversed(starts) if reverse else starts:
        page = ds[start : start + HISTORY_PAGE_ROWS]
        rows = [{k: _text(row[k]) for k in HISTORY_DTYPE.names} for row in page]
        yield from reversed(rows) if reverse else rows


def history_length(f: h5py.File) -> int:
    """The number of rows in ``/history`` (0 when there is none)."""
    return 0 if f.get(HISTORY, getlink=True) is None else int(_history(f).shape[0])


def history_since(f: h5py.File, start: int) -> list[dict]:
    """The history rows from row ``start`` on, oldest first."""
    if f.get(HISTORY, getlink=True) is None:
        return []
    page = _history(f)[start:]
    return [{k: _text(row[k]) for k in HISTORY_DTYPE.names} for row in page]


def read_history(f: h5py.File) -> list[dict]:
    return list(iter_history(f))


def history_of(rows, rec: str, *, newest_first: bool = False) -> list[dict]:
    """The changes of the recording now called ``rec``, oldest first, following its renames back; rows
    before an earlier recording of that name was deleted are not its own. ``rows`` oldest first (a list),
    or any iterable newest first with ``newest_first`` (``iter_history(reverse=True)``: read until done)."""
    mine = []
    alias = rec
    for row in rows if newest_first else reversed(rows):
        if row["recording"] != alias:
            continue
        if row["field"] == "deleted":
            break
        mine.append({k: row[k] for k in ("time_utc", "field", "old", "new")})
        if row["field"] == "name":
            alias = row["old"]
    return mine[::-1]


def move_metadata(f: h5py.File, old: str, new: str) -> None:
    if f.get(f"{META}/{old}") is not None:
        f[META].move(old, new)


def drop_metadata(f: h5py.File, rec: str) -> None:
    if f.get(f"{META}/{rec}") is not None:
        del f[META][rec]
