"""Benchmark: the store's read path and ``harvib stats STORE --all``, new code against the old, in one run.

Run: ``python benchmarks/bench_read.py [--recordings 200] [--keep DIR] [--old-rev REV] [--repeat 3]``.

The store (30 s x 3 channels at 1 kHz per recording, ``bench_campaign.generate``) is generated once. The
old code path is the harvib source at ``--old-rev`` (default: the commit before the fast read path),
unpacked with ``git archive`` into a temporary folder and run from there; the new path is this work tree.
Each measurement runs in a fresh process, old and new alternating, best of ``--repeat``:

- ``read``: every recording read (old: ``list_recordings`` then ``read_recording`` each, as
  ``campaign_stats`` did; new: ``Store.map_recordings``) -- the rate is MB of float64 samples per second;
- ``read1``: the new path with one reading thread (what the threads add);
- ``read-hdf5``: the new path with ``HARVIB_READ_PATH=hdf5`` (what inflating outside HDF5 adds);
- ``stats``: ``harvib stats STORE --all --json``, a whole command (interpreter and imports included).

The load average is printed with the figures: on the shared 2-core machine the wall times grow with it,
the ratios old/new much less (both run under the same load, interleaved).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _timing import campaign_and_old_code  # noqa: E402

OLD_REV = "71edf47"  # the commit before the fast read path (ingest/store/read.py)

_READ_OLD = """
import sys, time
from ingest import Store
s = Store(sys.argv[1], create=False)
t, c = time.perf_counter(), time.process_time()
n = sum(sum(ch.data.nbytes for ch in s.read_recording(i.name).channels) for i in s.list_recordings())
print(time.perf_counter() - t, time.process_time() - c, n)
"""
_READ_NEW = """
import sys, time
from ingest import Store
s = Store(sys.argv[1], create=False)
t, c = time.perf_counter(), time.process_time()
threads = int(sys.argv[2]) if len(sys.argv) > 2 else None
n = sum(s.map_recordings(s.recording_names(), lambda name, rec: sum(ch.data.nbytes for ch in rec.channels),
                         threads=threads))
print(time.perf_counter() - t, time.process_time() - c, n)
"""


def run(code_root: Path, args: list[str], env: dict | None = None) -> tuple[float, float, str]:
    """(wall s of the whole process, its CPU s, its stdout)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=code_root,
                          env=dict(os.environ, PYTHONPATH=str(code_root), **(env or {})))  # fmt: skip
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{args[:3]} in {code_root} failed:\n{proc.stderr[-2000:]}")
    return wall, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime), proc.stdout


def measured(key: str, code_root: Path, args: list[str], env: dict | None) -> tuple[float, float, str, int]:
    """(wall s, CPU s, stdout, sample bytes) of one case; a ``read*`` case reports its own timing of the read
    (without the interpreter's start) and the bytes it read."""
    wall, cpu_s, out = run(code_root, args, env)
    if key.startswith("read"):
        inner, inner_cpu, nbytes = out.split()
        return float(inner), float(inner_cpu), out, int(nbytes)
    return wall, cpu_s, out, 0


def measure(store: Path, old_root: Path, repeat: int) -> dict:
    cases = {
        "read_old": (old_root, ["-c", _READ_OLD, str(store)], None),
        "read_new": (ROOT, ["-c", _READ_NEW, str(store)], None),
        "read_new_1_thread": (ROOT, ["-c", _READ_NEW, str(store), "1"], None),
        "read_new_hdf5_inflate": (ROOT, ["-c", _READ_NEW, str(store)], {"HARVIB_READ_PATH": "hdf5"}),
        "stats_all_old": (old_root, ["-m", "harvib.cli.main", "stats", str(store), "--all", "--json"], None),
        "stats_all_new": (ROOT, ["-m", "harvib.cli.main", "stats", str(store), "--all", "--json"], None),
    }
    best: dict[str, float] = {}
    cpu: dict[str, float] = {}
    loads = []
    sample_bytes = 0
    outputs: dict[str, str] = {}
    for _ in range(repeat):
        for key, (code_root, args, env) in cases.items():
            wall, cpu_s, out, nbytes = measured(key, code_root, args, env)
            sample_bytes = nbytes or sample_bytes
            outputs[key] = out
            best[key] = min(best.get(key, float("inf")), wall)
            cpu[key] = min(cpu.get(key, float("inf")), cpu_s)
            loads.append(os.getloadavg()[0])
    old_rows = json.loads(outputs["stats_all_old"])["rows"]
    new_rows = json.loads(outputs["stats_all_new"])["rows"]
    assert old_rows == new_rows, "the new stats --all table differs from the old one"
    mb = sample_bytes / 1e6
    return {**{f"{k}_s": v for k, v in best.items()}, **{f"{k}_cpu_s": v for k, v in cpu.items()}, "samples_mb": mb,
            "read_old_mb_s": mb / best["read_old"], "read_new_mb_s": mb / best["read_new"],
            "read_speedup": best["read_old"] / best["read_new"],
            "read_speedup_cpu": cpu["read_old"] / cpu["read_new"],
            "stats_all_speedup": best["stats_all_old"] / best["stats_all_new"],
            "load_min": min(loads), "load_max": max(loads), "tables_equal": True}  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recordings", type=int, default=200)
    ap.add_argument("--keep", default=None, metavar="DIR", help="build the store here and keep it")
    ap.add_argument("--store", default=None, help="an existing generated store to use (instead of --keep's)")
    ap.add_argument("--old-rev", default=OLD_REV)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    with campaign_and_old_code(
        args.recordings, keep=args.keep, store=args.store, old_rev=args.old_rev, stem="campaign"
    ) as (store, old_root):
        run(ROOT, ["-c", _READ_NEW, str(store)])  # page cache warm for both alike
        r = measure(store, old_root, args.repeat)
    r["recordings"] = args.recordings
    if args.json:
        print(json.dumps(r))
        return 0
    print(
        f"{args.recordings} recordings x 3 channels x 30 s at 1 kHz ({r['samples_mb']:.0f} MB of float64), "
        f"load average {r['load_min']:.1f}-{r['load_max']:.1f}, best of {args.repeat}; wall s / CPU s:"
    )
    rows = [
        ("read, old path " + args.old_rev, "read_old"),
        ("read, new path", "read_new"),
        ("read, new path, 1 thread", "read_new_1_thread"),
        ("read, new path, HDF5 inflates", "read_new_hdf5_inflate"),
        ("harvib stats --all --json, old", "stats_all_old"),
        ("harvib stats --all --json, new", "stats_all_new"),
    ]
    for label, key in rows:
        extra = f"  ({r['samples_mb'] / r[key + '_s']:.0f} MB/s)" if key.startswith("read") else ""
        print(f"  {label:<34} {r[key + '_s']:6.2f} / {r[key + '_cpu_s']:5.2f}{extra}")
    print(
        f"  read: new {r['read_speedup']:.1f}x the old (wall), {r['read_speedup_cpu']:.1f}x (CPU); stats --all: "
        f"{r['stats_all_speedup']:.1f}x (wall; target <= 1.5 s idle); the two tables are equal"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
