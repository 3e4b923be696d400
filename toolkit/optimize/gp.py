"""The BO surrogate: a Gaussian process with scikit-optimize's kernel, fitted without scikit-learn's overhead.

The model is the one of ``skopt.utils.cook_estimator("GP")`` on the unit cube (amplitude x Matern 5/2 with one
length scale per parameter, normalised y, a fixed noise level or, for ``noise="gaussian"``, a fitted white
term that is dropped for prediction, as ``skopt.learning.GaussianProcessRegressor`` does). The log marginal
likelihood and its gradient are Rasmussen & Williams (2006) Alg. 2.1 and eq. 5.9, maximised by L-BFGS-B in
log space from cook_estimator's start (and any restarts), as scikit-learn does, with a coarser stopping rule
(:data:`FIT_OPTIONS`). The same numbers, many times cheaper at 30 rows: scikit-learn clones and validates its
kernel objects on every evaluation, 60 % of a 30-call optimisation (issue 28).
``tests/toolkit/test_bo_gp.py`` checks likelihood, gradient, fit (with restarts too) and prediction against
scikit-optimize's GP (its scikit-learn objects are in ``tests/toolkit/skopt_reference.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dpotrf, dpotri, dpotrs, dtrtri
from scipy.optimize import minimize

# cook_estimator's start and bounds (ConstantKernel(1.0, (0.01, 1000.0)) * Matern(1.0, (0.01, 100))), and
# scikit-learn's WhiteKernel defaults (1.0, (1e-5, 1e5)) for the fitted noise
AMPLITUDE_BOUNDS = (0.01, 1000.0)
LENGTH_SCALE_BOUNDS = (0.01, 100.0)
WHITE_NOISE_BOUNDS = (1e-5, 1e5)
JITTER = 1e-10  # scikit-optimize's GaussianProcessRegressor alpha, added to the diagonal
SQRT5 = np.sqrt(5.0)
# L-BFGS-B's stopping rule for the fit: scipy's defaults (ftol 2.2e-9, gtol 1e-5, scikit-learn's) spend
# 40-80 % of 50-80 evaluations polishing the last 1e-5 of the log likelihood; these stop after 14-21 with the
# likelihood within 1e-4 and the hyperparameters within 0.5 % (the paper problem's six fits of a 30-call run)
FIT_OPTIONS = {"ftol": 1e-5, "gtol": 1e-3}


@dataclass(frozen=True)
class GPHyper:
    """Hyperparameters on the unit cube, for normalised y: ``amplitude`` x Matern 5/2 (``length_scales``),
    plus ``noise_level`` on the training covariance's diagonal (not in predictions)."""

    amplitude: float
    length_scales: tuple[float, ...]
    noise_level: float


def _matern(r: np.ndarray) -> np.ndarray:
    return (1.0 + SQRT5 * r + 5.0 / 3.0 * r * r) * np.exp(-SQRT5 * r)


def matern52(A: np.ndarray, B: np.ndarray, length_scales: np.ndarray) -> np.ndarray:
    """Matern 5/2 correlation (1 + sqrt5 r + 5 r^2 / 3) exp(-sqrt5 r), r the scaled distance (R&W eq. 4.17),
    r^2 = |a|^2 + |b|^2 - 2 a.b of the scaled points (one matrix product; clipped at 0 against rounding)."""
    a, b = A / length_scales, B / length_scales
    r2 = (a * a).sum(axis=1)[:, None] + (b * b).sum(axis=1)[None, :] - 2.0 * (a @ b.T)
    return _matern(np.sqrt(np.maximum(r2, 0.0)))


def _normalise(y: np.ndarray) -> tuple[np.ndarray, float, float]:
    mean, std = float(np.mean(y)), float(np.std(y))
    std = std if std != 0.0 else 1.0  # scikit-learn's _handle_zeros_in_scale
    return (y - mean) / std, mean, std


