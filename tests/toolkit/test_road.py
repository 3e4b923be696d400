"""ISO 8608 road generators against their definition."""

import numpy as np
import pytest
from scipy import signal

from harvib.base.errors import HarvibError
from toolkit import road
from toolkit.excitation import RoadExcitation


def test_classes_are_table2():
    assert road.road_coefficient("D") == pytest.approx(1024e-6)
    assert road.road_coefficient("A", "lower") == pytest.approx(8e-6)
    assert road.road_coefficient("H", "upper") == pytest.approx(524288e-6)
    assert road.iso8608_class(1024e-6) == "D" and road.iso8608_class(600e-6) == "D"
    assert road.iso8608_class(511e-6) == "C" and road.iso8608_class(1e-9) == "<A"
    with pytest.raises(HarvibError, match="A..H"):
        road.road_coefficient("Z")


def _spatial_psd(q, fs, v):
    f, p = signal.welch(q, fs=fs, nperseg=2**14)
    return f / v, p * v  # temporal (m^2/Hz) -> spatial (m^3)


@pytest.mark.parametrize("method", ["filtered_white_noise", "harmonic"])
def test_road_psd_matches_iso8608(method):
    v, fs, G0 = 0.58, 200.0, road.road_coefficient("D")
    rng = np.random.default_rng(1)
    n = int(2000 * fs) if method == "filtered_white_noise" else int(600 * fs)
    exc = RoadExcitation(speed_m_s=v, method=method)
    q = exc.sample(n, fs, rng)[:, 0]
    n_sp, G = _spatial_psd(q, fs, v)
    band = (n_sp > 0.5) & (n_sp < 40.0)  # temporal 0.29 Hz .. 23 Hz, well below Nyquist
    target = road.iso8608_psd(n_sp[band], G0)
    if method == "filtered_white_noise":
        target = G0 * road.N0_PER_M**2 / (n_sp[band] ** 2 + road.N_MIN_PER_M**2)
    # average the PSD in octave-wide bins (the harmonic road is a line spectrum), then compare
    edges = np.geomspace(0.5, 40.0, 8)
    centres, means = [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (n_sp[band] >= lo) & (n_sp[band] < hi)
        assert np.mean(G[band][sel]) == pytest.approx(np.mean(target[sel]), rel=0.10)
        centres.append(np.sqrt(lo * hi))
        means.append(np.mean(G[band][sel]))
    slope = np.polyfit(np.log(centres), np.log(means), 1)[0]
    assert slope == pytest.approx(-2.0, abs=0.1)


def test_noise_power_half_not_one():
    """Stationary variance of the exact OU road is b^2/(4a): two-sided noise density 1/2 (docs/model_and_simulation.md)."""
    v, fs, G0 = 0.58, 100.0, road.road_coefficient("D")
    phi, sigma = road.filtered_white_noise_coefficients(v, G0, fs)
    a = 2 * np.pi * road.N_MIN_PER_M * v
    b = 2 * np.pi * road.N0_PER_M * np.sqrt(G0 * v)
    assert sigma**2 / (1 - phi**2) == pytest.approx(b**2 / (4 * a), rel=1e-12)


def test_deterministic_given_seed():
    a = RoadExcitation().sample(500, 1000.0, np.random.default_rng(7))
    b = RoadExcitation().sample(500, 1000.0, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)


def test_bad_settings_are_refused():
    with pytest.raises(HarvibError, match="speed"):
        RoadExcitation(speed_m_s=0.0)
    with pytest.raises(HarvibError, match="tracks"):
        RoadExcitation(tracks="left")
