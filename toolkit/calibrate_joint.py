"""Joint calibration of model parameters from several channels at once (vector Whittle likelihood).

Each run gives the Welch cross-spectral matrices of its channels (``toolkit.whittle_vector.MeasuredCSD``);
the model's matrix is S_r = G_r U_r(theta) + diag(n), U_r the expected Welch estimate of H S_q H^H at the
channels' points for G_q(n0) = 1 m^3 (``toolkit.plan.unit_csd``), G_r the road level of run r and n the
white-noise floor of each channel (shared by the runs that carry it). The estimator minimises
sum_r (nu_r/2) sum_k [log det S + tr(S^-1 P)] (``whittle_vector.vector_whittle_nll``, here computed with
its gradient); for fixed theta the
nuisances (log G_r, log n) are found by Fisher scoring with the analytic gradient
d/dz = (nu/2) sum_k tr(S^-1 (S - P) S^-1 dS/dz) and information (nu/2) sum_k tr(S^-1 dS_a S^-1 dS_b).
The search over theta is ``toolkit.calibrate``'s:
differential evolution on the unit cube of the ranges, then L-BFGS-B.

Intervals and identifiability are ``toolkit.calibrate``'s (``calibrate.estimate_intervals`` on this module's
profiled -log L): Wald intervals from the observed information (Hessian of the profiled -log L) times the
bin redundancy r = max(theory, residuals), the profile-likelihood interval where the quadratic fails at
the Wald ends, and ``toolkit.identifiability``'s rule against the expected Fisher information at the
estimate with the nuisances profiled out (Schur complement, ``whittle_vector.profiled_information`` --
the information the test plan predicts).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import scipy.optimize
import scipy.stats

from harvib.base.errors import HarvibError
from toolkit import plan as plan_mod
from toolkit import whittle
from toolkit.calibrate import (
    RESIDUAL_LAGS,
    CalibrationError,
    Checked,
    Estimate,
    check_ranges,
    estimate_intervals,
)
from toolkit.model import Model
from toolkit.ranges import ParameterRange
from toolkit.run_check import RunCheck
from toolkit.whittle_vector import MeasuredCSD

FD_EPS = 1e-5  # finite-difference step of the local search on the profiled -log L (unit coordinates)
NOISE_FLOOR = (
    1e-6  # lowest fitted noise PSD relative to a channel's smallest measured auto-spectrum in the band
)
MAX_SCORING_STEPS = 60  # Fisher-scoring steps of the nuisance fit (a handful from a warm start)


@dataclass(frozen=True, kw_only=True)
class ChannelFit(Checked):
    """One channel of one run against the model (diagonal of the fitted matrix); ``check`` is the verdict of
    ``toolkit.validation`` on the model simulated at the channel's point (``toolkit.calibrate_check.with_verdicts``,
    the rule ``compare`` applies to each channel), None until it is attached."""

    run: str
    channel: str
    point: str
    rms_measured_m_s2: float
    rms_model_m_s2: float
    rms_error_pct: float
    deviance_per_bin: float
    noise_rms_m_s2: float
    gq_n0_m3: float
    model_psd: np.ndarray
    check: RunCheck | None = None

    @property
    def key(self) -> str:
        return f"{self.run}/{self.channel}"

    def to_json(self) -> dict:
        """The keys of ``toolkit.calibrate.RunFit.to_json`` (the verdict, and ``validation`` when checked) plus
        run, channel, point and noise."""
        return self.with_verdict(
            {
                "run": self.run,
                "channel": self.channel,
                "point": self.point,
                "gq_n0_m3": self.gq_n0_m3,
                "rms_measured_m_s2": self.rms_measured_m_s2,
                "rms_model_m_s2": self.rms_model_m_s2,
                "rms_error_pct": self.rms_error_pct,
                "deviance_per_bin": self.deviance_per_bin,
                "noise_rms_m_s2": self.noise_rms_m_s2,
            }
        )


@dataclass(frozen=True, kw_only=True)
class JointCalibrationResult:
    """Estimates, road level per run, noise per channel, correlation, per-channel fits before/after."""

    estimates: tuple[Estimate, ...]
    road_gq: dict[str, float]
    noise_rms_m_s2: dict[str, float]
    correlation: np.ndarray
    before: tuple[ChannelFit, ...]
    after: tuple[ChannelFit, ...]
    objective: dict
    runs: tuple[MeasuredCSD, ...]
    model: Model
    updated: Model
    settings: dict = field(default_factory=dict)

    road = "per_run"

    @property
    def values(self) -> dict[str, float]:
        return {e.name: e.value for e in self.estimates}

    @property
    def spectra(self) -> tuple[MeasuredCSD, ...]:
        """The runs (``toolkit.model_update`` names their points, speed, fs and duration)."""
        return self.runs

    def curves(self) -> dict:
        """Per run and channel: ``freq_hz``, measured ``psd`` and the model's ``before``/``after`` ((m/s^2)^2/Hz)."""
        out = {}
        for run in self.runs:
            b = [f for f in self.before if f.run == run.name]
            a = [f for f in self.after if f.run == run.name]
            for j, (fb, fa) in enumerate(zip(b, a, strict=True)):
                psd = run.psd_m2_s4_hz[:, j]
                lo, hi = (run.dof * psd / scipy.stats.chi2.ppf(q, run.dof) for q in (0.975, 0.025))
                out[fb.key] = {
                    "point": run.points[j],
                    "freq_hz": run.freq_hz.tolist(),
                    "psd": psd.tolist(),
                    "lower": lo.tolist(),
                    "upper": hi.tolist(),
                    "before": fb.model_psd.tolist(),
                    "after": fa.model_psd.tolist(),
                    "used": run.used.tolist(),
                }
        return out

    def to_json(self, *, curves: bool = False) -> dict:
        names = [e.name for e in self.estimates]
        return {
            "joint": True,
            "parameters": {e.name: e.to_json() for e in self.estimates},
            "road_gq": {"mode": "per_run", "gq_n0_m3": self.road_gq},
            "noise_rms_m_s2": self.noise_rms_m_s2,
            "correlation": {"names": names, "matrix": self.correlation.tolist()},
            "before": {f.key: f.to_json() for f in self.before},
            "after": {f.key: f.to_json() for f in self.after},
            "objective": self.objective,
            "recordings": [
                {
                    "name": r.name,
                    "sha256": r.sha256,
                    "fs": r.fs,
                    "channels": list(r.channels),
                    "points": list(r.points),
                    "speed_m_s": r.speed_m_s,
                    "duration_s": r.duration_s,
                    "dof": r.dof,
                    "resolution_hz": r.resolution_hz,
                }
                for r in self.runs
            ],
            "settings": {**self.settings, "model": self.model.source_path, "model_sha256": self.model.sha256},
            **({"curves": self.curves()} if curves else {}),
        }


