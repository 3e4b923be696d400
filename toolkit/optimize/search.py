"""The search loop and its three strategies: Bayesian optimisation (paper section 3.2, ``bayesopt``
with 30 iterations), and a uniform-random and a full-grid baseline on the same budget.

Bayesian optimisation: ``n_initial_points`` Latin-hypercube points, then Gaussian-process proposals
with expected improvement, ``n_parallel`` at a time (constant-liar batches). ``callback(row, result)``
returning False stops a run (``stopped_early``); ``resume_from`` continues a stored run with the same
settings, and its history equals that of an uninterrupted run.
"""

from __future__ import annotations

import itertools
import json
import math
import multiprocessing
import time
import warnings
from collections.abc import Callable
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np
from threadpoolctl import threadpool_limits

from harvib import __version__
from toolkit.model import Model
from toolkit.optimize.errors import OptimizeError, OptimizeWarning
from toolkit.optimize.objective import Evaluation, Problem, evaluate_batch, is_deterministic
from toolkit.optimize.proposals import batches, propose_bo, row_seed, to_values, unit_design
from toolkit.optimize.result import OptimizationResult, make_result
from toolkit.optimize.settings import SearchSettings, search_settings
from toolkit.optimize.space import check_space

DETERMINISTIC_NOISE = 1e-10  # GP noise level for noise-free objectives (pulse, expected RMS)
# Settings that must agree for a stored run to be resumed.
RESUME_KEYS = (
    "method",
    "space",
    "weights",
    "excitation",
    "road_method",
    "fs",
    "duration_s",
    "seeds",
    "internal_sources",
    "n_initial_points",
    "seed",
    "acq_func",
    "points_per_dim",
    "model_sha256",
)


@dataclass(frozen=True)
class Strategy:
    """How a search proposes: ``design(start, size)`` rows first, then ``adaptive(X, y, start, size)``."""

    method: str
    n_first: int
    design: Callable[[int, int], np.ndarray]
    adaptive: Callable[[np.ndarray, np.ndarray, int, int], np.ndarray] | None = None
    extra_settings: dict = field(default_factory=dict)


def _limit_worker_threads() -> None:
    threadpool_limits(limits=1)


def _settings_record(
    model: Model, space, settings: SearchSettings, problem: Problem, strategy: Strategy
) -> dict:
    s = problem.settings
    return {
        "method": strategy.method,
        "space": [r.to_dict() for r in space],
        "weights": dict(s.weights),
        "excitation": s.excitation,
        "road_method": s.road_method if s.excitation["kind"] == "road" else None,
        "fs": s.fs,
        "duration_s": s.duration_s,
        "seeds": list(s.seeds),
        "internal_sources": s.internal_sources,
        "n_calls": settings.n_calls,
        "seed": settings.seed,
        "n_parallel": settings.n_parallel,
        "model_name": model.name,
        "model_source": model.source_path,
        "model_sha256": model.sha256,
        "overrides": dict(model.overrides),
        "harvib_version": __version__,
        **strategy.extra_settings,
    }


def _jsonable(obj):
    return json.loads(json.dumps(obj))


def _check_resume(previous: OptimizationResult, record: dict) -> list[dict]:
    for key in RESUME_KEYS:
        old, new = _jsonable(previous.settings.get(key)), _jsonable(record.get(key))
        if old != new:
            raise OptimizeError(f"cannot resume: setting {key!r} differs (stored {old!r}, now {new!r})")
    return previous.history.to_dict("records")


def run_search(
    model: Model,
    space,
    settings: SearchSettings,
    strategy: Strategy,
    *,
    executor: Executor | None = None,
    callback=None,
    resume_from: OptimizationResult | None = None,
) -> OptimizationResult:
    """Evaluate the strategy's proposals batch by batch; the loop every search method shares."""
    problem = Problem.of(model, settings)
    names = [r.name for r in space]
    record = _settings_record(model, space, settings, problem, strategy)
    rows: list[dict] = []
    if resume_from is not None:
        rows = _check_resume(resume_from, record)
        base_params = resume_from.baseline_params
        base_eval = Evaluation(objective=resume_from.baseline_objective, rms=dict(resume_from.baseline_rms))
        t_obj, t_opt = resume_from.objective_time_s, resume_from.optimizer_time_s
    else:
        base_params = {n: float(model.parameters[n].value) for n in names}
        base_eval = problem(base_params)
        t_obj = t_opt = 0.0
    baseline = (base_params, base_eval)
    own_pool = None
    if executor is None and settings.n_parallel > 1:
        ctx = multiprocessing.get_context(
            "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
        )
        own_pool = executor = ProcessPoolExecutor(
            max_workers=settings.n_parallel, mp_context=ctx, initializer=_limit_worker_threads
        )
    stopped = False
    try:
        with threadpool_limits(limits=1):
            for start, size in batches(settings.n_calls, strategy.n_first, settings.n_parallel):
                if start + size <= len(rows):
                    continue
                t0 = time.perf_counter()
                if start < strategy.n_first or strategy.adaptive is None:
                    points = strategy.design(start, size)
                else:
                    X = np.array([[r[n] for n in names] for r in rows[:start]], dtype=float)
                    y = np.array([r["objective"] for r in rows[:start]], dtype=float)
                    points = strategy.adaptive(X, y, start, size)
                t_opt += time.perf_counter() - t0
                done = len(rows) - start
                if done > 0:
                    stored = np.array([[r[n] for n in names] for r in rows[start:]], dtype=float)
                    if not np.allclose(stored, points[:done], rtol=1e-9, atol=0.0):
                        warnings.warn(
                            OptimizeWarning(
                                "resumed run: the stored points of the interrupted batch differ "
                                "from the recomputed proposals; keeping the stored ones"
                            ),
                            stacklevel=3,
                        )
                todo = [{n: float(v) for n, v in zip(names, p, strict=True)} for p in points[done:]]
                t0 = time.perf_counter()
                evals = evaluate_batch(problem, todo, executor)
                t_obj += time.perf_counter() - t0
                for p, ev in zip(todo, evals, strict=True):
                    row = {
                        "iteration": len(rows) + 1,
                        **p,
                        "objective": ev.objective,
                        **{f"rms_{d}": v for d, v in ev.rms.items()},
                    }
                    rows.append(row)
                    if callback is not None:
                        partial = make_result(
                            rows,
                            names,
                            record,
                            baseline,
                            stopped_early=False,
                            model=model,
                            t_obj=t_obj,
                            t_opt=t_opt,
                        )
                        if callback(dict(row), partial) is False:
                            stopped = True
                            break
                if stopped:
                    break
    finally:
        if own_pool is not None:
            own_pool.shutdown(wait=True, cancel_futures=True)
    return make_result(
        rows, names, record, baseline, stopped_early=stopped, model=model, t_obj=t_obj, t_opt=t_opt
    )


