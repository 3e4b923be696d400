"""Where the next points come from: designs (Latin hypercube, uniform random) and the GP proposals.

Every proposal is a pure function of (seed, row, history), so a run is reproducible and a resumed
run repeats exactly the history an uninterrupted one would have had. The proposal (:func:`propose_bo`) is
scikit-optimize's GP model (the kernel of ``cook_estimator``, computed by :mod:`toolkit.optimize.gp` without
scikit-learn's per-call overhead) and acquisition functions (those of ``gaussian_ei``/``pi``/``lcb``, an
L-BFGS polish on their analytic gradient) on the unit cube, with the hyperparameters refitted every
``BO_BUDGET.refit_every`` rows: scikit-optimize's
ask/tell ``Optimizer`` spends more on its own bookkeeping (space normalisation, a hyperparameter fit on
every ``tell``) than the model costs. The ``Optimizer`` (:func:`fitted_optimizer`) stays for ``gp_hedge``,
the surrogate maps and :func:`propose_bo_skopt`, the earlier proposal, kept for the benchmark.
"""

from __future__ import annotations

import functools
import warnings
import zlib
from collections import OrderedDict
from collections.abc import Sequence

import numpy as np
from scipy.stats import qmc

from toolkit.optimize.gp import GaussianProcess, GPHyper, fit_hyper
from toolkit.optimize.settings import BO_BUDGET, ProposalBudget
from toolkit.ranges import ParameterRange

# The budget of the earlier proposal through scikit-optimize's Optimizer (propose_bo_skopt, fitted_optimizer).
# scikit-optimize's defaults -- 10 000 random points and 5 L-BFGS restarts of the acquisition, 2 restarts of
# the GP's hyperparameter fit -- cost 0.3-1.5 s a call on the 4-parameter paper problem, for proposals no
# better at 30 calls (benchmarks/bench_bo_overhead.py: best J over 20 seeds, paper problem and Branin).
# The proposal's own budget is settings.BO_BUDGET.
ACQ_OPTIMIZER_KWARGS = {"n_points": 1000, "n_restarts_optimizer": 2}
GP_RESTARTS = 0
SKOPT_DEFAULTS = (
    {"n_points": 10000, "n_restarts_optimizer": 5},
    2,
)  # (acquisition kwargs, GP restarts): the old


def row_seed(seed: int, row: int) -> int:
    """A 31-bit seed that depends only on the run seed and the row a proposal starts at."""
    return int(np.random.SeedSequence([int(seed), int(row)]).generate_state(1)[0] & 0x7FFFFFFF)


def unit_design(n: int, d: int, seed: int, kind: str) -> np.ndarray:
    """n points in the unit cube: Latin hypercube (initial BO design) or uniform random (random search)."""
    if kind == "lhs":
        return qmc.LatinHypercube(d=d, rng=np.random.default_rng([int(seed), 0])).random(n)
    return np.random.default_rng([int(seed), 1]).random((n, d))


def to_values(space: Sequence[ParameterRange], U: np.ndarray) -> np.ndarray:
    return np.column_stack([r.from_unit(U[:, j]) for j, r in enumerate(space)])


def skopt_dimensions(space: Sequence[ParameterRange]):
    from skopt.space import Real

    return [
        Real(r.low, r.high, prior="log-uniform" if r.scale == "log" else "uniform", name=r.name)
        for r in space
    ]


