"""Road roughness from a measured RMS: exact inversion, Monte Carlo check, the paper's 3.22 m/s²."""

from pathlib import Path

import pytest

from toolkit.excitation import RoadExcitation
from toolkit.model import load_model
from toolkit.roughness import road_coefficient_from_rms
from toolkit.signals import SignalError, rms
from toolkit.simulate import simulate
from toolkit.stationary import expected_rms

MODEL = load_model(Path(__file__).resolve().parents[2] / "sample_data" / "harvester_paper.toml")
SPEED = 2.1 / 3.6  # the paper's towing speed, 2.1 km/h
FS = 1000.0


@pytest.mark.parametrize("gq, cls", [(3e-4, "C"), (5e-3, "E")])
def test_inverts_the_expected_rms_exactly(gq, cls):
    road = RoadExcitation(speed_m_s=SPEED, gq_n0_m3=gq)
    target = float(expected_rms(MODEL, road, fs=FS, internal_sources=True)["x1"])
    est = road_coefficient_from_rms(MODEL, target, speed_m_s=SPEED, fs=FS)
    assert est.gq_n0_m3 == pytest.approx(gq, rel=1e-6)  # Lyapunov solves agree to ~1e-8
    assert est.iso_class == cls
    lo, hi = est.class_range_m3
    assert lo <= est.gq_n0_m3 < hi


def test_monte_carlo_record_gives_back_its_roughness():
    gq = 2e-3
    res = simulate(MODEL, RoadExcitation(speed_m_s=SPEED, gq_n0_m3=gq), duration_s=300.0, fs=FS, seed=4)
    measured = rms(res.acceleration["x1"].to_numpy())
    est = road_coefficient_from_rms(MODEL, measured, speed_m_s=SPEED, fs=FS)
    assert est.gq_n0_m3 == pytest.approx(gq, rel=0.1)


def test_point_at_the_centre_of_mass_matches_the_dof():
    by_dof = road_coefficient_from_rms(MODEL, 3.22, speed_m_s=SPEED, fs=FS)
    by_point = road_coefficient_from_rms(MODEL, 3.22, speed_m_s=SPEED, fs=FS, point=("frame", 0.0, 0.0))
    assert by_point.gq_n0_m3 == pytest.approx(by_dof.gq_n0_m3, rel=1e-9)
    assert "point on frame" in by_point.response


def test_point_estimate_agrees_with_a_simulated_sensor():
    """A sensor 3 m ahead of the frame's centre: Monte Carlo record of that point gives its G_q back."""
    gq, point = 1e-3, ("frame", 3.0, 0.5)
    res = simulate(MODEL, RoadExcitation(speed_m_s=SPEED, gq_n0_m3=gq), duration_s=300.0, fs=FS, seed=5)
    measured = rms(res.point_acceleration(body="frame", longitudinal_m=3.0, lateral_m=0.5))
    est = road_coefficient_from_rms(MODEL, measured, speed_m_s=SPEED, fs=FS, point=point)
    assert est.gq_n0_m3 == pytest.approx(gq, rel=0.1)


def test_paper_measured_rms_is_class_d():
    """Meng et al. 2025 Table 6: 3.22 m/s² at 2.1 km/h, 1 kHz -> G_q(n0) = 7.4e-4 m³, ISO 8608 class D."""
    est = road_coefficient_from_rms(MODEL, 3.22, speed_m_s=SPEED, fs=FS)
    assert est.iso_class == "D"
    assert est.gq_n0_m3 == pytest.approx(7.42e-4, rel=0.01)
    assert est.internal_sources_rms < 0.01  # the paper's sources barely move the frame


def test_errors():
    with pytest.raises(SignalError):
        road_coefficient_from_rms(MODEL, 0.0, speed_m_s=SPEED, fs=FS)
    with pytest.raises(SignalError, match="dof"):
        road_coefficient_from_rms(MODEL, 3.0, speed_m_s=SPEED, fs=FS, dof="x99")
