"""Benchmark: a season's store (200 and 2000 recordings of 30 s x 3 channels at 1 kHz), new code against old.

Run: ``python benchmarks/bench_season.py [--recordings 200 2000] [--keep DIR] [--old-rev REV] [--repeat 2]
[--old-at 200] [--json]``. Generating 2000 recordings takes several minutes (``--keep`` keeps the stores for
the next run). For each size, in one run and under the same load (old and new interleaved, best of
``--repeat``, each in a fresh process):

- ``read``: every recording read in-process (old: ``list_recordings`` then ``read_recording`` each, as the old
  ``campaign_stats`` did; new: ``Store.map_recordings``, one thread, and two), MB/s of float64 samples;
- ``read, no summary``: the new path with ``HARVIB_STORE_SUMMARY=off`` (every recording's attributes read
  from its sample file, as for a store written before the summary table);
- ``stats --all``: ``harvib stats STORE --all --json``, a whole process (interpreter and imports included);
- ``list``: ``harvib list STORE --json``, a whole process.

The old code is the source at ``--old-rev`` (``_timing.unpack_old``); it runs only at the sizes in
``--old-at`` (its ``list`` of 2000 recordings takes minutes). Every line says the load average
(``os.getloadavg``) over its runs and the CPU seconds beside the wall ones: on the shared 2-core machine the
wall times grow with the load, the CPU times and the old/new ratios much less. Targets (issue 28, idle
2-core machine): read >= 4x the old rate; at 200 ``stats --all`` <= 1.5 s; at 2000 ``list`` <= 1 s,
``stats --all`` <= 15 s.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from _timing import campaign_and_old_code  # noqa: E402
from bench_read import _READ_NEW, _READ_OLD, OLD_REV, measured, run  # noqa: E402

TARGETS_S = {(200, "stats_all"): 1.5, (2000, "list"): 1.0, (2000, "stats_all"): 15.0}


def cases(store: Path, old_root: Path, with_old: bool) -> dict:
    """name -> (code root, argv, extra environment)."""
    stats = ["-m", "harvib.cli.main", "stats", str(store), "--all", "--json"]
    listing = ["-m", "harvib.cli.main", "list", str(store), "--json"]
    out = {
        "read_new": (ROOT, ["-c", _READ_NEW, str(store), "1"], None),
        "read_new_2_threads": (ROOT, ["-c", _READ_NEW, str(store), "2"], None),
        "read_new_no_summary": (ROOT, ["-c", _READ_NEW, str(store), "1"], {"HARVIB_STORE_SUMMARY": "off"}),
        "stats_all_new": (ROOT, stats, None),
        "list_new": (ROOT, listing, None),
    }
    if with_old:
        out |= {"read_old": (old_root, ["-c", _READ_OLD, str(store)], None),
                "stats_all_old": (old_root, stats, None), "list_old": (old_root, listing, None)}  # fmt: skip
    return out


def measure(store: Path, old_root: Path, repeat: int, with_old: bool, only: list[str] | None = None) -> dict:
    best: dict[str, float] = {}
    cpu: dict[str, float] = {}
    loads: dict[str, list[float]] = {}
    outputs: dict[str, str] = {}
    sample_bytes = 0
    for _ in range(repeat):
        for key, (code_root, argv, env) in cases(store, old_root, with_old).items():
            if only and key not in only:
                continue
            load0 = os.getloadavg()[0]
            wall, cpu_s, out, nbytes = measured(key, code_root, argv, env)
            sample_bytes = nbytes or sample_bytes
            outputs[key] = out
            best[key] = min(best.get(key, float("inf")), wall)
            cpu[key] = min(cpu.get(key, float("inf")), cpu_s)
            loads.setdefault(key, []).extend([load0, os.getloadavg()[0]])
    r = {"samples_mb": sample_bytes / 1e6, "wall_s": best, "cpu_s": cpu,
         "load": {k: (min(v), max(v)) for k, v in loads.items()}}  # fmt: skip
    if with_old and {"stats_all_old", "list_old"} <= set(outputs):  # the rows of stats; of list, the fields
        # both versions print
        r["stats_all_equal"] = _rows(outputs["stats_all_old"], "rows") == _rows(
            outputs["stats_all_new"], "rows"
        )
        old, new = _rows(outputs["list_old"], "recordings"), _rows(outputs["list_new"], "recordings")
        common = set(old[0]) & set(new[0]) if old and new else set()
        r["list_equal"] = [{k: o[k] for k in common} for o in old] == [{k: o[k] for k in common} for o in new]
    return r


def _rows(text: str, key: str) -> list[dict]:
    return json.loads(text)[key]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recordings", type=int, nargs="+", default=[200, 2000])
    ap.add_argument("--keep", default=None, metavar="DIR", help="build the stores here and keep them")
    ap.add_argument("--old-rev", default=OLD_REV)
    ap.add_argument(
        "--old-at", type=int, nargs="*", default=[200], help="sizes at which the old code runs too"
    )
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument(
        "--cases", nargs="*", default=None, help="only these (read_new, stats_all_new, list_new, ...)"
    )
    ap.add_argument("--no-warm", action="store_true", help="no warm-up read before the measurements")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    results = {}
    for n in args.recordings:
        with campaign_and_old_code(n, keep=args.keep, store=None, old_rev=args.old_rev, stem="season") as (
            store,
            old_root,
        ):
            if not args.no_warm:
                run(ROOT, ["-c", _READ_NEW, str(store), "1"])  # the page cache warm for old and new alike
            results[n] = measure(store, old_root, args.repeat, n in args.old_at, args.cases)
        if not args.json:
            report(n, results[n], args.repeat)
    if args.json:
        print(json.dumps(results))
    return 0


def report(n: int, r: dict, repeat: int) -> None:
    """Print the table of one store size."""
    w, c, ld = r["wall_s"], r["cpu_s"], r["load"]
    print(f"\n{n} recordings x 3 channels x 30 s at 1 kHz ({r['samples_mb']:.0f} MB of float64), best of "
          f"{repeat}; wall s / CPU s [load average]", flush=True)  # fmt: skip
    for key in w:
        extra = f"  {r['samples_mb'] / w[key]:5.0f} MB/s" if key.startswith("read") else ""
        target = TARGETS_S.get((n, key.removesuffix("_new")))
        extra += f"  target <= {target:g} s idle" if target and key.endswith("_new") else ""
        print(f"  {key:<22} {w[key]:7.2f} / {c[key]:6.2f}  [{ld[key][0]:4.1f}-{ld[key][1]:4.1f}]{extra}")
    if {"read_old", "read_new", "read_new_2_threads"} <= set(w):
        print(f"  read rate new/old: {w['read_old'] / w['read_new']:.1f}x wall, "
              f"{c['read_old'] / c['read_new']:.1f}x CPU (one thread); "
              f"{w['read_old'] / w['read_new_2_threads']:.1f}x wall with two (target >= 4x)")  # fmt: skip
    if "stats_all_equal" in r:
        print(f"  stats --all: {w['stats_all_old'] / w['stats_all_new']:.1f}x wall, output equal: "
              f"{r['stats_all_equal']}; list: {w['list_old'] / w['list_new']:.1f}x wall, "
              f"output equal: {r['list_equal']}", flush=True)  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())
