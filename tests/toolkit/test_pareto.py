"""Multi-objective mode: the non-dominated filter, the front of a run, and the NSGA-II search (Optuna)."""

import numpy as np
import pytest

from toolkit.model import PAPER_MODEL_PATH, load_model
from toolkit.optimize import grid_search
from toolkit.pareto import pareto_front, pareto_mask

FS_FAST = 200.0


@pytest.fixture(scope="module")
def model():
    return load_model(PAPER_MODEL_PATH)


@pytest.fixture(scope="module")
def grid(model):
    return grid_search(model, points_per_dim=3, fs=FS_FAST)


def test_pareto_mask_small_example():
    costs = np.array([[1, 5], [2, 2], [5, 1], [3, 3], [2, 2.5], [1, 5]])
    assert pareto_mask(costs).tolist() == [True, True, True, False, False, True]


def test_pareto_front_of_a_run(grid):
    front = pareto_front(grid)  # x1 min, x4 max, x6 max
    h = grid.history
    assert 1 <= len(front) < len(h)
    for _, row in front.iterrows():
        better = (h.rms_x1 <= row.rms_x1) & (h.rms_x4 >= row.rms_x4) & (h.rms_x6 >= row.rms_x6)
        strictly = (h.rms_x1 < row.rms_x1) | (h.rms_x4 > row.rms_x4) | (h.rms_x6 > row.rms_x6)
        assert not (better & strictly).any()
    assert front.rms_x1.min() == h.rms_x1.min()  # the lowest frame RMS is always on the front
    assert front.rms_x4.max() == h.rms_x4.max()


def test_pareto_search_random_and_nsga2(model):
    from toolkit.pareto import pareto_search

    res = pareto_search(model, n_calls=12, seed=0, fs=FS_FAST)
    assert len(res.samples) == 12 and 1 <= len(res.front) <= 12
    assert res.to_dict()["front"][0]["rms"].keys() == {"x1", "x4", "x6"}
    nsga = pareto_search(model, n_calls=12, seed=0, method="nsga2", fs=FS_FAST)
    assert len(nsga.samples) == 12 and len(nsga.front) >= 1
    both = pareto_front([nsga.samples, res.samples])
    assert len(both) >= 1
