"""Power of the verdict: which parameter changes ``toolkit.validation`` would have seen, from the model alone.

For one comparison setting (point, road, fs, duration, validation spec, road fitted or not) the
measured record is taken to come from the model with one parameter scaled by a factor f and the
simulated record from the model as it is. Both are Gaussian stationary (the model is linear), so
the Welch estimates the criteria use have a known distribution (Welch 1967; Bendat & Piersol 8.5):

- bin k of each Welch PSD is S_k chi^2_nu_k / nu_k, with S_k the *expected* Welch estimate (the exact
  sampled PSD of ``toolkit.response.road_psd`` convolved with the window's spectral window) and its
  variance and covariance with its neighbours computed from that PSD (:func:`welch_moments`: Isserlis
  over the overlapping segments, Percival & Walden 6.17). Welch's white-noise dof and bin correlation
  (``toolkit.whittle.bin_correlation``) are its limit for a PSD smooth over a bin; at a mode narrower
  than a bin (the disc's 0.7 Hz mode) the segments correlate more and a bin has far fewer dof
  (docs/validation.md, "Several channels");
- a band's power sum_k P_k df has mean df sum S_k and variance df^2 sum_kl Cov(P_k, P_l), taken as a
  scaled chi^2 with Satterthwaite's dof m = 2 mean^2 / variance (Satterthwaite 1946), the chi^2_m / m
  quantiles by the Wilson-Hilferty cube (Johnson, Kotz & Balakrishnan 18.5);
- neighbouring bands correlate through their edge bins: the RMS and band-ratio criteria are judged
  jointly on a fixed set of 1024 scrambled-Sobol nodes, made correlated by the Cholesky factor of the
  bands' correlation (a Gaussian copula; a numerical integral, not a simulation: the same nodes every
  time); the bands judged at a node are those ``toolkit.validation.selected_bands`` picks from that
  node's measured shares, as the verdict does from the measured record's;
- the PSD criterion: the simulated/measured ordinate ratio is (S_s/S_m) F(nu_s,k, nu_m,k), so each bin's
  inside-probability is exact; the fraction of bins inside is taken as normal with the variance from
  the bins' ordinate correlation; it is treated as independent of the band powers.

P(detect) = 1 - P(RMS and bands pass) P(PSD passes). The smallest relative decrease (increase) is
found by bisection in log f (six halvings, then linear interpolation of P) between 1 and the first
of x0.1, x0.5 (x10, x2) where P >= 0.8, assuming P grows with |log f| (checked at those points only;
x0.5 is not tried when the PSD at x0.1 differs from the model's by less than 2 % in every bin); none -> not detectable within
x0.1-x10. The road level scales the measured PSD; with the road fitted to the run (``road_fitted``)
it is not detectable by construction and the RMS criterion does not count. Results are cached per
(model, setting, spec). Checked against Monte Carlo in tests/toolkit/test_power.py,
benchmarks/bench_power.py, benchmarks/bench_power_criteria.py and benchmarks/bench_joint_verdict.py.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import ClassVar

import numpy as np
import scipy.stats

from harvib.base.errors import HarvibError
from toolkit import response, stationary, whittle
from toolkit.excitation import RoadExcitation
from toolkit.model import Model, parse_point
from toolkit.response import point_label
from toolkit.spectra import welch_dof
from toolkit.validation import ValidationSpec, criterion_bands

DETECTION = 0.8  # the probability a change must be seen with
FACTOR_RANGE = (0.1, 10.0)
FALSE_FAIL_WARN = 0.05  # a verdict that fails a right model more often than this says so (docs/validation.md)
ROAD_LEVEL = "road_level"  # the pseudo-parameter G_q(n0)
N_NODES = 1024
BISECTIONS = 6
MAX_LAG = 6
UNCHANGED = 0.02  # max |log S_f / S_1| at x0.1 or x10 below which the nearer factor is not tried


@dataclass(frozen=True, kw_only=True)
class PowerSetting:
    """What a comparison was: point ``BODY:LONG:LAT``, the ISO 8608 road, fs, duration, road fitted or not."""

    point: str
    excitation: RoadExcitation
    fs: float
    duration_s: float
    road_fitted: bool = False
    internal_sources: bool = True

    def __post_init__(self):
        for name in ("fs", "duration_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise HarvibError(f"power setting {name} = {v!r}: expected a positive number")
        if (
            not isinstance(self.excitation, RoadExcitation)
            or self.excitation.method != "filtered_white_noise"
        ):
            raise HarvibError("power: defined for the filtered_white_noise ISO 8608 road (the exact PSD)")
        object.__setattr__(self, "point", point_label(self.point))

    @property
    def speed_m_s(self) -> float:
        return self.excitation.speed_m_s

    @property
    def gq_n0_m3(self) -> float:
        return self.excitation.gq_n0

    def road(self, scale: float = 1.0) -> RoadExcitation:
        return dataclasses.replace(self.excitation, gq_n0_m3=self.excitation.gq_n0 * scale)


def setting_for(
    excitation,
    point,
    *,
    fs: float,
    duration_s: float,
    road_fitted: bool = False,
    internal_sources: bool = True,
) -> tuple[PowerSetting | None, str]:
    """(setting, "") for a point under the filtered-white-noise road, else (None, why no power is computed)."""
    if point is None:
        return None, "power is computed for a body point (the comparison is of a DOF)"
    if not isinstance(excitation, RoadExcitation):
        return (
            None,
            f"power is computed for the ISO 8608 road (the simulation's excitation is {type(excitation).__name__})",
        )
    if excitation.method != "filtered_white_noise":
        return (
            None,
            "power is computed for the filtered_white_noise road (the simulation used the harmonic road)",
        )
    return PowerSetting(
        point=point,
        excitation=excitation,
        fs=fs,
        duration_s=duration_s,
        road_fitted=road_fitted,
        internal_sources=internal_sources,
    ), ""


@dataclass(frozen=True, kw_only=True)
class Detectable:
    """Smallest relative factors (< 1 decrease, > 1 increase) detected with probability >= 0.8; None: not within x0.1-x10."""

    decrease: float | None
    increase: float | None

    @property
    def seen(self) -> bool:
        return self.decrease is not None or self.increase is not None

    def to_dict(self) -> dict:
        return {"decrease": self.decrease, "increase": self.increase}


@dataclass(frozen=True, kw_only=True)
class DetectableFactors:
    """Detectable factors per parameter of one test (a verdict, ``PowerTable``; a day's pooled test,
    ``toolkit.campaign_power.CampaignPower``) at detection probability ``detection``."""

    parameters: dict[str, Detectable]
    detection: float = DETECTION
    notes: tuple[str, ...] = field(default=())
    # names never listed as not seen (CampaignPower: the road level, fitted to each run by construction)
    UNLISTED: ClassVar[tuple[str, ...]] = ()

    @property
    def not_seen(self) -> tuple[str, ...]:
        """The parameters no change of which within x0.1-x10 the test would see (less ``UNLISTED``)."""
        return tuple(n for n, d in self.parameters.items() if not d.seen and n not in self.UNLISTED)

    def to_dict(self) -> dict:
        """``{parameter: {"decrease": f or None, "increase": f or None}}``: the JSON ``power`` key."""
        return {n: d.to_dict() for n, d in self.parameters.items()}


@dataclass(frozen=True, kw_only=True)
class PowerTable(DetectableFactors):
    """Detectable factors per parameter, the verdict's false-fail probability, and the setting."""

    false_fail_probability: float
    setting: PowerSetting
    spec: ValidationSpec

    def context(self) -> dict:
        s = self.setting
        return {
            "detection_probability": self.detection,
            "factor_range": list(FACTOR_RANGE),
            "false_fail_probability": self.false_fail_probability,
            "point": s.point,
            "speed_m_s": s.speed_m_s,
            "gq_n0_m3": s.gq_n0_m3,
            "tracks": s.excitation.tracks,
            "fs": s.fs,
            "duration_s": s.duration_s,
            "road_fitted": s.road_fitted,
            "not_detectable": list(self.not_seen),
            "method": "toolkit.power (exact model PSD, Welch estimate distribution; no Monte Carlo)",
            "notes": list(self.notes),
        }

    def words(self) -> str:
        """One sentence: which parameters this verdict could not have seen."""
        s = self.setting
        where = f"at {s.point}, {s.duration_s:g} s at {s.fs:g} Hz"
        p = self.false_fail_probability
        error_rate = f" A right model fails it with probability {p:.2g}" + (
            " - too often for a FAIL to be evidence: compare a longer record or loosen the RMS limit (docs/validation.md)."
            if p > FALSE_FAIL_WARN
            else "."
        )
        if not self.not_seen:
            return (
                f"This verdict ({where}) would see a change of x0.1 or x10 in every parameter with probability "
                f">= 0.8.{error_rate}"
            )
        return (
            f"This verdict ({where}) could not have seen a change of any size within x0.1-x10 "
            f"(probability >= {self.detection:g}) in: {', '.join(self.not_seen)}.{error_rate}"
        )


