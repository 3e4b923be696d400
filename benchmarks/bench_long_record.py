"""One-hour recordings on the Recordings page in headless Chromium (issue 28: render <= 2 s, a zoom refines <= 1 s).

A store holds a short record and two hour-long ones of 3 channels (X, Y, Z: sines and noise with one
shock), at 1 kHz and at 10 kHz (``--fs``). The page is opened on the short one; then, per hour-long
record and ``--repeats`` times: the record is picked in the Recording box and the time until its plot is
drawn and the script has stopped is taken (the first time includes the store read; later ones hit the
dashboard's cache), then a box is dragged over 1 % of the plot and the time until the window plot
(re-decimated from the raw samples) is drawn is taken; the first time, the Spectra page is opened on that
window and timed too. Also prints what the browser received per
plot (points per trace) and writes screenshots to ``--shots``.

    python benchmarks/bench_long_record.py [--repeats 3] [--fs 1000 10000] [--baseline] [--keep DIR]

``--baseline`` stores each hour a second time as a store written before overviews existed holds it
(``ingest/store/overview.py``; the page then reads every sample), so both are timed in the same run.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / "tests" / "dashboard")]
sys.path.append(str(REPO / "tests"))  # after the packages: tests/ingest must not shadow ingest
DURATION_S = 3600.0
CHART = '[data-testid="stPlotlyChart"]'


def hour_recording(fs: float, seed: int):
    """An hour of X, Y, Z at ``fs``: 2.3 and 11 Hz sines, noise, and one 40 m/s² shock in Z at 2345.678 s."""
    from ingest.recording import Channel, Recording

    rng = np.random.default_rng(seed)
    n = int(DURATION_S * fs)
    t = np.arange(n) / fs
    chans = []
    for k, axis in enumerate("XYZ"):
        x = (
            (1 + k) * np.sin(2 * np.pi * 2.3 * t + k)
            + 0.5 * np.sin(2 * np.pi * 11.0 * t)
            + 0.3 * rng.standard_normal(n)
        )
        if axis == "Z":
            x[int(2345.678 * fs)] = 40.0
        chans.append(Channel(name=axis, unit="m/s²", axis=axis, description=f"sensor {axis}", data=x))
    return Recording(
        fs=fs,
        start_time=None,
        raw_header="",
        source_path=f"hour_{fs:g}.csv",
        sha256=f"{seed:064d}",
        source_format="csv",
        channels=tuple(chans),
    )


def build_store(d: Path, rates: list[float], baseline: bool) -> tuple[str, list[str]]:
    """The store; with ``baseline``, each hour also as a store written before overviews existed holds it
    (``<name>_no_overview``), with the CPU time of writing it either way."""
    from dashboard_helpers import build_field_store

    import ingest
    from ingest.store import overview

    store = build_field_store(d, fs=200.0, duration_s=10.0)  # "field_run": the page opens on it
    s = ingest.Store(store, create=False)
    names = []
    for k, fs in enumerate(rates):
        rec = hour_recording(fs, 10 + k)
        name = f"hour_{fs / 1000:g}khz"
        for suffix in ("", "_no_overview") if baseline else ("",):
            threshold = overview.OVERVIEW_MIN_SAMPLES
            if suffix:
                overview.OVERVIEW_MIN_SAMPLES = 1 << 62  # as before overviews existed
            t0, c0 = time.perf_counter(), time.process_time()
            try:  # the same samples, another source hash (a store skips a file it holds already)
                s.write_recording(
                    dataclasses.replace(rec, sha256=f"{k}{suffix}".ljust(64, "0")), name=name + suffix
                )
            finally:
                overview.OVERVIEW_MIN_SAMPLES = threshold
            print(
                f"stored {name + suffix}: 3 x {int(DURATION_S * fs)} samples in {time.perf_counter() - t0:.1f} s "
                f"({time.process_time() - c0:.1f} s CPU)",
                flush=True,
            )
            names.append(name + suffix)
    return store, names


def _titles(page) -> list[str]:
    """The titles of the plots drawn (the recording's name, then the window plot's)."""
    return page.locator(f"{CHART} .gtitle").evaluate_all("els => els.map(e => e.textContent)")


def _points(page) -> list[int]:
    """Points per trace of every plot on the page (what the browser holds)."""
    return page.evaluate("""() => [...document.querySelectorAll('.js-plotly-plot')]
        .map(p => (p.calcdata || []).map(c => c.length)).flat()""")


def main() -> int:
    import test_browser as tb
    from bench_page_switch import cpu_s
    from test_browser_glance import _pick, _wait_done

    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--fs", type=float, nargs="+", default=[1000.0, 10000.0])
    ap.add_argument("--shots", default=str(Path(tempfile.gettempdir()) / "harvib-long-record"))
    ap.add_argument(
        "--baseline",
        action="store_true",
        help="also each hour as stored before overviews existed (<name>_no_overview), timed alike",
    )
    ap.add_argument("--keep", default=None, metavar="DIR", help="build the store here once and reuse it")
    args = ap.parse_args()
    tb.SHOTS = Path(args.shots)
    tb.STEP_TIMEOUT_MS = 240_000
    d = Path(args.keep or tempfile.mkdtemp(prefix="harvib-bench-"))
    d.mkdir(parents=True, exist_ok=True)
    if args.keep and (d / "campaign.h5").exists():  # built before (build_field_store's name)
        store = str(d / "campaign.h5")
        names = [
            f"hour_{fs / 1000:g}khz{x}" for fs in args.fs for x in ("", "_no_overview")[: 1 + args.baseline]
        ]
    else:
        store, names = build_store(d, args.fs, args.baseline)
    render: dict[str, list[float]] = {n: [] for n in names}
    zoom: dict[str, list[float]] = {n: [] for n in names}
    cpu: dict[str, list[tuple[float, float]]] = {n: [] for n in names}  # server CPU s of (render, zoom)
    load0 = os.getloadavg()
    spectra: dict[str, float] = {}
    with (
        tb.serve_dashboard(store, d / "streamlit.log", root=d) as url,
        tb.browser_page(url, plot=True) as page,
    ):
        for rep in range(args.repeats):
            for name in names:
                c0 = cpu_s()["server"]
                t0 = _pick(page, "Recording", name)
                render[name].append(_wait_done(page, lambda p, n=name: _titles(p)[:1] == [n], t0))
                c_render = cpu_s()["server"] - c0
                whole = _points(page)
                if rep == 0:
                    tb._check(page, f"{name}_whole")
                before = _titles(page)
                at = 0.645 - 0.05 * rep  # 1 % of the plot, at the shock (65 % of the hour), then elsewhere
                drag = page.locator(f"{CHART} .nsewdrag").first
                drag.scroll_into_view_if_needed()
                time.sleep(0.3)
                area = drag.bounding_box()
                y = area["y"] + area["height"] / 2
                page.mouse.move(area["x"] + at * area["width"], y)
                page.mouse.down()
                for k in range(1, 6):
                    page.mouse.move(area["x"] + (at + 0.01 * k / 5) * area["width"], y)
                c0, t0 = cpu_s()["server"], time.monotonic()
                page.mouse.up()
                zoom[name].append(
                    _wait_done(page, lambda p, b=before: len(_titles(p)) == 2 and _titles(p) != b, t0)
                )
                cpu[name].append((c_render, cpu_s()["server"] - c0))
                if rep == 0:
                    print(f"{name}: points per trace, whole record {whole}, with the window {_points(page)}")
                    tb._check(page, f"{name}_zoom")
                    t0 = time.monotonic()  # the Spectra page on that window (Welch PSD of its raw samples)
                    page.locator('[data-testid="stSidebarNav"]').get_by_text("Spectra", exact=True).click()
                    spectra[name] = _wait_done(
                        page,
                        lambda p: (
                            p.locator('h1:has-text("Spectra")').count() == 1
                            and p.locator(f"{CHART} .main-svg").count() >= 1
                        ),
                        t0,
                    )
                    tb._check(page, f"{name}_spectra")
                    tb._open(page, "Recordings")
                _pick(page, "Recording", "field_run")  # away, so the next pick renders the hour again
                tb._settle(page)
    load = os.getloadavg()
    print(
        f"Recordings page, one-hour record x 3 channels, median (min-max) of {args.repeats}; "
        f"load average (1 min) {load0[0]:.2f} at the start, {load[0]:.2f} at the end; first = store read included"
    )
    for name in names:
        r, z = render[name], zoom[name]
        print(
            f"  {name}: render first {r[0]:.2f} s, later {statistics.median(r[1:] or r):.2f} s "
            f"({min(r):.2f}-{max(r):.2f}; target <= 2 s); zoom refine {statistics.median(z):.2f} s "
            f"({min(z):.2f}-{max(z):.2f}; target <= 1 s); Spectra page on the window {spectra[name]:.2f} s"
        )
        print(
            f"    server CPU s (render, zoom) per repeat: {', '.join(f'({a:.2f}, {b:.2f})' for a, b in cpu[name])}"
        )
    print(f"screenshots in {args.shots}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
