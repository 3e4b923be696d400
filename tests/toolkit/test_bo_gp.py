"""The BO surrogate (toolkit/optimize/gp.py) and acquisition (proposals._acquisition) against scikit-optimize's
own GaussianProcessRegressor and skopt.acquisition: two implementations of one model, compared number by
number (likelihood, gradient, fitted hyperparameters, posterior, EI / PI / LCB)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.optimize import approx_fprime
from skopt_reference import log_marginal_likelihood, sklearn_kernel, skopt_gp

from toolkit.optimize import gp, proposals


def _data(n: int, d: int, seed: int, noisy: bool):
    rng = np.random.default_rng(seed)
    U = rng.random((n, d))
    y = np.sin(3 * U[:, 0]) + U[:, 1] ** 2 + (0.1 * rng.normal(size=n) if noisy else 0.0)
    return U, y


def _skopt_fit(U, y, noise):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return skopt_gp(U.shape[1], noise, fit=True).fit(U, y)


@pytest.mark.parametrize("noise", [1e-10, "gaussian"])
def test_likelihood_and_gradient_equal_scikit_learns(noise):
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

    U, y = _data(20, 3, 0, noise == "gaussian")
    yn = (y - y.mean()) / y.std()
    fixed = None if noise == "gaussian" else noise
    white = WhiteKernel(1.0) if fixed is None else WhiteKernel(fixed, "fixed")
    kernel = ConstantKernel(1.0) * Matern(length_scale=np.ones(3), nu=2.5) + white  # theta: our order
    ref_gp = GaussianProcessRegressor(kernel, alpha=gp.JITTER, normalize_y=True, optimizer=None).fit(U, y)
    theta = np.log([2.0, 0.3, 0.7, 1.9] + ([0.05] if fixed is None else []))
    lml, grad = log_marginal_likelihood(theta, U, yn, fixed)
    ref, ref_grad = ref_gp.log_marginal_likelihood(theta, eval_gradient=True)
    assert lml == pytest.approx(ref, rel=1e-10)
    np.testing.assert_allclose(grad, ref_grad, rtol=1e-8, atol=1e-10)
    fd = approx_fprime(theta, lambda t: log_marginal_likelihood(t, U, yn, fixed)[0], 1e-7)
    np.testing.assert_allclose(grad, fd, rtol=1e-4, atol=1e-5)  # and the likelihood's own derivative


@pytest.mark.parametrize("noise,seed", [(1e-10, 1), ("gaussian", 2), (1e-10, 3)])
def test_fitted_hyperparameters_and_posterior_equal_scikit_optimizes(noise, seed):
    U, y = _data(25, 4, seed, noise == "gaussian")
    sk = _skopt_fit(U, y, noise)
    hyper = gp.fit_hyper(U, y, noise)
    k = sk.kernel_.k1
    np.testing.assert_allclose(hyper.amplitude, k.k1.constant_value, rtol=0.02)
    np.testing.assert_allclose(hyper.length_scales, k.k2.length_scale, rtol=0.02)
    if noise == "gaussian":
        assert hyper.noise_level == pytest.approx(sk.noise_, rel=0.05)
    # the same posterior at the same hyperparameters, to rounding
    X = np.random.default_rng(seed + 10).random((50, 4))
    ref = skopt_gp(4, noise, kernel=sklearn_kernel(hyper, noise)).fit(U, y)
    mean, std = gp.GaussianProcess(hyper, U, y).predict(X, return_std=True)
    ref_mean, ref_std = ref.predict(X, return_std=True)
    np.testing.assert_allclose(mean, ref_mean, rtol=0, atol=1e-10 * np.ptp(y))
    # the variance amp - k K^-1 k cancels where K is nearly singular (noise 1e-10): |L^-1 k|^2 here and
    # k^T K^-1 k in scikit-optimize agree to ~1e-6 of the data's range there, to rounding elsewhere
    np.testing.assert_allclose(std, ref_std, rtol=0, atol=(1e-5 if noise != "gaussian" else 1e-9) * np.ptp(y))
    assert std.min() > 0  # away from the data the posterior is uncertain: the comparison is not of zeros
    # a training point is predicted (nearly) exactly when the noise is negligible
    if noise != "gaussian":
        m0, s0 = gp.GaussianProcess(hyper, U, y).predict(U[:3], return_std=True)
        np.testing.assert_allclose(m0, y[:3], atol=1e-6 * np.ptp(y))
        assert s0.max() < 1e-3 * np.ptp(y)


@pytest.mark.parametrize("acq", ["EI", "PI", "LCB"])
def test_acquisition_equals_skopts(acq):
    from skopt.acquisition import gaussian_ei, gaussian_lcb, gaussian_pi

    U, y = _data(15, 2, 4, False)
    hyper = gp.fit_hyper(U, y, 1e-10)
    model = gp.GaussianProcess(hyper, U, y)
    X = np.vstack([np.random.default_rng(5).random((200, 2)), U[:2]])  # U[:2]: std ~ 0 there
    ours = proposals._acquisition(X, model, float(y.min()), acq)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = {
            "EI": lambda: -gaussian_ei(X, model, float(y.min()), xi=proposals.XI),
            "PI": lambda: -gaussian_pi(X, model, float(y.min()), xi=proposals.XI),
            "LCB": lambda: gaussian_lcb(X, model, kappa=proposals.KAPPA),
        }[acq]()
    np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=1e-15)
    assert np.ptp(ours) > 0


@pytest.mark.parametrize("acq", ["EI", "PI", "LCB"])
def test_the_polish_gradient_equals_skopts_and_finite_differences(acq):
    from skopt.acquisition import gaussian_acquisition_1D

    U, y = _data(15, 3, 6, False)
    hyper = gp.fit_hyper(U, y, 1e-10)
    ours = gp.GaussianProcess(hyper, U, y)
    ref = skopt_gp(3, 1e-10, kernel=sklearn_kernel(hyper, 1e-10)).fit(U, y)
    y_opt = float(y.min())
    for x in np.random.default_rng(7).random((5, 3)):
        v, g = proposals.acquisition_and_gradient(x, ours, y_opt, acq)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rv, rg = gaussian_acquisition_1D(
                x, ref, y_opt, acq, {"xi": proposals.XI, "kappa": proposals.KAPPA}
            )
        # to the conditioning of K at noise 1e-10 (the std's two formulas, above)
        assert v == pytest.approx(float(np.ravel(rv)[0]), rel=1e-6, abs=1e-12)
        np.testing.assert_allclose(g, np.ravel(rg), rtol=1e-4, atol=1e-8)
        fd = approx_fprime(x, lambda z: proposals.acquisition_and_gradient(z, ours, y_opt, acq)[0], 1e-7)
        np.testing.assert_allclose(g, fd, rtol=1e-3, atol=1e-7 * max(1.0, abs(v)))


def _two_scales(seed: int):
    """y = sin(15 u0) + noise at 25 points: its likelihood (noise fitted) has a smooth, all-noise optimum
    near cook_estimator's start and a better one at length scale ~0.1 in u0."""
    rng = np.random.default_rng(seed)
    U = rng.random((25, 2))
    return U, np.sin(15 * U[:, 0]) + 0.3 * rng.normal(size=25)