class _Scaled:
    """The model with one parameter scaled, by the exact linearity of its matrices in each connection's
    stiffness and damping (K = sum k g g^T, C = sum c g g^T, B_k, B_c likewise; ``toolkit.model``):
    M(theta f) = M(theta) + (f - 1) (M(2 theta) - M(theta)). Everything else is the model's own."""

    def __init__(self, model: Model, mats):
        self._model, self._mats = model, mats

    def matrices(self):
        return self._mats

    def __getattr__(self, name):
        return getattr(self._model, name)


class _Derivatives:
    """dM/dtheta for each parameter (one re-evaluation at 2 theta), exact since M is linear in theta."""

    FIELDS = ("K", "C", "B_k", "B_c")

    def __init__(self, model: Model):
        self.model, self.mats, self.delta = model, model.matrices(), {}

    def scaled(self, name: str, factor: float):
        if name not in self.delta:
            m2 = self.model.with_params({name: 2 * self.model.parameters[name].value}).matrices()
            self.delta[name] = {f: getattr(m2, f) - getattr(self.mats, f) for f in self.FIELDS}
        d = self.delta[name]
        mats = dataclasses.replace(
            self.mats, **{f: getattr(self.mats, f) + (factor - 1) * d[f] for f in self.FIELDS}
        )
        return _Scaled(self.model, mats)