def _pair_sq_diffs(U: np.ndarray) -> np.ndarray:
    """(n * n, d) squared coordinate differences of every pair of rows: fixed while the hyperparameters move."""
    return ((U[:, None, :] - U[None, :, :]) ** 2).reshape(-1, U.shape[1])


def _lml(theta: np.ndarray, sq: np.ndarray, yn: np.ndarray, fixed_noise: float | None):
    n, d = len(yn), sq.shape[1]
    amp, inv_ls2 = np.exp(theta[0]), np.exp(-2.0 * theta[1 : 1 + d])
    noise = np.exp(theta[1 + d]) if fixed_noise is None else fixed_noise
    r = np.sqrt(sq @ inv_ls2).reshape(n, n)
    e = np.exp(-SQRT5 * r)
    M = (1.0 + SQRT5 * r + 5.0 / 3.0 * r * r) * e
    K = amp * M
    K.flat[:: n + 1] += noise + JITTER  # the diagonal (a strided view: no index arrays)
    L, info = dpotrf(K, lower=1, clean=1)  # LAPACK directly: scipy.linalg's wrappers cost more than n = 30
    if info != 0:
        return -np.inf, np.zeros_like(theta)
    alpha = dpotrs(L, yn, lower=1)[0]
    lml = -0.5 * yn @ alpha - np.log(np.diag(L)).sum() - n / 2 * np.log(2 * np.pi)
    K_inv = dpotri(L, lower=1)[0]  # its lower triangle; the upper is still clean=1's zeros
    K_inv += K_inv.T
    K_inv.flat[:: n + 1] *= 0.5
    W = np.outer(alpha, alpha) - K_inv
    grad = np.empty(len(theta))
    grad[0] = 0.5 * np.sum(W * K) - 0.5 * (noise + JITTER) * np.trace(W)  # dK/d log amplitude = amp M
    # dK/d log l_i = amp (5/3) (1 + sqrt5 r) exp(-sqrt5 r) (x_i - x'_i)^2 / l_i^2 (Matern 5/2)
    WdM = (W * (amp * 5.0 / 3.0 * (1.0 + SQRT5 * r) * e)).ravel()
    grad[1 : 1 + d] = 0.5 * (WdM @ sq) * inv_ls2
    if fixed_noise is None:
        grad[1 + d] = 0.5 * noise * np.trace(W)
    return float(lml), grad


def fit_hyper(U: np.ndarray, y: np.ndarray, noise, restarts: int = 0, seed: int = 0) -> GPHyper:
    """Maximum-likelihood hyperparameters on (U, y): L-BFGS-B in log space within the bounds from
    cook_estimator's start (amplitude 1, length scales 1, white noise 1 when ``noise == "gaussian"``) and from
    ``restarts`` more starts drawn log-uniform within the bounds by ``np.random.RandomState(seed)``, the largest
    likelihood kept: scikit-learn's ``n_restarts_optimizer`` with ``random_state=seed``, the same starts."""
    U, (yn, _, _) = np.asarray(U, dtype=float), _normalise(np.asarray(y, dtype=float))
    d = U.shape[1]
    fixed = None if noise == "gaussian" else float(noise or 0.0)
    bounds = [AMPLITUDE_BOUNDS] + [LENGTH_SCALE_BOUNDS] * d + ([WHITE_NOISE_BOUNDS] if fixed is None else [])
    log_bounds = np.log(np.array(bounds))
    rng = np.random.RandomState(seed)
    starts = [np.zeros(len(bounds))] + [
        rng.uniform(log_bounds[:, 0], log_bounds[:, 1]) for _ in range(restarts)
    ]

    sq = _pair_sq_diffs(U)

    def objective(theta):
        lml, grad = _lml(theta, sq, yn, fixed)
        return -lml, -grad

    fits = [
        minimize(objective, t0, method="L-BFGS-B", jac=True, bounds=log_bounds, options=FIT_OPTIONS)
        for t0 in starts
    ]
    theta = min(fits, key=lambda r: r.fun).x  # the first of equals, as scikit-learn's argmin
    noise_level = float(np.exp(theta[1 + d])) if fixed is None else fixed
    return GPHyper(float(np.exp(theta[0])), tuple(float(v) for v in np.exp(theta[1 : 1 + d])), noise_level)


