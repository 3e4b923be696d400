"""Bayesian optimisation of connection parameters (paper section 3.2: ``bayesopt``, 30 iterations).

Minimises J = sum_d w_d rms(d), a weighted sum of RMS accelerations (paper's objective with the
sign its text lost restored: 0.46 rms(x1) - 0.16 rms(x4) - 0.38 rms(x6), DESIGN.md), over a box of
model parameters, with a Gaussian-process surrogate and expected improvement (scikit-optimize's
ask/tell ``Optimizer``, used only inside :func:`_propose_bo`). Every proposal is a pure function
of (seed, row, history), so a run is reproducible and a resumed run repeats exactly the history
an uninterrupted one would have had.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import multiprocessing
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.stats import qmc
from threadpoolctl import threadpool_limits

from harvib import __version__
from harvib.base.errors import HarvibError, HarvibWarning
from toolkit.excitation import PulseExcitation, RoadExcitation, excitation_from_dict
from toolkit.model import Model, load_model_text
from toolkit.pareto import pareto_front
from toolkit.runs import model_attrs, model_from_attrs, read_run
from toolkit.signals import rms
from toolkit.simulate import SimulationResult, simulate
from toolkit.stationary import expected_rms

__all__ = [
    "DEFAULT_WEIGHTS", "ObjectiveSpec", "ParameterRange", "Evaluation", "OptimizationResult", "ObjectiveMap",
    "OptimizeError", "OptimizeWarning", "parse_param_spec", "space_from_model", "evaluate", "optimize",
    "random_search", "grid_search", "pareto_front", "save_optimization", "load_optimization",
    "list_optimizations", "objective_maps", "before_after",
]

DEFAULT_WEIGHTS = {"x1": 0.46, "x4": -0.16, "x6": -0.38}
PULSE_DURATION_S = 10.0  # paper 2.3: pulse at 2 s, 10 s simulated
ROAD_DURATION_S = 30.0
DETERMINISTIC_NOISE = 1e-10  # GP noise level for noise-free objectives (pulse, expected RMS)
METHODS = ("bo", "random", "grid")
# Settings that must agree for a stored run to be resumed.
_RESUME_KEYS = ("method", "space", "weights", "excitation", "road_method", "fs", "duration_s", "seeds",
                "internal_sources", "n_initial_points", "seed", "acq_func", "points_per_dim", "model_sha256")


class OptimizeError(HarvibError):
    """Bad optimisation input (parameter range, weights, excitation, stored run)."""


class OptimizeWarning(HarvibWarning):
    """Something about an optimisation run worth knowing (e.g. a resumed run that diverged)."""


# --------------------------------------------------------------------------- objective and space
@dataclass(frozen=True, kw_only=True)
class ObjectiveSpec:
    """J = sum_d w_d rms(d), minimised: a positive weight lowers a DOF's RMS, a negative one raises it."""

    weights: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_WEIGHTS))

    def __post_init__(self):
        if not self.weights:
            raise OptimizeError("objective weights: expected at least one DOF=WEIGHT")
        clean = {}
        for dof, w in dict(self.weights).items():
            try:
                w = float(w)
            except (TypeError, ValueError):
                raise OptimizeError(f"objective weight {dof}={w!r}: expected a number") from None
            if not math.isfinite(w):
                raise OptimizeError(f"objective weight {dof}={w}: expected a finite number")
            clean[str(dof)] = w
        object.__setattr__(self, "weights", clean)

    @classmethod
    def parse(cls, text: str) -> ObjectiveSpec:
        """``"x1=0.46,x4=-0.16,x6=-0.38"`` (the CLI's ``--weights``)."""
        weights = {}
        for part in text.split(","):
            if not part.strip():
                continue
            dof, sep, value = part.partition("=")
            try:
                if not sep or not dof.strip():
                    raise ValueError
                weights[dof.strip()] = float(value)
            except ValueError:
                raise OptimizeError(f"--weights {part!r}: expected DOF=NUMBER, e.g. x1=0.46") from None
        return cls(weights=weights)

    def value(self, rms_by_dof: Mapping[str, float]) -> float:
        missing = [d for d in self.weights if d not in rms_by_dof]
        if missing:
            raise OptimizeError(f"objective weights name DOFs {missing} the model does not have; "
                                f"DOFs: {', '.join(rms_by_dof)}")
        return float(sum(w * float(rms_by_dof[d]) for d, w in self.weights.items()))

    def describe(self) -> str:
        terms = [f"{'-' if w < 0 else '+'} {abs(w):g}·rms({d})" for d, w in self.weights.items()]
        text = " ".join(terms)
        return text[2:] if text.startswith("+ ") else "-" + text[2:]


