"""Benchmark: harvib's exact modal solver against scipy.signal.lsim on the same system and input.

Run: ``python benchmarks/bench_simulate.py [--json] [--repeat 5]``. Times are the best of
``--repeat`` runs, measured in the same process; the ratio is what matters, not the seconds.
Also reports how the cost grows for 10x and 100x longer records, for a batch of 100 parameter
sets (new matrices each time), the exact expected RMS (discrete Lyapunov), the scipy engine
(``HARVIB_SOLVER_ENGINE=scipy``: one lfilter per mode) and what the compiled engine costs once per
process (numba import and loading the cached machine code), measured in new processes.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from _timing import best_time  # noqa: E402  (benchmarks/_timing.py, beside this script)

from toolkit import lti  # noqa: E402
from toolkit.excitation import RoadExcitation  # noqa: E402
from toolkit.model import PAPER_MODEL_PATH, load_model  # noqa: E402
from toolkit.simulate import simulate, system_inputs  # noqa: E402
from toolkit.stationary import expected_rms  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")

_FIRST_CALLS = """
import json, sys, time
sys.path.insert(0, {root!r})
t0 = time.perf_counter()
import numpy as np
from toolkit import lti
from toolkit.model import PAPER_MODEL_PATH, load_model
from toolkit.simulate import system_inputs
mats, B0, B1 = system_inputs(load_model(PAPER_MODEL_PATH))
u = np.random.default_rng(0).normal(size=(30000, B0.shape[1]))
t1 = time.perf_counter()
lti.solve(mats.M, mats.C, mats.K, B0, B1, u, 1e-3, {engine!r})
t2 = time.perf_counter()
lti.solve(mats.M, mats.C, mats.K, B0, B1, u, 1e-3, {engine!r})
t3 = time.perf_counter()
print(json.dumps({{"first_s": t2 - t1, "second_s": t3 - t2}}))
"""


def first_calls(engine: str) -> dict:
    """First and second 30 s simulation in a new process (best of 3 processes)."""
    runs = []
    for _ in range(3):
        out = subprocess.run(
            [sys.executable, "-c", _FIRST_CALLS.format(root=ROOT, engine=engine)],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        runs.append(json.loads(out))
    return min(runs, key=lambda r: r["first_s"])


def cli_simulate_s(engine: str) -> float:
    """Wall time of ``harvib simulate`` (road, 30 s, written to HDF5), best of 3 processes."""
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(3):
            cmd = [
                sys.executable,
                "-m",
                "harvib.cli.main",
                "simulate",
                os.path.join(ROOT, "sample_data", "harvester_paper.toml"),
                "--excitation",
                "road",
                "--out",
                os.path.join(tmp, f"sim{i}.h5"),
            ]
            t0 = time.perf_counter()
            subprocess.run(
                cmd,
                check=True,
                capture_output=True,
                cwd=ROOT,
                env={**os.environ, "HARVIB_SOLVER_ENGINE": engine},
            )
            times.append(time.perf_counter() - t0)
    return min(times)


def inputs(model, duration_s: float, fs: float, seed: int = 0) -> np.ndarray:
    n = int(round(duration_s * fs))
    q = RoadExcitation().sample(n, fs, np.random.default_rng(seed))
    t = np.arange(n) / fs
    forces = np.column_stack([s.force(t) for s in model.sources])
    return np.hstack([q, forces])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="skip the 100x record and use a batch of 20")
    ap.add_argument(
        "--batch-only", action="store_true", help="only the batch of 100 sets: rms_batch against the loop"
    )
    args = ap.parse_args(argv)
    if args.batch_only:
        return batch_only(args.repeat)

    model = load_model(PAPER_MODEL_PATH)
    mats, B0, B1 = system_inputs(model)
    fs, h = 1000.0, 1e-3
    u = inputs(model, 30.0, fs)

    engine = lti.default_engine()

    def ours():
        return lti.solve(mats.M, mats.C, mats.K, B0, B1, u, h)

    def baseline():
        return lti.solve_lsim(mats.M, mats.C, mats.K, B0, B1, u, h)

    ours()  # the compiled engine loads once per process; that cost is measured below on its own
    t_ours = best_time(ours, args.repeat)[0]
    t_lsim = best_time(baseline, max(2, args.repeat // 2))[0]
    t_scipy = best_time(lambda: lti.solve(mats.M, mats.C, mats.K, B0, B1, u, h, "scipy"), args.repeat)[0]
    x1, v1, a1 = ours()
    x2, v2, a2 = baseline()
    rel = {
        name: float(np.max(np.abs(p - q)) / np.max(np.abs(q)))
        for name, p, q in (("acceleration", a1, a2), ("velocity", v1, v2), ("displacement", x1, x2))
    }
    per_process = {
        e: {**first_calls(e), "cli_simulate_s": cli_simulate_s(e)}
        for e in lti.ENGINES
        if e != "compiled" or lti.numba_installed()
    }
    t_full = best_time(lambda: simulate(model, RoadExcitation(), duration_s=30.0, fs=fs), args.repeat)[0]

    scaling = {}
    for factor in [10] if args.quick else [10, 100]:
        u_long = np.tile(u, (factor, 1))
        scaling[f"{factor}x"] = {
            # best of 2: the first call on a 10x larger array also pays the process's first-touch of memory
            "harvib_s": best_time(
                lambda u_long=u_long: lti.solve(mats.M, mats.C, mats.K, B0, B1, u_long, h), 2
            )[0],
            "lsim_s": best_time(
                lambda u_long=u_long: lti.solve_lsim(mats.M, mats.C, mats.K, B0, B1, u_long, h), 2
            )[0]
            if factor <= 10
            else None,
        }
    n_batch = 20 if args.quick else 100
    rng = np.random.default_rng(1)
    sets = [
        {
            "k4": rng.uniform(2000, 4000),
            "c4": rng.uniform(150, 2000),
            "k6": rng.uniform(15000, 30000),
            "c6": rng.uniform(1000, 3500),
        }
        for _ in range(n_batch)
    ]

    def batch(solver):
        for p in sets:
            mm, b0, b1 = system_inputs(model.with_params(p))
            solver(mm.M, mm.C, mm.K, b0, b1, u, h)

    def batch_shared():  # lti.solve_batch: stacked eig, sets in threads; the RMS of each kept (as an optimiser does)
        systems = []
        for p in sets:
            mm, b0, b1 = system_inputs(model.with_params(p))
            systems.append((mm.M, mm.C, mm.K, b0, b1))
        return lti.solve_batch(systems, u, h, reduce=lambda x, v, a: np.sqrt(np.mean(a * a, axis=0)))

    t_batch = best_time(lambda: batch(lti.solve), 1)[0]
    t_batch_shared = best_time(batch_shared, 2)[0]
    t_batch_serial = best_time(lambda: batch(lti.solve), 1)[0]  # again, after: the load changes during a run
    t_batch = min(t_batch, t_batch_serial)
    t_batch_lsim = best_time(lambda: batch(lti.solve_lsim), 1)[0] if args.quick else None
    t_erms = best_time(lambda: expected_rms(model, RoadExcitation(), fs=fs), 20)[0]

    result = {
        "harvib_s": t_ours,
        "lsim_s": t_lsim,
        "speedup": t_lsim / t_ours,
        "max_rel_diff": rel["acceleration"],
        "engine": engine,
        "harvib_scipy_engine_s": t_scipy,
        "speedup_scipy_engine": t_lsim / t_scipy,
        "max_rel_diff_by_output": rel,
        "simulate_total_s": t_full,
        "per_process": per_process,
        "scaling": scaling,
        "batch": {
            "n": n_batch,
            "harvib_s": t_batch,
            "per_set_s": t_batch / n_batch,
            "lsim_s": t_batch_lsim,
            "solve_batch_s": t_batch_shared,
            "solve_batch_speedup": t_batch / t_batch_shared,
            "load_average_1min": os.getloadavg()[0],
        },
        "expected_rms_s": t_erms,
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS", "default"),
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(f"30 s at 1 kHz, paper model, road + internal sources (best of {args.repeat}):")
        print(
            f"  harvib modal solver ({engine}) {t_ours * 1e3:8.1f} ms   scipy lsim {t_lsim * 1e3:8.1f} ms   "
            f"speedup {t_lsim / t_ours:5.1f}x   max rel diff (acceleration) {rel['acceleration']:.1e}"
        )
        print(
            f"  harvib scipy engine (lfilter per mode) {t_scipy * 1e3:8.1f} ms   speedup {t_lsim / t_scipy:5.1f}x"
        )
        for e, p in per_process.items():
            print(
                f"  new process, {e} engine: first simulation {p['first_s'] * 1e3:.0f} ms, second "
                f"{p['second_s'] * 1e3:.1f} ms; `harvib simulate` end to end {p['cli_simulate_s']:.2f} s"
            )
        print(f"  full simulate() incl. road generation and frames: {t_full * 1e3:.1f} ms")
        for k, v in scaling.items():
            lsim_txt = f"lsim {v['lsim_s']:.3f} s" if v["lsim_s"] else "lsim not run"
            print(f"  {k} longer record: harvib {v['harvib_s']:.3f} s, {lsim_txt}")
        print(
            f"  batch of {n_batch} parameter sets: {t_batch:.2f} s ({t_batch / n_batch * 1e3:.1f} ms each); "
            f"lti.solve_batch (stacked eig, threads, RMS kept): {t_batch_shared:.2f} s ({t_batch / t_batch_shared:.2f}x; "
            f"target <= 0.25 s idle; load {os.getloadavg()[0]:.1f})"
        )
        print(f"  expected RMS (exact, discrete Lyapunov): {t_erms * 1e3:.2f} ms")
    return 0


def batch_only(repeat: int) -> int:
    """100 parameter sets of the paper model, 30 s at 1 kHz each, RMS of x, v, a of every DOF, in one run:
    ``lti.rms_batch`` (stacked eig, the Gram matrices from the Stein identity, ``toolkit.lti_gram``), the
    earlier batch (``lti._rms_batch_per_set``: each set's states formed, d x d Gram per set) and the loop of
    single simulations (``lti.solve`` + RMS of its outputs); the systems built beforehand for all three.
    Wall and CPU time (``time.process_time``, all threads of the process) and the load average, since the
    machine may be shared."""
    model = load_model(PAPER_MODEL_PATH)
    u, h = inputs(model, 30.0, 1000.0), 1e-3
    rng = np.random.default_rng(1)
    t0 = time.perf_counter()
    systems = []
    for _ in range(100):
        p = {
            "k4": rng.uniform(2000, 4000),
            "c4": rng.uniform(150, 2000),
            "k6": rng.uniform(15000, 30000),
            "c6": rng.uniform(1000, 3500),
        }
        mm, b0, b1 = system_inputs(model.with_params(p))
        systems.append((mm.M, mm.C, mm.K, b0, b1))
    t_build = time.perf_counter() - t0

    def loop():
        return np.array([[np.sqrt(np.mean(o * o, axis=0)) for o in lti.solve(*s, u, h)] for s in systems])

    lti.rms_batch(systems[:2], u, h)  # the compiled engine loads once per process
    lti._rms_batch_per_set(systems[:2], u, h)
    paths = {
        "rms_batch (Stein)": lambda: lti.rms_batch(systems, u, h),
        "rms_batch (Stein), 1 thread": lambda: lti.rms_batch(systems, u, h, threads=1),
        "old rms_batch (states per set)": lambda: lti._rms_batch_per_set(systems, u, h),
        "old rms_batch, 1 thread": lambda: lti._rms_batch_per_set(systems, u, h, threads=1),
    }
    rows, results = {}, {}
    for _ in range(max(1, repeat)):  # alternating, so that both paths see the same load
        for name, fn in paths.items():
            c0, t0 = time.process_time(), time.perf_counter()
            results[name] = fn()
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            best = rows.get(name)
            if best is None or wall < best[0]:
                rows[name] = (wall, cpu, os.getloadavg()[0])
    c0, t0 = time.process_time(), time.perf_counter()
    want = loop()
    rows["loop of lti.solve"] = (time.perf_counter() - t0, time.process_time() - c0, os.getloadavg()[0])
    print(
        f"100 sets x 30 s at 1 kHz, RMS of x, v, a of 12 DOFs (best wall of {repeat}; {_batch_threads_text()}):"
    )
    print(f"  {'path':<32} {'wall s':>8} {'CPU s':>8} {'load':>6}   max rel diff vs the loop")
    for name, (wall, cpu, load) in rows.items():
        got = results.get(name, want)
        rel = float(np.max(np.abs(got - want) / np.abs(want)))
        print(f"  {name:<32} {wall:8.3f} {cpu:8.3f} {load:6.1f}   {rel:.1e}")
    new, old = rows["rms_batch (Stein)"], rows["old rms_batch (states per set)"]
    print(
        f"  new / old: wall {old[0] / new[0]:.1f}x, CPU {old[1] / new[1]:.1f}x; target <= 0.25 s on an idle 2-core "
        f"machine; building the 100 systems (model.with_params, system_inputs) {t_build:.3f} s, in no time above"
    )
    return 0


def _batch_threads_text() -> str:
    return f"{lti._batch_threads(None)} threads"


if __name__ == "__main__":
    sys.exit(main())
