"""Independent pieces of campaign work (recordings, parameter batches, seeds) in this process or on Dask.

``map_items(func, items, dask=None)`` is ``[func(x) for x in items]``; with ``dask="local"`` (the
cluster of ``harvib cluster start`` if one runs, else a LocalCluster of 2 single-threaded worker
processes), ``"local:N"`` (a LocalCluster of N workers, N at most the usable cores) or a scheduler
address (``"tcp://host:8786"``) the calls run as Dask tasks and the results come back in input
order. ``func`` and the items must pickle; each call must read what it needs itself (a store by its
path, never an open file), and only the caller writes. The results equal the serial ones: the same
function runs on the same inputs, only elsewhere (tested bit for bit). dask and distributed are
the optional extra ``harvib[dask]``.
"""

from __future__ import annotations

import contextlib
import logging
import re
import tempfile
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from harvib.base.errors import HarvibError

DEFAULT_LOCAL_WORKERS = 2
_LOCAL = re.compile(r"^local(?::(\d+))?$")
_ADDRESS = re.compile(r"^(tcp|tls|ucx|ws|wss|inproc)://\S+$")


class ParallelError(HarvibError):
    """A bad ``dask`` scheduler, or dask not installed."""


def check_scheduler(dask) -> None:
    """Raise ``ParallelError`` unless ``dask`` is None, a Client, ``local[:N]`` or a scheduler address (no connection made)."""
    if dask is None or _is_client(dask):
        return
    if not isinstance(dask, str) or not (_LOCAL.match(dask) or _ADDRESS.match(dask)):
        raise ParallelError(
            f"dask={dask!r}: expected None, 'local', 'local:N' (N worker processes) or a "
            "scheduler address such as 'tcp://host:8786'"
        )
    m = _LOCAL.match(dask)
    if m and m.group(1) is not None:
        from toolkit.cluster import ClusterError, check_workers

        try:
            check_workers(int(m.group(1)))
        except ClusterError as exc:
            raise ParallelError(f"dask={dask!r}: {str(exc).split(': ', 1)[1]}") from None
    _distributed(dask)  # installed?


def _is_client(obj) -> bool:
    return type(obj).__name__ == "Client" and hasattr(obj, "gather") and hasattr(obj, "map")


def _distributed(dask):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ParallelError(
            f"dask={dask!r} needs the optional dask extra: pip install 'harvib[dask]'"
        ) from None
    return Client, LocalCluster


@contextlib.contextmanager
def dask_client(dask) -> Iterator[Any]:
    """A ``distributed.Client`` for ``dask`` (None yields None; a Client is used as it is, not closed).

    ``local`` connects to the cluster ``harvib cluster start`` left running (``toolkit.cluster``), if
    any; otherwise, and for ``local:N``, it starts a LocalCluster of N worker processes (at most the
    usable cores) with one thread each (numpy work holds the GIL between calls, so processes, not
    threads), no dashboard and its scratch space (the workers' and the scheduler's, which takes dask's
    ``temporary-directory``, not ``local_directory``: else ``$TMPDIR/dask-scratch-space/*.lock`` stays) in a
    temporary folder, and stops it and removes the folder after.
    """
    check_scheduler(dask)
    if dask is None or _is_client(dask):
        yield dask
        return
    Client, LocalCluster = _distributed(dask)
    m = _LOCAL.match(dask)
    if m and m.group(1) is None:
        from toolkit.cluster import running

        state = running()
        if state is not None:
            dask = state.address  # reuse: no start-up paid
            m = None
    if m:
        from dask import config as dask_config  # the scheduler's scratch too (it ignores local_directory)

        from toolkit.cluster import max_local_workers

        n = int(m.group(1) or min(DEFAULT_LOCAL_WORKERS, max_local_workers()))
        with tempfile.TemporaryDirectory(prefix="harvib-dask-") as scratch, \
                dask_config.set({"temporary-directory": scratch}), \
                LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                             local_directory=scratch, silence_logs=logging.ERROR) as cluster, \
                Client(cluster) as client:  # fmt: skip
            yield client
        return
    try:
        client = Client(dask, timeout="10s")
    except OSError as exc:
        raise ParallelError(f"dask={dask!r}: cannot reach the scheduler ({exc})") from None
    with client:
        yield client


def map_items(func: Callable, items: Iterable, *, dask=None) -> list:
    """``[func(x) for x in items]``, serially or as Dask tasks (``dask``: see the module doc); input order kept.

    A task's exception is raised here, as it would be serially (the first in input order).
    """
    items = list(items)
    check_scheduler(dask)
    if dask is None or not items:
        return [func(x) for x in items]
    with dask_client(dask) as client:
        futures = client.map(func, items, pure=False)
        try:
            return client.gather(futures)
        finally:
            for f in futures:
                f.release()


def mapper(dask=None) -> Callable[[Callable, Iterable], list]:
    """``map_items`` with ``dask`` fixed: the ``mapper(func, items)`` slot of ``toolkit.campaign``-style APIs."""
    check_scheduler(dask)

    def run(func: Callable, items: Iterable) -> list:
        return map_items(func, items, dask=dask)

    return run


class DaskExecutor:
    """The ``submit(fn, *args)`` of ``concurrent.futures.Executor`` on a Dask client (for ``optimize(executor=)``)."""

    def __init__(self, client):
        self.client = client

    def submit(self, fn, *args, **kwargs):
        return self.client.submit(fn, *args, pure=False, **kwargs)


@contextlib.contextmanager
def executor(dask=None) -> Iterator[DaskExecutor | None]:
    """An executor for ``dask`` (None: None, i.e. evaluate in this process), open for the ``with`` block."""
    with dask_client(dask) as client:
        yield None if client is None else DaskExecutor(client)
