"""Model updating: fit stiffness/damping parameters to measured acceleration spectra.

The road under a measured run is unknown, so the fit works on spectra (issue 14): each
recording's Welch PSD at its point (``toolkit.whittle.MeasuredSpectrum``) against the model's
exact PSD there (``toolkit.response.road_psd`` x the ISO 8608 road at the run's speed, convolved
with the Welch spectral window). The estimator is the Whittle likelihood of the Welch bins
(Whittle 1953; chi^2 with the equivalent dof nu, Welch 1967). The road roughness G_q(n0) is a
nuisance parameter profiled out in closed form -- one per run by default (``road="per_run"``:
runs may cross different ground), or one shared by all runs (``road="shared"``).

Search: ``scipy.optimize.differential_evolution`` on the unit cube of the parameter ranges
(log-scaled ranges map log-uniformly), then L-BFGS-B. Intervals: 95 % Wald intervals from the
observed Fisher information H (the Hessian of -log L at the optimum, by central differences in the
unit coordinates), times the bin redundancy r: neighbouring Welch bins are correlated (tapered,
overlapping segments), which multiplies the score variance by r = 1 + 2 sum_l rho_l; r is the
larger of the window's theoretical value (``whittle.bin_redundancy``, about 2 for Hann at 50 %)
and the residuals' autocorrelation at lags <= 3 (``whittle.residual_redundancy``). The same r
scales the profile statistic 2 dlogL / r (a composite-likelihood adjustment, Varin et al. 2011);
where the profile likelihood at the Wald ends departs from the quadratic by more than 25 %, the
interval is the profile-likelihood one (2 dlogL / r = chi^2_1(0.95)), clipped to the range.
``identifiable`` is ``toolkit.identifiability``'s rule (the one of ``calibrate --joint`` and the test plan):
false when the information is singular, when the wider of this interval and the Wald interval of the
expected Fisher information at the estimate spans more than half the range or more than a factor 2, or
(``soft``) when the estimate lies within one standard error of a range bound or the profile likelihood on
``PROFILE_GRID`` points across the range has several minima. Such a parameter keeps its value in the
updated model (its estimate and interval are still reported) -- unless ``accept_bound=True``
(``harvib calibrate --accept-bound``) and a soft reason is the only one.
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
from toolkit import identifiability, response, whittle, whittle_vector
from toolkit import ranges as ranges_mod
from toolkit.excitation import RoadExcitation
from toolkit.identifiability import PROFILE_BUMP, PROFILE_GRID, count_minima
from toolkit.model import Model
from toolkit.ranges import ParameterRange
from toolkit.run_check import RunCheck
from toolkit.whittle import MeasuredSpectrum

CHI2_95 = float(scipy.stats.chi2.ppf(0.95, 1))
RESIDUAL_LAGS = 3
FD_STEP = 1e-3  # central-difference step (unit coordinates) of the expected information's derivatives


class CalibrationError(HarvibError):
    """Bad calibration input; the message names the parameter, recording or API argument."""


def parse_range(text: str) -> ParameterRange:
    """``NAME=LOW:HIGH[:log]`` -> ``toolkit.ranges.ParameterRange`` (validated there: finite, 0 <= low < high)."""
    return ranges_mod.parse_range(str(text))


def check_ranges(model: Model, ranges: Sequence[ParameterRange]) -> None:
    """Unknown, repeated or unused parameters are errors naming the parameter (the numbers of a range
    are checked when it is built, ``toolkit.ranges``: finite, 0 <= low < high, low > 0 on a log scale)."""
    if not ranges:
        raise CalibrationError("ranges: expected at least one parameter to calibrate")
    used = {v for c in model.connections for v in (c.stiffness, c.damping) if isinstance(v, str)}
    seen = set()
    for r in ranges:
        if r.name not in model.parameters:
            raise CalibrationError(
                f"parameter {r.name!r}: unknown in {model.source_path}; known: "
                f"{', '.join(sorted(model.parameters))}"
            )
        if r.name in seen:
            raise CalibrationError(f"parameter {r.name!r}: given twice")
        seen.add(r.name)
        if r.name not in used:
            raise CalibrationError(f"parameter {r.name!r}: no connection of {model.source_path} uses it")


@dataclass(frozen=True, kw_only=True)
class Estimate:
    """One fitted parameter: value, 95 % interval, how the interval was found, identifiability."""

    name: str
    value: float
    ci95: tuple[float, float]
    identifiable: bool
    initial: float
    low: float
    high: float
    log: bool
    interval_method: str  # "fisher" or "profile"
    std_unit: float  # standard deviation in the unit coordinate (range = 1)
    reason: str = ""
    applied: bool = True  # the updated model carries the estimate (False: it keeps the initial value)
    profile_minima: int = 1  # local minima of the profile likelihood on the grid
    note: str = ""  # a strong correlation (not a reason)
    std_unit_expected: float = math.nan  # sd (unit coordinate) from the expected information at the estimate

    def to_json(self) -> dict:
        return {
            "value": self.value,
            "ci95": list(self.ci95),
            "identifiable": self.identifiable,
            "initial": self.initial,
            "range": [self.low, self.high],
            "scale": "log" if self.log else "linear",
            "interval_method": self.interval_method,
            "reason": self.reason,
            "applied": self.applied,
            "profile_minima": self.profile_minima,
            "note": self.note,
            "std_unit": _finite(self.std_unit),
            "std_unit_expected": _finite(self.std_unit_expected),
        }


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


class Checked:
    """A fit that carries ``check`` (a ``RunCheck`` or None): its verdict and the verdict's JSON."""

    check: RunCheck | None

    @property
    def verdict(self) -> str:
        """``pass``/``fail`` of toolkit.validation (the rule of ``compare`` and the reports); ``not checked``
        when no time series was compared."""
        return self.check.verdict if self.check is not None else "not checked"

    def with_verdict(self, fields: dict) -> dict:
        """``fields`` after ``"verdict"`` and, when checked, before ``"validation"``: passed, failed, the fitted
        criteria, RMS error, seed and every criterion."""
        out = {"verdict": self.verdict, **fields}
        if self.check is not None:
            v = self.check.validation
            out["validation"] = {
                "passed": v.passed,
                "failed": list(v.failed),
                "fitted": [c.name for c in v.criteria if c.fitted],
                "rms_error_percent": self.check.rms_error_percent,
                "seed": self.check.seed,
                "criteria": v.to_dict()["criteria"],
            }
        return out