@dataclass(frozen=True, kw_only=True)
class ParameterRange:
    """A search interval [low, high] of one model parameter, searched on a linear or log scale."""

    name: str
    low: float
    high: float
    scale: str = "linear"

    def __post_init__(self):
        object.__setattr__(self, "low", float(self.low))
        object.__setattr__(self, "high", float(self.high))
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise OptimizeError(f"parameter {self.name}: range {self.low:g}:{self.high:g}: expected low < high")
        if self.scale not in ("linear", "log"):
            raise OptimizeError(f"parameter {self.name}: scale {self.scale!r}: expected linear or log")
        if self.scale == "log" and self.low <= 0:
            raise OptimizeError(f"parameter {self.name}: a log scale needs low > 0, got {self.low:g}")

    def from_unit(self, u):
        """Map u in [0, 1] to the range (uniform in the value, or in its logarithm)."""
        u = np.asarray(u, dtype=float)
        if self.scale == "log":
            lo, hi = math.log(self.low), math.log(self.high)
            return np.clip(np.exp(lo + u * (hi - lo)), self.low, self.high)
        return self.low + u * (self.high - self.low)

    def to_unit(self, x):
        x = np.asarray(x, dtype=float)
        if self.scale == "log":
            lo, hi = math.log(self.low), math.log(self.high)
            return (np.log(x) - lo) / (hi - lo)
        return (x - self.low) / (self.high - self.low)

    def to_dict(self) -> dict:
        return {"name": self.name, "low": self.low, "high": self.high, "scale": self.scale}


def parse_param_spec(text: str) -> ParameterRange:
    """``"k4=2000:4000"`` or ``"k4=2000:4000:log"`` (the CLI's ``--param``)."""
    name, sep, rest = text.partition("=")
    parts = rest.split(":")
    if not sep or not name.strip() or len(parts) not in (2, 3):
        raise OptimizeError(f"--param {text!r}: expected NAME=LOW:HIGH or NAME=LOW:HIGH:log, e.g. k4=2000:4000")
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise OptimizeError(f"--param {text!r}: LOW and HIGH must be numbers") from None
    scale = parts[2].strip().lower() if len(parts) == 3 else "linear"
    return ParameterRange(name=name.strip(), low=low, high=high, scale=scale)


def space_from_model(model: Model) -> list[ParameterRange]:
    """The model file's tunable parameters (those with a ``range``) as a search space."""
    space = [ParameterRange(name=p.name, low=p.low, high=p.high, scale=p.scale) for p in model.tunable.values()]
    if not space:
        raise OptimizeError(f"{model.source_path}: no parameter has a range; give the space, e.g. --param k4=2000:4000")
    return space


def _check_space(model: Model, space: Sequence[ParameterRange]) -> list[ParameterRange]:
    space = list(space)
    if not space:
        raise OptimizeError("empty parameter space: give at least one parameter range")
    names = [r.name for r in space]
    if len(set(names)) != len(names):
        raise OptimizeError(f"parameter space names a parameter twice: {names}")
    unknown = [n for n in names if n not in model.parameters]
    if unknown:
        raise OptimizeError(f"{model.source_path}: unknown parameters {unknown}; known: {', '.join(sorted(model.parameters))}")
    for r in space:
        if r.low < 0:
            raise OptimizeError(f"parameter {r.name}: range {r.low:g}:{r.high:g}: stiffness and damping cannot be negative")
    return space


# --------------------------------------------------------------------------- evaluation
@dataclass(frozen=True, kw_only=True)
class Evaluation:
    """One objective evaluation: J and the RMS acceleration of every DOF (m/s², rad/s²)."""

    objective: float
    rms: dict[str, float]


def _excitation(excitation) -> PulseExcitation | RoadExcitation:
    if isinstance(excitation, (PulseExcitation, RoadExcitation)):
        return excitation
    if isinstance(excitation, Mapping):
        return excitation_from_dict(dict(excitation))
    if excitation == "pulse":
        return PulseExcitation()
    if excitation == "road":
        return RoadExcitation()
    raise OptimizeError(f"excitation {excitation!r}: expected pulse or road")