def noise_key(channel: str, point: str) -> str:
    return f"{channel}@{point}"


class _JointProblem:
    """Profiled -log L(u): for each u the road levels and noise floors minimise the vector Whittle nll."""

    def __init__(
        self,
        model: Model,
        runs: Sequence[MeasuredCSD],
        ranges: Sequence[ParameterRange],
        psd_model: str,
        tracks: str,
    ):
        self.model, self.runs, self.ranges = model, list(runs), list(ranges)
        self.psd_model, self.tracks = psd_model, tracks
        keys = [noise_key(c, p) for r in self.runs for c, p in zip(r.channels, r.points, strict=True)]
        self.noise_keys = list(dict.fromkeys(keys))
        self.noise_index = [
            tuple(self.noise_keys.index(noise_key(c, p)) for c, p in zip(r.channels, r.points, strict=True))
            for r in self.runs
        ]
        self.P = [r.csd_m2_s4_hz[r.used] for r in self.runs]
        self.evaluations = 0
        diag = [np.real(np.einsum("fcc->fc", P)) for P in self.P]
        self.z_start = None
        # the lowest noise level fitted: NOISE_FLOOR x the channel's smallest auto-spectrum in the band (below it
        # the likelihood is flat in log n, and Fisher scoring from there cannot find its way back up)
        low = [
            min(
                float(np.min(d[:, j]))
                for d, idx in zip(diag, self.noise_index, strict=True)
                for j, k in enumerate(idx)
                if k == kk
            )
            for kk in range(len(self.noise_keys))
        ]
        self.z_low = np.concatenate(
            [np.full(len(self.runs), -np.inf), np.log(np.maximum(NOISE_FLOOR * np.array(low), 1e-300))]
        )
        self.noise_floor0 = np.array(
            [
                np.median(
                    [
                        np.median(d[:, j])
                        for d, idx in zip(diag, self.noise_index, strict=True)
                        for j, k in enumerate(idx)
                        if k == kk
                    ]
                )
                for kk in range(len(self.noise_keys))
            ]
        )

    def model_at(self, u) -> Model:
        return self.model.with_params(
            {r.name: float(r.from_unit(x)) for r, x in zip(self.ranges, u, strict=True)}
        )

    def unit(self, model: Model) -> list[np.ndarray]:
        cache: dict[tuple, np.ndarray] = {}
        out = []
        for r in self.runs:
            key = (r.points, r.fs, r.speed_m_s, r.freq_hz[0], r.freq_hz.size, r.nperseg)
            if key not in cache:
                cache[key] = plan_mod.unit_csd(
                    model,
                    r.points,
                    r,
                    speed_m_s=r.speed_m_s,
                    fs=r.fs if self.psd_model == "sampled" else None,
                    tracks=self.tracks,
                )
            out.append(cache[key])
        return out

    def _split(self, z):
        R = len(self.runs)
        return np.exp(z[:R]), np.exp(z[R:])

    def _nll_grad(self, z, U, with_information: bool = False):
        """(-log L, its gradient in z = [log G_r, log n_k][, the Fisher information of z])."""
        gains, noise = self._split(z)
        total, grad = 0.0, np.zeros_like(z)
        info = np.zeros((z.size, z.size))
        R = len(self.runs)
        for r, (run, P, Ur, idx) in enumerate(zip(self.runs, self.P, U, self.noise_index, strict=True)):
            n = noise[list(idx)]
            gUm = gains[r] * Ur[run.used]
            S = gUm + np.eye(len(idx))[None] * n[None, None, :]
            sign, logdet = np.linalg.slogdet(S)
            if np.any(sign.real <= 0):
                return 1e300, grad, info
            Sinv = np.linalg.inv(S)
            SP = Sinv @ P
            total += 0.5 * run.dof * float(np.sum(logdet) + np.real(np.einsum("fcc->", SP)))
            W = Sinv - SP @ Sinv
            grad[r] += 0.5 * run.dof * float(np.real(np.einsum("fij,fji->", W, gUm)))
            wdiag = np.real(np.einsum("fcc->c", W))
            cols = [r] + [R + k for k in idx]
            for j, k in enumerate(idx):
                grad[R + k] += 0.5 * run.dof * wdiag[j] * n[j]
            if with_information:
                A = [Sinv @ gUm] + [
                    Sinv[:, :, [j]] * n[j] for j in range(len(idx))
                ]  # S^-1 dS (dS_j = n_j e_j e_j^T)
                for a in range(len(A)):
                    for b in range(a, len(A)):
                        if a and b:  # tr(S^-1 e_a e_a^T S^-1 e_b e_b^T) n_a n_b = |Sinv_ab|^2 n_a n_b
                            v = np.sum(np.abs(Sinv[:, a - 1, b - 1]) ** 2) * n[a - 1] * n[b - 1]
                        elif a == 0 and b == 0:
                            v = np.real(np.einsum("fij,fji->", A[0], A[0]))
                        else:  # tr(S^-1 gU S^-1 e_j e_j^T) n_j = (S^-1 gU S^-1)_jj n_j
                            v = (
                                np.real(np.einsum("fij,fji->", A[0][:, b - 1 : b, :], Sinv[:, :, b - 1 : b]))
                                * n[b - 1]
                            )
                        info[cols[a], cols[b]] += 0.5 * run.dof * float(v)
                        if a != b:
                            info[cols[b], cols[a]] += 0.5 * run.dof * float(v)
        return total, grad, info

    def start(self, U) -> np.ndarray:
        g0 = [
            max(
                float(
                    np.mean(
                        [
                            whittle.profiled_gain(
                                np.real(P[:, c, c]), np.real(Ur[run.used][:, c, c]), run.dof
                            )
                            for c in range(P.shape[1])
                        ]
                    )
                ),
                1e-30,
            )
            for run, P, Ur in zip(self.runs, self.P, U, strict=True)
        ]
        return np.concatenate([np.log(g0), np.log(np.maximum(1e-2 * self.noise_floor0, 1e-30))])

    def nuisances(self, U) -> tuple[float, np.ndarray]:
        """min over z of -log L by Fisher scoring, from the previous solution and from the per-channel profiled gains
        with a low noise floor, the better of the two: the likelihood in a channel's log noise level can have a
        second, spurious minimum at the floor (a flat direction where noise is far below the signal), which a warm
        start alone would not leave."""
        base = self.start(U)
        best = self._scoring(base, U)
        if self.z_start is not None:
            warm = self._scoring(self.z_start.copy(), U)
            best = warm if warm[0] <= best[0] else best
        self.z_start = best[1]
        return best

    def _scoring(self, z, U) -> tuple[float, np.ndarray]:
        """Fisher scoring (Newton with the expected information, step halving, noise kept above its floor) from z."""
        z = np.maximum(z, self.z_low)
        val, grad, info = self._nll_grad(z, U, True)
        if val >= 1e300:
            return float(val), z
        for _ in range(MAX_SCORING_STEPS):
            step = -np.linalg.solve(info + np.diag(1e-9 * np.diag(info) + 1e-300), grad)  # scale-free damping
            step = np.clip(step, -3.0, 3.0)
            t = 1.0
            while t > 1e-4:
                trial = np.maximum(z + t * step, self.z_low)
                new = self._nll_grad(trial, U, True)
                if new[0] <= val:
                    break
                t *= 0.5
            else:
                break
            moved = np.max(np.abs(trial - z))
            z = trial
            improved = val - new[0]
            val, grad, info = new
            if improved < 1e-12 * max(1.0, abs(val)) and moved < 1e-7:
                break
        return float(val), z

    def nll(self, u) -> float:
        self.evaluations += 1
        try:
            U = self.unit(self.model_at(u))
        except (HarvibError, np.linalg.LinAlgError):
            return 1e300
        val, z = self.nuisances(U)
        return val

    def fits(self, model: Model) -> tuple[tuple[ChannelFit, ...], np.ndarray]:
        U = self.unit(model)
        _, z = self.nuisances(U)
        gains, noise = self._split(z)
        out = []
        for r, (run, Ur, idx) in enumerate(zip(self.runs, U, self.noise_index, strict=True)):
            for j, k in enumerate(idx):
                S = gains[r] * np.real(Ur[:, j, j]) + noise[k]
                Pm = run.psd_m2_s4_hz[:, j]
                ms_meas, ms_mod = float(np.sum(Pm) * run.resolution_hz), float(np.sum(S) * run.resolution_hz)
                out.append(
                    ChannelFit(
                        run=run.name,
                        channel=run.channels[j],
                        point=run.points[j],
                        rms_measured_m_s2=math.sqrt(ms_meas),
                        rms_model_m_s2=math.sqrt(ms_mod),
                        rms_error_pct=100 * (math.sqrt(ms_mod / ms_meas) - 1),
                        deviance_per_bin=whittle.whittle_deviance(Pm[run.used], S[run.used], run.dof)
                        / run.used.sum(),
                        noise_rms_m_s2=math.sqrt(noise[k] * run.fs / 2),
                        gq_n0_m3=float(gains[r]),
                        model_psd=S,
                    )
                )
        return tuple(out), z