@dataclass(frozen=True, kw_only=True)
class RunFit(Checked):
    """A recording against the model: band RMS (model with its fitted road roughness), per-band power
    ratios and the Whittle deviance per bin; ``check`` is the verdict of ``toolkit.validation`` on a
    simulated run (``toolkit.calibrate_check.with_verdicts``), None until it is attached."""

    name: str
    gq_n0_m3: float
    rms_measured_m_s2: float
    rms_model_m_s2: float
    rms_error_pct: float
    band_ratios: dict[str, float]
    deviance_per_bin: float
    model_psd: np.ndarray
    check: RunCheck | None = None

    @property
    def key(self) -> str:
        """The fit's name in ``before``/``after`` and in ``with_verdicts``' series: the recording."""
        return self.name

    def to_json(self) -> dict:
        return self.with_verdict(
            {
                "gq_n0_m3": self.gq_n0_m3,
                "rms_measured_m_s2": self.rms_measured_m_s2,
                "rms_model_m_s2": self.rms_model_m_s2,
                "rms_error_pct": self.rms_error_pct,
                "band_power_ratio_model_over_measured": self.band_ratios,
                "deviance_per_bin": self.deviance_per_bin,
            }
        )


@dataclass(frozen=True, kw_only=True)
class CalibrationResult:
    """Estimates, nuisance roughness, correlation, before/after fits and the objective."""

    estimates: tuple[Estimate, ...]
    road: str
    road_gq: dict[str, float]
    correlation: np.ndarray
    before: tuple[RunFit, ...]
    after: tuple[RunFit, ...]
    objective: dict
    spectra: tuple[MeasuredSpectrum, ...]
    model: Model
    updated: Model
    settings: dict = field(default_factory=dict)

    @property
    def values(self) -> dict[str, float]:
        return {e.name: e.value for e in self.estimates}

    def curves(self) -> dict:
        """Per recording: ``freq_hz``, measured ``psd`` with its 95 % ``lower``/``upper`` band, and the
        expected Welch estimate of the model ``before`` and ``after`` ((m/s^2)^2/Hz), fitted bins ``used``."""
        return {
            s.name: {
                "freq_hz": s.freq_hz.tolist(),
                "psd": s.psd_m2_s4_hz.tolist(),
                "lower": s.lower_m2_s4_hz.tolist(),
                "upper": s.upper_m2_s4_hz.tolist(),
                "before": b.model_psd.tolist(),
                "after": a.model_psd.tolist(),
                "used": s.used.tolist(),
            }
            for s, b, a in zip(self.spectra, self.before, self.after, strict=True)
        }

    def to_json(self, *, curves: bool = False) -> dict:
        names = [e.name for e in self.estimates]
        return {
            "parameters": {e.name: e.to_json() for e in self.estimates},
            "road_gq": {"mode": self.road, "gq_n0_m3": self.road_gq},
            "correlation": {"names": names, "matrix": self.correlation.tolist()},
            "before": {r.name: r.to_json() for r in self.before},
            "after": {r.name: r.to_json() for r in self.after},
            "objective": self.objective,
            "recordings": [
                {
                    "name": s.name,
                    "sha256": s.sha256,
                    "fs": s.fs,
                    "point": s.point,
                    "speed_m_s": s.speed_m_s,
                    "duration_s": s.duration_s,
                    "dof": s.dof,
                    "resolution_hz": s.resolution_hz,
                }
                for s in self.spectra
            ],
            "settings": {**self.settings, "model": self.model.source_path, "model_sha256": self.model.sha256},
            **({"curves": self.curves()} if curves else {}),
        }