def welch_plan(
    fs: float, duration_s: float, resolution_hz: float, window: str = "hann"
) -> tuple[int, int, int, float]:
    """(nperseg, step, n_segments, dof) of ``toolkit.spectra.welch_psd`` (50 % overlap) for the record."""
    import scipy.signal

    n = int(round(fs * duration_s))
    nperseg = min(int(round(fs / resolution_hz)), n)
    step = nperseg - int(round(0.5 * nperseg))
    k = 1 + (n - nperseg) // step
    return nperseg, step, k, welch_dof(scipy.signal.get_window(window, nperseg, fftbins=True), step, k)


@lru_cache(maxsize=64)
def _welch_grid(fs: float, nperseg: int, window: str, bins: tuple[int, ...]):
    off, wts = whittle.spectral_window(window, nperseg)
    res = fs / nperseg
    fine = (np.array(bins)[:, None] + off[None]) * res
    grid = np.clip(np.abs(fine), res / whittle.OVERSAMPLE / 2, fs / 2)
    flat, inverse = np.unique(grid, return_inverse=True)
    return flat, inverse.reshape(grid.shape), wts


def expected_welch_bins(
    model: Model,
    point: str,
    road: RoadExcitation,
    fs: float,
    freq_hz: np.ndarray,
    nperseg: int,
    window: str = "hann",
) -> np.ndarray:
    """E[Welch estimate] of the sampled road response at bins ``freq_hz``: the exact PSD on a sub-bin grid
    convolved with the spectral window (Bendat & Piersol 11.5.2); a PSD is even in f, so leakage from
    below 0 Hz is the PSD at |f|."""
    bins = tuple(int(k) for k in np.round(np.asarray(freq_hz) * nperseg / fs))
    flat, inverse, wts = _welch_grid(float(fs), int(nperseg), window, bins)
    return response.road_psd(model, point, flat, road, fs=fs).psd_m2_s4_hz[inverse] @ wts


