"""The store's summary table ``/summary`` (docs/store.md): per recording what ``harvib list`` shows and what a
read needs of its sample file's attributes, so that neither opens 2000 sample files to answer.

``/summary`` is a table of (name, entry) text rows, the entry a JSON object: the recording group's attributes
and its channels' (as :func:`ingest.store.check.plain` values), the sample count, the current channel labels
and run metadata, and the sample file it was read from with that file's size and modification time. Every
writer rewrites it in the same transaction as its change (``Store._transaction``): the recordings named by
the history rows the change appended are read again, the others kept; it then stamps the index's
modification time into the table (``index_mtime_ns``) and gives the new index that time.

What is trusted, and when (nothing else is):
- the table, only while the index file's modification time is the one stamped in it: any other program that
  writes the index (h5py, MATLAB, an older harvib) changes that time, and the table is then ignored (read
  again from the recordings until the next harvib write rebuilds it). A copy that does not keep times
  (``cp`` without ``-p``) only makes ``list`` as slow as it was before the table existed;
- an entry, only while its sample file has the size and time the entry holds (sample files are never
  changed after they are written: a changed one is read again, a missing one is named as before);
- its attributes, for a read, only when their SHA-256 is the one in the sample file
  (:func:`ingest.store.check.group_layout`).
A recording held inline (layout 1), behind a foreign link, or damaged is never summarised: it is read each
time, as before. ``harvib check`` compares every entry with its recording.
"""

from __future__ import annotations

import json
import math
import os
import time

import h5py
import numpy as np

from harvib.base.errors import HarvibError
from ingest.metadata import RunMetadata
from ingest.store import check as store_check
from ingest.store import files
from ingest.store import metadata as smeta
from ingest.store.lock import INDEX_LOCK

SUMMARY = "summary"
ENV_SUMMARY = (
    "HARVIB_STORE_SUMMARY"  # "off": readers ignore the table (every recording read as before it existed)
)
MTIME_ATTR = "index_mtime_ns"
FORMAT_ATTR = "summary_format"
FORMAT = 1
_STR = h5py.string_dtype("utf-8")
DTYPE = np.dtype([("name", _STR), ("entry", _STR)])


def stamp_ns() -> int:
    """The modification time a writer gives the new index: now, in whole seconds (kept by every file system
    but FAT, whose 2 s steps only make the table be ignored)."""
    return time.time_ns() // 1_000_000_000 * 1_000_000_000


def load(f: h5py.File, index_path: str) -> dict[str, str] | None:
    """name -> entry JSON of the summary in the index ``f`` of the store at ``index_path``, or None when there is
    none, it is not what harvib writes, or the index was changed since (its modification time)."""
    with INDEX_LOCK:  # not while another thread opens or closes the index (see ingest.store.lock.INDEX_LOCK)
        link = f.get(SUMMARY, getlink=True)
        if link is None or not isinstance(link, h5py.HardLink):
            return None
        try:
            ds = f[SUMMARY]
            if not isinstance(ds, h5py.Dataset) or ds.ndim != 1 or ds.dtype.names != DTYPE.names:
                return None
            if int(ds.attrs.get(FORMAT_ATTR, -1)) != FORMAT:
                return None
            if int(ds.attrs.get(MTIME_ATTR, -1)) != os.stat(index_path).st_mtime_ns:
                return None
            store_check.check_extent(ds, f"{index_path}: /{SUMMARY}")
            store_check.check_chunks(ds, f"{index_path}: /{SUMMARY}")
            rows = ds[()]
            del ds
        except (HarvibError, *store_check.INDEX_ERRORS):
            return None
    return {_text(r["name"]): _text(r["entry"]) for r in rows}