class _Problem:
    """-log L(u) for unit coordinates u, road roughness profiled out."""

    def __init__(
        self,
        model: Model,
        spectra: Sequence[MeasuredSpectrum],
        ranges: Sequence[ParameterRange],
        road: str,
        psd_model: str,
        tracks: str,
    ):
        self.model, self.spectra, self.ranges = model, list(spectra), list(ranges)
        self.road, self.psd_model, self.tracks = road, psd_model, tracks
        self.grids = [whittle.fine_grid(s) for s in self.spectra]
        self.evaluations = 0

    def unit_psd(self, model: Model) -> list[np.ndarray]:
        """Expected Welch estimate of each run for G_q(n0) = 1 m^3."""
        out = []
        cache: dict[tuple, np.ndarray] = {}
        for s, grid in zip(self.spectra, self.grids, strict=True):
            key = (s.point, s.fs, s.speed_m_s, grid[0], grid.size, s.nperseg)
            if key not in cache:
                road = RoadExcitation(speed_m_s=s.speed_m_s, tracks=self.tracks)
                fs = s.fs if self.psd_model == "sampled" else None
                fine = response.road_psd(model, s.point, grid, road, fs=fs, gq_n0_m3=1.0).psd_m2_s4_hz
                cache[key] = whittle.expected_welch(s, fine)
            out.append(cache[key])
        return out

    def model_at(self, u) -> Model:
        return self.model.with_params(
            {r.name: float(r.from_unit(ui)) for r, ui in zip(self.ranges, u, strict=True)}
        )

    def gains(self, unit: list[np.ndarray]) -> list[float]:
        if self.road == "shared":
            num = sum(
                s.dof * np.sum((s.psd_m2_s4_hz / m)[s.used]) for s, m in zip(self.spectra, unit, strict=True)
            )
            den = sum(s.dof * s.used.sum() for s in self.spectra)
            return [num / den] * len(unit)
        return [
            whittle.profiled_gain(s.psd_m2_s4_hz[s.used], m[s.used], s.dof)
            for s, m in zip(self.spectra, unit, strict=True)
        ]

    def nll(self, u) -> float:
        self.evaluations += 1
        try:
            unit = self.unit_psd(self.model_at(u))
        except (HarvibError, np.linalg.LinAlgError):
            return 1e300
        total = 0.0
        for s, m, g in zip(self.spectra, unit, self.gains(unit), strict=True):
            if not (g > 0 and np.all(m > 0)):
                return 1e300
            total += whittle.whittle_nll(s.psd_m2_s4_hz[s.used], g * m[s.used], s.dof)
        return total

    def log_model_bins(self, u) -> list[np.ndarray]:
        """log S (road gain profiled) at each run's fitted bins."""
        unit = self.unit_psd(self.model_at(u))
        return [np.log(g * m[s.used]) for s, m, g in zip(self.spectra, unit, self.gains(unit), strict=True)]

    def fits(self, model: Model) -> tuple[RunFit, ...]:
        unit = self.unit_psd(model)
        out = []
        for s, m, g in zip(self.spectra, unit, self.gains(unit), strict=True):
            S = g * m
            df = s.resolution_hz
            ms_meas, ms_mod = float(np.sum(s.psd_m2_s4_hz) * df), float(np.sum(S) * df)
            edges = np.geomspace(s.freq_hz[0], s.freq_hz[-1] + 1e-9, 4)
            ratios = {}
            for lo, hi in zip(edges[:-1], edges[1:], strict=True):
                sel = (s.freq_hz >= lo) & (s.freq_hz < hi)
                if sel.any():
                    ratios[f"{lo:.3g}-{hi:.3g} Hz"] = float(np.sum(S[sel]) / np.sum(s.psd_m2_s4_hz[sel]))
            out.append(
                RunFit(
                    name=s.name,
                    gq_n0_m3=g,
                    rms_measured_m_s2=math.sqrt(ms_meas),
                    rms_model_m_s2=math.sqrt(ms_mod),
                    rms_error_pct=100 * (math.sqrt(ms_mod) / math.sqrt(ms_meas) - 1),
                    band_ratios=ratios,
                    deviance_per_bin=whittle.whittle_deviance(s.psd_m2_s4_hz[s.used], S[s.used], s.dof)
                    / s.used.sum(),
                    model_psd=S,
                )
            )
        return tuple(out)


