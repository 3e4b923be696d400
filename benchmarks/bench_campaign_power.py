"""Power of the campaign verdict: toolkit.campaign_power's detectable factors against a Monte Carlo rate.

One fixed day like issue 22's (tests/synthetic_records.day_layout: six runs of 30-60 s at 0.4-1.0 m/s, classes
C and D, frame:3.5:0, 1 kHz, 0.05 m/s^2 sensor noise): for each parameter given, the measured runs come from
the paper's model with the parameter scaled by f, the pooled test (toolkit.campaign_verdict) judges the
paper's model. Prints the predicted factors, the Monte Carlo fail rate at f - 0.05, f, f + 0.05 (or at the
range's ends when not detectable) beside the predicted probability, the predicted and simulated mean statistic
(dof + lambda) at f, and the false-fail rate at f = 1.

    python benchmarks/bench_campaign_power.py [--seeds 40] [--params ka1,ca1,k4,k6,c6] [--layout-seed 0]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.append(os.path.join(ROOT, "tests"))

from synthetic_records import DAY_FS, DAY_POINT, day_layout, fixed_day  # noqa: E402

from toolkit.campaign_power import _Pooled, campaign_power  # noqa: E402
from toolkit.campaign_verdict import pooled_verdict, run_evidence  # noqa: E402
from toolkit.model import PAPER_MODEL_PATH, load_model  # noqa: E402
from toolkit.validation import ValidationSpec  # noqa: E402


def evidence(model, runs):
    return [
        run_evidence(model, r["x"], DAY_FS, point=DAY_POINT, speed_m_s=r["speed_m_s"], name=r["name"])
        for r in runs
    ]


def mc(model, name, factor, layout, seeds):
    """(fail rate, mean statistic) of the pooled test of ``model`` on ``seeds`` days from ``name`` x ``factor``."""
    truth = model if factor == 1 else model.with_params({name: model.parameters[name].value * factor})
    verdicts = [pooled_verdict(evidence(model, fixed_day(truth, layout, 1000 + s))) for s in range(seeds)]
    return float(np.mean([not v.passed for v in verdicts])), float(np.mean([v.statistic for v in verdicts]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--params", default="ka1,ca1,k4,k6,c6")
    ap.add_argument("--layout-seed", type=int, default=0)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    model = load_model(PAPER_MODEL_PATH)
    layout = day_layout(args.layout_seed)
    print("day:", ", ".join(f"{v:.2f} m/s {d:g} s class {c}" for v, d, c in layout))
    ev = evidence(model, fixed_day(model, layout, 0))
    t0 = time.perf_counter()
    table = campaign_power(model, ev)
    print(f"toolkit.campaign_power on every parameter: {time.perf_counter() - t0:.1f} s")
    print(table.words())
    setup = _Pooled(model, ev, ValidationSpec(), 0.01)
    t0 = time.perf_counter()
    rate, mean = mc(model, "ka1", 1.0, layout, args.seeds)
    print(
        f"false-fail rate ({args.seeds} days): {rate:.3f} (alpha 0.01); mean statistic {mean:.1f}, dof {setup.dof}"
    )
    for name in args.params.split(","):
        d = table.parameters[name]
        print(f"\n{name}: predicted decrease {d.decrease}, increase {d.increase}")
        for f, end in ((d.decrease, 0.1), (d.increase, 10.0)):
            probes = [end] if f is None else [f - 0.05, f, f + 0.05]
            for probe in probes:
                rate, mean = mc(model, name, probe, layout, args.seeds)
                lam = setup.noncentrality(name, probe)
                print(
                    f"  x{probe:.3f}: predicted P {setup.detect(name, probe):.3f}, Monte Carlo {rate:.3f}; "
                    f"mean statistic predicted {setup.dof + lam:.1f}, simulated {mean:.1f}"
                )
    print(f"\n({time.perf_counter() - t0:.0f} s of Monte Carlo)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