def save(f: h5py.File, entries: list[tuple[str, str]], mtime_ns: int) -> None:
    """Write the summary (``entries``: (name, entry JSON) in recording order), stamped ``mtime_ns``."""
    if f.get(SUMMARY, getlink=True) is not None:
        del f[SUMMARY]
    data = np.array(entries, dtype=DTYPE) if entries else np.zeros(0, dtype=DTYPE)
    ds = f.create_dataset(SUMMARY, data=data, maxshape=(None,), chunks=(max(1, min(len(entries), 256)),))
    ds.attrs[FORMAT_ATTR] = FORMAT
    ds.attrs[MTIME_ATTR] = mtime_ns


def entry_of(f: h5py.File, index_path: str, name: str, *, allow_external: bool) -> str | None:
    """The entry JSON of recording ``name`` read from the index ``f`` (a write copy too: its sample file is
    opened read-only, by path), or None when it is not summarised (inline, foreign link, damaged)."""
    link = f["recordings"].get(name, getlink=True)
    if not isinstance(link, h5py.ExternalLink) or not store_check.is_own_sample(index_path, link):
        return None
    sample = files.own_sample_path(index_path, link.filename)
    if sample is None:
        return None
    where = f"{index_path}: recording {name!r}"
    try:
        st = os.stat(sample)
        with h5py.File(sample, "r") as sf:
            g = sf.get(link.path)
            if g is None:
                return None
            layout = store_check.group_layout(g, where, allow_external=allow_external)
            if store_check.DIGEST not in layout.attrs:
                return None  # written before the checksum: nothing ties an entry to the file
        labels = [smeta.channel_labels(f, name, k, layout.channel_attrs[k]) for k in layout.keys]
        metadata = smeta.read_run_metadata(f, name, path=index_path)
    except (HarvibError, *store_check.INDEX_ERRORS):
        return None
    return json.dumps(
        {
            "attrs": store_check.plain_attributes(layout.attrs),
            "channels": {k: store_check.plain_attributes(a) for k, a in layout.channel_attrs.items()},
            "n": layout.n,
            "labels": labels,
            "metadata": metadata.to_json(),
            "sample": [link.filename, st.st_size, st.st_mtime_ns],
        },
        ensure_ascii=False,
    )


class Entry:
    """One parsed entry: ``known`` for ``ingest.store.check.group_layout``, ``labels``, ``metadata``, ``n``.

    The table is as crafted as anything else in the index (its stamp is a modification time anyone can set), so
    every value is checked for what harvib writes (the run metadata by the index's own rules,
    ``ingest.store.metadata.checked_value``); any other raises ``TypeError``/``ValueError`` and the entry is not
    used: the recording is read from its files, which are checked as ever."""

    def __init__(self, data: dict):
        self.attrs: dict = _typed(data["attrs"], dict)
        store_check.sample_rate(
            self.attrs, "summary"
        )  # what harvib list shows of them, checked as from a file
        store_check.start_time(self.attrs, "summary")
        self.channel_attrs: dict = _typed(data["channels"], dict)
        if not all(isinstance(a, dict) for a in self.channel_attrs.values()):
            raise TypeError("channel attributes")
        self.n = _typed(data["n"], int)
        if isinstance(self.n, bool) or self.n < 0:
            raise ValueError("sample count")
        self.labels: list[dict] = [_label(c) for c in _typed(data["labels"], list)]
        md = _typed(data["metadata"], dict)
        extra = _typed(md.get("extra", {}), dict)
        values = {k: md.get(k) for k in ("point", "speed_m_s", "field", "condition", "notes")}
        values = {k: smeta.checked_value(k, v if v is not None else ("" if k != "speed_m_s" else np.nan), "", frozenset())
                  for k, v in values.items()}  # fmt: skip
        if not all(isinstance(k, str) and isinstance(v, str) for k, v in extra.items()):
            raise TypeError("metadata keys and values are text")
        self.metadata = RunMetadata(**{**values, "point": values["point"] or None}, extra=dict(extra))

    @property
    def known(self) -> tuple[dict, dict]:
        return self.attrs, self.channel_attrs


def _typed(value, kind):
    if not isinstance(value, kind):
        raise TypeError(f"expected {kind.__name__}")
    return value


