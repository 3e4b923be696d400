"""Gaussian records with the model's exact sampled PSD at a point (plus its sine lines): fast stand-ins for
``toolkit.simulate`` in Monte Carlo studies of the verdicts (benchmarks/bench_power.py,
benchmarks/bench_campaign_verdict.py, benchmarks/bench_false_fail.py and their tests), and issue 22's
synthetic field day.

The model is linear and the road Gaussian, so the simulated point acceleration is a Gaussian
stationary process with the one-sided PSD S(f) of ``toolkit.response.road_psd`` (``fs`` given: the
sampled system ``toolkit.simulate`` integrates). A record of N samples is synthesised by circulant
embedding: rfft coefficients X_k = sqrt(N fs S(f_k) / 2) (g1 + i g2) / sqrt(2), g ~ N(0, 1), so that
the variance is sum S df (Percival & Walden 7.9 for the periodic approximation). The internal sources
add their steady-state lines (``toolkit.response.sine_lines``) with random phase.
"""

from __future__ import annotations

import numpy as np

from toolkit import response
from toolkit.excitation import RoadExcitation
from toolkit.model import Model
from toolkit.road import road_coefficient

DAY_POINT = "frame:3.5:0"
DAY_FS = 1000.0
DAY_NOISE_RMS = 0.05  # m/s², white sensor noise


def gaussian_record(
    model: Model,
    point: str,
    road: RoadExcitation,
    *,
    fs: float,
    duration_s: float,
    rng: np.random.Generator,
    internal_sources: bool = True,
    noise_rms: float = 0.0,
) -> np.ndarray:
    """One record (m/s^2) of the point's acceleration: Gaussian with the exact sampled PSD, lines, white noise."""
    n = int(round(fs * duration_s))
    f = np.fft.rfftfreq(n, 1 / fs)
    S = np.zeros(f.size)
    S[1:] = response.road_psd(model, point, f[1:], road, fs=fs).psd_m2_s4_hz
    if n % 2 == 0:
        S[-1] = 0.0  # the Nyquist bin is real: left empty (the PSD is negligible there)
    g = rng.standard_normal((2, f.size))
    X = np.sqrt(n * fs * S / 2) * (g[0] + 1j * g[1]) / np.sqrt(2)
    x = np.fft.irfft(X, n) * 1.0
    if internal_sources:
        t = np.arange(n) / fs
        for _, row in response.sine_lines(model, point).iterrows():
            x += row["amplitude_m_s2"] * np.sin(2 * np.pi * row["freq_hz"] * t + rng.uniform(0, 2 * np.pi))
    if noise_rms:
        x += rng.normal(0.0, noise_rms, n)
    return x


def wrong_truth(paper: Model) -> Model:
    """Issue 22's changed model: left walk wheel stiffness and damping x0.6, k4 x1.8."""
    p = paper.parameters
    return paper.with_params(
        {"ka1": 0.6 * p["ka1"].value, "ca1": 0.6 * p["ca1"].value, "k4": 1.8 * p["k4"].value}
    )


def synthetic_day(truth: Model, seed: int, n_runs: int = 6) -> list[dict]:
    """Issue 22's day: six runs at frame:3.5:0, 30-60 s, 0.4-1.0 m/s, classes C and D alternating, 1 kHz, noise."""
    rng = np.random.default_rng(22_000 + seed)
    runs = []
    for k in range(n_runs):
        speed = float(rng.uniform(0.4, 1.0))
        duration = float(rng.choice([30.0, 40.0, 50.0, 60.0]))
        road = RoadExcitation(speed_m_s=speed, gq_n0_m3=road_coefficient("CD"[k % 2]))
        x = gaussian_record(
            truth, DAY_POINT, road, fs=DAY_FS, duration_s=duration, rng=rng, noise_rms=DAY_NOISE_RMS
        )
        runs.append({"name": f"run{k + 1:02d}", "x": x, "speed_m_s": speed})
    return runs


def day_layout(seed: int, n_runs: int = 6) -> list[tuple[float, float, str]]:
    """(speed m/s, duration s, ISO 8608 class) of the runs of a day like :func:`synthetic_day`'s: 0.4-1.0 m/s,
    30-60 s, classes C and D alternating."""
    rng = np.random.default_rng(44_000 + seed)
    return [
        (float(rng.uniform(0.4, 1.0)), float(rng.choice([30.0, 40.0, 50.0, 60.0])), "CD"[k % 2])
        for k in range(n_runs)
    ]


def fixed_day(truth: Model, layout, seed: int, noise_rms: float = DAY_NOISE_RMS) -> list[dict]:
    """A day of the runs ``layout`` ((speed, duration, class) each) with new records for ``seed``: the same
    settings every seed, for Monte Carlo rates of one day's design (benchmarks/bench_campaign_power.py)."""
    rng = np.random.default_rng(33_000 + seed)
    runs = []
    for k, (speed, duration, cls) in enumerate(layout):
        road = RoadExcitation(speed_m_s=speed, gq_n0_m3=road_coefficient(cls))
        x = gaussian_record(
            truth, DAY_POINT, road, fs=DAY_FS, duration_s=duration, rng=rng, noise_rms=noise_rms
        )
        runs.append({"name": f"run{k + 1:02d}", "x": x, "speed_m_s": speed})
    return runs
