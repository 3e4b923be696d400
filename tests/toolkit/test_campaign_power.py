"""toolkit.campaign_power: what the pooled campaign verdict can see, against Monte Carlo on a fixed day
(benchmarks/bench_campaign_power.py runs 40 days per factor)."""

import warnings

import numpy as np
import pytest
import scipy.stats
from synthetic_records import DAY_FS, DAY_POINT, day_layout, fixed_day, wrong_truth

from toolkit.campaign_power import _Pooled, campaign_power
from toolkit.campaign_verdict import expected_cell_power, pooled_verdict, run_evidence
from toolkit.model import PAPER_MODEL_PATH, load_model
from toolkit.power import ROAD_LEVEL
from toolkit.validation import ValidationSpec

LAYOUT = day_layout(0, n_runs=3)


@pytest.fixture(scope="module")
def paper():
    return load_model(PAPER_MODEL_PATH)


def _evidence(model, runs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return [
            run_evidence(model, r["x"], DAY_FS, point=DAY_POINT, speed_m_s=r["speed_m_s"], name=r["name"])
            for r in runs
        ]


@pytest.fixture(scope="module")
def pooled(paper):
    return _Pooled(paper, _evidence(paper, fixed_day(paper, LAYOUT, 0)), ValidationSpec(), 0.01)


def test_the_speed_free_ratio_is_the_changed_models_own_expectation(paper, pooled):
    """E'_b by |T'|^2/|T|^2 times the run's PSD equals E'_b evaluated on the changed model at the run's speed."""
    scaled = pooled.derivatives.scaled("ka1", 0.7)
    for run in pooled.runs:
        r, cells, freq_all, nperseg = run[:4]
        want = expected_cell_power(
            paper.with_params({"ka1": 0.7 * paper.parameters["ka1"].value}), cells, freq_all, r.fs, nperseg,
            point=r.point, speed_m_s=r.speed_m_s,
        )[0]  # fmt: skip
        np.testing.assert_allclose(pooled._expected(scaled, ("ka1", 0.7), run), want, rtol=1e-9)


def test_no_change_fails_at_alpha_and_a_pure_road_level_is_invisible(pooled):
    assert pooled.detect("ka1", 1.0) == pytest.approx(0.01)
    assert pooled.noncentrality("ka1", 1.0) == pytest.approx(0.0, abs=1e-18)


def test_statistic_is_noncentral_chi2_with_the_predicted_noncentrality(paper, pooled):
    """12 days from the model with ka1 x0.85 (predicted lambda about 30): the mean statistic is dof + lambda
    within 3 standard errors (sd of chi'^2 = sqrt(2 (dof + 2 lambda)))."""
    lam = pooled.noncentrality("ka1", 0.85)
    assert 10 < lam < 80
    truth = paper.with_params({"ka1": 0.85 * paper.parameters["ka1"].value})
    stats = [pooled_verdict(_evidence(paper, fixed_day(truth, LAYOUT, s))).statistic for s in range(1, 13)]
    mean, dof = float(np.mean(stats)), pooled.dof
    se = np.sqrt(2 * (dof + 2 * lam) / len(stats))
    assert abs(mean - (dof + lam)) < 3 * se, (mean, dof, lam, se)
    # and the model itself gives the central chi^2 (mean dof)
    null = [pooled_verdict(_evidence(paper, fixed_day(paper, LAYOUT, s))).statistic for s in range(20, 26)]
    assert abs(np.mean(null) - dof) < 3 * np.sqrt(2 * dof / len(null))
    p = scipy.stats.ncx2.sf(pooled.critical, dof, lam)
    assert p == pytest.approx(pooled.detect("ka1", 0.85))


def test_the_wrong_days_k4_is_not_seen_its_wheel_is(paper):
    """On issue 22's day the pooled test fails the paper's model through the wheel (ka1, ca1 x0.6), not k4: k4 x1.8
    alone is far below detection, and no change of k4 within x0.1-x10 is seen."""
    truth = wrong_truth(paper)
    ev = _evidence(paper, fixed_day(truth, LAYOUT, 0))
    cp = campaign_power(paper, ev, parameters=["ka1", "ca1", "k4"])
    assert cp.parameters["k4"].to_dict() == {"decrease": None, "increase": None}
    assert 0.6 < cp.parameters["ka1"].decrease < 0.95 and cp.parameters["ca1"].decrease is not None
    assert cp.parameters[ROAD_LEVEL].to_dict() == {"decrease": None, "increase": None}
    assert "k4" in cp.not_seen and ROAD_LEVEL not in cp.not_seen and "k4" in cp.words()
    setup = _Pooled(paper, ev, ValidationSpec(), 0.01)
    assert setup.detect("k4", 1.8) < 0.05
    assert not pooled_verdict(ev).passed  # the wheel's change is what it sees