def _hessian(f: Callable, x: np.ndarray, h: float = 2e-3) -> np.ndarray:
    """Central-difference Hessian (Abramowitz & Stegun 25.3.26-27)."""
    p = x.size
    H = np.zeros((p, p))
    f0 = f(x)
    E = np.eye(p) * h
    for i in range(p):
        H[i, i] = (f(x + E[i]) - 2 * f0 + f(x - E[i])) / h**2
        for j in range(i + 1, p):
            H[i, j] = H[j, i] = (
                f(x + E[i] + E[j]) - f(x + E[i] - E[j]) - f(x - E[i] + E[j]) + f(x - E[i] - E[j])
            ) / (4 * h**2)
    return H


def _profile(problem: _Problem, i: int, ui: float, start: np.ndarray) -> tuple[float, np.ndarray]:
    """min over the other unit coordinates of -log L with coordinate i held at ``ui``."""
    others = [j for j in range(start.size) if j != i]
    if not others:
        x = start.copy()
        x[i] = ui
        return problem.nll(x), x

    def g(v):
        x = start.copy()
        x[others] = v
        x[i] = ui
        return problem.nll(x)

    res = scipy.optimize.minimize(
        g, start[others], method="L-BFGS-B", bounds=[(0.0, 1.0)] * len(others), options={"maxiter": 60}
    )
    x = start.copy()
    x[others] = res.x
    x[i] = ui
    return float(res.fun), x


