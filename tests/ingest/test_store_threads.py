"""A campaign mapped over a thread pool, each task opening the store itself: one thread read the summary's
variable-length strings while another opened or closed its own handle of the same index, and the process
died of SIGSEGV inside h5py (within the first 20-100 campaign reads). ingest.store.lock.INDEX_LOCK."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_a_thread_pool_of_store_readers_does_not_crash(tmp_path):
    code = textwrap.dedent(f"""
        import sys
        sys.path[:0] = [{str(ROOT / "tests")!r}, {str(ROOT)!r}]
        from concurrent.futures import ThreadPoolExecutor
        from pathlib import Path
        from campaign_fixtures import RUNS, build_campaign_store
        from toolkit.campaign import campaign_stats
        store = build_campaign_store(Path({str(tmp_path)!r}) / "day.h5")
        for _ in range(60):
            with ThreadPoolExecutor(2) as pool:
                table = campaign_stats(store, mapper=pool.map)
            assert len(table) == 3 * len(RUNS)
        print("ok")
    """)
    run = subprocess.run([sys.executable, "-X", "faulthandler", "-c", code], capture_output=True, text=True,
                         timeout=600)  # fmt: skip
    assert run.returncode == 0 and run.stdout.strip() == "ok", (run.returncode, run.stderr[-3000:])