def evaluate(model: Model, params: Mapping[str, float], *, spec: ObjectiveSpec | None = None,
             excitation="pulse", road_method: str = "expected", fs: float = 1000.0, seeds: Sequence[int] = (0,),
             duration_s: float | None = None, internal_sources: bool = False) -> Evaluation:
    """J and per-DOF RMS for ``params``: pulse simulation, exact stationary road RMS, or road simulations.

    ``road_method="simulated"`` pools the records of all ``seeds`` (RMS over their union).
    """
    spec = spec or ObjectiveSpec()
    exc = _excitation(excitation)
    m = model.with_params(dict(params))
    if isinstance(exc, PulseExcitation):
        res = simulate(m, exc, duration_s=duration_s or PULSE_DURATION_S, fs=fs, internal_sources=internal_sources)
        values = res.rms_acceleration
    elif road_method == "expected":
        values = expected_rms(m, exc, fs=fs, internal_sources=internal_sources)
    elif road_method == "simulated":
        if not seeds:
            raise OptimizeError("road_method simulated: expected at least one seed")
        records = [simulate(m, exc, duration_s=duration_s or ROAD_DURATION_S, fs=fs, seed=int(s),
                            internal_sources=internal_sources).acceleration for s in seeds]
        values = pd.Series(rms(np.vstack([r.to_numpy() for r in records]), axis=0), index=records[0].columns)
    else:
        raise OptimizeError(f"road_method {road_method!r}: expected expected or simulated")
    rms_by_dof = {str(k): float(v) for k, v in values.items()}
    return Evaluation(objective=spec.value(rms_by_dof), rms=rms_by_dof)


@functools.lru_cache(maxsize=8)
def _cached_model(text: str, source: str, overrides: tuple[tuple[str, float], ...]) -> Model:
    return load_model_text(text, source=source).with_params(dict(overrides))


@dataclass(frozen=True)
class _Problem:
    """Everything an evaluation needs, in picklable form (a worker process rebuilds the model once)."""

    model_text: str
    model_source: str
    overrides: tuple[tuple[str, float], ...]
    weights: tuple[tuple[str, float], ...]
    excitation: dict
    road_method: str | None  # None for the pulse
    fs: float
    duration_s: float | None
    seeds: tuple[int, ...]
    internal_sources: bool

    def __call__(self, params: Mapping[str, float]) -> Evaluation:
        model = _cached_model(self.model_text, self.model_source, self.overrides)
        return evaluate(model, params, spec=ObjectiveSpec(weights=dict(self.weights)), excitation=self.excitation,
                        road_method=self.road_method, fs=self.fs, seeds=self.seeds, duration_s=self.duration_s,
                        internal_sources=self.internal_sources)


def _limit_worker_threads() -> None:
    threadpool_limits(limits=1)


# --------------------------------------------------------------------------- result
@dataclass(frozen=True, kw_only=True, eq=False)
class OptimizationResult:
    """A search run: best point, baseline (the model's own values), every evaluation, full settings.

    ``history`` has one row per evaluation: ``iteration`` (1-based), one column per parameter,
    ``objective`` and ``rms_<dof>`` (m/s², rad/s²).
    """

    best: dict[str, float]
    best_objective: float
    best_rms: dict[str, float]
    baseline_params: dict[str, float]
    baseline_rms: dict[str, float]
    baseline_objective: float
    history: pd.DataFrame
    n_calls: int
    settings: dict
    stopped_early: bool = False
    objective_time_s: float = 0.0
    optimizer_time_s: float = 0.0
    model: Model | None = field(default=None, repr=False)

    @property
    def param_names(self) -> list[str]:
        return [r["name"] for r in self.settings["space"]]

    @property
    def space(self) -> list[ParameterRange]:
        return [ParameterRange(**r) for r in self.settings["space"]]

    @property
    def spec(self) -> ObjectiveSpec:
        return ObjectiveSpec(weights=self.settings["weights"])

    @property
    def method(self) -> str:
        return self.settings["method"]

    def best_so_far(self) -> pd.Series:
        """Best objective after each evaluation (paper Figure 11), indexed by iteration."""
        return pd.Series(self.history["objective"].cummin().to_numpy(), index=self.history["iteration"].to_numpy(),
                         name="best objective")

    def calls_to_within(self, target: float, rel: float = 0.01) -> int | None:
        """First iteration whose best-so-far is within ``rel`` (relative to |target|) of ``target``."""
        hit = np.flatnonzero(self.best_so_far().to_numpy() <= target + rel * abs(target))
        return int(self.history["iteration"].iloc[hit[0]]) if hit.size else None

    def best_model(self) -> Model:
        if self.model is None:
            raise OptimizeError("this result carries no model")
        return self.model.with_params(self.best)

    def to_dict(self) -> dict:
        """DESIGN.md ``optimize`` JSON (best, best_objective, best_rms, history, n_calls) plus extras."""
        names, dofs = self.param_names, _rms_columns(self.history)
        history = [{"iteration": int(row["iteration"]), "params": {n: float(row[n]) for n in names},
                    "objective": float(row["objective"]), "rms": {d: float(row[f"rms_{d}"]) for d in dofs}}
                   for _, row in self.history.iterrows()]
        return {
            "best": dict(self.best), "best_objective": self.best_objective, "best_rms": dict(self.best_rms),
            "history": history, "n_calls": self.n_calls,
            "baseline": {"params": dict(self.baseline_params), "objective": self.baseline_objective,
                         "rms": dict(self.baseline_rms)},
            "stopped_early": self.stopped_early, "method": self.method,
            "objective": self.spec.describe(),
            "timing": {"objective_s": self.objective_time_s, "optimizer_s": self.optimizer_time_s},
            "settings": dict(self.settings),
        }


