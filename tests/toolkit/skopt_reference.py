"""The reference the BO surrogate (toolkit/optimize/gp.py) is checked against: scikit-optimize's own
``GaussianProcessRegressor`` with ``cook_estimator``'s kernel, and gp.py's likelihood as a function of the
points (the toolkit calls its private form on precomputed differences). Used by tests/toolkit/test_bo_gp.py."""

from __future__ import annotations

import numpy as np

from toolkit.optimize import gp
from toolkit.optimize.gp import GPHyper


def skopt_gp(d: int, noise, kernel=None, restarts: int = 0, seed: int = 0, fit: bool = False):
    """scikit-optimize's GP with ``cook_estimator``'s kernel (amplitude x Matern 5/2 on the unit cube,
    normalised y): its hyperparameters fitted from ``kernel`` (default ``cook_estimator``'s start) with
    ``restarts`` more starts seeded by ``seed`` when ``fit``, else held at ``kernel``."""
    from skopt.learning import GaussianProcessRegressor
    from skopt.learning.gaussian_process.kernels import ConstantKernel, Matern

    if kernel is None:
        kernel = ConstantKernel(1.0, gp.AMPLITUDE_BOUNDS) * Matern(
            length_scale=np.ones(d), length_scale_bounds=[gp.LENGTH_SCALE_BOUNDS] * d, nu=2.5
        )
    return GaussianProcessRegressor(
        kernel=kernel,
        normalize_y=True,
        noise=noise,
        optimizer="fmin_l_bfgs_b" if fit else None,
        n_restarts_optimizer=restarts,
        random_state=seed,
    )


def sklearn_kernel(hyper: GPHyper, noise):
    """The kernel of ``hyper`` as scikit-optimize's objects, held fixed (to compare the two posteriors)."""
    from skopt.learning.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

    kernel = ConstantKernel(hyper.amplitude, "fixed") * Matern(
        length_scale=np.array(hyper.length_scales), length_scale_bounds="fixed", nu=2.5
    )
    if noise == "gaussian":
        kernel = kernel + WhiteKernel(noise_level=hyper.noise_level, noise_level_bounds="fixed")
    return kernel


def log_marginal_likelihood(theta: np.ndarray, U: np.ndarray, yn: np.ndarray, fixed_noise: float | None):
    """gp.py's log p(yn | U, theta) and its gradient in theta = [log amplitude, log length scales, (log noise)]
    (R&W Alg. 2.1 and eq. 5.9); the noise is fitted (last entry of theta) when ``fixed_noise`` is None."""
    return gp._lml(theta, gp._pair_sq_diffs(U), yn, fixed_noise)
