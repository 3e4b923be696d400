"""The BO proposal's budget (toolkit/optimize/proposals.py, settings.BO_BUDGET, issue 28): cheaper than
scikit-optimize's Optimizer and still finding a known optimum; every proposal a function of its history (the
hyperparameter cache changes nothing). The 20-seed comparison with the earlier proposals is
benchmarks/bench_bo_overhead.py."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.optimize import proposals
from toolkit.ranges import ParameterRange

BRANIN_MIN = 0.397887357729738  # at (-pi, 12.275), (pi, 2.275), (9.42478, 2.475)
SPACE = [ParameterRange(name="x1_plus_5", low=0.0, high=15.0), ParameterRange(name="x2", low=0.0, high=15.0)]


def branin(x) -> float:
    x1, x2 = x[0] - 5.0, x[1]
    b, c, t = 5.1 / (4 * np.pi**2), 5 / np.pi, 1 / (8 * np.pi)
    return float((x2 - b * x1**2 + c * x1 - 6) ** 2 + 10 * (1 - t) * np.cos(x1) + 10)


def _bo(seed: int, calls: int) -> np.ndarray:
    X = proposals.to_values(SPACE, proposals.unit_design(8, 2, seed, "lhs"))
    y = np.array([branin(x) for x in X])
    while len(y) < calls:
        p = proposals.propose_bo(
            SPACE, X, y, 1, seed=proposals.row_seed(seed, len(y)), acq_func="EI", noise=1e-10, n_design=8
        )
        X, y = np.vstack([X, p]), np.append(y, branin(p[0]))
    return y


def test_branin_reference_value():
    for x1, x2 in ((-np.pi, 12.275), (np.pi, 2.275), (9.42478, 2.475)):
        assert abs(branin([x1 + 5, x2]) - BRANIN_MIN) < 1e-5
    assert branin([5.0, 0.0]) > BRANIN_MIN + 10


def test_the_cheaper_budget_finds_branins_minimum_in_30_calls():
    y = _bo(0, 30)  # ~0.1 s a proposal idle; more seeds: benchmarks/bench_bo_overhead.py
    assert y[:8].min() > BRANIN_MIN + 0.3  # the design alone is far off: the proposals did the work
    assert y.min() < BRANIN_MIN + 0.02, y.min()


def test_the_budget_reaches_scikit_optimize_and_proposals_are_reproducible():
    X = proposals.to_values(SPACE, proposals.unit_design(8, 2, 3, "lhs"))
    y = np.array([branin(x) for x in X])
    opt = proposals.fitted_optimizer(SPACE, X, y, seed=5, acq_func="EI", noise=1e-10)
    assert (
        opt.n_points == proposals.ACQ_OPTIMIZER_KWARGS["n_points"] < proposals.SKOPT_DEFAULTS[0]["n_points"]
    )
    assert opt.n_restarts_optimizer == proposals.ACQ_OPTIMIZER_KWARGS["n_restarts_optimizer"]
    assert opt.base_estimator_.n_restarts_optimizer == proposals.GP_RESTARTS
    a = proposals.propose_bo(SPACE, X, y, 2, seed=5, acq_func="EI", noise=1e-10)
    b = proposals.propose_bo(SPACE, X, y, 2, seed=5, acq_func="EI", noise=1e-10)
    assert np.array_equal(a, b)


def test_hyperparameters_are_refitted_every_k_rows_after_the_design():
    every = 4
    assert [proposals.hyper_rows(n, 8, every) for n in (8, 9, 11, 12, 15, 16)] == [8, 8, 8, 12, 12, 16]
    assert proposals.hyper_rows(3, 8, every) == 3  # before the design is complete: all rows


def test_a_proposal_is_a_function_of_its_history_not_of_the_cache():
    """A resumed run recomputes its proposals in a fresh process: clearing the hyperparameter cache must not change them."""
    X = proposals.to_values(SPACE, proposals.unit_design(8, 2, 4, "lhs"))
    y = np.array([branin(x) for x in X])
    for _ in range(5):  # rows 8..12: two hyperparameter windows (refit_every rows each) with the default
        p = proposals.propose_bo(SPACE, X, y, 1, seed=7, acq_func="EI", noise=1e-10, n_design=8)
        X, y = np.vstack([X, p]), np.append(y, branin(p[0]))
    a = proposals.propose_bo(SPACE, X, y, 3, seed=11, acq_func="EI", noise=1e-10, n_design=8)
    proposals._HYPERS.clear()
    b = proposals.propose_bo(SPACE, X, y, 3, seed=11, acq_func="EI", noise=1e-10, n_design=8)
    assert np.array_equal(a, b)
    assert len({tuple(r) for r in a}) == 3  # constant liar: three different points
    lo, hi = np.array([r.low for r in SPACE]), np.array([r.high for r in SPACE])
    assert np.all((a >= lo) & (a <= hi))


def test_a_corner_optimum_is_reached_exactly():
    """The paper's optimum lies at a corner of its box; the local candidates are clipped into the box, so a
    shifted quadratic whose minimum is outside the box is minimised at the corner itself."""
    f = lambda x: float((x[0] - 20.0) ** 2 + (x[1] - 18.0) ** 2)  # noqa: E731  minimum over the box at (15, 15)
    X = proposals.to_values(SPACE, proposals.unit_design(8, 2, 0, "lhs"))
    y = np.array([f(x) for x in X])
    while len(y) < 16:
        p = proposals.propose_bo(SPACE, X, y, 1, seed=len(y), acq_func="EI", noise=1e-10, n_design=8)
        X, y = np.vstack([X, p]), np.append(y, f(p[0]))
    assert y[:8].min() > f([15.0, 15.0]) + 1.0
    assert y.min() == pytest.approx(f([15.0, 15.0]), abs=1e-9)