def calibrate(
    model: Model,
    spectra: Sequence[MeasuredSpectrum],
    ranges: Sequence[ParameterRange],
    *,
    road: str = "per_run",
    psd_model: str = "sampled",
    tracks: str = "same",
    seed: int = 0,
    popsize: int = 8,
    maxiter: int = 40,
    progress: Callable[[str], None] | None = None,
    accept_bound: bool = False,
) -> CalibrationResult:
    """Fit ``ranges`` of ``model`` to ``spectra`` (see the module docstring for the method).

    ``accept_bound``: an estimate not identifiable only because it sits at a range bound or its
    profile has several minima is still written to the updated model (``--accept-bound``).

    ``psd_model``: ``sampled`` (the exact PSD of the simulation at each recording's fs, what
    ``toolkit.simulate`` and the validation compare) or ``continuous``.
    """
    check_ranges(model, ranges)
    if road not in ("per_run", "shared"):
        raise CalibrationError(f"road {road!r}: expected per_run or shared")
    if psd_model not in ("sampled", "continuous"):
        raise CalibrationError(f"psd_model {psd_model!r}: expected sampled or continuous")
    if not spectra:
        raise CalibrationError("spectra: expected at least one measured spectrum")
    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    problem = _Problem(model, spectra, ranges, road, psd_model, tracks)
    p = len(ranges)
    say(f"global search (differential evolution, {p} parameters, {len(spectra)} recordings)")
    de = scipy.optimize.differential_evolution(
        problem.nll,
        [(0.0, 1.0)] * p,
        seed=seed,
        popsize=popsize,
        maxiter=maxiter,
        tol=1e-7,
        init="sobol",
        polish=False,
    )
    say(f"local refinement from {de.fun:.6g} after {problem.evaluations} evaluations")
    loc = scipy.optimize.minimize(
        problem.nll, de.x, method="L-BFGS-B", bounds=[(0.0, 1.0)] * p, options={"ftol": 1e-12, "gtol": 1e-7}
    )
    u_hat = loc.x if loc.fun <= de.fun else de.x
    nll_hat = min(loc.fun, de.fun)
    r_theory = float(
        np.mean([whittle.bin_redundancy(s.window, s.nperseg, s.step, s.n_segments) for s in spectra])
    )
    resid = [
        s.psd_m2_s4_hz[s.used] / np.exp(b)
        for s, b in zip(spectra, problem.log_model_bins(u_hat), strict=True)
    ]
    r_resid = float(np.mean([whittle.residual_redundancy(x, RESIDUAL_LAGS) for x in resid]))
    r = max(r_theory, r_resid)
    say("intervals (Fisher information, profile likelihood where not quadratic)")
    estimates, corr = estimate_intervals(
        problem,
        model,
        ranges,
        u_hat,
        nll_hat,
        r,
        _expected_information(problem, u_hat),
        accept_bound=accept_bound,
        say=say,
    )
    # A parameter the data cannot pin keeps its value: a point of a flat likelihood is not an update.
    updated = model.with_params({e.name: e.value for e in estimates if e.applied})
    before, after = problem.fits(model), problem.fits(updated)
    gq = {f.name: f.gq_n0_m3 for f in after} if road == "per_run" else {"shared": after[0].gq_n0_m3}
    n_bins = int(sum(s.used.sum() for s in spectra))
    objective = {
        "estimator": "Whittle likelihood of Welch bins (chi^2 with equivalent dof; Whittle 1953, Welch 1967)",
        "neg_log_likelihood": float(nll_hat),
        "deviance_per_bin_before": float(np.mean([f.deviance_per_bin for f in before])),
        "deviance_per_bin_after": float(np.mean([f.deviance_per_bin for f in after])),
        "n_bins": n_bins,
        "bin_redundancy": r,
        "bin_redundancy_theory": r_theory,
        "bin_redundancy_residuals": r_resid,
        "covariance": "r H^-1 (observed Fisher information H, bin redundancy r)",
        "evaluations": problem.evaluations,
        "global": "scipy.optimize.differential_evolution",
        "local": "scipy.optimize.minimize L-BFGS-B",
        "elapsed_s": time.perf_counter() - t0,
    }
    say(f"done in {objective['elapsed_s']:.1f} s, {problem.evaluations} evaluations")
    return CalibrationResult(
        estimates=tuple(estimates),
        road=road,
        road_gq=gq,
        correlation=corr,
        before=before,
        after=after,
        objective=objective,
        spectra=tuple(spectra),
        model=model,
        updated=updated,
        settings={
            "road": road,
            "psd_model": psd_model,
            "tracks": tracks,
            "seed": seed,
            "accept_bound": accept_bound,
            "band_hz": [
                float(min(s.freq_hz[0] for s in spectra)),
                float(max(s.freq_hz[-1] for s in spectra)),
            ],
        },
    )