def optimize(
    model: Model,
    space=None,
    settings: SearchSettings | None = None,
    *,
    executor: Executor | None = None,
    callback=None,
    resume_from: OptimizationResult | None = None,
    **changes,
) -> OptimizationResult:
    """Bayesian optimisation (GP, expected improvement) of ``model``'s parameters over ``space``.

    ``settings`` (a :class:`SearchSettings`) or keyword changes to the defaults (``n_calls=30``).
    """
    s = search_settings(settings, changes)
    s.check_bo_budget()
    space = check_space(model, space)
    design = to_values(space, unit_design(s.n_initial_points, len(space), s.seed, "lhs"))
    noise = DETERMINISTIC_NOISE if is_deterministic(s) else "gaussian"

    def adaptive(X, y, start, size):
        return propose_bo(
            space, X, y, size, seed=row_seed(s.seed, start), acq_func=s.acq_func, noise=noise,
            n_design=s.n_initial_points,
        )  # fmt: skip

    strategy = Strategy(
        method="bo",
        n_first=s.n_initial_points,
        design=lambda start, size: design[start : start + size],
        adaptive=adaptive,
        extra_settings={
            "n_initial_points": s.n_initial_points,
            "acq_func": s.acq_func,
            "gp_noise": noise,
            "engine": f"scikit-optimize {_skopt_version()}",
        },
    )
    return run_search(
        model, space, s, strategy, executor=executor, callback=callback, resume_from=resume_from
    )


def _skopt_version() -> str:
    import skopt

    return skopt.__version__


def random_search(
    model: Model,
    space=None,
    settings: SearchSettings | None = None,
    *,
    executor=None,
    callback=None,
    resume_from=None,
    **changes,
) -> OptimizationResult:
    """Uniform random sampling of the box (in each parameter's scale) on the same budget as :func:`optimize`."""
    s = search_settings(settings, changes)
    space = check_space(model, space)
    points = to_values(space, unit_design(s.n_calls, len(space), s.seed, "random"))
    strategy = Strategy(
        method="random", n_first=s.n_calls, design=lambda start, size: points[start : start + size]
    )
    return run_search(
        model, space, s, strategy, executor=executor, callback=callback, resume_from=resume_from
    )


def grid_search(
    model: Model,
    space=None,
    settings: SearchSettings | None = None,
    *,
    executor=None,
    callback=None,
    resume_from=None,
    **changes,
) -> OptimizationResult:
    """A full factorial grid including the box edges: ``points_per_dim`` per parameter, or the
    largest grid within ``n_calls`` evaluations (at least 2 per parameter)."""
    s = search_settings(settings, changes)
    space = check_space(model, space)
    d = len(space)
    per_dim = s.points_per_dim or max(2, int(math.floor(s.n_calls ** (1.0 / d) + 1e-9)))
    if float(per_dim) ** d > s.max_n_calls:  # checked before the grid is built
        raise OptimizeError(
            f"points_per_dim {per_dim} over {d} parameters: {float(per_dim) ** d:.3g} evaluations, "
            f"more than the cap of {s.max_n_calls}; raise max_n_calls if you mean it"
        )
    axis = np.linspace(0.0, 1.0, per_dim)
    points = to_values(space, np.array(list(itertools.product(axis, repeat=d))))
    s = s.with_changes(n_calls=len(points), points_per_dim=per_dim, seed=0)  # len(points) <= the cap
    strategy = Strategy(
        method="grid",
        n_first=len(points),
        design=lambda start, size: points[start : start + size],
        extra_settings={"points_per_dim": per_dim},
    )
    return run_search(
        model, space, s, strategy, executor=executor, callback=callback, resume_from=resume_from
    )
