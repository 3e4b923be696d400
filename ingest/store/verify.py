"""``harvib check STORE``: every recording (attributes, shapes, every chunk decoded, its run metadata and channel
labels as every reader checks them), every run's storage, the history, and the store's summary table against
the recordings (``ingest.store.summary.verify``)."""

from __future__ import annotations

from dataclasses import dataclass

import h5py
import numpy as np

from harvib.base.errors import HarvibError
from ingest.store import metadata as smeta
from ingest.store import overview, summary
from ingest.store.check import (
    INDEX_ERRORS,
    RUN_GROUPS,
    StoreDamaged,
    check_top,
    damage_as_message,
    read_samples,
    recording,
    run_group,
)
from ingest.store.read import samples


@dataclass(frozen=True)
class CheckReport:
    """``harvib check``: per recording/run, "ok" or the problem found."""

    path: str
    results: dict[str, str]

    @property
    def ok(self) -> bool:
        return all(v == "ok" for v in self.results.values())

    def to_json(self) -> dict:
        return {"store": self.path, "ok": self.ok, "results": self.results}


def check_store(path: str, *, allow_external: bool = False) -> CheckReport:
    """Validate every recording (attributes, shapes, every chunk decoded) and every run's storage."""
    results: dict[str, str] = {}
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise HarvibError(f"{path}: not a readable HDF5 store ({exc})") from None
    with f, damage_as_message(path):
        check_top(f, path, allow_external=allow_external)
        for name in f["recordings"].keys():
            try:
                g, layout = recording(f, path, name, allow_external=allow_external)
                smeta.read_run_metadata(f, name, path=path)  # what list, meta and every reader refuse too
                for key in layout.keys:
                    smeta.channel_labels(f, name, key, layout.channel_attrs[key])
                for key in layout.keys:
                    ds = layout.datasets.get(key)  # the fast path: a chunk inflates to at most its size
                    data = samples(
                        g[key] if ds is None else ds, f"{path}: recording {name!r}: channel {key!r}"
                    )
                    if not np.all(np.isfinite(data)):
                        raise StoreDamaged(
                            f"{path}: recording {name!r}: channel {key!r}: holds NaN or inf samples"
                        )
                    _check_overview(g.file, key, data, f"{path}: recording {name!r}: channel {key!r}")
                results[f"recordings/{name}"] = "ok"
            except HarvibError as exc:
                results[f"recordings/{name}"] = str(exc)
            except INDEX_ERRORS as exc:
                results[f"recordings/{name}"] = f"{path}: recording {name!r}: cannot be read ({exc}): damaged"
        for kind in RUN_GROUPS:
            if kind not in f.keys():
                continue
            for name in f[kind].keys():
                try:
                    g = run_group(f, path, kind, name, allow_external=allow_external)
                    for key in g.keys():
                        if isinstance(g[key], h5py.Dataset):
                            read_samples(g[key], f"{path}: /{kind}/{name}/{key}")
                    results[f"{kind}/{name}"] = "ok"
                except HarvibError as exc:
                    results[f"{kind}/{name}"] = str(exc)
                except INDEX_ERRORS as exc:
                    results[f"{kind}/{name}"] = f"{path}: /{kind}/{name}: cannot be read ({exc}): damaged"
        try:  # every page of the history (its extent and chunks checked first)
            for _ in smeta.iter_history(f, path=path):
                pass
        except HarvibError as exc:
            results[smeta.HISTORY] = str(exc)
        except INDEX_ERRORS as exc:
            results[smeta.HISTORY] = f"{path}: /{smeta.HISTORY}: cannot be read ({exc}): damaged"
        problem = summary.verify(f, path, allow_external=allow_external)
        if problem:
            results[summary.SUMMARY] = problem
    return CheckReport(path, results)


def _check_overview(sample_file: h5py.File, key: str, data: np.ndarray, where: str) -> None:
    """A channel's stored overview (``ingest.store.overview``), if it has one, is sound and is its samples'."""
    problem = overview.problem(sample_file, key, data.size)
    if problem == "missing":
        return
    if problem is not None:
        raise StoreDamaged(f"{where}: its overview (/{overview.GROUP}/{key}) is damaged: {problem}")
    stored, fresh = overview.read(sample_file, key, data.size), overview.compute(data)
    if (
        stored is None
        or not np.array_equal(stored.index, fresh.index)
        or not np.array_equal(stored.value, fresh.value)
        or stored.moments != fresh.moments
    ):
        raise StoreDamaged(
            f"{where}: its overview (/{overview.GROUP}/{key}: plot and moments of the whole record) does not "
            "match its samples: the file is damaged"
        )
