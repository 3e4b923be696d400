"""Page switches of the dashboard in headless Chromium under two CPU burners (issue 26: every page <= 1 s).

A store of two field-day runs (one with channels X/Y/Z; one whose channels are 1-01/1-02/1-03 on X/Y/Z,
0.4 m/s on class C in its metadata) is served; two busy-loop processes load the 2-core machine; each page
is visited once (its first visit: caches empty, timed too), then opened from the sidebar ``--repeats`` times
(from the page before it in the list); the time from the click to the drawn, settled page is taken, with the
CPU time the Streamlit server spent on it (``/proc``) and the load average. Prints every visit, the median
and the maximum per page and writes a screenshot of each page to ``--shots`` (default /tmp/harvib-page-switch).

    python benchmarks/bench_page_switch.py [--repeats 5] [--burners 2] [--json]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / "tests" / "dashboard")]
sys.path.append(str(REPO / "tests"))  # after the packages: tests/ingest must not shadow ingest
PAGES = ("Recordings", "Spectra", "Model vs measurement", "Comfort (ISO 2631-1)", "Campaign", "Report")


def cpu_s() -> dict[str, float]:
    """CPU seconds (user + system) used so far by this process's descendants (``/proc``), as ``server`` (the
    Streamlit servers) and ``browser`` (Chromium's processes): on a shared machine the wall time of a page
    grows with the load, the CPU time much less, and the two say where a page switch spends it."""
    tick = os.sysconf("SC_CLK_TCK")
    procs = {}  # pid: (ppid, CPU s, command line)
    for d in Path("/proc").glob("[0-9]*"):
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            procs[int(d.name)] = (
                int(fields[1]),
                (int(fields[11]) + int(fields[12])) / tick,
                (d / "cmdline").read_bytes(),
            )  # fmt: skip  (proc(5): ppid, utime, stime)
        except (OSError, ValueError, IndexError):
            continue
    mine, todo = set(), [os.getpid()]
    while todo:
        parent = todo.pop()
        kids = [pid for pid, (ppid, _, _) in procs.items() if ppid == parent and pid not in mine]
        mine.update(kids)
        todo += kids
    out = {"server": 0.0, "browser": 0.0}
    for pid in mine:
        _, cpu, cmd = procs[pid]
        kind = (
            "server"
            if b"dashboard.serve" in cmd or b"streamlit" in cmd
            else "browser"
            if b"chrom" in cmd
            else None
        )
        if kind:
            out[kind] += cpu
    return out


def server_cpu_s() -> float:
    """CPU seconds used so far by the Streamlit servers this process started (:func:`cpu_s`)."""
    return cpu_s()["server"]


def build_store(d: Path) -> str:
    from dataclasses import replace

    from dashboard_helpers import build_field_store

    import ingest

    store = build_field_store(d, fs=1000.0, duration_s=60.0)
    s = ingest.Store(store, create=False)
    rec = s.read_recording("field_run")
    chans = tuple(replace(c, name=f"1-0{k}") for k, c in enumerate(rec.channels, start=1))
    s.write_recording(
        replace(rec, channels=chans, sha256="e" * 64, source_path="numbered.txt"), "numbered_run"
    )
    s.set_metadata("field_run", point="frame:1.0:0.5", speed_m_s=0.58)
    s.set_metadata("numbered_run", point="frame:1.0:0.5", speed_m_s=0.4, road_class="C")
    return store


CHARTLESS = ("Model vs measurement", "Report")  # no figure before a simulation


def _drawn(page, title: str) -> bool:
    return page.locator(f'h1:has-text("{title}")').count() == 1 and (
        title in CHARTLESS or page.locator('[data-testid="stPlotlyChart"] .main-svg').count() > 0
    )


def main() -> int:
    import browser_session
    import test_browser as tb
    from test_browser_glance import _wait_done

    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--burners", type=int, default=2)
    ap.add_argument("--shots", default=str(Path(tempfile.gettempdir()) / "harvib-page-switch"))
    ap.add_argument("--json", action="store_true", help="also print the numbers as one JSON line")
    args = ap.parse_args()
    tb.SHOTS = Path(args.shots)
    tb.STEP_TIMEOUT_MS = browser_session.STEP_TIMEOUT_MS = (
        240_000  # the first load under the burners imports all
    )
    d = Path(tempfile.mkdtemp(prefix="harvib-bench-"))
    store = build_store(d)
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(args.burners)]
    first: dict[
        str, tuple[float, float, float]
    ] = {}  # page: (wall s, server, browser CPU s) of its first visit
    times: dict[str, list[tuple[float, float, float]]] = {p: [] for p in PAGES}
    load0 = os.getloadavg()

    def switch(page, title: str) -> tuple[float, float, float]:
        """(wall s, server CPU s, browser CPU s) of a click on ``title`` in the sidebar until it is drawn."""
        c0, t0 = cpu_s(), time.monotonic()
        page.locator('[data-testid="stSidebarNav"]').get_by_text(title, exact=True).click()
        wall = _wait_done(page, lambda p, t=title: _drawn(p, t), t0)
        c1 = cpu_s()
        return wall, c1["server"] - c0["server"], c1["browser"] - c0["browser"]

    try:
        with tb.serve_dashboard(store, d / "streamlit.log", root=d) as url:
            c0, t0 = cpu_s(), time.monotonic()
            with tb.browser_page(url, plot=True) as page:  # the app's first load: Recordings' first visit
                c1 = cpu_s()
                first[PAGES[0]] = (
                    time.monotonic() - t0,
                    c1["server"] - c0["server"],
                    c1["browser"] - c0["browser"],
                )
                tb._check(page, "recordings")
                for title in PAGES[
                    1:
                ]:  # every other page's first visit (its caches empty), then a screenshot
                    first[title] = switch(page, title)
                    tb._settle(page)
                    tb._check(page, title.split(" ")[0].lower(), plots=title not in CHARTLESS)
                for _ in range(args.repeats):
                    for title in PAGES:
                        times[title].append(switch(page, title))
                        tb._settle(page)
    finally:
        for b in burners:
            b.kill()
    load1 = os.getloadavg()
    print(
        f"page switch (click to drawn, script stopped), {args.burners} CPU burners; load average "
        f"{load0[0]:.1f} at the start, {load1[0]:.1f} at the end (1 min); wall s [server CPU s, browser CPU s]; target <= 1 s:"
    )
    worst = 0.0
    for title in PAGES:
        walls = [w for w, _, _ in times[title]]
        worst = max(worst, *walls)
        each = " ".join(f"{w:.2f}[{c:.2f},{b:.2f}]" for w, c, b in times[title])
        w1, c1, b1 = first[title]
        print(
            f"  {title:24s} first visit {w1:5.2f} [{c1:.2f},{b1:.2f}]; revisits median "
            f"{statistics.median(walls):.2f} max {max(walls):.2f}: {each}"
        )
    print(
        f"worst revisit {worst:.2f} s ({'met' if worst <= 1.0 else 'NOT met'}); screenshots in {args.shots}"
    )
    if args.json:
        import json

        print(json.dumps({"burners": args.burners, "load_start": load0[0], "load_end": load1[0],
                          "first_visit": first, "revisits": times, "worst_revisit_s": worst}))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