def _lml_of(hyper, U, y):
    theta = np.log([hyper.amplitude, *hyper.length_scales, hyper.noise_level])
    return log_marginal_likelihood(theta, U, (y - y.mean()) / y.std(), None)[0]


@pytest.mark.parametrize("seed", [1, 4])
def test_restarts_reach_scikit_learns_optimum_from_its_starts(seed):
    """``restarts`` more starts drawn as scikit-learn's ``n_restarts_optimizer`` draws them (the same
    RandomState): where the one start stays in the all-noise optimum, both reach the short length scale."""
    U, y = _two_scales(seed)
    one, four = gp.fit_hyper(U, y, "gaussian"), gp.fit_hyper(U, y, "gaussian", restarts=4, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sk = skopt_gp(2, "gaussian", restarts=4, seed=seed, fit=True).fit(U, y)
    assert _lml_of(one, U, y) < sk.log_marginal_likelihood_value_ - 5  # one start: the poor optimum
    assert _lml_of(four, U, y) == pytest.approx(sk.log_marginal_likelihood_value_, abs=2e-3)
    assert four.length_scales[0] == pytest.approx(sk.kernel_.k1.k2.length_scale[0], rel=0.02)
    assert 0.05 < four.length_scales[0] < 0.15 and one.length_scales[0] > 1
    assert four.noise_level == pytest.approx(sk.noise_, rel=0.02)


def test_the_proposals_restarts_are_the_budgets_and_seeded_by_the_rows():
    """``ProposalBudget.gp_restarts`` reaches the fit (the restarts' seed a function of the rows alone)."""
    import zlib

    U, y = _two_scales(1)
    proposals._HYPERS.clear()
    got = proposals.fitted_hyper(U, y, "gaussian", 4)
    seed = zlib.crc32(np.ascontiguousarray(U).tobytes() + np.ascontiguousarray(y).tobytes()) & 0x7FFFFFFF
    assert got == gp.fit_hyper(U, y, "gaussian", restarts=4, seed=seed)
    assert got.length_scales[0] < 0.15 and proposals.fitted_hyper(U, y, "gaussian", 0).length_scales[0] > 1
    budget = proposals.ProposalBudget(gp_restarts=4, refit_every=4)
    assert proposals.window_hyper(U, y, 25, "gaussian", budget) == got
