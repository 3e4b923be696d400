"""Benchmark: ``harvib stats STORE --all`` on a generated campaign of 200 recordings (30 s x 3 channels at 1 kHz).

Run: ``python benchmarks/bench_campaign.py [--recordings 200] [--keep DIR] [--json] [--page [--page-only [--rounds N]
[--sessions S] [--baseline-ref REF]]]``. The store is
generated once (written through ``Store.batch`` with run metadata, as an ingest writes it), then:

1. the command ``harvib stats STORE --all --json`` as a user runs it (a new process: interpreter and
   imports included), target < 10 s for 200 recordings;
2. ``toolkit.campaign.campaign_stats`` in this process;
3. the baseline: reading every recording from the store (``Store.read_recording``, the HDF5 reads and
   gzip decompression the statistics cannot avoid), measured in the same run.

4. with ``--page``: the dashboard's Campaign page in headless Chromium (issue 28: first render <= 3 s at 2000
   recordings): a fresh server, the page opened by its URL as soon as the server answers, the time until its
   title and run table are drawn and the script has stopped, with the server's CPU time; then in new browser
   sessions (the server's caches warm); the server's start until it answers, and the command's start until the
   first page is drawn. ``--page-only`` skips 1-3; with it, ``--rounds N`` fresh servers, ``--sessions S`` sessions
   each, and ``--baseline-ref REF`` the same for the code at a git ref (``git archive``), alternating with this
   checkout's in the same run.

The ratio stats / baseline says what the statistics add on top of reading the data. Each is given as
wall time and CPU time (the CPU time of the command's process for 1): on a shared machine the wall
time grows with the load average (printed), the CPU time much less.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timedelta
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ingest import Store  # noqa: E402
from ingest.metadata import RunMetadata  # noqa: E402
from ingest.recording import Channel, Recording  # noqa: E402
from toolkit.campaign import campaign_stats  # noqa: E402

FS = 1000.0
DURATION_S = 30.0


def generate(path: Path, n_recordings: int, seed: int = 0) -> float:
    """Write the campaign; returns the seconds it took."""
    rng = np.random.default_rng(seed)
    n = int(FS * DURATION_S)
    t = np.arange(n) / FS
    t0 = time.perf_counter()
    store = Store(path)
    with store.batch() as batch:
        for k in range(n_recordings):
            speed = 0.4 + 0.1 * (k % 12)
            z = (1 + speed) * np.sin(2 * np.pi * 6.0 * t) + 0.5 * rng.standard_normal(n)
            chans = tuple(Channel(name=a, unit="m/s²", axis=a, description=f"frame {a}", data=d)
                          for a, d in (("X", 0.3 * rng.standard_normal(n)), ("Y", 0.3 * rng.standard_normal(n)),
                                       ("Z", z)))  # fmt: skip
            rec = Recording(fs=FS, start_time=datetime(2025, 9, 14, 8) + timedelta(minutes=k), channels=chans,
                            raw_header="", source_path=f"/exports/run{k:03d}.txt", sha256=f"{k:064x}",
                            source_format="dhdas-txt")  # fmt: skip
            meta = RunMetadata(point=f"frame:{1.0 + (k % 3):g}:0", speed_m_s=speed, field=f"field{k % 4}",
                               condition="dry" if k % 2 else "wet")  # fmt: skip
            batch.write_recording(rec, f"run{k:03d}", metadata=meta)
            if (k + 1) % 20 == 0:
                print(f"  generated {k + 1}/{n_recordings}", file=sys.stderr, flush=True)
    return time.perf_counter() - t0


def timed(fn) -> tuple[float, float, object]:
    """(wall s, CPU s of this process, result)."""
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w0, time.process_time() - c0, out


def read_all(path: Path) -> int:
    store = Store(path, create=False)
    return sum(store.read_recording(info.name).n_samples for info in store.list_recordings())


def _drawn(page) -> bool:
    return (
        page.locator('h1:has-text("Campaign")').count() == 1
        and page.locator('[data-testid="stDataFrame"]').count() >= 1
    )


def campaign_page(store: Path, tree: Path = ROOT, sessions: int = 2) -> dict:
    """One fresh server of the dashboard in ``tree`` (this checkout, or an old one from :func:`old_tree`): the wall
    and server CPU s of the Campaign page in its first session and in ``sessions - 1`` new sessions after it (the
    server's caches warm), the server's start until it answers, and the command's start until the first page is
    drawn, each with the 1-minute load average beside it."""
    sys.path[:0] = [str(ROOT / "benchmarks"), str(ROOT / "tests" / "dashboard")]
    import browser_session as bs
    from bench_page_switch import cpu_s
    from test_browser_glance import _wait_done

    out = {"tree": str(tree), "load_before": os.getloadavg()[0]}
    with bs._chromium() as browser:
        # a user's browser is running already: its own start-up (CPU after launch) is not the page's
        warm = browser.new_context(viewport=bs.VIEWPORT)
        warm.new_page().goto("about:blank")
        warm.close()
        started = time.monotonic()
        with (
            tempfile.TemporaryDirectory(prefix="harvib-bench-page-") as tmp,
            bs.serve_dashboard(str(store), Path(tmp) / "streamlit.log", root=str(store.parent), cwd=tree,
                               env={"PYTHONPATH": str(tree)}, app=tree / "dashboard" / "app.py") as url,
        ):  # fmt: skip
            # until the server answers: Python, Streamlit's start (dashboard.serve warms the pages meanwhile)
            out["server_start_s"] = time.monotonic() - started
            for k in range(sessions):
                label = "first_render" if k == 0 else "second_session" if k == 1 else f"session_{k + 1}"
                context = browser.new_context(viewport=bs.VIEWPORT)
                page = context.new_page()
                c0, t0 = cpu_s()["server"], time.monotonic()
                page.goto(f"{url}/campaign")
                out[f"page_{label}_s"] = _wait_done(page, _drawn, t0, timeout_s=600)
                out[f"page_{label}_server_cpu_s"] = cpu_s()["server"] - c0
                if k == 0:
                    out["start_to_first_page_s"] = time.monotonic() - started
                shot = Path(tempfile.gettempdir()) / f"harvib-campaign-page-{label}.png"
                page.screenshot(path=str(shot), full_page=True)
                context.close()
    out["load_after"] = os.getloadavg()[0]
    return out


def old_tree(ref: str, folder: Path) -> Path:
    """The repository at ``ref`` (``git archive``) in ``folder``: the old code, served the same way in the same run."""
    folder.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref], capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


def page_rounds(store: Path, rounds: int, sessions: int, baseline_ref: str | None) -> list[dict]:
    """``rounds`` fresh servers of this checkout (alternating with the ``baseline_ref`` tree's, when given)."""
    with tempfile.TemporaryDirectory(prefix="harvib-bench-old-") as tmp:
        trees = [ROOT] + ([old_tree(baseline_ref, Path(tmp) / "old")] if baseline_ref else [])
        out = []
        for r in range(rounds):
            for tree in trees:
                res = campaign_page(store, tree, sessions) | {
                    "round": r,
                    "code": "new" if tree == ROOT else baseline_ref,
                }
                print(_page_line(res), file=sys.stderr, flush=True)
                out.append(res)
        return out


def _page_line(r: dict) -> str:
    later = [f"{r[k]:.2f} / {r[k[:-2] + '_server_cpu_s']:.2f}" for k in r
             if k.startswith("page_") and k.endswith("_s") and "cpu" not in k and "first" not in k]  # fmt: skip
    return (f"  [{r.get('code', 'new')}] load {r['load_before']:.1f}->{r['load_after']:.1f}: server answers after "
            f"{r['server_start_s']:.2f} s; Campaign page, first session {r['page_first_render_s']:.2f} s wall / "
            f"{r['page_first_render_server_cpu_s']:.2f} s server CPU (command start to drawn "
            f"{r['start_to_first_page_s']:.2f} s); later sessions {', '.join(later)}")  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recordings", type=int, default=200)
    ap.add_argument("--keep", default=None, metavar="DIR", help="build the store here and keep it")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--store", default=None, help="an existing generated store (bench_season's or --keep's)")
    ap.add_argument("--page", action="store_true", help="also time the Campaign page in headless Chromium")
    ap.add_argument("--page-only", action="store_true", help="only the Campaign page (implies --page)")
    ap.add_argument("--rounds", type=int, default=1, help="fresh servers for --page-only (each code)")
    ap.add_argument(
        "--sessions", type=int, default=2, help="sessions of each fresh server (the first and later)"
    )
    ap.add_argument(
        "--baseline-ref",
        default=None,
        metavar="REF",
        help="--page-only: also the code at this git ref (git archive), alternating, in the same run",
    )
    args = ap.parse_args()
    tmp = None if args.keep else tempfile.TemporaryDirectory(prefix="harvib-bench-campaign-")
    folder = Path(args.keep or tmp.name)
    folder.mkdir(parents=True, exist_ok=True)
    store = Path(args.store) if args.store else folder / "campaign.h5"
    gen_s = generate(store, args.recordings) if not store.exists() else float("nan")
    if args.store:  # the store's own count, not the option's default
        from ingest import Store

        args.recordings = len(Store(store, create=False).recording_names())
    # the index file plus the recordings' sample files beside it (docs/store.md)
    size_mb = sum(p.stat().st_size for p in {store, *Path(f"{store}.d").rglob("*")} if p.is_file()) / 1e6

    if args.page_only:
        runs = page_rounds(store, args.rounds, args.sessions, args.baseline_ref)
        if args.json:
            print(json.dumps({"recordings": args.recordings, "runs": runs, "target_page_s": 3.0}))
        else:
            for code in dict.fromkeys(r["code"] for r in runs):
                mine = [r for r in runs if r["code"] == code]
                first = sorted(r["page_first_render_s"] for r in mine)
                cpu = sorted(r["page_first_render_server_cpu_s"] for r in mine)
                later = sorted(r[k] for r in mine for k in r if k.startswith("page_") and k.endswith("_s")
                               and "cpu" not in k and "first" not in k)  # fmt: skip
                print(f"{args.recordings} recordings, {code} code, {len(mine)} fresh servers (load "
                      f"{min(r['load_before'] for r in mine):.1f}-{max(r['load_after'] for r in mine):.1f}): Campaign "
                      f"page first session {first[0]:.2f}-{first[-1]:.2f} s wall (median {statistics.median(first):.2f}) "
                      f"/ {cpu[0]:.2f}-{cpu[-1]:.2f} s server CPU; later sessions "
                      + (f"{later[0]:.2f}-{later[-1]:.2f} s" if later else "not run") + "; server answers after "
                      f"{min(r['server_start_s'] for r in mine):.2f}-{max(r['server_start_s'] for r in mine):.2f} s; "
                      f"command start to first page {min(r['start_to_first_page_s'] for r in mine):.2f}-"
                      f"{max(r['start_to_first_page_s'] for r in mine):.2f} s (target <= 3 s from navigation)")  # fmt: skip
        if tmp is not None:
            tmp.cleanup()
        return 0
    read_all(store)  # warm the page cache for every measurement alike
    baseline_s, baseline_cpu, _ = timed(lambda: read_all(store))
    api_s, api_cpu, table = timed(lambda: campaign_stats(store))
    harvib = [sys.executable, "-m", "harvib.cli.main"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([*harvib, "stats", str(store), "--all", "--json"], capture_output=True, text=True,
                          cwd=ROOT, env=dict(os.environ, PYTHONPATH=str(ROOT)))  # fmt: skip
    cli_s = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cli_cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    if proc.returncode != 0:
        print(proc.stderr, file=sys.stderr)
        return 1
    rows = len(json.loads(proc.stdout)["rows"])
    assert rows == len(table) == 3 * args.recordings

    load = os.getloadavg()[0]
    result = {"recordings": args.recordings, "rows": rows, "store_mb": size_mb, "generate_s": gen_s,
              "load_average_1min": load, "read_all_s": baseline_s, "read_all_cpu_s": baseline_cpu,
              "campaign_stats_s": api_s, "campaign_stats_cpu_s": api_cpu, "cli_stats_all_s": cli_s,
              "cli_stats_all_cpu_s": cli_cpu, "campaign_stats_over_read": api_s / baseline_s,
              "campaign_stats_over_read_cpu": api_cpu / baseline_cpu, "target_cli_s": 10.0,
              "met": cli_s < 10.0, **(campaign_page(store) if args.page else {})}  # fmt: skip
    if args.json:
        print(json.dumps(result))
    else:
        print(
            f"{args.recordings} recordings x 3 channels x {DURATION_S:g} s at {FS:g} Hz ({size_mb:.0f} MB store, "
            f"generated in {gen_s:.1f} s)"
        )
        print(f"load average {load:.1f}; wall s / CPU s:")
        print(f"  read every recording (baseline)   {baseline_s:6.2f} / {baseline_cpu:5.2f}")
        print(
            f"  toolkit.campaign.campaign_stats   {api_s:6.2f} / {api_cpu:5.2f}  ({api_s / baseline_s:.2f}x / "
            f"{api_cpu / baseline_cpu:.2f}x the baseline)"
        )
        print(
            f"  harvib stats STORE --all --json   {cli_s:6.2f} / {cli_cpu:5.2f}  (target < 10 s wall: "
            f"{'met' if cli_s < 10 else 'NOT met'})"
        )
        if args.page:
            r = result
            print(f"  Campaign page, first render       {r['page_first_render_s']:6.2f} / "
                  f"{r['page_first_render_server_cpu_s']:5.2f} server CPU (target <= 3 s at 2000); second "
                  f"session {r['page_second_session_s']:.2f} / {r['page_second_session_server_cpu_s']:.2f}")  # fmt: skip
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