def _rms_columns(history: pd.DataFrame) -> list[str]:
    return [c[4:] for c in history.columns if c.startswith("rms_")]


def _make_result(rows: list[dict], names: list[str], settings: dict, baseline: tuple[dict, Evaluation],
                 *, stopped_early: bool, model: Model | None, t_obj: float = 0.0, t_opt: float = 0.0
                 ) -> OptimizationResult:
    base_params, base_eval = baseline
    history = pd.DataFrame(rows)
    if history.empty:
        history = pd.DataFrame(columns=["iteration", *names, "objective", *(f"rms_{d}" for d in base_eval.rms)])
        best, best_obj, best_rms = {}, math.nan, {}
    else:
        i = int(np.argmin(history["objective"].to_numpy()))
        best = {n: float(history[n].iloc[i]) for n in names}
        best_obj = float(history["objective"].iloc[i])
        best_rms = {d: float(history[f"rms_{d}"].iloc[i]) for d in _rms_columns(history)}
    history["iteration"] = history["iteration"].astype(int)
    return OptimizationResult(
        best=best, best_objective=best_obj, best_rms=best_rms, baseline_params=dict(base_params),
        baseline_rms=dict(base_eval.rms), baseline_objective=base_eval.objective, history=history,
        n_calls=len(history), settings=settings, stopped_early=stopped_early, objective_time_s=t_obj,
        optimizer_time_s=t_opt, model=model,
    )


# --------------------------------------------------------------------------- proposals
def _row_seed(seed: int, row: int) -> int:
    """A 31-bit seed that depends only on the run seed and the row a proposal starts at."""
    return int(np.random.SeedSequence([int(seed), int(row)]).generate_state(1)[0] & 0x7FFFFFFF)


def _unit_design(n: int, d: int, seed: int, kind: str) -> np.ndarray:
    """n points in the unit cube: Latin hypercube (initial BO design) or uniform random (random search)."""
    if kind == "lhs":
        return qmc.LatinHypercube(d=d, rng=np.random.default_rng([int(seed), 0])).random(n)
    return np.random.default_rng([int(seed), 1]).random((n, d))


def _to_values(space: Sequence[ParameterRange], U: np.ndarray) -> np.ndarray:
    return np.column_stack([r.from_unit(U[:, j]) for j, r in enumerate(space)])


def _skopt_dimensions(space: Sequence[ParameterRange]):
    from skopt.space import Real

    return [Real(r.low, r.high, prior="log-uniform" if r.scale == "log" else "uniform", name=r.name) for r in space]


