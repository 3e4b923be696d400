"""FRFs between channels: a noise-driven single-DOF system simulated by the toolkit against its
analytic FRF; the peak/mode table on a simulated recording of the paper model."""

import numpy as np
import pytest
from model_files import sdof

from harvib.base.errors import HarvibError
from toolkit import transfer
from toolkit.excitation import RoadExcitation
from toolkit.labels import labelled
from toolkit.model import PAPER_MODEL_PATH, load_model, load_model_text
from toolkit.simulate import simulate

M, K, C = 100.0, 4.0e4, 200.0
FS = 500.0


def analytic(f):
    """Base displacement q -> mass acceleration of m x'' + c (x' - q') + k (x - q) = 0."""
    w = 2 * np.pi * f
    return -(w**2) * (K + 1j * w * C) / (K - M * w**2 + 1j * w * C)


@pytest.fixture(scope="module")
def sdof_run():
    sim = simulate(load_model_text(sdof(m=M, k=K, c=C)), RoadExcitation(), duration_s=400.0, fs=FS, seed=3)
    return sim.road["left_track"].to_numpy(), sim.acceleration["x"].to_numpy()


def test_h1_holds_the_analytic_frf_within_its_confidence_band(sdof_run):
    q, a = sdof_run
    y = a + 0.3 * a.std() * np.random.default_rng(0).standard_normal(a.size)  # output noise: gamma² ≈ 0.97
    r = transfer.frf(q, y, FS, resolution_hz=0.05, input_unit="m", output_unit="m/s²")
    sel = (r.freq_hz >= 1.0) & (r.freq_hz <= 8.0)
    h = np.abs(analytic(r.freq_hz[sel]))
    inside = (h >= r.h1_mag_lower[sel]) & (h <= r.h1_mag_upper[sel])
    assert inside.mean() >= 0.9  # a 95 % band (Bendat & Piersol 9.90)
    half_width = (r.h1_mag_upper - r.h1_mag_lower)[sel] / (2 * np.abs(r.h1[sel]))
    assert np.median(half_width) < 0.1  # and the band is not trivially wide
    phase_err = np.abs(np.angle(r.h1[sel] / analytic(r.freq_hz[sel])))
    assert np.mean(phase_err <= r.h1_phase_ci_rad[sel]) >= 0.9
    assert 0.9 < np.median(r.coherence[sel]) < 0.99
    assert r.unit == "(m/s²)/(m)" and r.n_segments == 39


def test_h2_is_unbiased_by_input_noise_where_h1_is_not(sdof_run):
    q, a = sdof_run
    rng = np.random.default_rng(1)
    r = transfer.frf(q + 0.5 * q.std() * rng.standard_normal(q.size), a, FS, resolution_hz=0.1)
    sel = (r.freq_hz >= 2.0) & (r.freq_hz <= 5.0)
    h = np.abs(analytic(r.freq_hz[sel]))
    assert np.median(np.abs(r.h2[sel]) / h) == pytest.approx(1.0, abs=0.05)
    assert np.median(np.abs(r.h1[sel]) / h) < 0.9  # H1 reads low by G_xx / (G_xx + G_nn)


def test_peak_frequency_and_half_power_damping(sdof_run):
    q, a = sdof_run
    peaks = transfer.frf_peaks(transfer.frf(q, a, FS, resolution_hz=0.05), fmax_hz=10.0)
    assert len(peaks) == 1
    fn = np.sqrt(K / M) / (2 * np.pi)
    zeta = C / (2 * np.sqrt(K * M))
    assert peaks[0].frequency_hz == pytest.approx(fn, rel=0.01)
    assert peaks[0].damping_ratio == pytest.approx(zeta, rel=0.2)


def test_mode_table_on_a_simulated_recording():
    """The paper model under the road, three frame points: the frame heave mode's peak, its MAC."""
    model = load_model(PAPER_MODEL_PATH)
    sim = simulate(model, RoadExcitation(), duration_s=300.0, fs=200.0, seed=3, internal_sources=False)
    q = sim.road["left_track"].to_numpy()
    points = [("frame", 3.5, 0.0), ("frame", 0.6, -1.0), ("frame", 0.6, 1.0)]
    resp = [transfer.frf(q, sim.point_acceleration(*p), 200.0, resolution_hz=0.05) for p in points]
    table = transfer.mode_table(resp, model, points, fmax_hz=20.0)
    assert len(table) >= 1
    row = table.iloc[0]
    assert row["model_dominant_dof"] == "x1"
    assert abs(row["frequency_error_percent"]) < 5  # an acceleration FRF peaks a little above f_d
    assert row["mac"] > 0.95
    assert row["model_damping_ratio"] == pytest.approx(row["measured_damping_ratio"], rel=0.25)
    one = transfer.mode_table(resp[:1], model, points[:1], fmax_hz=20.0)
    assert "mac" not in one.columns
    # what the dashboard and the CLI print: every column in words, the peak magnitude with the FRF's unit
    shown = labelled(table, resp[0].unit)
    assert all("_" not in c for c in shown.columns), list(shown.columns)
    assert "peak |H1| (-)" in shown.columns and "MAC (-)" in shown.columns  # these FRFs carry no unit
    assert "peak |H1| ((m/s²)/m)" in labelled(table, "(m/s²)/m").columns


def test_bad_input_names_the_parameter():
    with pytest.raises(HarvibError, match="at least 3 averages"):
        transfer.frf(np.zeros(1000), np.zeros(1000), 100.0, resolution_hz=0.05)
    with pytest.raises(HarvibError, match="one length"):
        transfer.frf(np.zeros(10), np.zeros(11), 100.0)
    assert transfer.mac([1, 0], [0, 1]) == 0.0 and transfer.mac([1, 2], [2, 4]) == pytest.approx(1.0)


def test_a_peak_no_mode_explains_keeps_empty_model_columns():
    """A 15 Hz machine tone on top of the frame response: no visible mode within 25 % of it."""
    model = load_model(PAPER_MODEL_PATH)
    sim = simulate(model, RoadExcitation(), duration_s=200.0, fs=200.0, seed=4, internal_sources=False)
    q = sim.road["left_track"].to_numpy()
    t = np.arange(q.size) / 200.0
    tone = 5.0 * q.std() * np.sin(2 * np.pi * 15.0 * t)  # correlated with nothing but itself: put it on both
    y = sim.point_acceleration("frame", 3.5, 0.0) + 2e5 * tone
    resp = [transfer.frf(q + tone, y, 200.0, resolution_hz=0.1)]
    table = transfer.mode_table(resp, model, [("frame", 3.5, 0.0)], fmax_hz=30.0)
    tone_row = table[(table["measured_frequency_hz"] - 15.0).abs() < 0.2]
    assert len(tone_row) == 1 and np.isnan(tone_row["model_frequency_hz"].iloc[0])
