"""``harvib optimize``: Bayesian optimisation (or a random/grid baseline) of model parameters."""

from __future__ import annotations

import sys

from tqdm import tqdm

from harvib.base.errors import HarvibError
from harvib.cli.common import add_json_flag, emit, format_table, parse_assignments
from toolkit.excitation import PulseExcitation, RoadExcitation
from toolkit.model import load_model
from toolkit.optimize import (
    ObjectiveSpec,
    grid_search,
    list_optimizations,
    load_optimization,
    optimize,
    parse_param_spec,
    random_search,
    save_optimization,
    space_from_model,
)

MAX_CALLS = 2000  # default cap on objective evaluations (a 30-call BO takes about a minute)


def register(sub) -> None:
    p = sub.add_parser("optimize", help="tune connection parameters to a weighted RMS objective (Bayesian optimisation)")
    p.add_argument("model", help="model file (TOML)")
    p.add_argument("--param", action="append", metavar="NAME=LOW:HIGH[:log]",
                   help="a parameter to search (repeat); default: the model file's parameters with a range")
    p.add_argument("--weights", default="x1=0.46,x4=-0.16,x6=-0.38",
                   help="objective sum w*rms(DOF), minimised; negative weights raise a DOF's RMS")
    p.add_argument("--excitation", choices=["pulse", "road"], default="pulse")
    p.add_argument("--road-method", choices=["expected", "simulated"], default="expected",
                   help="road objective: exact stationary RMS (noise-free) or simulations with fixed --seeds")
    p.add_argument("--road-class", default="D", help="ISO 8608 class A..H")
    p.add_argument("--speed", type=float, default=0.58, help="forward speed, m/s (paper: 0.58)")
    p.add_argument("--seeds", default="0", help="road seeds pooled by --road-method simulated, e.g. 0,1,2")
    p.add_argument("--fs", type=float, default=1000.0, help="sample rate, Hz (the RMS depends on it)")
    p.add_argument("--duration", type=float, default=None, help="seconds simulated (default 10 pulse, 30 road)")
    p.add_argument("--method", choices=["bo", "random", "grid"], default="bo",
                   help="bo (GP + expected improvement), or a random / full-grid baseline on the same budget")
    p.add_argument("--n-calls", type=int, default=30,
                   help="objective evaluations (grid: largest grid within it); at most --max-calls")
    p.add_argument("--max-calls", type=int, default=MAX_CALLS,
                   help=f"cap on --n-calls and on a grid's size (default {MAX_CALLS}), against runs without end")
    p.add_argument("--n-initial-points", type=int, default=8, help="Latin-hypercube points before the GP")
    p.add_argument("--points-per-dim", type=int, default=None, help="grid points per parameter (overrides --n-calls)")
    p.add_argument("--acq-func", choices=["EI", "PI", "LCB", "gp_hedge"], default="EI")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--n-parallel", type=int, default=1, help="evaluations at a time (process pool)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="fix another parameter, e.g. k5=70000")
    p.add_argument("--out", help="write the run (history and all inputs) to this HDF5 store")
    p.add_argument("--name", help="name of the run in --out (default METHOD_EXCITATION_seedN)")
    p.add_argument("--overwrite", action="store_true", help="replace a run of the same name in --out")
    p.add_argument("--resume", action="store_true",
                   help="continue the interrupted run --name in --out (same options as the first time)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    add_json_flag(p)
    p.set_defaults(func=cmd_optimize)


def _seeds(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise HarvibError(f"--seeds {text!r}: expected integers separated by commas, e.g. 0,1,2") from None


def _resume_from(args):
    if not args.out:
        raise HarvibError("--resume needs --out STORE.h5 (the store the interrupted run was written to)")
    name = args.name
    if name is None:
        names = list_optimizations(args.out)
        if len(names) != 1:
            raise HarvibError(f"--resume: {args.out} holds optimisation runs {names}; name one with --name")
        name = names[0]
    return load_optimization(args.out, name), name


def check_budget(args, n_params: int) -> None:
    """Refuse a call budget above the cap, and more initial points than calls (the GP would never run)."""
    if args.max_calls < 1:
        raise HarvibError(f"--max-calls {args.max_calls}: expected a positive number of calls")
    if args.n_calls < 1:
        raise HarvibError(f"--n-calls {args.n_calls}: expected a positive number of calls")
    if args.n_calls > args.max_calls:
        raise HarvibError(f"--n-calls {args.n_calls}: more than the cap of {args.max_calls} evaluations; "
                          f"raise --max-calls if you mean it")
    if args.method == "grid" and args.points_per_dim is not None:
        if args.points_per_dim < 1:
            raise HarvibError(f"--points-per-dim {args.points_per_dim}: expected a positive number")
        if float(args.points_per_dim) ** n_params > args.max_calls:
            raise HarvibError(f"--points-per-dim {args.points_per_dim} over {n_params} parameters: "
                              f"{float(args.points_per_dim) ** n_params:.3g} evaluations, more than the cap of "
                              f"{args.max_calls}; raise --max-calls if you mean it")
    if args.method == "bo" and args.n_initial_points > args.n_calls:
        raise HarvibError(f"--n-initial-points {args.n_initial_points}: more than --n-calls {args.n_calls}; "
                          "the Gaussian process would never be used")
    if args.n_initial_points < 1:
        raise HarvibError(f"--n-initial-points {args.n_initial_points}: expected a positive number")


def cmd_optimize(args) -> int:
    model = load_model(args.model).with_params(parse_assignments(args.set, "--set"))
    space = [parse_param_spec(t) for t in args.param] if args.param else space_from_model(model)
    check_budget(args, len(space))
    spec = ObjectiveSpec.parse(args.weights)
    if args.excitation == "road":
        excitation = RoadExcitation(road_class=args.road_class, speed_m_s=args.speed)
    else:
        excitation = PulseExcitation()
    previous, name = _resume_from(args) if args.resume else (None, args.name)
    common = dict(spec=spec, excitation=excitation, road_method=args.road_method, fs=args.fs,
                  duration_s=args.duration, seeds=_seeds(args.seeds), n_parallel=args.n_parallel,
                  resume_from=previous)
    if args.method == "grid":
        total = args.points_per_dim ** len(space) if args.points_per_dim else None
    else:
        total = args.n_calls
    latest = {"result": previous}
    bar = tqdm(total=total, initial=previous.n_calls if previous else 0, desc=f"optimize ({args.method})",
               unit="call", file=sys.stderr, disable=True if args.no_progress else None)

    def progress(row, partial):
        latest["result"] = partial
        bar.set_postfix(best=f"{partial.best_objective:.4g}", refresh=False)
        bar.update(1)

    common["callback"] = progress
    try:
        if args.method == "bo":
            result = optimize(model, space, n_calls=args.n_calls, n_initial_points=args.n_initial_points,
                              seed=args.seed, acq_func=args.acq_func, **common)
        elif args.method == "random":
            result = random_search(model, space, n_calls=args.n_calls, seed=args.seed, **common)
        else:
            result = grid_search(model, space, n_calls=args.n_calls, points_per_dim=args.points_per_dim, **common)
    except KeyboardInterrupt:
        bar.close()
        partial = latest["result"]
        if args.out and partial is not None and partial.n_calls:
            saved = save_optimization(partial, args.out, name, overwrite=True)
            print(f"harvib optimize: interrupted after {partial.n_calls} calls; saved as optimizations/{saved} "
                  f"in {args.out}; run the same command with --resume --name {saved} to continue", file=sys.stderr)
        else:
            print("harvib optimize: interrupted; nothing was saved (give --out to keep partial runs)", file=sys.stderr)
        return 130
    bar.close()
    payload = result.to_dict()
    text = _summary(result)
    if args.out:
        saved = save_optimization(result, args.out, name, overwrite=args.overwrite or args.resume)
        payload["out"], payload["name"] = args.out, saved
        text += f"\nwritten to {args.out} as optimizations/{saved}"
    emit(args, payload, text)
    return 0


def _summary(result) -> str:
    s = result.settings
    exc = s["excitation"]["kind"] + (f" ({s['road_method']} RMS)" if s["excitation"]["kind"] == "road" else "")
    lines = [f"{s['model_name']}: {result.method} search, {result.n_calls} calls, {exc} excitation at {s['fs']:g} Hz",
             f"objective (minimised): {result.spec.describe()}",
             f"baseline {result.baseline_objective:.5g} -> best {result.best_objective:.5g}"]
    rows = [[r.name, result.baseline_params[r.name], result.best[r.name], r.low, r.high, r.scale] for r in result.space]
    lines.append(format_table(rows, ["parameter", "baseline", "best", "low", "high", "scale"]))
    dofs = list(result.spec.weights) + [d for d in result.best_rms if d not in result.spec.weights]
    rows = [[d, result.baseline_rms[d], result.best_rms[d],
             f"{100 * (result.best_rms[d] / result.baseline_rms[d] - 1):+.1f} %" if result.baseline_rms[d] else "-"]
            for d in dofs]
    lines.append(format_table(rows, ["DOF", "RMS baseline", "RMS best", "change"]))
    if result.stopped_early:
        lines.append("stopped early")
    return "\n".join(lines)
