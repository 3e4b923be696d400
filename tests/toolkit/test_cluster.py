"""``harvib cluster start/stop`` (toolkit/cluster.py): one detached cluster reused by ``--dask local``, bounded
by the usable cores, its scratch folder and state file gone after ``stop``; a stale state file is ignored."""

from __future__ import annotations

import json
import os
import tempfile

import pytest

from toolkit import cluster, parallel


@pytest.fixture
def state_file(tmp_path, monkeypatch):
    path = tmp_path / "cluster.json"
    monkeypatch.setenv(cluster.ENV_STATE, str(path))
    yield path
    cluster.stop()  # never leave a cluster behind, whatever failed


def test_workers_are_bounded_by_the_usable_cores(state_file):
    limit = cluster.max_local_workers()
    assert limit == len(os.sched_getaffinity(0))
    assert cluster.check_workers(limit) == limit
    with pytest.raises(cluster.ClusterError, match=f"expected 1 to {limit} workers"):
        cluster.check_workers(limit + 1)
    with pytest.raises(parallel.ParallelError, match=rf"local:1000.*expected 1 to {limit} workers"):
        parallel.check_scheduler("local:1000")
    with pytest.raises(cluster.ClusterError):
        cluster.start(limit + 1)
    assert not state_file.exists()


def test_a_stale_state_file_is_removed_with_its_scratch(state_file, tmp_path):
    scratch = tmp_path / "harvib-dask-old"
    scratch.mkdir()
    (scratch / "lock").write_text("x")
    dead = os.fork()
    if dead == 0:
        os._exit(0)
    os.waitpid(dead, 0)  # a process id that no longer runs
    state_file.write_text(
        json.dumps(
            {
                "address": "tcp://127.0.0.1:1",
                "pid": dead,
                "workers": 1,
                "scratch": str(scratch),
                "started_utc": "2026-01-01T00:00:00Z",
            }
        )
    )
    assert cluster.running() is None
    assert not state_file.exists() and not scratch.exists()
    state_file.write_text("not json")
    assert cluster.running() is None and not state_file.exists()
    assert cluster.stop() is None


@pytest.fixture
def temp_dir(tmp_path, monkeypatch):
    """A temp folder of the test's own (``$TMPDIR`` for the cluster's processes, ``tempfile`` here)."""
    d = tmp_path / "tmp"
    d.mkdir()
    monkeypatch.setenv("TMPDIR", str(d))
    monkeypatch.setattr(tempfile, "tempdir", str(d))
    return d


def test_a_local_run_leaves_nothing_in_the_temp_folder(state_file, temp_dir):
    """issue 29: the scheduler made ``$TMPDIR/dask-scratch-space/{global,purge}.lock`` on every run."""
    assert parallel.map_items(abs, [-1, 2], dask="local:1") == [1, 2]
    assert sorted(p.name for p in temp_dir.rglob("*")) == []


def test_start_reuse_stop(state_file, temp_dir):
    """One start; ``dask="local"`` runs on that cluster (same workers, twice); stop removes everything."""
    state = cluster.start(1)
    assert os.path.dirname(state.scratch) == str(temp_dir)
    try:
        assert state_file.exists() and os.path.isdir(state.scratch) and state.workers == 1
        assert cluster.start() == state  # already running: returned, not started again
        with parallel.dask_client("local") as client:
            assert client.scheduler.address == state.address
            assert len(client.scheduler_info()["workers"]) == 1
        assert parallel.map_items(abs, [-1, 2, -3], dask="local") == [
            1,
            2,
            3,
        ]  # the workers import only harvib
        assert cluster.running() == state  # the command's client left the cluster running
    finally:
        stopped = cluster.stop()
    assert stopped == state
    assert not state_file.exists() and not os.path.exists(state.scratch)
    assert sorted(p.name for p in temp_dir.rglob("*")) == []  # no dask-scratch-space beside it either
    assert cluster.running() is None
