"""The paper's published numbers (Section 3.2) reproduced by the model file and the solver."""

import numpy as np
import pandas as pd
import pytest

from toolkit.excitation import PulseExcitation, RoadExcitation
from toolkit.model import PAPER_MODEL_PATH, load_model
from toolkit.modes import modal_analysis
from toolkit.paper import PAPER_OPTIMUM, reproduction_table
from toolkit.simulate import simulate
from toolkit.stationary import expected_rms


@pytest.fixture(scope="module")
def model():
    return load_model(PAPER_MODEL_PATH)


def test_pulse_rms_disc_and_chain_within_5_percent(model):
    rms = simulate(model, PulseExcitation(), duration_s=10.0, fs=1000.0).rms_acceleration
    assert rms["x4"] == pytest.approx(8.88, rel=0.05)
    assert rms["x6"] == pytest.approx(19.48, rel=0.05)
    # the frame sees c q'/m at the pulse edges: with q' sampled at 1 kHz it is within 2 % of 146.92
    assert rms["x1"] == pytest.approx(146.92, rel=0.02)


def test_pulse_after_optimum_chain_matches(model):
    rms = simulate(model.with_params(PAPER_OPTIMUM), PulseExcitation(), duration_s=10.0).rms_acceleration
    assert rms["x6"] == pytest.approx(38.16, rel=0.05)
    assert rms["x1"] < 146.92 and rms["x4"] > 30.19 * 0.9  # frame down, disc up by >3x as in the paper


def test_pulse_after_optimum_disc_against_the_papers_own_objective(model):
    """The paper prints x4 = 30.19 after optimisation but J = 44.39, which with its x1 = 143.86 and
    x6 = 38.16 needs x4 = 45.5 m/s² (eq. 19 weights); our disc and our J both match the latter."""
    from toolkit.defaults import OBJECTIVE_WEIGHTS
    from toolkit.paper import PAPER_PULSE_OPTIMUM_OBJECTIVE, paper_implied_disc_rms_after

    implied = paper_implied_disc_rms_after()
    assert implied == pytest.approx(45.53, abs=0.01)
    rms = simulate(model.with_params(PAPER_OPTIMUM), PulseExcitation(), duration_s=10.0).rms_acceleration
    assert rms["x4"] == pytest.approx(implied, rel=0.05)
    J = sum(w * rms[d] for d, w in OBJECTIVE_WEIGHTS.items())
    assert J == pytest.approx(PAPER_PULSE_OPTIMUM_OBJECTIVE, rel=0.05)  # 42.25: the frame is 3.5 % lower


def test_road_class_d_before_after(model):
    road = RoadExcitation(road_class="D", speed_m_s=0.58)
    before = expected_rms(model, road, fs=1000.0)
    after = expected_rms(model.with_params(PAPER_OPTIMUM), road, fs=1000.0)
    table = pd.DataFrame({"before": before, "after": after}).loc[["x1", "x4", "x6"]]
    # README reproduction table (1 kHz records); the frame value depends on fs (see README)
    np.testing.assert_allclose(table["before"], [3.771, 0.1927, 0.4771], rtol=2e-3)
    np.testing.assert_allclose(table["after"], [3.428, 1.080, 0.9437], rtol=5e-3)
    paper = pd.DataFrame({"before": [3.29, 0.16, 0.44], "after": [2.98, 1.01, 0.89]}, index=table.index)
    # same direction and similar size of change as the paper's
    assert table.loc["x1", "after"] < table.loc["x1", "before"]
    np.testing.assert_allclose(table["after"] - table["before"], paper["after"] - paper["before"], atol=0.12)
    np.testing.assert_allclose(table.loc[["x4", "x6"], "after"], paper.loc[["x4", "x6"], "after"], rtol=0.08)


def test_modes_range_and_rigid_pitch(model):
    ma = modal_analysis(model)
    f = ma.modes["frequency_hz"].to_numpy()
    assert f.min() == pytest.approx(0.708, abs=0.01) and 6.0 < f[f < 50].max() < 6.2
    assert np.sum(f > 50) == 2 and 92 < f[f > 50].min() < 94 and 184 < f.max() < 186
    assert len(ma.rigid_body_modes) == 1
    rb = ma.rigid_body_modes[0]
    assert rb["dominant_dof"] == "alpha" and "hitch" in ma.hint
    # the free motion is a pitch about the wheel axle: the wheel points do not move
    shape = rb["shape"]
    assert shape["x1"] + 0.632 * shape["alpha"] == pytest.approx(0.0, abs=1e-9)


def test_hitch_removes_rigid_mode(model):
    text = (
        model.text
        + """
[[connections]]
name = "hitch"
a = { ground = "fixed" }
b = { body = "frame", longitudinal_m = 4.3 }
stiffness = 2.0e5
damping = 2000.0
"""
    )
    from toolkit.model import load_model_text

    ma = modal_analysis(load_model_text(text))
    assert ma.rigid_body_modes == () and ma.hint == ""


def test_reproduction_table_is_the_readme_table(model):
    t = reproduction_table(model)
    assert len(t) == 12
    assert t.loc[("pulse", "before", "x4"), "difference_percent"] == pytest.approx(2.96, abs=0.05)
    assert t.loc[("road D", "before", "x1"), "harvib_at_200_hz"] == pytest.approx(3.234, abs=0.002)
    assert t.loc[("pulse", "after", "x6"), "paper"] == 38.16
