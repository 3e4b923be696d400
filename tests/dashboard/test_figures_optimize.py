"""Optimisation figures draw the run's numbers: best-so-far, maps with the optimum, before/after traces."""

import numpy as np
import pytest

from dashboard.figures_optimize import before_after_figure, convergence_figure, parameter_maps_figure
from toolkit.model import PAPER_MODEL_PATH, load_model
from toolkit.optimize import before_after, optimize, random_search
from toolkit.signals import rms

FS = 200.0  # 10 s pulse = 2001 samples: below the display decimation limit, so traces are the data


@pytest.fixture(scope="module")
def run():
    return optimize(load_model(PAPER_MODEL_PATH), n_calls=10, n_initial_points=5, seed=0, fs=FS)


def test_convergence_is_the_running_minimum(run):
    rnd = random_search(run.model, n_calls=10, seed=0, fs=FS)
    fig = convergence_figure({"BO": run, "random": rnd}, target=run.best_objective)
    best_lines = [t for t in fig.data if t.name.endswith("best so far")]
    assert [t.name for t in best_lines] == ["BO: best so far", "random: best so far"]
    y = np.asarray(best_lines[0].y)
    assert np.all(np.diff(y) <= 0) and y[-1] == run.best_objective
    np.testing.assert_array_equal(y, np.minimum.accumulate(run.history.objective.to_numpy()))


def test_six_maps_with_the_optimum_marked(run):
    paper = {"k4": 3949.0, "c4": 1997.0, "k6": 29395.0, "c6": 3495.0}
    fig = parameter_maps_figure(run, resolution=6, mark=paper, mark_label="paper optimum")
    contours = [t for t in fig.data if t.type == "contour"]
    stars = [t for t in fig.data if t.name == "optimum"]
    assert len(contours) == 6 and len(stars) == 6 and len(fig.layout.annotations) == 6
    for t in stars:
        xaxis = "xaxis" + t.xaxis[1:]
        xname = fig.layout[xaxis].title.text
        assert t.x[0] == run.best[xname]
    assert sum(t.name == "paper optimum" for t in fig.data) == 6


def test_before_after_traces_are_the_simulations(run):
    before, after = before_after(run)
    assert before.rms_acceleration["x1"] == pytest.approx(run.baseline_rms["x1"], rel=1e-9)
    assert after.rms_acceleration["x6"] == pytest.approx(run.best_rms["x6"], rel=1e-9)
    fig = before_after_figure(run, (before, after))
    assert len(fig.data) == 6
    after_x4 = [t for t in fig.data if t.name.startswith("after")][1]
    assert rms(np.asarray(after_x4.y)) == pytest.approx(run.best_rms["x4"], rel=1e-9)