class GaussianProcess:
    """The posterior at fixed hyperparameters: ``predict(X, return_std=True)`` as scikit-optimize's GP gives it
    (R&W Alg. 2.1 lines 4-6, the white term left out of the prediction), for ``skopt.acquisition``."""

    def __init__(self, hyper: GPHyper, U: np.ndarray, y: np.ndarray):
        self.hyper = hyper
        self.U = np.asarray(U, dtype=float)
        yn, self.y_mean, self.y_std = _normalise(np.asarray(y, dtype=float))
        self._ls = np.asarray(hyper.length_scales)
        # the training covariance from the coordinate differences themselves: exact where points are close
        # (its conditioning decides the posterior's variance), the candidates' by matrix product (predict)
        n = len(self.U)
        K = hyper.amplitude * _matern(np.sqrt(_pair_sq_diffs(self.U) @ self._ls**-2.0).reshape(n, n))
        K.flat[:: n + 1] += hyper.noise_level + JITTER
        L, info = dpotrf(K, lower=1, clean=1)
        if info != 0:
            raise np.linalg.LinAlgError(
                f"the GP's covariance is not positive definite (LAPACK dpotrf info {info})"
            )
        self.alpha = dpotrs(L, yn, lower=1)[0]
        self._L_inv = dtrtri(L, lower=1)[0]

    def predict(self, X: np.ndarray, return_std: bool = False):
        K_trans = self.hyper.amplitude * matern52(np.asarray(X, dtype=float), self.U, self._ls)
        mean = self.y_std * (K_trans @ self.alpha) + self.y_mean
        if not return_std:
            return mean
        V = K_trans @ self._L_inv.T  # k*^T K^-1 k* = |L^-1 k*|^2
        var = np.maximum(self.hyper.amplitude - np.einsum("ij,ij->i", V, V), 0.0)
        return mean, np.sqrt(var) * self.y_std

    def predict_with_gradient(self, x: np.ndarray) -> tuple[float, float, np.ndarray, np.ndarray]:
        """Mean, standard deviation and their gradients in x at one point: dk/dx_i = -amp (5/3)(1 + sqrt5 r)
        exp(-sqrt5 r) (x_i - x'_i) / l_i^2 (Matern 5/2), d mean = y_std dk^T alpha, d std = -k^T K^-1 dk / std
        (zero where std is zero, as scikit-optimize)."""
        x = np.asarray(x, dtype=float).reshape(1, -1)
        diff = (x - self.U) / self._ls**2  # (n, d)
        r = np.sqrt((((x - self.U) / self._ls) ** 2).sum(axis=1))
        e = np.exp(-SQRT5 * r)
        k = self.hyper.amplitude * (1.0 + SQRT5 * r + 5.0 / 3.0 * r * r) * e
        dk = -(self.hyper.amplitude * 5.0 / 3.0 * (1.0 + SQRT5 * r) * e)[:, None] * diff  # (n, d)
        mean = float(self.y_std * (k @ self.alpha) + self.y_mean)
        mean_grad = self.y_std * (dk.T @ self.alpha)
        v = self._L_inv @ k
        std_n = float(np.sqrt(max(self.hyper.amplitude - v @ v, 0.0)))
        if std_n == 0.0:
            return mean, 0.0, mean_grad, np.zeros_like(mean_grad)
        std_grad = -(self._L_inv.T @ v) @ dk / std_n * self.y_std
        return mean, std_n * self.y_std, mean_grad, std_grad
