"""``stats --all --dask local`` against a running ``harvib cluster`` versus the serial command (issue 28).

Target: with a cluster already running, the Dask run adds at most 2 s to the serial run's wall time at
200 recordings; and the cluster's start-up, measured on an idle machine. In one run this script:
1. generates the 200-recording campaign (``bench_campaign.generate``);
2. times ``harvib cluster start`` (cold start-up of the scheduler and its workers);
3. times ``harvib stats STORE --all --json`` serially and with ``--dask local`` (which connects to the
   running cluster), alternating, best of ``--repeat``, and checks the two tables are equal;
4. stops the cluster (also on error) and prints the table and the load average.

    python benchmarks/bench_cluster.py [--recordings 200] [--repeat 3] [--workers 2] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_campaign import generate  # noqa: E402

HARVIB = [sys.executable, "-m", "harvib.cli.main"]


def _run(args: list[str], env: dict) -> tuple[float, str]:
    """Wall seconds and stdout of one harvib command (raises with its stderr if it fails)."""
    t0 = time.perf_counter()
    done = subprocess.run(HARVIB + args, capture_output=True, text=True, env=env)
    took = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"harvib {' '.join(args)} exited {done.returncode}:\n{done.stderr}")
    return took, done.stdout


def _rows(stdout: str) -> list:
    """The statistics rows of ``stats --all --json``, without anything that names how they were computed."""
    payload = json.loads(stdout)
    rows = payload["rows"] if isinstance(payload, dict) and "rows" in payload else payload
    return sorted(rows, key=lambda r: json.dumps(r, sort_keys=True))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--recordings", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="harvib-bench-cluster-") as tmp:
        store = Path(tmp) / f"campaign{a.recordings}.h5"
        generate(store, a.recordings)
        env = {**os.environ, "HARVIB_CLUSTER_FILE": str(Path(tmp) / "cluster.json")}
        load_before = os.getloadavg()[0]
        start_s, _ = _run(["cluster", "start", "--workers", str(a.workers)], env)
        try:
            serial, dask, same = [], [], True
            base = ["stats", str(store), "--all", "--json"]
            for _ in range(a.repeat):
                t_serial, out_serial = _run(base, env)
                t_dask, out_dask = _run(base + ["--dask", "local"], env)
                serial.append(t_serial)
                dask.append(t_dask)
                same = same and _rows(out_serial) == _rows(out_dask)
        finally:
            subprocess.run(HARVIB + ["cluster", "stop"], capture_output=True, env=env)
    result = {
        "recordings": a.recordings,
        "workers": a.workers,
        "cluster_start_s": start_s,
        "serial_best_s": min(serial),
        "dask_best_s": min(dask),
        "dask_added_s": min(dask) - min(serial),
        "tables_equal": same,
        "target_added_s": 2.0,
        "load_avg_1min_before": load_before,
        "load_avg_1min_after": os.getloadavg()[0],
    }
    if a.json:
        print(json.dumps(result, indent=2))
        return
    print(f"{a.recordings} recordings, cluster of {a.workers} worker(s), best of {a.repeat}; "
          f"load {load_before:.1f} -> {result['load_avg_1min_after']:.1f}")  # fmt: skip
    print(f"  harvib cluster start             {start_s:7.2f} s")
    print(
        f"  stats --all (serial)             {result['serial_best_s']:7.2f} s   all: {', '.join(f'{t:.2f}' for t in serial)}"
    )
    print(
        f"  stats --all --dask local         {result['dask_best_s']:7.2f} s   all: {', '.join(f'{t:.2f}' for t in dask)}"
    )
    print(f"  added by Dask                    {result['dask_added_s']:+7.2f} s   (target <= +2.00 s)")
    print(f"  tables equal                     {same}")


if __name__ == "__main__":
    main()