def _label(c) -> dict:
    """A channel's labels as harvib writes them: name, unit, axis text; sensitivity a finite number or None."""
    c = dict(_typed(c, dict))
    if not all(isinstance(c.get(k), str) for k in ("name", "unit", "axis")):
        raise TypeError("channel labels are text")
    s = c.get("sensitivity")
    if s is not None and (isinstance(s, bool) or not isinstance(s, (int, float)) or not math.isfinite(s)):
        raise TypeError("sensitivity")
    return c


def parse(index_path: str, text: str | None) -> Entry | None:
    """The entry, if its sample file is still the one it was read from (size and time), else None."""
    if text is None:
        return None
    try:
        data = json.loads(text)
        filename, size, mtime_ns = data["sample"]
        st = os.stat(os.path.join(os.path.dirname(index_path), filename))
        if (st.st_size, st.st_mtime_ns) != (size, mtime_ns):
            return None
        return Entry(data)
    except (
        OSError,
        ValueError,
        KeyError,
        TypeError,
        RecursionError,
        HarvibError,
    ):  # a crafted entry: not used
        return None


def fresh(f: h5py.File, index_path: str) -> dict[str, Entry]:
    """The entries a reader may use: of a summary that is current (:func:`load`), each whose sample file is
    unchanged (:func:`parse`); none with ``HARVIB_STORE_SUMMARY=off`` (for benchmarks and comparisons)."""
    if os.environ.get(ENV_SUMMARY) == "off":
        return {}
    raw = load(f, index_path) or {}
    out = {}
    for name, text in raw.items():
        e = parse(index_path, text)
        if e is not None:
            out[name] = e
    return out


def touched(rows: list[dict]) -> set[str]:
    """The recordings that history ``rows`` changed (a rename: both names)."""
    out = {r["recording"] for r in rows}
    out |= {r["old"] for r in rows if r["field"] == "name"}
    return out


def update(f: h5py.File, index_path: str, before: dict[str, str] | None, changed: set[str], *,
           allow_external: bool) -> int:  # fmt: skip
    """Rewrite the summary of the write copy ``f``: the entries of ``before`` (the summary as it was, None when
    not current: all read again) kept but for ``changed`` and the recordings not in it, read again. Returns
    the modification time to give the new index: the summary's own when nothing changed (it is kept as it
    was, so a commit that changes nothing leaves the index byte for byte as it was)."""
    if before is not None and not changed:
        return int(f[SUMMARY].attrs[MTIME_ATTR])
    mtime_ns = stamp_ns()
    entries = []
    for name in f["recordings"].keys():
        text = before.get(name) if before is not None and name not in changed else None
        if text is None:
            text = entry_of(f, index_path, name, allow_external=allow_external)
        if text is not None:
            entries.append((name, text))
    save(f, entries, mtime_ns)
    return mtime_ns


def _text(value) -> str:
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def verify(f: h5py.File, index_path: str, *, allow_external: bool) -> str:
    """'' when every entry of a current summary is what its recording says now (a summary that is absent or
    not current is never used, so it is not a problem), else what differs and how to rebuild it."""
    loaded = load(f, index_path)
    if loaded is None:
        return ""
    names = set(f["recordings"].keys())
    for name, text in loaded.items():
        if name not in names:
            return (f"{index_path}: /{SUMMARY} lists a recording {name!r} that the store does not hold"
                    f"{_REBUILD}")  # fmt: skip
        if parse(index_path, text) is None:
            continue  # its sample file changed since: the entry is not used
        now = entry_of(f, index_path, name, allow_external=allow_external)
        if now is None or json.loads(now) != json.loads(text):
            return (f"{index_path}: /{SUMMARY}: the entry of recording {name!r} differs from the recording "
                    f"(harvib list would show it wrong){_REBUILD}")  # fmt: skip
    return ""


_REBUILD = "; harvib compact STORE rebuilds the table from the recordings"
