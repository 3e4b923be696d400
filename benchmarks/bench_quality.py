"""Detection and false-alarm rates of the quality screen on the generated fault corpus (quality_corpus.py).

Each of the 13 fault kinds at three severities is put on clean road-response records of the paper's
model (30/45/60 s, 1 and 2 kHz); a case is detected when the screen reports a finding of that kind.
Day-level kinds (units, axes swapped) are judged with five clean records of the same day. False
alarms: every finding on the clean records (alone, and in days of six).

    python benchmarks/bench_quality.py [--clean 120] [--per-case 20] [--markdown]

docs/quality.md: --clean 300 --per-case 20 (the false-finding bound), --clean 60 --per-case 60 (the detection bound).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import zlib
from collections import Counter

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from quality_corpus import DAY_KINDS, FAULTS, SEVERITIES, clean_record  # noqa: E402

from toolkit.quality import screen_day, screen_recording  # noqa: E402


def run(n_clean: int, per_case: int) -> dict:
    t0 = time.perf_counter()
    clean = [clean_record(seed) for seed in range(n_clean)]
    t_sim = time.perf_counter() - t0
    t1 = time.perf_counter()
    reports = [screen_recording(rec, name=str(i)) for i, rec in enumerate(clean)]
    per_screen_s = (time.perf_counter() - t1) / n_clean
    false = Counter(f.kind for r in reports for f in r.findings)
    false_examples = [f.message for r in reports for f in r.findings][:5]
    n_days = n_clean // 6
    for d in range(n_days):
        day = screen_day(reports[6 * d : 6 * d + 6])
        false.update(
            f.kind for r in day for f in r.findings if f.kind in ("axes_swapped",) or f.unit.startswith("×")
        )
    detected = {}
    for kind, fault in FAULTS.items():
        for severity in SEVERITIES:
            hits = 0
            for j in range(per_case):
                seed = j % n_clean
                rng = np.random.default_rng(
                    [zlib.crc32(f"{kind}/{severity}".encode()), j]
                )  # same in every run
                bad = screen_recording(fault(clean[seed], rng, severity), name="bad")
                if kind in DAY_KINDS:
                    others = [reports[(seed + k) % n_clean] for k in range(1, 6)]
                    bad = screen_day([bad, *others])[0]
                hits += bool(bad.of_kind(kind))
            detected[kind, severity] = hits / per_case
    return {
        "elapsed_s": time.perf_counter() - t0,
        "n_clean": n_clean,
        "n_days": n_days,
        "per_case": per_case,
        "false": false,
        "detected": detected,
        "false_examples": false_examples,
        "simulate_s": t_sim,
        "screen_s": per_screen_s,
    }


def table(res: dict) -> str:
    rows = ["| kind | mild | medium | severe | false findings on clean |", "|---|---|---|---|---|"]
    for kind in FAULTS:
        d = [f"{100 * res['detected'][kind, s]:.0f} %" for s in SEVERITIES]
        rows.append(f"| {kind} | {' | '.join(d)} | {res['false'].get(kind, 0)} |")
    total = sum(res["false"].values())
    rows.append(
        f"| **all** | | | | {total} in {res['n_clean']} records ({100 * total / res['n_clean']:.2g} per 100; "
        f"95 % upper bound {100 * false_rate_upper(total, res['n_clean']):.2g}) |"
    )
    return "\n".join(rows)


def false_rate_upper(k: int, n: int, confidence: float = 0.95) -> float:
    """One-sided Clopper-Pearson upper bound of a rate seen k times in n (0 in n: 1 - 0.05^(1/n) ≈ 3/n)."""
    from scipy import stats

    return 1.0 if k >= n else float(stats.beta.ppf(confidence, k + 1, n - k))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--clean", type=int, default=120, help="clean records (also the base of the faulty ones)")
    p.add_argument("--per-case", type=int, default=20, help="records per kind and severity")
    p.add_argument("--markdown", action="store_true")
    args = p.parse_args(argv)
    res = run(args.clean, args.per_case)
    print(table(res))
    print(
        f"\n{res['n_clean']} clean records ({res['n_days']} days of six), {res['per_case']} per kind and severity; "
        f"simulating took {res['simulate_s']:.1f} s, one screen {1000 * res['screen_s']:.1f} ms on average"
    )
    t = res["elapsed_s"]
    print(f"the whole run took {t:.0f} s of wall time")
    for text in res["false_examples"]:
        print("false finding:", text)
    fails = [(k, s) for (k, s), v in res["detected"].items() if s != "mild" and v < 0.95]
    worst = min(v for (k, s), v in res["detected"].items() if s != "mild")
    n = res["per_case"]
    print(
        f"lowest medium/severe detection rate {100 * worst:.0f} % of {n}; its one-sided 95 % lower bound "
        f"{100 * (1 - false_rate_upper(n - round(worst * n), n)):.0f} %"
    )
    total_false = sum(res["false"].values())
    ok = not fails and total_false <= res["n_clean"] / 100
    print(
        "targets (>= 95 % of medium and severe, <= 1 false finding per 100 clean):",
        "met" if ok else f"NOT met {fails}",
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