def fitted_optimizer(space, X: np.ndarray, y: np.ndarray, *, seed: int, acq_func: str, noise):
    """A scikit-optimize GP ``Optimizer`` told (X, y), with its next proposal computed."""
    from skopt import Optimizer
    from skopt.utils import cook_estimator

    dims = skopt_dimensions(space)
    estimator = cook_estimator("GP", space=dims, random_state=seed, noise=noise)
    estimator.set_params(n_restarts_optimizer=GP_RESTARTS)
    opt = Optimizer(
        dims,
        base_estimator=estimator,
        n_initial_points=0,
        acq_func=acq_func,
        random_state=seed,
        acq_optimizer="lbfgs",
        acq_optimizer_kwargs=dict(ACQ_OPTIMIZER_KWARGS),
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        opt.tell([[float(v) for v in row] for row in X], [float(v) for v in y])
    return opt


def propose_bo_skopt(
    space, X: np.ndarray, y: np.ndarray, size: int, *, seed: int, acq_func: str, noise
) -> np.ndarray:
    """The next ``size`` points by scikit-optimize's ``Optimizer`` (a hyperparameter fit per ``tell``): the
    proposal before issue 28, kept for ``gp_hedge`` and the benchmark. Batches by the constant liar CL-min."""
    opt = fitted_optimizer(space, X, y, seed=seed, acq_func=acq_func, noise=noise)
    pts = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for k in range(size):
            pts.append(opt.ask())
            if k < size - 1:
                opt.tell(pts[-1], float(np.min(opt.yi)))
    return np.asarray(pts, dtype=float)


_HYPERS: OrderedDict = (
    OrderedDict()
)  # fitted hyperparameters by history prefix (a cache: refitting gives the same)
_HYPERS_KEPT = 64


def hyper_rows(n_rows: int, n_design: int, every: int) -> int:
    """How many history rows the hyperparameters of a proposal at ``n_rows`` are fitted on: the design, then
    every ``every``-th adaptive row (n_design + every * floor((n_rows - n_design) / every))."""
    if n_rows <= n_design:
        return max(n_rows, 1)
    return n_design + every * ((n_rows - n_design) // max(every, 1))


def fitted_hyper(U: np.ndarray, y: np.ndarray, noise, restarts: int) -> GPHyper:
    """The hyperparameters fitted on (U, y) (unit cube) from ``cook_estimator``'s start and ``restarts`` more
    (:func:`gp.fit_hyper`, a fitted white-noise level included when ``noise == "gaussian"``), the restarts
    seeded by the rows. Cached by the rows, so it is a function of the history alone."""
    U, y = np.ascontiguousarray(U, dtype=float), np.ascontiguousarray(y, dtype=float)
    key = (U.shape, U.tobytes(), y.tobytes(), repr(noise), int(restarts))
    if key in _HYPERS:
        _HYPERS.move_to_end(key)
        return _HYPERS[key]
    seed = zlib.crc32(U.tobytes() + y.tobytes()) & 0x7FFFFFFF
    hyper = fit_hyper(U, y, noise, restarts=int(restarts), seed=seed)
    _HYPERS[key] = hyper
    while len(_HYPERS) > _HYPERS_KEPT:
        _HYPERS.popitem(last=False)
    return hyper


def window_hyper(U: np.ndarray, y: np.ndarray, n_design: int, noise, budget: ProposalBudget) -> GPHyper:
    """The hyperparameters of a proposal after the rows (U, y): fitted on the first :func:`hyper_rows` rows
    from ``cook_estimator``'s start, as scikit-optimize does on every call (a warm start from the previous
    window's carried a poor local optimum on: benchmarks/bench_bo_overhead.py, Branin's worst seeds)."""
    rows = hyper_rows(len(y), n_design, budget.refit_every)
    return fitted_hyper(U[:rows], y[:rows], noise, budget.gp_restarts)


XI, KAPPA = 0.01, 1.96  # scikit-optimize's defaults of gaussian_ei / gaussian_pi and gaussian_lcb


def _acquisition(U: np.ndarray, gp, y_opt: float, acq_func: str) -> np.ndarray:
    """The acquisition to minimise at the rows of U: minus expected improvement (Jones et al. 1998, eq. 15),
    minus probability of improvement, or the lower confidence bound, as ``skopt.acquisition`` defines them
    (xi = 0.01, kappa = 1.96; zero where the predicted standard deviation is zero), without scipy.stats'
    per-call overhead (tests/toolkit/test_bo_gp.py compares them)."""
    from scipy.special import ndtr

    mu, std = gp.predict(U, return_std=True)
    if acq_func == "LCB":
        return mu - KAPPA * std
    values = np.zeros_like(mu)
    ok = std > 0
    improve = y_opt - XI - mu[ok]
    z = improve / std[ok]
    if acq_func == "PI":
        values[ok] = ndtr(z)
    else:
        values[ok] = improve * ndtr(z) + std[ok] * np.exp(-0.5 * z * z) / np.sqrt(2.0 * np.pi)
    return -values


def acquisition_and_gradient(x: np.ndarray, gp, y_opt: float, acq_func: str) -> tuple[float, np.ndarray]:
    """:func:`_acquisition` at one point and its gradient in x, for the L-BFGS polish: d EI = -Phi(z) d mu +
    phi(z) d sigma; d PI = phi(z) dz with z = (y_opt - xi - mu) / sigma; d LCB = d mu - kappa d sigma."""
    from scipy.special import ndtr

    mu, std, dmu, dstd = gp.predict_with_gradient(x)
    if acq_func == "LCB":
        return mu - KAPPA * std, dmu - KAPPA * dstd
    if std == 0.0:
        return 0.0, np.zeros_like(dmu)
    improve = y_opt - XI - mu
    z = improve / std
    pdf = np.exp(-0.5 * z * z) / np.sqrt(2.0 * np.pi)
    if acq_func == "PI":
        return -float(ndtr(z)), -pdf * (-dmu * std - improve * dstd) / std**2
    return -float(improve * ndtr(z) + std * pdf), -(-dmu * ndtr(z) + pdf * dstd)


@functools.cache
def _blas_controller():
    """The process's BLAS libraries, found once (a ``threadpool_limits`` call scans /proc/self/maps: 13 ms)."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def propose_bo(
    space,
    X: np.ndarray,
    y: np.ndarray,
    size: int,
    *,
    seed: int,
    acq_func: str,
    noise,
    n_design: int | None = None,
    budget: ProposalBudget | None = None,
) -> np.ndarray:
    """The next ``size`` points by GP + acquisition, deterministic given ``seed`` and the history.

    The GP is scikit-optimize's model (:class:`gp.GaussianProcess`) on the unit cube of ``space``, its
    hyperparameters those fitted on
    the first :func:`hyper_rows` rows (:func:`window_hyper`; ``n_design``: the design's size, default all
    of ``X``); the
    acquisition is minimised over ``budget.n_points`` uniform candidates and ``n_local`` about the incumbent
    and the best candidates (:class:`~toolkit.optimize.settings.ProposalBudget`), the best ``acq_restarts``
    polished by L-BFGS (``maxiter`` 20, as scikit-optimize). A batch is built by the constant liar CL-min
    (Ginsbourger et al. 2010): each proposal is told to the surrogate with the lowest objective seen so far
    before the next one is asked. ``gp_hedge`` goes through :func:`propose_bo_skopt`.
    """
    if acq_func == "gp_hedge":
        return propose_bo_skopt(space, X, y, size, seed=seed, acq_func=acq_func, noise=noise)
    # one BLAS thread: on 30 x 30 matrices OpenBLAS's threads only spin (a hyperparameter fit 118 ms of CPU
    # with them, 8 ms without, on the 2-core machine under load)
    with _blas_controller().limit(limits=1):
        return _propose_bo(space, X, y, size, seed=seed, acq_func=acq_func, noise=noise, n_design=n_design,
                           budget=budget)  # fmt: skip


def _propose_bo(space, X, y, size, *, seed, acq_func, noise, n_design, budget) -> np.ndarray:
    from scipy.optimize import fmin_l_bfgs_b

    b = budget or BO_BUDGET
    X, y = np.asarray(X, dtype=float), np.asarray(y, dtype=float)
    U = np.column_stack([r.to_unit(X[:, j]) for j, r in enumerate(space)])
    d = U.shape[1]
    hyper = window_hyper(U, y, len(y) if n_design is None else n_design, noise, b)
    rng = np.random.default_rng(seed)
    pts = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(size):
            gp = GaussianProcess(hyper, U, y)
            y_opt = float(np.min(y))
            cand = rng.random((b.n_points, d))
            values = _acquisition(cand, gp, y_opt, acq_func)
            order = np.argsort(values)
            if b.n_local:
                centres = np.vstack([U[np.argmin(y)], cand[order[:3]]])
                local = centres[rng.integers(len(centres), size=b.n_local)]
                local = np.clip(local + rng.normal(0.0, b.local_sigma, local.shape), 0.0, 1.0)
                cand, values = (
                    np.vstack([cand, local]),
                    np.concatenate([values, _acquisition(local, gp, y_opt, acq_func)]),
                )
                order = np.argsort(values)
            best_x, best_v = cand[order[0]], float(values[order[0]])
            for x0 in cand[order[: b.acq_restarts]]:
                x, v, _ = fmin_l_bfgs_b(acquisition_and_gradient, x0, args=(gp, y_opt, acq_func),
                                        bounds=[(0.0, 1.0)] * d, maxiter=b.polish_maxiter)  # fmt: skip
                if float(v) < best_v:
                    best_x, best_v = x, float(v)
            best_x = np.clip(best_x, 0.0, 1.0)
            pts.append(best_x)
            U, y = np.vstack([U, best_x]), np.append(y, y_opt)
    return to_values(space, np.array(pts))


def batches(n_calls: int, n_first: int, size: int):
    """(start, length) of each batch: the design rows first, then the adaptive rows, ``size`` at a time."""
    for lo, hi in ((0, min(n_first, n_calls)), (min(n_first, n_calls), n_calls)):
        for start in range(lo, hi, size):
            yield start, min(size, hi - start)