def estimate_intervals(
    problem,
    model: Model,
    ranges: Sequence[ParameterRange],
    u_hat: np.ndarray,
    nll_hat: float,
    r: float,
    info_expected: np.ndarray,
    *,
    accept_bound: bool = False,
    say: Callable[[str], None] = lambda _m: None,
) -> tuple[list[Estimate], np.ndarray]:
    """(estimates, correlation) at the optimum ``u_hat`` of ``problem.nll`` (any profiled -log L of the unit
    coordinates: this module's, ``toolkit.calibrate_joint``'s): Wald intervals from the observed information
    times ``r``, the profile-likelihood interval where the quadratic fails, and ``toolkit.identifiability``'s
    verdict against the expected information ``info_expected`` (unit coordinates, before dividing by r)."""
    p = len(ranges)
    H = _hessian(problem.nll, u_hat)
    try:
        pd_ok = bool(np.all(np.linalg.eigvalsh(H) > 0))
        Hinv = np.linalg.inv(H) if pd_ok else None
    except np.linalg.LinAlgError:
        pd_ok, Hinv = False, None
    cov = r * Hinv if pd_ok else np.full((p, p), np.nan)
    sd = np.sqrt(np.diag(cov)) if pd_ok else np.full(p, np.nan)
    corr = cov / np.outer(sd, sd) if pd_ok else np.full((p, p), np.nan)
    pd_e, _, sd_e, _, _ = whittle_vector.information_covariance(info_expected, r)
    estimates = []
    for i, rg in enumerate(ranges):
        method = "fisher"
        lo_u, hi_u = (u_hat[i] - 1.96 * sd[i], u_hat[i] + 1.96 * sd[i]) if pd_ok else (np.nan, np.nan)
        quadratic = pd_ok
        if pd_ok:  # check the quadratic at the Wald ends on the profile likelihood
            for end in (lo_u, hi_u):
                if 0.0 <= end <= 1.0:
                    start = u_hat + cov[:, i] / cov[i, i] * (end - u_hat[i])
                    val, _ = _profile(problem, i, end, np.clip(start, 0, 1))
                    stat = 2 * (val - nll_hat) / r
                    if not 0.75 * CHI2_95 <= stat <= 1.25 * CHI2_95:
                        quadratic = False
        if not quadratic:
            method = "profile"
            lo_u, hi_u = _profile_interval(problem, i, u_hat, nll_hat, r)
        lo_u, hi_u = max(lo_u, 0.0), min(hi_u, 1.0)
        say(f"profile likelihood of {rg.name} across its range ({PROFILE_GRID} points)")
        minima = _profile_minima(problem, i, u_hat, nll_hat, r)
        se = max(sd[i] if pd_ok else 0.0, sd_e[i] if pd_e else 0.0)
        others = [abs(corr[i, j]) for j in range(p) if j != i] if pd_ok else []
        judged = identifiability.judge(
            rg,
            float(u_hat[i]),
            [
                ("", (lo_u, hi_u)),
                (
                    "expected information at the estimate",
                    (u_hat[i] - 1.96 * sd_e[i], u_hat[i] + 1.96 * sd_e[i]),
                ),
            ],
            pd_ok=pd_ok and pd_e,
            se_unit=se,
            correlation_max=max(others) if others else None,
            minima=minima,
        )
        estimates.append(
            Estimate(
                name=rg.name,
                value=float(rg.from_unit(u_hat[i])),
                ci95=(float(rg.from_unit(lo_u)), float(rg.from_unit(hi_u))),
                identifiable=judged.identifiable,
                initial=float(model.parameters[rg.name].value),
                low=rg.low,
                high=rg.high,
                log=rg.scale == "log",
                interval_method=method,
                std_unit=float(sd[i]),
                reason=judged.why,
                profile_minima=minima,
                applied=judged.identifiable or (accept_bound and not judged.reason),
                note=judged.note,
                std_unit_expected=float(sd_e[i]) if pd_e else math.inf,
            )
        )
    return estimates, corr


