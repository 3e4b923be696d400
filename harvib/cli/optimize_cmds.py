"""``harvib optimize``: Bayesian optimisation (or a random/grid baseline) of model parameters."""

from __future__ import annotations

import sys

from harvib.base.errors import HarvibError
from harvib.cli.common import (
    add_dask_option,
    add_json_flag,
    check_output,
    dask_scheduler,
    emit,
    format_table,
    parse_assignments,
    prepare_output,
)


def register(sub) -> None:
    from toolkit.defaults import ROAD_CLASS, SPEED_M_S
    from toolkit.optimize.settings import DEFAULTS as D

    weights = ",".join(f"{k}={v:g}" for k, v in D.weights.items())
    p = sub.add_parser(
        "optimize", help="tune connection parameters to a weighted RMS objective (Bayesian optimisation)"
    )
    p.add_argument(
        "model",
        nargs="?",
        default=None,
        help="model file (TOML); default: the paper's model shipped with harvib",
    )
    p.add_argument(
        "--param",
        action="append",
        metavar="NAME=LOW:HIGH[:log]",
        help="a parameter to search (repeat); default: the model file's parameters with a range",
    )
    p.add_argument(
        "--weights",
        default=weights,
        help=f"objective sum w*rms(DOF), minimised; negative weights raise a DOF's RMS (default {weights})",
    )
    p.add_argument("--excitation", choices=["pulse", "road"], default=D.excitation)
    p.add_argument(
        "--road-method",
        choices=["expected", "simulated"],
        default=D.road_method,
        help="road objective: exact stationary RMS (noise-free) or simulations with fixed --seeds",
    )
    p.add_argument("--road-class", default=ROAD_CLASS, help="ISO 8608 class A..H")
    p.add_argument(
        "--speed", type=float, default=SPEED_M_S, help=f"forward speed, m/s (paper: {SPEED_M_S:g})"
    )
    p.add_argument(
        "--seeds", default=",".join(map(str, D.seeds)), help="road seeds pooled by --road-method simulated"
    )
    p.add_argument("--fs", type=float, default=D.fs, help="sample rate, Hz (the RMS depends on it)")
    p.add_argument(
        "--duration", type=float, default=None, help="seconds simulated (default 10 pulse, 30 road)"
    )
    p.add_argument(
        "--no-internal",
        action="store_true",
        help="switch the model's internal sine sources off (on by default, as in every command)",
    )
    p.add_argument(
        "--method",
        choices=["bo", "random", "grid"],
        default="bo",
        help="bo (GP + expected improvement), or a random / full-grid baseline on the same budget",
    )
    p.add_argument(
        "--n-calls", type=int, default=D.n_calls, help="objective evaluations (grid: largest grid within it)"
    )
    p.add_argument(
        "--max-calls",
        type=int,
        default=D.max_n_calls,
        help=f"cap on --n-calls and on a grid's size (default {D.max_n_calls}), against runs without end",
    )
    p.add_argument(
        "--n-initial-points",
        type=int,
        default=D.n_initial_points,
        help="Latin-hypercube points before the GP (at most --n-calls)",
    )
    p.add_argument(
        "--points-per-dim", type=int, default=None, help="grid points per parameter (overrides --n-calls)"
    )
    p.add_argument("--acq-func", choices=["EI", "PI", "LCB", "gp_hedge"], default=D.acq_func)
    p.add_argument("--seed", type=int, default=D.seed)
    p.add_argument(
        "--n-parallel",
        type=int,
        default=D.n_parallel,
        help="evaluations at a time (a batch; on a process pool, or on --dask)",
    )
    add_dask_option(p, "each batch's evaluations (--n-parallel at a time)")
    p.add_argument(
        "--set", action="append", metavar="NAME=VALUE", help="fix another parameter, e.g. k5=70000"
    )
    p.add_argument(
        "--store",
        default=None,
        metavar="STORE.h5",
        help="measurements to check the tuned parameters against: names those no stored run's point, "
        "speed and length could see (toolkit.power, road level fitted per run)",
    )
    p.add_argument("--out", help="write the run (history and all inputs) to this HDF5 store")
    p.add_argument("--name", help="name of the run in --out (default METHOD_EXCITATION_seedN)")
    p.add_argument("--overwrite", action="store_true", help="replace a run of the same name in --out")
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the interrupted run --name in --out (same options as the first time)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    add_json_flag(p)
    p.set_defaults(func=cmd_optimize)


