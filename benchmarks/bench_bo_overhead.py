"""Benchmark: the BO proposal's own cost and quality, the new proposal against the earlier ones, one run.

Run: ``python benchmarks/bench_bo_overhead.py [--seeds 20] [--calls 30] [--json]``. For each seed and
each proposal, alternating under the same load:

- ``new``: ``proposals.propose_bo`` with ``settings.BO_BUDGET`` (scikit-optimize's GP and acquisition
  called directly, hyperparameters refitted every ``refit_every`` rows, sampled acquisition);
- ``skopt_optimizer``: the proposal before it, ``proposals.propose_bo_skopt`` (scikit-optimize's
  ``Optimizer``, 1000 points / 2 L-BFGS restarts, GP fit on every call without restarts);
- ``skopt_defaults``: the same ``Optimizer`` with scikit-optimize's defaults (``SKOPT_DEFAULTS``);

on

- the paper's problem (``optimize(model, n_calls=30, seed=s)``: pulse at 1 kHz, J of Table 5's box):
  the optimiser's own time against the model's (target: optimiser <= 1/3 of the model per call) and
  the best J;
- Branin-Hoo on [-5, 10] x [0, 15] (known minimum 0.397887; searched as x1 + 5 in [0, 15], ranges being
  non-negative), the same loop (8 Latin-hypercube points,
  then GP + EI proposals, ``propose_bo``): the best value after ``--calls`` calls.

Reports medians, the best over the seeds, the per-seed comparison (how many seeds the new proposal is at
least as good on), the optimiser's wall and CPU time against the model's, and the load average.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from toolkit.model import PAPER_MODEL_PATH, load_model  # noqa: E402
from toolkit.optimize import optimize, proposals, search  # noqa: E402
from toolkit.ranges import ParameterRange  # noqa: E402

BRANIN_MIN = 0.397887357729738
SHIPPED_SKOPT = (dict(proposals.ACQ_OPTIMIZER_KWARGS), proposals.GP_RESTARTS)
BUDGETS = ("new", "skopt_optimizer", "skopt_defaults")
OLD = "skopt_optimizer"  # today's proposal, the one the new must be at least as good as


def _skopt_proposal(space, X, y, size, *, seed, acq_func, noise, n_design=None, budget=None):
    return proposals.propose_bo_skopt(space, X, y, size, seed=seed, acq_func=acq_func, noise=noise)


def use(budget: str) -> None:
    """Route ``optimize`` and :func:`branin_bo` to one proposal."""
    kw, restarts = proposals.SKOPT_DEFAULTS if budget == "skopt_defaults" else SHIPPED_SKOPT
    proposals.ACQ_OPTIMIZER_KWARGS, proposals.GP_RESTARTS = dict(kw), restarts
    search.propose_bo = proposals.propose_bo if budget == "new" else _skopt_proposal


def branin(x: np.ndarray) -> float:
    x = np.array([x[0] - 5.0, x[1]])  # searched as x1 + 5
    a, b, c, r, s, t = 1.0, 5.1 / (4 * np.pi**2), 5 / np.pi, 6.0, 10.0, 1 / (8 * np.pi)
    return float(a * (x[1] - b * x[0] ** 2 + c * x[0] - r) ** 2 + s * (1 - t) * np.cos(x[0]) + s)


def branin_bo(seed: int, calls: int) -> tuple[float, float]:
    """(best value, optimiser seconds) of the harvib BO loop on Branin (the proposal :func:`use` chose)."""
    space = [
        ParameterRange(name="x1_plus_5", low=0.0, high=15.0),
        ParameterRange(name="x2", low=0.0, high=15.0),
    ]
    X = proposals.to_values(space, proposals.unit_design(8, 2, seed, "lhs"))
    y = np.array([branin(x) for x in X])
    t_opt = 0.0
    while len(y) < calls:
        t0 = time.perf_counter()
        p = search.propose_bo(
            space, X, y, 1, seed=proposals.row_seed(seed, len(y)), acq_func="EI", noise=1e-10, n_design=8
        )
        t_opt += time.perf_counter() - t0
        X, y = np.vstack([X, p]), np.append(y, branin(p[0]))
    return float(y.min()), t_opt


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--calls", type=int, default=30)
    ap.add_argument("--json", action="store_true")
    ap.add_argument(
        "--with-skopt-defaults",
        action="store_true",
        help="also scikit-optimize's defaults (about 3x the run time)",
    )
    args = ap.parse_args()
    model = load_model(PAPER_MODEL_PATH)
    keys = ("paper_best", "paper_opt_s", "paper_obj_s", "paper_opt_cpu_s", "branin_best", "branin_opt_s")
    budgets = BUDGETS if args.with_skopt_defaults else BUDGETS[:2]
    rows = {b: {k: [] for k in keys} for b in budgets}
    loads = []
    optimize(model, n_calls=10, seed=0)  # imports and the compiled engine, once
    for seed in range(args.seeds):
        for budget in budgets:
            use(budget)
            c0 = time.process_time()
            r = optimize(model, n_calls=args.calls, seed=seed)
            cpu = time.process_time() - c0
            rows[budget]["paper_best"].append(r.best_objective)
            rows[budget]["paper_opt_s"].append(r.optimizer_time_s)
            rows[budget]["paper_obj_s"].append(r.objective_time_s)
            # the optimiser's CPU: the run's CPU less the model's share (the model is serial, CPU ~ wall share)
            share = r.optimizer_time_s / (r.optimizer_time_s + r.objective_time_s)
            rows[budget]["paper_opt_cpu_s"].append(cpu * share)
            best, t_opt = branin_bo(seed, args.calls)
            rows[budget]["branin_best"].append(best)
            rows[budget]["branin_opt_s"].append(t_opt)
        loads.append(os.getloadavg()[0])
        print(
            f"  seed {seed}: paper J new {rows['new']['paper_best'][-1]:.5f} / old "
            f"{rows[OLD]['paper_best'][-1]:.5f}; Branin new {rows['new']['branin_best'][-1]:.4f} / "
            f"old {rows[OLD]['branin_best'][-1]:.4f}; optimiser / model new "
            f"{rows['new']['paper_opt_s'][-1] / rows['new']['paper_obj_s'][-1]:.2f}, old "
            f"{rows[OLD]['paper_opt_s'][-1] / rows[OLD]['paper_obj_s'][-1]:.2f}; load {loads[-1]:.1f}",
            file=sys.stderr,
            flush=True,
        )
    use("new")
    out: dict = {"seeds": args.seeds, "calls": args.calls, "load_min": min(loads), "load_max": max(loads)}
    for budget, r in rows.items():
        opt, obj = np.array(r["paper_opt_s"]), np.array(r["paper_obj_s"])
        out[budget] = {"paper_best_median": float(np.median(r["paper_best"])), "paper_best_min": min(r["paper_best"]),
                       "paper_optimizer_over_model": float(np.median(opt / obj)),
                       "paper_optimizer_s_per_call": float(np.median(opt)) / args.calls,
                       "paper_optimizer_cpu_s_per_call": float(np.median(r["paper_opt_cpu_s"])) / args.calls,
                       "paper_optimizer_s": float(np.median(opt)), "paper_model_s": float(np.median(obj)),
                       "paper_model_s_per_call": float(np.median(obj)) / args.calls,
                       "branin_best_median": float(np.median(r["branin_best"])),
                       "branin_best_min": min(r["branin_best"]),
                       "branin_gap_median": float(np.median(r["branin_best"])) - BRANIN_MIN,
                       "branin_optimizer_s": float(np.median(r["branin_opt_s"]))}  # fmt: skip
    new, old = rows["new"], rows[OLD]
    out["paper_new_at_least_as_good_seeds"] = int(
        sum(a <= b + 1e-12 for a, b in zip(new["paper_best"], old["paper_best"], strict=True))
    )
    out["branin_new_at_least_as_good_seeds"] = int(
        sum(a <= b + 1e-12 for a, b in zip(new["branin_best"], old["branin_best"], strict=True))
    )
    if args.json:
        print(json.dumps(out))
        return 0
    print(
        f"{args.seeds} seeds x {args.calls} calls, load average {out['load_min']:.1f}-{out['load_max']:.1f}"
    )
    print(f"  {'proposal':<16} {'paper J: median':>15} {'best':>9} {'opt s':>6} {'opt CPU s':>9} {'model s':>7} "
          f"{'opt/model':>9}   {'Branin: median gap':>18} {'best':>7} {'opt s':>6}")  # fmt: skip
    for budget in budgets:
        o = out[budget]
        print(
            f"  {budget:<16} {o['paper_best_median']:15.5f} {o['paper_best_min']:9.5f} {o['paper_optimizer_s']:6.2f} "
            f"{o['paper_optimizer_cpu_s_per_call'] * args.calls:9.2f} {o['paper_model_s']:7.2f} "
            f"{o['paper_optimizer_over_model']:9.2f}   {o['branin_gap_median']:18.2e} {o['branin_best_min']:7.4f} "
            f"{o['branin_optimizer_s']:6.2f}"
        )
    print(
        "  (medians over seeds; opt/model = median of the optimiser's over the model's wall time, target <= 0.33)"
    )
    print(
        f"  new at least as good as {OLD}: paper {out['paper_new_at_least_as_good_seeds']}/{args.seeds} seeds, "
        f"Branin {out['branin_new_at_least_as_good_seeds']}/{args.seeds}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
