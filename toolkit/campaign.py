"""A field day as one table: statistics of every recording × channel next to the run metadata.

:func:`recording_stats` works on one recording of a store, given by path and name only, so it can
be mapped over a process pool or Dask (each call opens the store read-only by itself);
:func:`campaign_stats` maps it over the store (``mapper`` chooses how) and concatenates the rows.
The statistics are :func:`toolkit.signals.time_stats` (the conventions stated there); acceleration
channels are converted to m/s² first (``harvib.base.units``) so runs in g and in m/s² line up.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable, Iterable, Sequence
from typing import TYPE_CHECKING

from threadpoolctl import ThreadpoolController

from harvib.base.errors import HarvibError
from harvib.base.units import SI_ACCELERATION
from toolkit.labels import UNKNOWN_UNIT
from toolkit.quality import METADATA_KEY as QUALITY_KEY
from toolkit.quality import QualityReport
from toolkit.signals import STATS_JSON_KEYS, time_stats
from toolkit.timeseries import Signal

if TYPE_CHECKING:  # imported where a frame is built: `harvib stats --all --json` needs no pandas
    import pandas as pd

# Columns of every row, in order: identity, channel description, statistics, run metadata.
ID_COLUMNS = ("recording", "channel", "axis", "unit", "sensitivity", "fs_hz", "duration_s", "start_time")
STAT_COLUMNS = tuple(k for k in STATS_JSON_KEYS if k not in ("n", "fs")) + ("n",)
METADATA_COLUMNS = ("point", "speed_m_s", "field", "condition", "notes")
MAPPER_TASKS = 16  # a campaign given to a mapper (Dask) goes as this many tasks of consecutive recordings
PROCESS_MIN_RECORDINGS = 400  # from this many recordings on, statistics are computed in worker processes
PROCESS_TASKS = 32  # ... as this many tasks of consecutive recordings (the progress bar moves once a task)
ENV_PROCESSES = "HARVIB_STATS_PROCESSES"  # worker processes for campaign statistics (1: this process only)


def metadata_row(meta) -> dict:
    """The run metadata as flat columns: the agreed fields, then each ``extra`` key as ``extra.KEY``."""
    if meta is None:
        return {k: None for k in METADATA_COLUMNS}
    row = {k: getattr(meta, k, None) for k in METADATA_COLUMNS}
    for key, value in (getattr(meta, "extra", None) or {}).items():
        if key == QUALITY_KEY:  # the screen's JSON: one count column instead (docs/quality.md)
            report = QualityReport.from_metadata("", value)
            row["quality_findings"] = report.count if report is not None else None
            continue
        row[f"extra.{key}"] = value
    return row


_STORES: dict[str, object] = {}  # one checked Store per path and process (each read opens the file anew)
_THREADPOOLS: list[ThreadpoolController] = []  # inspected once per process: a new inspection costs ~3 ms


def _read(store_path, name: str):
    from ingest import Store

    key = os.path.abspath(os.fspath(store_path))
    if key not in _STORES or not os.path.exists(key):  # a store gone since: Store() says so
        _STORES[key] = Store(store_path, create=False)
    store = _STORES[key]
    return store, store.read_recording(name)


def _one_blas_thread():
    if not _THREADPOOLS:
        _THREADPOOLS.append(ThreadpoolController())
    return _THREADPOOLS[0].limit(limits=1, user_api="blas")


def recording_stats(
    store_path,
    name: str,
    *,
    channel: str | None = None,
    start_s: float | None = None,
    end_s: float | None = None,
    detrend: str | None = None,
    highpass_hz: float | None = None,
    metadata=None,
) -> pd.DataFrame:
    """One row per channel of recording ``name`` (or only ``channel``, a name or axis X/Y/Z).

    ``metadata`` (an ``ingest.metadata.RunMetadata``) saves a read when the caller has it already;
    by default it is read from the store. Acceleration channels are reported in m/s²; any other
    unit is kept as stored (column ``unit``), and a channel without one says ``unknown``.
    """
    with _one_blas_thread():  # BLAS threads only slow np.dot of one record (see below)
        return _recording_stats(store_path, name, channel, dict(start_s=start_s, end_s=end_s, detrend=detrend,
                                                                highpass_hz=highpass_hz), metadata)  # fmt: skip


def _recording_stats(
    store_path, name: str, channel: str | None, conditioning: dict, metadata
) -> pd.DataFrame:
    """Body of :func:`recording_stats`. On a busy 2-core machine, OpenBLAS's threads made one ``np.dot`` of
    30 000 samples take 13 ms instead of 0.06 ms (measured), hence the one-thread limit around it."""
    import pandas as pd

    store, rec = _read(store_path, name)
    if metadata is None:
        metadata = store.recording_metadata(name)
    return pd.DataFrame(_rows(store.path, name, rec, channel, conditioning, metadata))


def _rows(path: str, name: str, rec, channel: str | None, conditioning: dict, metadata) -> list[dict]:
    """The table rows of one read recording (one per channel, or only ``channel``)."""
    channels = [rec.channel(channel)] if channel else list(rec.channels)
    meta = metadata_row(metadata)
    start = rec.start_time.isoformat(sep=" ") if rec.start_time is not None else ""
    rows = []
    for ch in channels:
        try:
            if not ch.unit.strip():  # no unit stored (a MAT export's ch1-ch3): never assumed to be m/s²
                data, unit = ch.data, UNKNOWN_UNIT
            else:
                data = Signal.from_channel(ch, fs_hz=rec.fs, where=f"{path}: recording {name!r}").in_si().data
                unit = SI_ACCELERATION
        except HarvibError:  # not an acceleration: statistics in its own unit
            data, unit = ch.data, ch.unit
        s = time_stats(data, rec.fs, **conditioning)
        sens = getattr(ch, "sensitivity", None)
        rows.append({
            "recording": name, "channel": ch.name, "axis": ch.axis, "unit": unit,
            "sensitivity": math.nan if sens is None else sens, "fs_hz": rec.fs,
            "duration_s": (s.end_s - s.start_s), "start_time": start,
            **{k: getattr(s, k) for k in STAT_COLUMNS}, **meta,
        })  # fmt: skip
    return rows


def campaign_rows(
    store_path,
    *,
    names: Sequence[str] | None = None,
    channel: str | None = None,
    progress: Callable[[int, int, str], None] | None = None,
    threads: int | None = None,
    processes: int | None = None,
    **conditioning,
) -> list[dict]:
    """The rows of :func:`campaign_stats` as dicts (no pandas: a command printing JSON need not import it;
    :func:`records` gives them as the table's ``to_dict(orient="records")``).

    ``progress(i, n, name)`` is called after each recording (after each task of recordings when ``processes``
    > 1). The recordings are read in ``processes`` worker processes (default :func:`default_processes`: one
    per usable core for a season-sized campaign, else 1, this process), each in ``threads`` threads over one
    open store (``Store.map_recordings``; default 1, see ``ingest.store.read.default_threads``). The rows are
    the same, in the same order, however they are read. With ``channel``, a recording that lacks it raises a
    HarvibError naming the recording.
    """
    store, names = _store_names(store_path, names)
    processes = default_processes(len(names)) if processes is None else max(1, int(processes))
    if processes > 1 and len(names) > 1:
        return _rows_in_processes(store.path, names, channel, conditioning, processes, progress)
    metas = store.run_metadata(names)
    rows: list[dict] = []
    with _one_blas_thread():  # process-wide, so set once around the reading threads

        def one_rows(name: str, rec) -> list[dict]:  # in a reading thread: numpy releases the GIL
            return _rows(store.path, name, rec, channel, conditioning, metas[name])

        for i, (name, got) in enumerate(zip(names, store.map_recordings(names, one_rows, threads=threads),
                                            strict=True), 1):  # fmt: skip
            rows += got
            if progress is not None:
                progress(i, len(names), name)
    return rows


def default_processes(n_recordings: int) -> int:
    """Worker processes for the statistics of ``n_recordings``: ``$HARVIB_STATS_PROCESSES`` if set, else one per
    usable core (at most 4) from ``PROCESS_MIN_RECORDINGS`` recordings on, else 1. Below that the workers'
    start (a forkserver importing the science stack, about 0.5 s) costs more than the second core gives;
    reading threads do not help (``ingest.store.read.default_threads``): the GIL, not the inflate, bounds them."""
    from toolkit.cluster import max_local_workers

    try:
        env = int(os.environ.get(ENV_PROCESSES, "0"))
    except ValueError:
        env = 0
    if env >= 1:
        return env
    return min(max_local_workers(), 4) if n_recordings >= PROCESS_MIN_RECORDINGS else 1


def _rows_in_processes(path: str, names: list[str], channel, conditioning: dict, processes: int, progress):
    """:func:`campaign_rows` over ``PROCESS_TASKS`` chunks of consecutive names in a pool of ``processes``
    (forkserver, preloaded with this module: each worker forks with the imports done), rows in name order."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    method = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    ctx = multiprocessing.get_context(method)
    if method == "forkserver":
        ctx.set_forkserver_preload([__name__])
    size = max(1, math.ceil(len(names) / PROCESS_TASKS))
    chunks = [names[i : i + size] for i in range(0, len(names), size)]
    task = functools.partial(_chunk_rows, path, channel, conditioning)
    rows: list[dict] = []
    done = 0
    with ProcessPoolExecutor(max_workers=min(processes, len(chunks)), mp_context=ctx) as pool:
        for chunk, got in zip(chunks, pool.map(task, chunks), strict=True):
            rows += got
            done += len(chunk)
            if progress is not None:
                progress(done, len(names), chunk[-1])
    return rows


def _chunk_rows(store_path: str, channel: str | None, conditioning: dict, names: list[str]) -> list[dict]:
    """One worker task of :func:`_rows_in_processes`: the rows of some recordings, read in that process."""
    return campaign_rows(store_path, names=names, channel=channel, processes=1, **conditioning)


def campaign_stats(
    store_path,
    *,
    names: Sequence[str] | None = None,
    channel: str | None = None,
    mapper: Callable[[Callable, Iterable], Iterable[pd.DataFrame]] | None = None,
    progress: Callable[[int, int, str], None] | None = None,
    threads: int | None = None,
    processes: int | None = None,
    **conditioning,
) -> pd.DataFrame:
    """:func:`recording_stats` of every recording (or ``names``), concatenated: one row per recording × channel.

    ``mapper(func, chunks)`` runs a function over up to ``MAPPER_TASKS`` chunks of consecutive names
    (each chunk read in one thread; a Dask client's ``map`` + ``gather`` fits the slot); without it
    the work runs here (:func:`campaign_rows`: ``progress``, ``threads``, ``processes``).
    """
    if mapper is None:
        return table(campaign_rows(store_path, names=names, channel=channel, progress=progress, threads=threads,
                                   processes=processes, **conditioning))  # fmt: skip
    import pandas as pd

    _, names = _store_names(store_path, names)
    size = max(1, math.ceil(len(names) / MAPPER_TASKS))  # chunks, not one task each: a task costs ms on Dask
    task = functools.partial(_chunk_stats, os.path.abspath(os.fspath(store_path)), channel, conditioning)
    frames = [f for f in mapper(task, [names[i : i + size] for i in range(0, len(names), size)]) if len(f)]
    return pd.concat(frames, ignore_index=True) if frames else _empty()


def _store_names(store_path, names: Sequence[str] | None):
    """(the store, the names asked for, checked: every recording by default)."""
    from ingest import Store

    store = Store(store_path, create=False)
    have = store.recording_names()  # the index only: each sample file is opened once, by the read below
    if names is None:
        names = have
    missing = [n for n in names if n not in set(have)]
    if missing:
        raise HarvibError(f"{store.path}: no recording {', '.join(map(repr, missing))} (recordings: "
                          f"{', '.join(have) or 'none'})")  # fmt: skip
    return store, list(names)


def records(rows: list[dict]) -> list[dict]:
    """``_frame(rows).to_dict(orient="records")`` without pandas: every row with every column (NaN where a row
    lacks it), and a column of integers and floats only given as floats, as pandas types it."""
    import numpy as np

    columns = list(dict.fromkeys(k for r in rows for k in r))
    table = [[v.item() if isinstance(v, np.generic) else v for v in (r.get(k, math.nan) for k in columns)]
             for r in rows]  # fmt: skip
    for j in range(len(columns)):
        values = [t[j] for t in table]
        if any(v is None or isinstance(v, bool) or not isinstance(v, (int, float)) for v in values):
            continue  # text, None, bools: kept as they are (object columns)
        if any(isinstance(v, float) for v in values):
            for t in table:
                t[j] = float(t[j])
    return [dict(zip(columns, t, strict=True)) for t in table]


def table(rows: list[dict]) -> pd.DataFrame:
    """The :func:`campaign_stats` table of :func:`campaign_rows`' rows."""
    return _frame(rows) if rows else _empty()


def _frame(rows: list[dict]) -> pd.DataFrame:
    """One table of all rows, typed as the concatenation of per-recording tables was: a column holding an
    unset value (None) keeps it as None (object dtype); a key some rows lack is NaN there."""
    import pandas as pd

    columns = list(dict.fromkeys(k for r in rows for k in r))
    data = {}
    for k in columns:
        values = [r.get(k, math.nan) for r in rows]
        data[k] = pd.Series(values, dtype=object) if any(v is None for v in values) else pd.Series(values)
    return pd.DataFrame(data)


def _chunk_stats(store_path: str, channel: str | None, conditioning: dict, names: list[str]) -> pd.DataFrame:
    """One mapper task: :func:`campaign_stats` of some recordings, read in one thread (the worker is a process)."""
    return campaign_stats(store_path, names=names, channel=channel, threads=1, processes=1, **conditioning)


def _empty() -> pd.DataFrame:
    import pandas as pd

    return pd.DataFrame(columns=[*ID_COLUMNS, *STAT_COLUMNS, *METADATA_COLUMNS])
