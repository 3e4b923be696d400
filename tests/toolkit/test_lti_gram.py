"""``lti.rms_batch`` by the Stein identity (``toolkit.lti_gram``): against closed-form responses (a 1-DOF
oscillator and a free mass under a constant force, exact at the samples), the continuous white-noise answer
of a 1-DOF oscillator, and the earlier path that forms every set's states (``lti._rms_batch_per_set``)."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit import lti, lti_gram
from toolkit.model import PAPER_MODEL_PATH, load_model
from toolkit.simulate import system_inputs

needs_numba = pytest.mark.skipif(
    not lti.numba_installed(), reason="the Stein path runs with the compiled engine"
)


def _one_dof(m, c, k):
    return (np.array([[m]]), np.array([[c]]), np.array([[k]]), np.array([[1.0]]), np.array([[0.0]]))


def _rms(x):
    return np.sqrt(np.mean(np.asarray(x) ** 2))


@needs_numba
def test_step_response_of_an_oscillator_and_a_free_mass_closed_form():
    """Force F0 from t = 0 (constant under the hold): x = F0/k (1 - e^(-zeta wn t)(cos wd t + zeta/sqrt(1-zeta^2)
    sin wd t)), v = F0/(m wd) e^(-zeta wn t) sin wd t; the free mass x = F0 t^2 / (2 m), v = F0 t / m."""
    m, k, zeta, F0, h, n = 2.0, 800.0, 0.05, 3.0, 1e-3, 20000
    wn = np.sqrt(k / m)
    c = 2 * zeta * wn * m
    wd = wn * np.sqrt(1 - zeta**2)
    t = np.arange(n) * h
    decay = np.exp(-zeta * wn * t)
    x = F0 / k * (1 - decay * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t)))
    v = F0 / (m * wd) * decay * np.sin(wd * t)
    a = (F0 - c * v - k * x) / m
    free = (np.array([[m]]), np.array([[0.0]]), np.array([[0.0]]), np.array([[1.0]]), np.array([[0.0]]))
    u = np.full((n, 1), F0)
    got = lti.rms_batch([_one_dof(m, c, k), free], u, h)
    np.testing.assert_allclose(got[0, :, 0], [_rms(x), _rms(v), _rms(a)], rtol=1e-9)
    np.testing.assert_allclose(got[1, :, 0], [_rms(F0 * t**2 / (2 * m)), _rms(F0 * t / m), F0 / m], rtol=1e-9)


@needs_numba
def test_white_noise_oscillator_matches_the_continuous_answer():
    """Force of two-sided PSD S0 = sigma^2 h / (2 pi) (samples of variance sigma^2, fs >> fn):
    E[x^2] = pi S0 / (k c), E[v^2] = pi S0 / (m c) (Newland, Random Vibrations, 5.4); one 400 s record,
    the estimate's spread at this record length is about 3 % (correlation time 1/(zeta wn) = 0.16 s)."""
    m, k, zeta, h, n = 1.0, (2 * np.pi * 5.0) ** 2, 0.2, 1e-3, 400_000
    wn = np.sqrt(k / m)
    c = 2 * zeta * wn * m
    sigma = 10.0
    u = np.random.default_rng(4).normal(0, sigma, size=(n, 1))
    S0 = sigma**2 * h / (2 * np.pi)
    got = lti.rms_batch([_one_dof(m, c, k)], u, h)[0, :, 0]
    assert got[0] ** 2 == pytest.approx(np.pi * S0 / (k * c), rel=0.12)
    assert got[1] ** 2 == pytest.approx(np.pi * S0 / (m * c), rel=0.12)


def _paper_systems(n: int, seed: int):
    model = load_model(PAPER_MODEL_PATH)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        p = {"k4": rng.uniform(2000, 4000), "c4": rng.uniform(150, 2000),
             "k6": rng.uniform(15000, 30000), "c6": rng.uniform(1000, 3500)}  # fmt: skip
        mats, b0, b1 = system_inputs(model.with_params(p))
        out.append((mats.M, mats.C, mats.K, b0, b1))
    return out


@needs_numba
def test_paper_sets_equal_the_per_set_states_path():
    """Paper model (a free pitch, some overdamped modes, so sets of two shapes), road-like input with u' terms."""
    systems = _paper_systems(30, seed=11)
    h = 1e-3
    rng = np.random.default_rng(3)
    u = np.cumsum(rng.normal(size=(4000, systems[0][3].shape[1])), axis=0) * 1e-3 + rng.normal(size=(4000, 1))
    solvers = lti.solvers_batch(systems, h)
    assert len({s.lam.size for s in solvers}) > 1 and all(lti_gram.stein_ready(s) for s in solvers)
    got = lti.rms_batch(systems, u, h, threads=2)
    want = lti._rms_batch_per_set(systems, u, h)
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=0)
    # the Gram itself, element by element, against W^T W of the states the solver forms
    W = np.vstack([Wb.copy() for _, Wb in solvers[1]._state_blocks(u)])
    G = lti_gram.gram_batch([solvers[1]], u)[0]
    Gd = W.T @ W
    assert np.max(np.abs(G - Gd)) <= 1e-9 * np.max(np.abs(Gd))


@needs_numba
def test_undamped_mode_falls_back_to_the_states():
    """|e| = 1 makes 1 - e conj(e) = 0: the batch forms that set's states instead, the other set goes by
    the Stein identity, and both agree with single solves."""
    u = np.sin(np.arange(3000) * 1e-3 * 7.0)[:, None]
    systems = [_one_dof(1.0, 0.0, 400.0), _one_dof(1.0, 2.0, 400.0)]
    assert [lti_gram.stein_ready(s) for s in lti.solvers_batch(systems, 1e-3)] == [False, True]
    got = lti.rms_batch(systems, u, 1e-3)[:, :, 0]
    want = np.array([[_rms(o) for o in lti.solve(*s, u, 1e-3)] for s in systems])
    np.testing.assert_allclose(got, want, rtol=1e-10)
