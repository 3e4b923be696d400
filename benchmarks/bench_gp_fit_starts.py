"""How often the BO surrogate's one-start hyperparameter fit (toolkit/optimize/gp.py, L-BFGS-B at FIT_OPTIONS)
ends below scikit-learn's (scipy's default tolerances) on a two-optimum likelihood, and what restarts change.

Data: y = sin(F u0) + 0.3 N(0, 1) at 25 uniform points of the unit square, noise fitted (``noise="gaussian"``);
its likelihood has an all-noise optimum near cook_estimator's start and a better one at length scale ~1/F.
Printed per F: the fits more than 1 nat of log likelihood below scikit-optimize's GP with the same starts,
with one start and with 4 restarts (the same RandomState draws). ``python benchmarks/bench_gp_fit_starts.py``
(about a minute).
"""

from __future__ import annotations

import os
import sys
import warnings

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:0] = [ROOT, os.path.join(ROOT, "tests", "toolkit")]

from skopt_reference import log_marginal_likelihood, skopt_gp  # noqa: E402

from toolkit.optimize import gp  # noqa: E402

SEEDS = 20


def _lml(hyper, U, y) -> float:
    theta = np.log([hyper.amplitude, *hyper.length_scales, hyper.noise_level])
    return log_marginal_likelihood(theta, U, (y - y.mean()) / y.std(), None)[0]


def main() -> None:
    print(f"{'F':>4} {'restarts':>8} {'ours > 1 nat below skopt':>26} {'mean gap (nat)':>15}")
    for freq in (3.0, 15.0):
        for restarts in (0, 4):
            gaps = []
            for seed in range(SEEDS):
                rng = np.random.default_rng(seed)
                U = rng.random((25, 2))
                y = np.sin(freq * U[:, 0]) + 0.3 * rng.normal(size=25)
                ours = gp.fit_hyper(U, y, "gaussian", restarts=restarts, seed=seed)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    ref = skopt_gp(2, "gaussian", restarts=restarts, seed=seed, fit=True).fit(U, y)
                gaps.append(ref.log_marginal_likelihood_value_ - _lml(ours, U, y))
            gaps = np.array(gaps)
            print(f"{freq:4g} {restarts:8d} {f'{int((gaps > 1).sum())} of {SEEDS}':>26} {gaps.mean():15.3g}")


if __name__ == "__main__":
    main()