def _expected_information(problem: _Problem, u_hat: np.ndarray) -> np.ndarray:
    """The expected Fisher information of the unit coordinates at ``u_hat``, road levels profiled out (per run or
    shared): ``whittle_vector.profiled_information`` with one channel and no fitted noise -- what the test plan
    computes for a record like these (``toolkit.plan``)."""
    U0, dU = whittle_vector.unit_derivatives(lambda u: problem.unit_psd(problem.model_at(u)), u_hat, FD_STEP)
    gains = problem.gains(U0)
    blocks = [
        whittle_vector.RunBlock(
            U=U0[k][:, None, None],
            dU=[d[k][:, None, None] for d in dU],
            gain=gains[k],
            noise_psd=np.zeros(1),
            noise_index=(),
            dof=s.dof,
            mask=s.used,
            gain_index=0 if problem.road == "shared" else None,
        )
        for k, s in enumerate(problem.spectra)
    ]
    return whittle_vector.profiled_information(blocks, 0)[1]


def _profile_minima(problem: _Problem, i: int, u_hat: np.ndarray, nll_hat: float, r: float) -> int:
    """Local minima of the profile statistic 2 (nll_p - nll_hat) / r over a grid across the range plus the
    estimate; a minimum counts when it lies at least PROFILE_BUMP below the highest point between it and the
    next minimum (walked from the estimate outward, each point warm-started from its neighbour)."""
    grid = sorted({*np.linspace(0.0, 1.0, PROFILE_GRID), float(u_hat[i])})
    k0 = grid.index(float(u_hat[i]))
    stat = {k0: 0.0}
    for side in (range(k0 + 1, len(grid)), range(k0 - 1, -1, -1)):
        start = u_hat.copy()
        for k in side:
            val, start = _profile(problem, i, grid[k], start)
            stat[k] = 2 * (min(val, 1e299) - nll_hat) / r
    y = [stat[k] for k in range(len(grid))]
    return count_minima(y, PROFILE_BUMP)


def _profile_interval(
    problem: _Problem, i: int, u_hat: np.ndarray, nll_hat: float, r: float
) -> tuple[float, float]:
    """Profile-likelihood 95 % interval of unit coordinate i: where 2 (nll_p - nll_hat) / r = chi^2_1(0.95)."""
    ends = []
    for bound in (0.0, 1.0):
        start = u_hat.copy()

        def stat(ui, start=start):
            val, x = _profile(problem, i, ui, start)
            start[:] = x
            return 2 * (val - nll_hat) / r - CHI2_95

        if abs(bound - u_hat[i]) < 1e-9 or stat(bound) < 0:
            ends.append(bound)
            continue
        start[:] = u_hat
        ends.append(scipy.optimize.brentq(stat, u_hat[i], bound, xtol=2e-3))
    return ends[0], ends[1]