def calibrate_joint(
    model: Model,
    runs: Sequence[MeasuredCSD],
    ranges: Sequence[ParameterRange],
    *,
    psd_model: str = "sampled",
    tracks: str = "same",
    seed: int = 0,
    popsize: int = 6,
    maxiter: int = 15,
    progress: Callable[[str], None] | None = None,
    accept_bound: bool = False,
) -> JointCalibrationResult:
    """Fit ``ranges`` of ``model`` to every channel of ``runs`` jointly (module docstring); ``accept_bound`` as
    ``toolkit.calibrate.calibrate``."""
    check_ranges(model, ranges)
    if psd_model not in ("sampled", "continuous"):
        raise CalibrationError(f"psd_model {psd_model!r}: expected sampled or continuous")
    if not runs:
        raise CalibrationError("runs: expected at least one measured cross-spectral matrix")
    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    prob = _JointProblem(model, runs, ranges, psd_model, tracks)
    p = len(ranges)
    n_ch = sum(len(r.channels) for r in runs)
    say(f"global search (differential evolution, {p} parameters, {len(runs)} runs, {n_ch} channels)")
    de = scipy.optimize.differential_evolution(
        prob.nll,
        [(0.0, 1.0)] * p,
        seed=seed,
        popsize=popsize,
        maxiter=maxiter,
        tol=1e-7,
        init="sobol",
        polish=False,
    )
    loc = scipy.optimize.minimize(
        prob.nll,
        de.x,
        method="L-BFGS-B",
        bounds=[(0.0, 1.0)] * p,
        options={"ftol": 1e-12, "gtol": 1e-6, "eps": FD_EPS},
    )
    u_hat = loc.x if loc.fun <= de.fun else de.x
    nll_hat = min(loc.fun, de.fun)
    say("intervals (road level and sensor noise profiled out; profile likelihood where not quadratic)")
    m_hat = prob.model_at(u_hat)
    after_fits, z = prob.fits(m_hat)
    gains, noise = prob._split(z)
    blocks = []
    for r, (run, idx) in enumerate(zip(runs, prob.noise_index, strict=True)):
        U, dU = plan_mod.unit_csd_derivatives(
            model,
            run.points,
            ranges,
            u_hat,
            run,
            speed_m_s=run.speed_m_s,
            fs=run.fs if psd_model == "sampled" else None,
            tracks=tracks,
        )
        blocks.append(
            plan_mod.RunBlock(
                U=U,
                dU=dU,
                gain=gains[r],
                noise_psd=noise[list(idx)],
                noise_index=idx,
                dof=run.dof,
                mask=run.used,
            )
        )
    _, info_u = plan_mod.profiled_information(blocks, len(prob.noise_keys))
    r_theory = float(
        np.mean([whittle.bin_redundancy(s.window, s.nperseg, s.step, s.n_segments) for s in runs])
    )
    ratios = []
    for run in runs:
        for j, f in enumerate(f for f in after_fits if f.run == run.name):
            ratios.append(run.psd_m2_s4_hz[run.used, j] / f.model_psd[run.used])
    r_resid = float(np.mean([whittle.residual_redundancy(x, RESIDUAL_LAGS) for x in ratios]))
    red = max(r_theory, r_resid)
    estimates, corr = estimate_intervals(
        prob, model, ranges, u_hat, nll_hat, red, info_u, accept_bound=accept_bound, say=say
    )
    updated = model.with_params({e.name: e.value for e in estimates if e.applied})
    before_fits, _ = prob.fits(model)
    after_fits, z_after = prob.fits(updated)
    g_after, n_after = prob._split(z_after)
    fs0 = runs[0].fs
    objective = {
        "estimator": "vector Whittle likelihood of Welch cross-spectral matrices (complex Wishart; Whittle 1953)",
        "neg_log_likelihood": float(nll_hat),
        "n_bins": int(sum(r.used.sum() for r in runs)),
        "channels": n_ch,
        "bin_redundancy": red,
        "bin_redundancy_theory": r_theory,
        "bin_redundancy_residuals": r_resid,
        "covariance": "r H^-1 (observed information of the profiled -log L; identifiability also against the "
        "expected information, nuisances profiled by the Schur complement)",
        "evaluations": prob.evaluations,
        "elapsed_s": time.perf_counter() - t0,
        "global": "scipy.optimize.differential_evolution",
        "local": "scipy.optimize.minimize L-BFGS-B",
        "deviance_per_bin_before": float(np.mean([f.deviance_per_bin for f in before_fits])),
        "deviance_per_bin_after": float(np.mean([f.deviance_per_bin for f in after_fits])),
    }
    say(f"done in {objective['elapsed_s']:.1f} s, {prob.evaluations} evaluations")
    return JointCalibrationResult(
        estimates=tuple(estimates),
        road_gq={r.name: float(g) for r, g in zip(runs, g_after, strict=True)},
        noise_rms_m_s2={
            k: float(math.sqrt(n * fs0 / 2)) for k, n in zip(prob.noise_keys, n_after, strict=True)
        },
        correlation=corr,
        before=before_fits,
        after=after_fits,
        objective=objective,
        runs=tuple(runs),
        model=model,
        updated=updated,
        settings={
            "psd_model": psd_model,
            "tracks": tracks,
            "seed": seed,
            "road": "per_run",
            "accept_bound": accept_bound,
            "band_hz": [float(min(r.freq_hz[0] for r in runs)), float(max(r.freq_hz[-1] for r in runs))],
        },
    )