VAR_OVERSAMPLE = 16  # model PSD points per bin for the Welch covariance (resolves a mode narrower than a bin)


@lru_cache(maxsize=16)
def _welch_kernels(nperseg: int, step: int, n_segments: int, window: str = "hann"):
    """(offsets o in bins, |V(o)|^2 / sum, kernels G[o, L, d], segment-lag weights) with V(o) = sum_n w_n e^(2 pi i o n / N):
    G[o, L, d] = V(o) conj V(o - L) e^(2 pi i o d step / N) for bin lags L = 0..MAX_LAG and segment lags
    |d| <= K-1 (and below 8 segment lengths), weighted by (1 - |d|/K) / K under the square (see :func:`welch_moments`)."""
    import scipy.signal

    w = scipy.signal.get_window(window, nperseg, fftbins=True)
    h = whittle.HALF_WIDTH_BINS
    off = np.arange(-h * VAR_OVERSAMPLE, (h + MAX_LAG) * VAR_OVERSAMPLE + 1) / VAR_OVERSAMPLE
    n = np.arange(nperseg)

    def V(o):
        return np.exp(2j * np.pi * np.outer(o, n) / nperseg) @ w

    v0 = V(off)
    # the 1/16-bin grid makes the process periodic over 16 segment lengths: segment lags beyond half of it alias,
    # and are dropped (a process correlated over 8 segment lengths, a mode narrower than 1/(8 T_seg), is not held)
    d_max = min(n_segments - 1, math.ceil(VAR_OVERSAMPLE * nperseg / (2 * step)) - 1)
    d = np.arange(-d_max, d_max + 1)
    phase = np.exp(2j * np.pi * np.outer(off, d) * step / nperseg)
    G = np.stack(
        [(v0 * np.conj(V(off - lag)))[:, None] * phase for lag in range(MAX_LAG + 1)], axis=1
    )  # [o, L, d]
    mean_w = np.where(np.abs(off) <= h, np.abs(v0) ** 2, 0.0)
    return off, mean_w / mean_w.sum(), G, (1 - np.abs(d) / n_segments) / n_segments