def _fitted_optimizer(space, X: np.ndarray, y: np.ndarray, *, seed: int, acq_func: str, noise):
    """A scikit-optimize GP ``Optimizer`` told (X, y), with its next proposal computed."""
    from skopt import Optimizer
    from skopt.utils import cook_estimator

    dims = _skopt_dimensions(space)
    estimator = cook_estimator("GP", space=dims, random_state=seed, noise=noise)
    opt = Optimizer(dims, base_estimator=estimator, n_initial_points=0, acq_func=acq_func, random_state=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        opt.tell([[float(v) for v in row] for row in X], [float(v) for v in y])
    return opt


def _propose_bo(space, X: np.ndarray, y: np.ndarray, size: int, *, seed: int, acq_func: str, noise) -> np.ndarray:
    """The next ``size`` points by GP + acquisition, deterministic given ``seed``.

    A batch is built by the constant liar CL-min (Ginsbourger et al. 2010): each proposal is told
    to the surrogate with the lowest objective seen so far before the next one is asked.
    """
    opt = _fitted_optimizer(space, X, y, seed=seed, acq_func=acq_func, noise=noise)
    pts = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for k in range(size):
            pts.append(opt.ask())
            if k < size - 1:
                opt.tell(pts[-1], float(np.min(opt.yi)))
    return np.asarray(pts, dtype=float)


def _batches(n_calls: int, n_first: int, size: int):
    """(start, length) of each batch: the design rows first, then the adaptive rows, ``size`` at a time."""
    for lo, hi in ((0, min(n_first, n_calls)), (min(n_first, n_calls), n_calls)):
        for start in range(lo, hi, size):
            yield start, min(size, hi - start)


# --------------------------------------------------------------------------- search loop
def _problem(model: Model, spec, excitation, road_method, fs, duration_s, seeds, internal_sources) -> _Problem:
    exc = _excitation(excitation)
    is_road = isinstance(exc, RoadExcitation)
    if is_road and road_method not in ("expected", "simulated"):
        raise OptimizeError(f"road_method {road_method!r}: expected expected or simulated")
    if not (fs > 0 and math.isfinite(fs)):
        raise OptimizeError(f"fs {fs}: expected a positive sample rate in Hz")
    return _Problem(
        model_text=model.text, model_source=model.source_path,
        overrides=tuple(sorted((k, float(v)) for k, v in model.overrides.items())),
        weights=tuple(spec.weights.items()), excitation=exc.to_dict(),
        road_method=road_method if is_road else None,
        fs=float(fs), duration_s=None if duration_s is None else float(duration_s),
        seeds=tuple(int(s) for s in seeds), internal_sources=bool(internal_sources),
    )


def _jsonable(obj):
    return json.loads(json.dumps(obj))


def _check_resume(previous: OptimizationResult, settings: dict) -> list[dict]:
    for key in _RESUME_KEYS:
        old, new = _jsonable(previous.settings.get(key)), _jsonable(settings.get(key))
        if old != new:
            raise OptimizeError(f"cannot resume: setting {key!r} differs (stored {old!r}, now {new!r})")
    return previous.history.to_dict("records")


def _search(model: Model, space, *, method: str, spec, excitation, road_method, fs, duration_s, seeds,
            internal_sources, n_calls: int, n_first: int, seed: int, n_parallel: int, executor, callback,
            resume_from, extra_settings: dict, propose_design: Callable[[int, int], np.ndarray],
            propose_adaptive: Callable[[np.ndarray, np.ndarray, int, int], np.ndarray] | None,
            ) -> OptimizationResult:
    spec = spec or ObjectiveSpec()
    space = _check_space(model, space if space is not None else space_from_model(model))
    if int(n_calls) < 1:
        raise OptimizeError(f"n_calls {n_calls}: expected at least 1")
    if int(n_parallel) < 1:
        raise OptimizeError(f"n_parallel {n_parallel}: expected at least 1")
    problem = _problem(model, spec, excitation, road_method, fs, duration_s, seeds, internal_sources)
    names = [r.name for r in space]
    settings = {
        "method": method, "space": [r.to_dict() for r in space], "weights": dict(spec.weights),
        "excitation": problem.excitation, "road_method": problem.road_method, "fs": problem.fs,
        "duration_s": problem.duration_s, "seeds": list(problem.seeds), "internal_sources": problem.internal_sources,
        "n_calls": int(n_calls), "seed": int(seed), "n_parallel": int(n_parallel),
        "model_name": model.name, "model_source": model.source_path, "model_sha256": model.sha256,
        "overrides": dict(model.overrides), "harvib_version": __version__, **extra_settings,
    }
    rows: list[dict] = []
    if resume_from is not None:
        rows = _check_resume(resume_from, settings)
        base_params, base_eval = resume_from.baseline_params, Evaluation(
            objective=resume_from.baseline_objective, rms=dict(resume_from.baseline_rms))
    else:
        base_params = {n: float(model.parameters[n].value) for n in names}
        base_eval = problem(base_params)
    baseline = (base_params, base_eval)
    t_obj = resume_from.objective_time_s if resume_from is not None else 0.0
    t_opt = resume_from.optimizer_time_s if resume_from is not None else 0.0
    own_pool = None
    if executor is None and n_parallel > 1:
        ctx = multiprocessing.get_context("forkserver" if "forkserver" in multiprocessing.get_all_start_methods()
                                          else "spawn")
        own_pool = executor = ProcessPoolExecutor(max_workers=int(n_parallel), mp_context=ctx,
                                                  initializer=_limit_worker_threads)
    stopped = False
    try:
        with threadpool_limits(limits=1):
            for start, size in _batches(int(n_calls), n_first, int(n_parallel)):
                if start + size <= len(rows):
                    continue
                t0 = time.perf_counter()
                if start < n_first or propose_adaptive is None:
                    points = propose_design(start, size)
                else:
                    X = np.array([[r[n] for n in names] for r in rows[:start]], dtype=float)
                    y = np.array([r["objective"] for r in rows[:start]], dtype=float)
                    points = propose_adaptive(X, y, start, size)
                t_opt += time.perf_counter() - t0
                done = len(rows) - start
                if done > 0:
                    stored = np.array([[r[n] for n in names] for r in rows[start:]], dtype=float)
                    if not np.allclose(stored, points[:done], rtol=1e-9, atol=0.0):
                        warnings.warn(OptimizeWarning("resumed run: the stored points of the interrupted batch differ "
                                                      "from the recomputed proposals; keeping the stored ones"),
                                      stacklevel=3)
                todo = [{n: float(v) for n, v in zip(names, p, strict=True)} for p in points[done:]]
                t0 = time.perf_counter()
                if executor is None:
                    evals = [problem(p) for p in todo]
                else:
                    evals = [f.result() for f in [executor.submit(problem, p) for p in todo]]
                t_obj += time.perf_counter() - t0
                for p, ev in zip(todo, evals, strict=True):
                    row = {"iteration": len(rows) + 1, **p, "objective": ev.objective,
                           **{f"rms_{d}": v for d, v in ev.rms.items()}}
                    rows.append(row)
                    if callback is not None:
                        partial = _make_result(rows, names, settings, baseline, stopped_early=False, model=model,
                                               t_obj=t_obj, t_opt=t_opt)
                        if callback(dict(row), partial) is False:
                            stopped = True
                            break
                if stopped:
                    break
    finally:
        if own_pool is not None:
            own_pool.shutdown(wait=True, cancel_futures=True)
    return _make_result(rows, names, settings, baseline, stopped_early=stopped, model=model, t_obj=t_obj, t_opt=t_opt)


def optimize(model: Model, space: Sequence[ParameterRange] | None = None, *, spec: ObjectiveSpec | None = None,
             excitation="pulse", road_method: str = "expected", n_calls: int = 30, n_initial_points: int = 8,
             seed: int = 0, n_parallel: int = 1, executor: Executor | None = None, callback=None,
             resume_from: OptimizationResult | None = None, fs: float = 1000.0, duration_s: float | None = None,
             seeds: Sequence[int] = (0,), internal_sources: bool = False, acq_func: str = "EI",
             ) -> OptimizationResult:
    """Bayesian optimisation (GP, expected improvement) of ``model``'s parameters over ``space``.

    ``n_initial_points`` Latin-hypercube points, then GP proposals, ``n_parallel`` at a time
    (constant-liar batches, evaluated on ``executor`` or a process pool). ``callback(row, result)``
    returning False stops the run (``stopped_early``). ``resume_from`` continues a stored run
    with the same settings; the history equals that of an uninterrupted run with the same
    ``n_parallel``.
    """
    if int(n_initial_points) < 1:
        raise OptimizeError(f"n_initial_points {n_initial_points}: the GP needs at least 1 initial point")
    if acq_func not in ("EI", "PI", "LCB", "gp_hedge"):
        raise OptimizeError(f"acq_func {acq_func!r}: expected EI, PI, LCB or gp_hedge")
    space = _check_space(model, space if space is not None else space_from_model(model))
    n_first = int(n_initial_points)
    design = _to_values(space, _unit_design(n_first, len(space), seed, "lhs"))
    deterministic = _excitation(excitation).kind == "pulse" or road_method == "expected"
    noise = DETERMINISTIC_NOISE if deterministic else "gaussian"

    def adaptive(X, y, start, size):
        return _propose_bo(space, X, y, size, seed=_row_seed(seed, start), acq_func=acq_func, noise=noise)

    return _search(
        model, space, method="bo", spec=spec, excitation=excitation, road_method=road_method, fs=fs,
        duration_s=duration_s, seeds=seeds, internal_sources=internal_sources, n_calls=n_calls, n_first=n_first,
        seed=seed, n_parallel=n_parallel, executor=executor, callback=callback, resume_from=resume_from,
        extra_settings={"n_initial_points": n_first, "acq_func": acq_func, "gp_noise": noise,
                        "engine": f"scikit-optimize {_skopt_version()}"},
        propose_design=lambda start, size: design[start:start + size], propose_adaptive=adaptive,
    )


def _skopt_version() -> str:
    import skopt

    return skopt.__version__


# --------------------------------------------------------------------------- baselines
def random_search(model: Model, space: Sequence[ParameterRange] | None = None, *, n_calls: int = 30, seed: int = 0,
                  **kwargs) -> OptimizationResult:
    """Uniform random sampling of the box (in each parameter's scale) on the same budget as :func:`optimize`."""
    space = _check_space(model, space if space is not None else space_from_model(model))
    points = _to_values(space, _unit_design(int(n_calls), len(space), seed, "random"))
    return _search(model, space, method="random", n_calls=n_calls, n_first=int(n_calls), seed=seed,
                   extra_settings={}, propose_design=lambda start, size: points[start:start + size],
                   propose_adaptive=None, **_search_kwargs(kwargs))


def grid_search(model: Model, space: Sequence[ParameterRange] | None = None, *, points_per_dim: int | None = None,
                n_calls: int = 30, **kwargs) -> OptimizationResult:
    """A full factorial grid including the box edges: ``points_per_dim`` per parameter, or the
    largest grid within ``n_calls`` evaluations (at least 2 per parameter)."""
    space = _check_space(model, space if space is not None else space_from_model(model))
    d = len(space)
    if points_per_dim is None:
        points_per_dim = max(2, int(math.floor(int(n_calls) ** (1.0 / d) + 1e-9)))
    if int(points_per_dim) < 2:
        raise OptimizeError(f"points_per_dim {points_per_dim}: expected at least 2")
    axis = np.linspace(0.0, 1.0, int(points_per_dim))
    points = _to_values(space, np.array(list(itertools.product(axis, repeat=d))))
    return _search(model, space, method="grid", n_calls=len(points), n_first=len(points), seed=0,
                   extra_settings={"points_per_dim": int(points_per_dim)},
                   propose_design=lambda start, size: points[start:start + size],
                   propose_adaptive=None, **_search_kwargs(kwargs))


def _search_kwargs(kwargs: dict) -> dict:
    allowed = {"spec": None, "excitation": "pulse", "road_method": "expected", "fs": 1000.0, "duration_s": None,
               "seeds": (0,), "internal_sources": False, "n_parallel": 1, "executor": None, "callback": None,
               "resume_from": None}
    unknown = set(kwargs) - set(allowed)
    if unknown:
        raise TypeError(f"unexpected keyword arguments {sorted(unknown)}")
    return allowed | kwargs


# --------------------------------------------------------------------------- maps and curves
@dataclass(frozen=True, kw_only=True)
class ObjectiveMap:
    """J over a plane of two parameters, the others held at the best point (paper Figure 10).

    ``objective[i, j]`` is J at (x[j], y[i]); ``method`` is ``surrogate`` (the GP fitted to the
    run's history) or ``exact`` (the objective evaluated on the grid).
    """

    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    objective: np.ndarray
    best: tuple[float, float]
    fixed: dict[str, float]
    method: str


def objective_maps(result: OptimizationResult, *, resolution: int = 30, method: str = "surrogate",
                   pairs: Sequence[tuple[str, str]] | None = None) -> list[ObjectiveMap]:
    """The pairwise maps of J through the best point: every pair of parameters (6 for 4 parameters)."""
    space = result.space
    by_name = {r.name: r for r in space}
    names = [r.name for r in space]
    if len(names) < 2:
        raise OptimizeError("objective maps need at least two parameters")
    pairs = list(pairs) if pairs is not None else list(itertools.combinations(names, 2))
    axes = {n: by_name[n].from_unit(np.linspace(0.0, 1.0, int(resolution))) for n in names}
    best = np.array([result.best[n] for n in names])
    if method == "surrogate":
        X = result.history[names].to_numpy(dtype=float)
        y = result.history["objective"].to_numpy(dtype=float)
        noise = result.settings.get("gp_noise", DETERMINISTIC_NOISE)
        with threadpool_limits(limits=1):
            opt = _fitted_optimizer(space, X, y, seed=int(result.settings.get("seed", 0)), acq_func="EI", noise=noise)
        gp = opt.models[-1]

        def predict(P):
            return gp.predict(opt.space.transform(P.tolist()))
    elif method == "exact":
        if result.model is None:
            raise OptimizeError("exact objective maps need the result's model")
        s = result.settings
        problem = _problem(result.model, result.spec, s["excitation"], s["road_method"], s["fs"], s["duration_s"],
                           s["seeds"], s["internal_sources"])

        def predict(P):
            return np.array([problem(dict(zip(names, p, strict=True))).objective for p in P])
    else:
        raise OptimizeError(f"map method {method!r}: expected surrogate or exact")
    maps = []
    for xn, yn in pairs:
        if xn not in by_name or yn not in by_name:
            raise OptimizeError(f"map pair ({xn}, {yn}): both must be searched parameters {names}")
        gx, gy = np.meshgrid(axes[xn], axes[yn])
        P = np.tile(best, (gx.size, 1))
        P[:, names.index(xn)] = gx.ravel()
        P[:, names.index(yn)] = gy.ravel()
        J = np.asarray(predict(P), dtype=float).reshape(gx.shape)
        maps.append(ObjectiveMap(x_name=xn, y_name=yn, x=axes[xn], y=axes[yn], objective=J,
                                 best=(result.best[xn], result.best[yn]),
                                 fixed={n: result.best[n] for n in names if n not in (xn, yn)}, method=method))
    return maps


def before_after(result: OptimizationResult, *, duration_s: float | None = None, seed: int = 0
                 ) -> tuple[SimulationResult, SimulationResult]:
    """Simulations of the baseline and the best parameters under the run's excitation (paper Figure 12).

    A run optimised on the expected road RMS is shown with one simulated road record (``seed``).
    """
    if result.model is None:
        raise OptimizeError("before/after simulations need the result's model")
    s = result.settings
    exc = _excitation(s["excitation"])
    if duration_s is None:
        duration_s = s["duration_s"] or (PULSE_DURATION_S if exc.kind == "pulse" else ROAD_DURATION_S)
    runs = [simulate(result.model.with_params(p), exc, duration_s=duration_s, fs=s["fs"], seed=seed,
                     internal_sources=s["internal_sources"]) for p in (result.baseline_params, result.best)]
    return runs[0], runs[1]


# --------------------------------------------------------------------------- storage
def _default_name(result: OptimizationResult) -> str:
    s = result.settings
    return f"{s['method']}_{s['excitation']['kind']}_seed{s['seed']}"


def save_optimization(result: OptimizationResult, path, name: str | None = None, *, overwrite: bool = False) -> str:
    """Write the run (history and full inputs) to ``/optimizations/<name>/`` of an HDF5 store."""
    from ingest import Store

    if result.model is None:
        raise OptimizeError("cannot save a result without its model (the model text is part of the inputs)")
    history = result.history
    arrays = {
        "history": history.to_numpy(dtype=float),
        "history_columns": np.array([str(c) for c in history.columns]),
        "best_so_far": result.best_so_far().to_numpy(dtype=float),
    }
    s = result.settings
    attrs = {
        **model_attrs(result.model),
        "settings_json": json.dumps(_jsonable(s)), "space_json": json.dumps(s["space"]),
        "weights_json": json.dumps(s["weights"]), "excitation_json": json.dumps(s["excitation"]),
        "method": s["method"], "seed": int(s["seed"]), "n_calls": int(result.n_calls),
        "best_json": json.dumps(result.best), "best_objective": float(result.best_objective),
        "baseline_json": json.dumps({"params": result.baseline_params, "rms": result.baseline_rms,
                                     "objective": result.baseline_objective}),
        "stopped_early": bool(result.stopped_early), "objective_time_s": float(result.objective_time_s),
        "optimizer_time_s": float(result.optimizer_time_s),
    }
    return Store(path).write_run("optimizations", name or _default_name(result), arrays, attrs, overwrite=overwrite)


def list_optimizations(path) -> list[str]:
    from ingest import Store

    return Store(path, create=False).list_runs("optimizations")


def load_optimization(path, name: str | None = None) -> OptimizationResult:
    """Read a stored run back; the model is rebuilt from the stored file text and overrides."""
    name, arrays, attrs = read_run(path, "optimizations", name)
    try:
        settings = json.loads(attrs["settings_json"])
        model = model_from_attrs(attrs, f"{path}: optimizations/{name}")
        columns = [str(c) for c in np.ravel(arrays["history_columns"])]
        data = np.asarray(arrays["history"], dtype=float).reshape(-1, len(columns))
        baseline = json.loads(attrs["baseline_json"])
    except KeyError as exc:
        raise OptimizeError(f"{path}: optimizations/{name} lacks {exc.args[0]!r}; not a harvib optimisation run") from None
    rows = pd.DataFrame(data, columns=columns).to_dict("records")
    names = [r["name"] for r in settings["space"]]
    return _make_result(rows, names, settings, (baseline["params"], Evaluation(objective=baseline["objective"],
                                                                                rms=baseline["rms"])),
                        stopped_early=bool(attrs["stopped_early"]), model=model,
                        t_obj=float(attrs.get("objective_time_s", 0.0)), t_opt=float(attrs.get("optimizer_time_s", 0.0)))