def _seeds(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise HarvibError(f"--seeds {text!r}: expected integers separated by commas, e.g. 0,1,2") from None


def _resume_from(args):
    from toolkit.optimize import list_optimizations, load_optimization

    if not args.out:
        raise HarvibError("--resume needs --out STORE.h5 (the store the interrupted run was written to)")
    name = args.name
    if name is None:
        names = list_optimizations(args.out)
        if len(names) != 1:
            raise HarvibError(f"--resume: {args.out} holds optimisation runs {names}; name one with --name")
        name = names[0]
    return load_optimization(args.out, name), name


def cmd_optimize(args) -> int:
    from tqdm import tqdm

    from toolkit.excitation import PulseExcitation, RoadExcitation
    from toolkit.model import PAPER_MODEL_PATH, load_model
    from toolkit.optimize import (
        ObjectiveSpec,
        SearchSettings,
        grid_search,
        optimize,
        parse_param_spec,
        random_search,
        save_optimization,
        space_from_model,
    )

    check_output(args.out, "--out")
    model = load_model(args.model or PAPER_MODEL_PATH).with_params(parse_assignments(args.set, "--set"))
    space = [parse_param_spec(t) for t in args.param] if args.param else space_from_model(model)
    # before the search: a bad store is refused at once
    unseen = (
        _unseen_by_store(args.store, model, [r.name for r in space], args.road_class) if args.store else None
    )
    excitation = (
        RoadExcitation(road_class=args.road_class, speed_m_s=args.speed)
        if args.excitation == "road"
        else PulseExcitation()
    )
    settings = SearchSettings(
        weights=ObjectiveSpec.parse(args.weights).weights,
        excitation=excitation,
        road_method=args.road_method,
        fs=args.fs,
        duration_s=args.duration,
        seeds=_seeds(args.seeds),
        internal_sources=not args.no_internal,
        n_calls=args.n_calls,
        n_initial_points=args.n_initial_points,
        acq_func=args.acq_func,
        seed=args.seed,
        n_parallel=args.n_parallel,
        points_per_dim=args.points_per_dim,
        max_n_calls=args.max_calls,
    )
    if args.method == "bo":
        settings.check_bo_budget()
    previous, name = _resume_from(args) if args.resume else (None, args.name)
    if args.method == "grid":
        total = args.points_per_dim ** len(space) if args.points_per_dim else None
    else:
        total = args.n_calls
    latest = {"result": previous}
    bar = tqdm(
        total=total,
        initial=previous.n_calls if previous else 0,
        desc=f"optimize ({args.method})",
        unit="call",
        file=sys.stderr,
        disable=True if args.no_progress else None,
    )

    def progress(row, partial):
        latest["result"] = partial
        bar.set_postfix(best=f"{partial.best_objective:.4g}", refresh=False)
        bar.update(1)

    search = {"bo": optimize, "random": random_search, "grid": grid_search}[args.method]
    dask = dask_scheduler(args)
    if dask and args.n_parallel == 1:
        print(
            "harvib optimize: note: --dask with --n-parallel 1 evaluates one point at a time; give --n-parallel "
            "(the batch size, e.g. 2 x the workers) to use the workers",
            file=sys.stderr,
        )
    from toolkit.parallel import executor as dask_executor

    try:
        with dask_executor(dask) as pool:  # None without --dask: the search's own process pool or serial
            result = search(model, space, settings, callback=progress, resume_from=previous, executor=pool)
    except KeyboardInterrupt:
        bar.close()
        partial = latest["result"]
        if args.out and partial is not None and partial.n_calls:
            saved = save_optimization(partial, prepare_output(args.out, "--out"), name, overwrite=True)
            print(
                f"harvib optimize: interrupted after {partial.n_calls} calls; saved as optimizations/{saved} "
                f"in {args.out}; run the same command with --resume --name {saved} to continue",
                file=sys.stderr,
            )
        else:
            print(
                "harvib optimize: interrupted; nothing was saved (give --out to keep partial runs)",
                file=sys.stderr,
            )
        return 130
    bar.close()
    from toolkit.optimize import bound_diagnostics

    diag = bound_diagnostics(result)
    payload = {**result.to_dict(), "bound_diagnostics": diag.to_dict()}
    text = _summary(result, diag)
    if unseen is not None:
        payload["unseen_by_measurements"] = unseen
        text += (
            "\nthe stored measurements cannot see (x0.1-x10, probability 0.8): "
            + (", ".join(unseen["parameters"]) or "none")
            + f" by any one run's verdict ({len(unseen['points'])} run settings); "
            + (", ".join(unseen["pooled_parameters"]) or "none")
            + " by the campaign verdict over all of them (toolkit.campaign_power)"
        )
    if args.out:
        saved = save_optimization(
            result, prepare_output(args.out, "--out"), name, overwrite=args.overwrite or args.resume
        )
        payload["out"], payload["name"] = args.out, saved
        text += f"\nwritten to {args.out} as optimizations/{saved}"
    emit(args, payload, text)
    return 0


def _unseen_by_store(store_path: str, model, names: list[str], road_class: str) -> dict:
    """The tuned parameters no run of ``store_path`` (with a point and a speed in its metadata) could see."""
    from harvib.cli.common import open_store
    from toolkit.campaign_power import RunSetting, campaign_power
    from toolkit.excitation import RoadExcitation
    from toolkit.power import PowerSetting, unseen_by
    from toolkit.run_context import HOW_TO_SET

    settings, runs = [], []
    for info in open_store(store_path).list_recordings():
        md = info.metadata
        if md.point and md.speed_m_s and info.fs > 0 and info.n > 0:
            runs.append(
                RunSetting(name=info.name, point=md.point, speed_m_s=float(md.speed_m_s), fs=info.fs,
                           duration_s=info.n / info.fs)
            )  # fmt: skip
            settings.append(
                PowerSetting(
                    point=md.point,
                    excitation=RoadExcitation(road_class=road_class, speed_m_s=float(md.speed_m_s)),
                    fs=info.fs,
                    duration_s=info.n / info.fs,
                    road_fitted=True,
                )
            )
    if not settings:
        raise HarvibError(
            f"--store {store_path}: no recording has a point and a speed in its metadata "
            f"(harvib meta STORE REC --set {HOW_TO_SET['point']} {HOW_TO_SET['speed_m_s']})"
        )
    settings = list(dict.fromkeys(settings))
    pooled = campaign_power(model, runs, names)
    return {
        "store": store_path,
        "parameters": unseen_by(model, settings, names),
        "pooled_parameters": list(pooled.not_seen),
        "points": [
            {"point": s.point, "speed_m_s": s.speed_m_s, "fs": s.fs, "duration_s": s.duration_s}
            for s in settings
        ],
    }


def _summary(result, diag) -> str:
    s = result.settings
    exc = s["excitation"]["kind"] + (
        f" ({s['road_method']} RMS)" if s["excitation"]["kind"] == "road" else ""
    )
    lines = [
        f"{s['model_name']}: {result.method} search, {result.n_calls} calls, {exc} excitation at {s['fs']:g} Hz",
        f"objective (minimised): {result.spec.describe()}",
        f"baseline {result.baseline_objective:.5g} -> best {result.best_objective:.5g}",
    ]
    rows = [
        [r.name, result.baseline_params[r.name], result.best[r.name], r.low, r.high, r.scale]
        for r in result.space
    ]
    lines.append(format_table(rows, ["parameter", "baseline", "best", "low", "high", "scale"]))
    sens = diag.sensitivity
    dj = [c for c in sens.columns if c.startswith("ΔJ")][0]
    lines.append(
        format_table(
            [
                [r["parameter"], r["unit"], r["on bound"] or "-", r[dj], r["difference"]]
                for _, r in sens.iterrows()
            ],
            ["parameter", "unit", "on bound", dj, "difference"],
        )
    )
    if diag.message:
        lines.append(f"warning: {diag.message}")
    dofs = list(result.spec.weights) + [d for d in result.best_rms if d not in result.spec.weights]
    unit = result.model.acceleration_unit if result.model is not None else (lambda d: "")
    rows = [
        [
            d,
            unit(d),
            result.baseline_rms[d],
            result.best_rms[d],
            f"{100 * (result.best_rms[d] / result.baseline_rms[d] - 1):+.1f} %"
            if result.baseline_rms[d]
            else "-",
        ]
        for d in dofs
    ]
    lines.append(format_table(rows, ["DOF", "unit", "RMS baseline", "RMS best", "change"]))
    if result.stopped_early:
        lines.append("stopped early")
    return "\n".join(lines)