def welch_moments(
    model: Model,
    point: str,
    road: RoadExcitation,
    fs: float,
    freq_hz: np.ndarray,
    nperseg: int,
    step: int,
    n_segments: int,
    window: str = "hann",
) -> tuple[np.ndarray, np.ndarray]:
    """(E[P_k], c[k, L] = Cov(P_k, P_(k+L)) / (E[P_k] E[P_(k+L)]), L = 0..MAX_LAG) of the Welch estimate P of
    the Gaussian road response, from its exact PSD S (even in f) on a grid of 1/16 bin.

    With Y_m(k) the windowed DFT of segment m, R_d(k, l) = E[Y_m(k) conj Y_(m+d)(l)] = int S(f) V(f - f_k)
    conj V(f - f_l) e^(2 pi i f d step) df and Cov(P_k, P_l) ~ (1/K) sum_d (1 - |d|/K) |R_d(k, l)|^2
    (Isserlis; Percival & Walden 6.17, Welch 1967). For white S this is Welch's dof 2 / c[k, 0] and
    ``toolkit.whittle.bin_correlation``; a mode narrower than the segment step correlates the segments
    more and lowers the dof of its bins."""
    off, mean_w, G, dw = _welch_kernels(int(nperseg), int(step), int(n_segments), window)
    res = fs / nperseg
    k = np.round(np.asarray(freq_hz) * nperseg / fs).astype(int)
    j = k[:, None] * VAR_OVERSAMPLE + np.round(off * VAR_OVERSAMPLE).astype(int)[None]
    flat, inverse = np.unique(j, return_inverse=True)
    f = np.clip(np.abs(flat) * res / VAR_OVERSAMPLE, res / VAR_OVERSAMPLE / 2, fs / 2)
    S = response.road_psd(model, point, f, road, fs=fs).psd_m2_s4_hz[inverse.reshape(j.shape)]
    R = (S.astype(complex) @ G.reshape(off.size, -1)).reshape(
        k.size, MAX_LAG + 1, -1
    )  # R_d(k, k + L), up to a phase
    c = (R.real**2 + R.imag**2) @ dw
    r0 = np.abs(R[:, 0, (dw.size - 1) // 2])  # d = 0
    norm = np.ones_like(c)
    for lag in range(MAX_LAG + 1):
        norm[: k.size - lag, lag] = r0[: k.size - lag] * r0[lag:]
        norm[k.size - lag :, lag] = np.inf  # no bin k + L
    return S @ mean_w, c / norm


@lru_cache(maxsize=4)
def _nodes(dim: int) -> np.ndarray:
    u = scipy.stats.qmc.Sobol(dim, scramble=True, seed=20261219).random(N_NODES)
    return scipy.stats.norm.ppf(np.clip(u, 1e-12, 1 - 1e-12))


def _chi2_over_dof(m: np.ndarray, z: np.ndarray) -> np.ndarray:
    """chi^2_m / m at standard-normal nodes z (Wilson-Hilferty)."""
    a = 2.0 / (9.0 * m)
    return np.maximum(1 - a + z * np.sqrt(a), 0.0) ** 3


class _Setup:
    """The bins, cells and Welch distribution of one setting and spec."""

    def __init__(self, model: Model, setting: PowerSetting, spec: ValidationSpec):
        self.model, self.setting, self.spec = model, setting, spec
        fs = setting.fs
        self.nperseg, step, k, self.dof = welch_plan(fs, setting.duration_s, spec.resolution_hz)
        self.res = fs / self.nperseg
        lo, hi = spec.valid_band(fs)
        f = np.arange(1, self.nperseg // 2 + 1) * self.res
        self.freq = f[(f >= lo) & (f < hi)]
        if self.freq.size < 4:
            raise HarvibError(
                f"power: {self.freq.size} Welch bins in the valid band {lo:g}-{hi:g} Hz; expected >= 4"
            )
        self.step, self.n_segments = step, k
        bands = criterion_bands(spec, fs, self.res)
        items = (
            list(bands.items())
            if isinstance(bands, dict)
            else [(f"{a:g}-{b:g} Hz", (a, b)) for a, b in bands]
        )
        self.labels, cells = [], []
        covered = np.zeros(self.freq.size, bool)
        for label, (a, b) in items:
            sel = (self.freq >= a) & (self.freq < b)
            if sel.any():
                self.labels.append(label)
                cells.append(sel)
                covered |= sel
        self.n_judged = len(self.labels)
        if not covered.all():
            self.labels.append("rest of the valid band")
            cells.append(~covered)
        self.cells = cells
        p_lo, p_hi = spec.psd_band(fs)
        self.psd_sel = (self.freq >= p_lo) & (self.freq <= p_hi)
        alpha = 1 - spec.psd_confidence
        self.ratio_lo = self.dof / scipy.stats.chi2.ppf(1 - alpha / 2, self.dof)
        self.ratio_hi = self.dof / scipy.stats.chi2.ppf(alpha / 2, self.dof)
        self.z = _nodes(2 * len(cells))
        lo_v, hi_v = self.freq[0] - self.res, self.freq[-1] + self.res  # the sine lines inside the valid band
        self.line_hz = [
            (t.frequency_hz, j, t.amplitude)
            for j, src in enumerate(model.sources)
            for t in src.terms
            if lo_v <= t.frequency_hz <= hi_v
        ]
        self.derivatives = _Derivatives(model)
        self.base = self.spectrum(model, 1.0)
        self.false_fail = self.probability(self.base)

    def spectrum(self, model: Model, road_scale: float) -> tuple:
        """(expected Welch bins, their relative covariance c[k, L] (:func:`welch_moments`), sine-line mean
        square per cell, full-band (road, sines) mean square) of ``model``."""
        s = self.setting
        road = s.road(road_scale)
        S, cov = welch_moments(
            model, s.point, road, s.fs, self.freq, self.nperseg, self.step, self.n_segments
        )
        lines = np.zeros(len(self.cells))
        if s.internal_sources and self.line_hz:
            H = response.frf(model, [f for f, _, _ in self.line_hz], [s.point]).values[:, 0, :]
            for row, (_, j, amp) in enumerate(self.line_hz):
                k = int(np.argmin(np.abs(self.freq - self.line_hz[row][0])))
                lines[[i for i, c in enumerate(self.cells) if c[k]]] += abs(H[row, 2 + j] * amp) ** 2 / 2
        total = (math.nan, math.nan)
        if (
            s.road_fitted
        ):  # (road, sines) full-band mean square: the road is fitted to their sum (toolkit.roughness)
            where = {"p": parse_point(s.point, "point")}
            road_ms = float(
                stationary.expected_rms(model, road, fs=s.fs, internal_sources=False, points=where)["p"] ** 2
            )
            both = road_ms
            if s.internal_sources:
                both = float(
                    stationary.expected_rms(model, road, fs=s.fs, internal_sources=True, points=where)["p"]
                    ** 2
                )
            total = (road_ms, max(both - road_ms, 0.0))
        return S, cov, lines, total

    def _cell_moments(self, S: np.ndarray, cov: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Mean, Satterthwaite dof 2 mean^2 / var and the Cholesky factor of the correlation of the cells' band
        powers, from Cov(P_k, P_l) = S_k S_l c[k, |l - k|] (neighbouring cells correlate through their edge bins)."""
        A = np.array(self.cells, float) * S[None]
        n = S.size
        C = (A * cov[:, 0]) @ A.T
        for lag in range(1, MAX_LAG + 1):
            half = (A[:, : n - lag] * cov[: n - lag, lag]) @ A[:, lag:].T
            C += half + half.T
        mean = A.sum(axis=1)
        var = np.diag(C).copy()
        corr = C / np.sqrt(np.outer(var, var))
        return mean * self.res, 2 * mean**2 / var, np.linalg.cholesky(corr + 1e-12 * np.eye(len(mean)))

    def criteria(self, truth: tuple | None = None) -> dict[str, float]:
        """P(each criterion fails) alone, and of the verdict (``"verdict"``), when the measurement comes
        from ``truth`` (default: the model) and the simulation from the model; band ratios keyed by label."""
        S_m, cov_m, lines_m, total_m = truth if truth is not None else self.base
        S_s, cov_s, lines_s, total_s = self.base
        gain = 1.0
        if self.setting.road_fitted:  # the road of the simulation explains the measured mean square
            gain = max(sum(total_m) - total_s[1], 1e-300) / max(total_s[0], 1e-300)
        S_s = gain * S_s
        mean_m, dof_m, chol_m = self._cell_moments(S_m, cov_m)
        mean_s, dof_s, chol_s = self._cell_moments(S_s, cov_s)
        nc = len(self.cells)  # correlated cells: a Gaussian copula on the Wilson-Hilferty nodes
        Pm = mean_m * _chi2_over_dof(dof_m, self.z[:, :nc] @ chol_m.T) + lines_m
        Ps = mean_s * _chi2_over_dof(dof_s, self.z[:, nc:] @ chol_s.T) + lines_s
        spec, out = self.spec, {}
        fail = np.zeros(N_NODES, bool)
        if not self.setting.road_fitted:
            err = np.abs(np.sqrt(Ps.sum(axis=1) / Pm.sum(axis=1)) - 1)
            fail |= err > spec.rms_error_max_percent / 100
            out["RMS error"] = float(fail.mean())
        r = spec.band_ratio_max
        ratio = np.sqrt(Ps[:, : self.n_judged] / Pm[:, : self.n_judged])
        bad = ((ratio < 1 / r) | (ratio > r)) & self._judged(Pm)
        for i, label in enumerate(self.labels[: self.n_judged]):
            out[f"band RMS ratio {label}"] = float(bad[:, i].mean())
        fail |= bad.any(axis=1)
        p_psd = self._psd_pass(S_s / S_m, cov_m, cov_s)
        out["PSD"] = 1.0 - p_psd
        out["verdict"] = (
            1.0 - float(1 - fail.mean()) * p_psd
        )  # the PSD criterion independent of the band powers
        return out

    def probability(self, truth: tuple) -> float:
        """P(the verdict fails) when the measurement comes from ``truth`` and the simulation from the model."""
        return self.criteria(truth)["verdict"]

    def _judged(self, Pm: np.ndarray) -> np.ndarray:
        """Which bands ``selected_bands`` judges at each node: by the node's measured shares, as the verdict does."""
        spec, nj = self.spec, self.n_judged
        shares = Pm[:, :nj] / Pm.sum(axis=1, keepdims=True)
        chosen = np.zeros(shares.shape, bool)
        if spec.band_cumulative_share is not None:
            order = np.argsort(-shares, axis=1, kind="stable")
            ranked = np.take_along_axis(shares, order, axis=1)
            before = np.cumsum(ranked, axis=1) - ranked  # share of the larger bands taken before this one
            np.put_along_axis(chosen, order, before < spec.band_cumulative_share - 1e-12, axis=1)
        if spec.band_min_share is not None:
            chosen |= shares >= spec.band_min_share
        return chosen

    def _psd_pass(self, q_all: np.ndarray, cov_m: np.ndarray, cov_s: np.ndarray) -> float:
        """P(PSD criterion passes): bin k inside with probability F(nu_s, nu_m) between the band's limits / q_k
        (nu = 2 / c[k, 0] each side), the inside-fraction normal with the bins' ordinate correlation."""
        sel = self.psd_sel
        q = q_all[sel]
        nu_m, nu_s = 2 / cov_m[sel, 0], 2 / cov_s[sel, 0]
        F = scipy.stats.f(nu_s, nu_m)
        p_in = F.cdf(self.ratio_hi / q) - F.cdf(self.ratio_lo / q)
        n = p_in.size
        sv = np.sqrt(p_in * (1 - p_in))
        var = float(np.sum(sv**2))
        for lag in range(1, MAX_LAG + 1):
            rho = 0.0
            for cov in (cov_m, cov_s):
                c = cov[sel]
                rho = rho + 0.5 * c[: n - lag, lag] / np.sqrt(c[: n - lag, 0] * c[lag:, 0])
            var += 2 * float(np.sum(rho * sv[: n - lag] * sv[lag:]))
        sd = math.sqrt(max(var, 1e-12)) / n
        return float(scipy.stats.norm.sf((self.spec.psd_min_fraction - 0.5 / n - p_in.mean()) / sd))

    def detect(self, name: str, factor: float) -> float:
        self.last_change = math.inf
        try:
            if name == ROAD_LEVEL:
                truth = self.spectrum(self.model, factor)
            else:
                truth = self.spectrum(self.derivatives.scaled(name, factor), 1.0)
            p = self.probability(truth)
            self.last_change = float(np.max(np.abs(np.log(truth[0] / self.base[0]))))
        except (HarvibError, np.linalg.LinAlgError, ValueError):
            return math.nan
        return p if math.isfinite(p) else math.nan


def _smallest(setup: _Setup, name: str, ends: tuple[float, float]) -> float | None:
    """The factor closest to 1 (towards ``ends``) whose detection probability is >= DETECTION."""
    p_hi, hit = math.nan, None
    for f in ends:
        p_hi = setup.detect(name, f)
        if p_hi >= DETECTION:
            hit = f
            break
        if setup.last_change < UNCHANGED:  # the PSD hardly moves even at the range's end: nothing nearer
            break
    if hit is None:
        return None
    lo, hi, p_lo = (
        0.0,
        math.log(hit),
        setup.false_fail,
    )  # log factor: not detected at lo (f = 1), detected at hi
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        p = setup.detect(name, math.exp(mid))
        if p >= DETECTION:
            hi, p_hi = mid, p
        else:
            lo, p_lo = mid, (p if math.isfinite(p) else p_lo)
    t = (DETECTION - p_lo) / (p_hi - p_lo) if p_hi > p_lo else 1.0  # linear in log f inside the last bracket
    return float(math.exp(lo + min(max(t, 0.0), 1.0) * (hi - lo)))


def tunable_parameters(model: Model) -> list[str]:
    """Every parameter a connection uses (stiffness and damping), in file order."""
    used = {v for c in model.connections for v in (c.stiffness, c.damping) if isinstance(v, str)}
    return [n for n in model.parameters if n in used]


_CACHE: dict[tuple, PowerTable] = {}


def verdict_power(
    model: Model,
    setting: PowerSetting,
    spec: ValidationSpec | None = None,
    parameters: list[str] | None = None,
) -> PowerTable:
    """Detectable factors of every connection parameter and the road level (see module docstring)."""
    spec = spec or ValidationSpec()
    names = list(parameters) if parameters is not None else [*tunable_parameters(model), ROAD_LEVEL]
    key = (
        model.sha256,
        tuple((n, p.value) for n, p in model.parameters.items()),
        setting,
        repr(spec),
        tuple(names),
    )
    if key in _CACHE:
        return _CACHE[key]
    setup = _Setup(model, setting, spec)
    table, notes = {}, []
    for name in names:
        if name != ROAD_LEVEL and name not in model.parameters:
            raise HarvibError(
                f"power: parameter {name!r} unknown; known: {', '.join(sorted(model.parameters))}"
            )
        if name == ROAD_LEVEL and setting.road_fitted:
            table[name] = Detectable(decrease=None, increase=None)
            notes.append("road level fitted to the run: not detectable by construction")
            continue
        table[name] = Detectable(
            decrease=_smallest(setup, name, (FACTOR_RANGE[0], 0.5)),
            increase=_smallest(setup, name, (FACTOR_RANGE[1], 2.0)),
        )
    out = PowerTable(
        parameters=table,
        false_fail_probability=setup.false_fail,
        setting=setting,
        spec=spec,
        notes=tuple(notes),
    )
    _CACHE[key] = out
    return out


def sidak_bound(probabilities) -> float:
    """1 - prod(1 - p_i): Šidák's (1967) upper bound of the rate at which a right model fails at least one of
    several verdicts with false-fail probabilities p_i on one road (their pass events positively dependent)."""
    return 1.0 - math.prod(1.0 - float(p) for p in probabilities)


def unseen_by(model: Model, settings, names: list[str], spec: ValidationSpec | None = None) -> list[str]:
    """Of ``names``, the parameters no setting's verdict could see (x0.1-x10 undetected at every one)."""
    seen: set[str] = set()
    for setting in settings:
        table = verdict_power(model, setting, spec, parameters=list(names))
        seen |= {n for n, d in table.parameters.items() if d.seen}
    return [n for n in names if n not in seen]
