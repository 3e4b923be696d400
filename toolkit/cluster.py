"""A local Dask cluster that outlives one command: ``harvib cluster start`` / ``stop`` (docs/scale_out.md).

Starting a LocalCluster costs seconds to tens of seconds on a loaded machine; paying it on every
``--dask local`` command made small jobs slower than serial ones. :func:`start` launches the cluster in
a detached process (``python -m toolkit.cluster``) that records its address in a state file
(:func:`state_path`: ``$HARVIB_CLUSTER_FILE``, else one per user in the temp folder); while that file
names a live process, ``--dask local`` connects to it instead of starting its own. :func:`stop` ends the
process, which closes the cluster and removes its scratch folder and the state file.

Bounds: at most :func:`max_local_workers` workers (the cores this process may use, by affinity); the
workers' scratch space (spilled data, locks) is a ``harvib-dask-*`` folder inside the temp folder,
removed when the cluster stops (a ``dask-scratch-space`` left in the working folder is what it avoids).
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass

from harvib.base.errors import HarvibError
from harvib.base.files import write_atomically

ENV_STATE = "HARVIB_CLUSTER_FILE"
START_TIMEOUT_S = 180.0


class ClusterError(HarvibError):
    """The local cluster cannot be started, reached or stopped."""


@dataclass(frozen=True)
class ClusterState:
    """What the state file records: the scheduler's address, the serving process, its workers and scratch."""

    address: str
    pid: int
    workers: int
    scratch: str
    started_utc: str


def max_local_workers() -> int:
    """The cores this process may run on (``os.sched_getaffinity``; ``os.cpu_count`` elsewhere)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def check_workers(n: int, what: str = "local") -> int:
    """``n`` if 1 <= n <= :func:`max_local_workers`, else a ``ClusterError`` saying the bound."""
    limit = max_local_workers()
    if not 1 <= n <= limit:
        raise ClusterError(f"{what}:{n}: expected 1 to {limit} workers (the cores this process may use)")
    return n


def state_path() -> str:
    """The state file: ``$HARVIB_CLUSTER_FILE``, else ``<tmp>/harvib-cluster-<uid>.json``."""
    return os.environ.get(ENV_STATE) or os.path.join(
        tempfile.gettempdir(), f"harvib-cluster-{os.getuid()}.json"
    )


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process with that id
        return False
    return True


def running() -> ClusterState | None:
    """The recorded cluster if its process is alive; a stale state file (the process died) is removed."""
    path = state_path()
    try:
        with open(path, encoding="utf-8") as fh:
            state = ClusterState(**json.load(fh))
    except FileNotFoundError:
        return None
    except (OSError, ValueError, TypeError):
        with contextlib.suppress(OSError):
            os.remove(path)
        return None
    if not _alive(state.pid):
        with contextlib.suppress(OSError):
            os.remove(path)
        shutil.rmtree(state.scratch, ignore_errors=True)
        return None
    return state


def start(workers: int | None = None, *, timeout_s: float = START_TIMEOUT_S) -> ClusterState:
    """Start the detached cluster (or return the running one) with ``workers`` (default: all usable cores)."""
    current = running()
    if current is not None:
        return current
    n = check_workers(max_local_workers() if workers is None else int(workers))
    scratch = tempfile.mkdtemp(prefix="harvib-dask-")
    log = open(os.path.join(scratch, "cluster.log"), "wb")  # noqa: SIM115 - handed to the child
    proc = subprocess.Popen([sys.executable, "-m", "toolkit.cluster", str(n), scratch, state_path()],
                            stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
                            cwd=scratch)  # fmt: skip
    log.close()
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        state = running()
        if state is not None and state.pid == proc.pid:
            return state
        if proc.poll() is not None:
            text = _tail(os.path.join(scratch, "cluster.log"))
            shutil.rmtree(scratch, ignore_errors=True)
            raise ClusterError(f"the local cluster did not start (exit {proc.returncode}): {text}")
        time.sleep(0.2)
    proc.terminate()
    proc.wait(30)
    shutil.rmtree(scratch, ignore_errors=True)
    raise ClusterError(f"the local cluster did not start within {timeout_s:g} s")


def stop(timeout_s: float = 60.0) -> ClusterState | None:
    """Stop the running cluster (None if there was none); its scratch folder and state file are removed."""
    state = running()
    if state is None:
        return None
    with contextlib.suppress(ProcessLookupError):
        os.kill(state.pid, signal.SIGTERM)
    deadline = time.monotonic() + timeout_s
    while _alive(state.pid) and time.monotonic() < deadline:
        with contextlib.suppress(ChildProcessError):
            os.waitpid(state.pid, os.WNOHANG)  # our own child (tests): reap it
        time.sleep(0.1)
    if _alive(state.pid):
        with contextlib.suppress(ProcessLookupError):
            os.kill(state.pid, signal.SIGKILL)
    with contextlib.suppress(OSError):
        os.remove(state_path())
    shutil.rmtree(state.scratch, ignore_errors=True)
    return state


def _tail(path: str, n: int = 600) -> str:
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            return fh.read()[-n:].strip() or "no output"
    except OSError:
        return "no output"


def serve(workers: int, scratch: str, state_file: str) -> None:
    """The detached process: run the cluster, record it, wait for SIGTERM, then close and clean up."""
    import logging

    from distributed import LocalCluster

    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append(1))
    signal.signal(signal.SIGINT, lambda *_: stopping.append(1))
    from dask import config as dask_config

    dask_config.set({"temporary-directory": scratch})  # the scheduler's scratch (it ignores local_directory)
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           local_directory=scratch, silence_logs=logging.ERROR)  # fmt: skip
    try:
        state = ClusterState(address=cluster.scheduler_address, pid=os.getpid(), workers=workers, scratch=scratch,
                             started_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))  # fmt: skip
        write_atomically(state_file, json.dumps(asdict(state)))
        while not stopping:
            time.sleep(0.2)
    finally:
        cluster.close()
        with contextlib.suppress(OSError):
            os.remove(state_file)
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":  # python -m toolkit.cluster WORKERS SCRATCH STATE_FILE (started by start())
    serve(int(sys.argv[1]), sys.argv[2], sys.argv[3])
