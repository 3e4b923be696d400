"""Modal analysis: single-DOF closed form, and the paper model's free pitch about the wheel axle."""

import math

import pytest
from model_files import sdof

from toolkit.model import PAPER_MODEL_PATH, load_model, load_model_text
from toolkit.modes import modal_analysis


def test_sdof_frequency_and_damping_ratio_are_the_closed_form():
    m, k, c = 120.0, 5.0e4, 300.0
    ma = modal_analysis(load_model_text(sdof(m=m, k=k, c=c)))
    wn = math.sqrt(k / m)
    zeta = c / (2 * math.sqrt(k * m))
    row = ma.modes.iloc[0]
    assert len(ma.modes) == 1 and ma.rigid_body_modes == ()
    assert row["frequency_hz"] == pytest.approx(wn / (2 * math.pi), rel=1e-10)
    assert row["damping_ratio"] == pytest.approx(zeta, rel=1e-10)
    assert row["damped_frequency_hz"] == pytest.approx(wn * math.sqrt(1 - zeta**2) / (2 * math.pi), rel=1e-10)
    assert row["dominant_dof"] == "x"


def test_paper_model_has_one_rigid_pitch_mode_and_says_how_to_remove_it():
    ma = modal_analysis(load_model(PAPER_MODEL_PATH))
    assert len(ma.rigid_body_modes) == 1
    assert ma.hint  # the towed frame pitches freely about its axle unless a hitch is modelled
    freqs = ma.modes["frequency_hz"].to_numpy()
    assert (freqs > 0).all() and freqs.min() == pytest.approx(0.708, abs=1e-3)
