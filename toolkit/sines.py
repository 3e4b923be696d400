"""Sine-sum fitting of a record: x(t) = c + Σ A_k sin(2π f_k t + φ_k), t = 0 at the first sample.

:func:`fit_sines` finds the components one at a time in the Hann-windowed spectrum of the residual
(a peak is kept when it stands out of the local noise floor at a 0.1 % false-alarm level and its
term removes more residual power than such a noise peak would), starts
each frequency from a parabola through the log-magnitude peak (Grandke 1983), the amplitudes and
phases from linear least squares at those frequencies, and refines all parameters jointly by
nonlinear least squares with the analytic Jacobian. Standard errors are sqrt(diag(σ_k² (JᵀJ)⁻¹)) with
σ_k² the residual's local spectral level at line k's frequency (fs times its two-sided PSD there), the
asymptotic Cramér–Rao bound for sinusoids in coloured Gaussian noise (Kay 1993, §3.11 and problem 3.21;
Stoica & Moses 2005, §4.3): in white noise it is the residual variance, in a road response it is not.
A component whose period is not shorter than the record, or two components closer than the
Rayleigh limit 1/T, cannot be identified from the record: it is kept (it describes the data) but
flagged ``resolvable=False`` with the reason in ``warnings``.

:func:`peak_interval_fit` is the reference paper's method (Meng et al. 2025, §2.1: amplitude from
the peaks, period from the interval between adjacent peaks, zero phase), kept as a baseline.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import scipy.fft
import scipy.ndimage
import scipy.optimize
import scipy.signal
import threadpoolctl

from harvib.base.files import write_atomically
from toolkit.signals import SignalError, SignalWarning, as_signal, rms

FALSE_ALARM = 1e-3  # probability that a noise-only spectrum yields one spurious component
MAX_SINES = 12
NUMERICAL_FLOOR = 1e-7  # components weaker than this fraction of the strongest one are numerical noise
JOINT_BUDGET = 5e7  # N·P² up to which all terms are refitted jointly at every step (about 0.1 s a fit)
COUPLING_BINS = 4  # terms closer than this many 1/T are refitted jointly (farther ones barely interact)
LOCAL_NOISE_BINS = 8  # the residual's spectral level at a line: mean of the 1/T bins within this many of it,
LOCAL_NOTCH_BINS = 1  # ... leaving out those within this many of any fitted line (the fit empties them)
COMPONENT_COLUMNS = (
    "amplitude", "frequency_hz", "period_s", "phase_rad",
    "amplitude_se", "frequency_se_hz", "phase_se_rad", "resolvable",
)  # fmt: skip


@dataclass(frozen=True, kw_only=True)
class SineComponent:
    """One term A sin(2π f t + φ) with its standard errors (A in signal units, f in Hz, φ in rad)."""

    amplitude: float
    frequency_hz: float
    phase_rad: float
    amplitude_se: float = math.nan
    frequency_se_hz: float = math.nan
    phase_se_rad: float = math.nan
    resolvable: bool = True

    @property
    def period_s(self) -> float:
        return 1.0 / self.frequency_hz if self.frequency_hz > 0 else math.inf

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in COMPONENT_COLUMNS}


@dataclass(frozen=True, kw_only=True)
class SineFit:
    """A fitted sine sum: components, offset, residual RMS, the record it came from, and its caveats."""

    components: tuple[SineComponent, ...]
    offset: float
    residual_rms: float
    fs: float
    n: int
    method: str = "nls"
    offset_se: float = math.nan
    warnings: tuple[str, ...] = field(default_factory=tuple)
    t0_s: float = (
        0.0  # time of the fitted record's first sample on the recording's clock: the phases' reference
    )

    @property
    def duration_s(self) -> float:
        return self.n / self.fs

    @property
    def table(self) -> pd.DataFrame:
        """Components as a DataFrame (one row per term, the docs/cli.md fit-sines columns)."""
        return pd.DataFrame([c.to_dict() for c in self.components], columns=list(COMPONENT_COLUMNS))

    def evaluate(self, t) -> np.ndarray:
        """The fitted sum at times t (s from the first sample of the fitted record)."""
        t = np.asarray(t, dtype=np.float64)
        out = np.full(t.shape, self.offset)
        for c in self.components:
            out += c.amplitude * np.sin(2 * np.pi * c.frequency_hz * t + c.phase_rad)
        return out

    def to_dict(self) -> dict:
        """The docs/cli.md ``fit-sines`` JSON (plus fs, n, duration_s, method)."""
        return {
            "sines": [c.to_dict() for c in self.components],
            "offset": self.offset,
            "residual_rms": self.residual_rms,
            "warnings": list(self.warnings),
            "fs": self.fs,
            "n": self.n,
            "duration_s": self.duration_s,
            "method": self.method,
            "t0_s": self.t0_s,
        }


# ----------------------------------------------------------------------------------------------
# Model and Jacobian. Parameter vector p = [c, A_1, f_1, φ_1, A_2, f_2, φ_2, ...].


def phasors(n: int, fs: float, freqs_hz: np.ndarray, phases_rad: np.ndarray) -> np.ndarray:
    """exp(i(2π f k/fs + φ)) for k = 0..n-1, shape (n, K), as an outer product of a coarse and a fine grid.

    k = a·B + b gives exp(iθ_k) = exp(i(2πf aB/fs + φ)) · exp(i 2πf b/fs): two short exponentials and one
    complex multiply per sample instead of a sine and a cosine (exact to rounding, no error build-up).
    """
    freqs_hz = np.atleast_1d(np.asarray(freqs_hz, dtype=np.float64))
    phases_rad = np.atleast_1d(np.asarray(phases_rad, dtype=np.float64))
    block = max(1, math.isqrt(max(n - 1, 0)) + 1)
    n_blocks = -(-n // block)
    w = 2 * np.pi * freqs_hz / fs
    coarse = np.exp(1j * (np.multiply.outer(np.arange(n_blocks) * block, w) + phases_rad))  # (A, K)
    fine = np.exp(1j * np.multiply.outer(np.arange(block), w))  # (B, K)
    return (coarse[:, None, :] * fine[None, :, :]).reshape(n_blocks * block, -1)[:n]


class _SumOfSines:
    """Residual and analytic Jacobian of c + Σ A sin(2π f t + φ) − x on t = k/fs, sharing sin/cos."""

    def __init__(self, x: np.ndarray, fs: float):
        self.x = x
        self.fs = fs
        self.t = np.arange(x.size) / fs
        self._p = None
        self._sc = None

    def _sincos(self, p: np.ndarray):
        if self._p is None or not np.array_equal(p, self._p):
            z = phasors(self.x.size, self.fs, p[2::3], p[3::3])
            self._sc = (z.imag, z.real)
            self._p = p.copy()
        return self._sc

    def model(self, p: np.ndarray) -> np.ndarray:
        s, _ = self._sincos(p)
        return p[0] + s @ p[1::3]

    def residual(self, p: np.ndarray) -> np.ndarray:
        return self.model(p) - self.x

    def jacobian(self, p: np.ndarray) -> np.ndarray:
        """∂model/∂p: 1 for c; sin θ, 2πA t cos θ, A cos θ for (A, f, φ) with θ = 2π f t + φ."""
        s, c = self._sincos(p)
        jac = np.empty((self.t.size, p.size), order="F")  # column-contiguous: each column is one write
        jac[:, 0] = 1.0
        jac[:, 1::3] = s
        ac = c * p[1::3]
        jac[:, 2::3] = ac * (2 * np.pi * self.t)[:, None]
        jac[:, 3::3] = ac
        return jac


def _model(p: np.ndarray, n: int, fs: float) -> np.ndarray:
    return _SumOfSines(np.zeros(n), fs).model(p)


def _linear_start(resid: np.ndarray, t: np.ndarray, f: float) -> tuple[float, float, float]:
    """(offset, A, φ) of the best c + A sin(2π f t + φ) at a fixed f, by linear least squares."""
    w = 2 * np.pi * f * t
    design = np.empty((t.size, 3))
    design[:, 0] = 1.0
    design[:, 1] = np.sin(w)
    design[:, 2] = np.cos(w)
    c0, b, c = np.linalg.solve(design.T @ design, design.T @ resid)
    return float(c0), math.hypot(b, c), math.atan2(c, b)


def _refine(x, fs, p0, f_lo, f_hi, max_nfev: int | None = None):
    """Joint nonlinear least squares of all parameters with the analytic Jacobian.

    Levenberg–Marquardt (MINPACK) first, as it is fast; if a frequency leaves [f_lo, f_hi] (a slow,
    unresolved term drifting towards 0 Hz), redo the fit with bounds (trust-region reflective).
    """
    k = (p0.size - 1) // 3
    prob = _SumOfSines(x, fs)
    budget = max_nfev or 50 + 20 * k  # good starts converge in a few steps; cap ill-conditioned wandering
    common = dict(jac=prob.jacobian, x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=budget)
    p0 = p0.copy()
    p0[2::3] = np.clip(p0[2::3], f_lo * (1 + 1e-9), f_hi * (1 - 1e-9))
    res = scipy.optimize.least_squares(prob.residual, p0, method="lm", **common)
    p = _fold_negative_frequencies(res.x)
    if np.all((p[2::3] >= f_lo) & (p[2::3] <= f_hi)):
        return p
    lo = np.full(p0.size, -np.inf)
    hi = np.full(p0.size, np.inf)
    lo[2::3] = f_lo
    hi[2::3] = f_hi
    res = scipy.optimize.least_squares(prob.residual, p0, bounds=(lo, hi), method="trf", **common)
    return res.x


def _clusters(freqs: np.ndarray, width_hz: float) -> list[list[int]]:
    """Groups of term indices whose frequencies chain together within width_hz (sorted, single linkage)."""
    order = np.argsort(freqs)
    groups: list[list[int]] = []
    for i in order:
        if groups and freqs[i] - freqs[groups[-1][-1]] < width_hz:
            groups[-1].append(int(i))
        else:
            groups.append([int(i)])
    return groups


def _refit_terms(x, fs, p, idx: list[int], f_lo, f_hi) -> np.ndarray:
    """Refit the offset and the terms ``idx`` jointly with every other term held fixed (subtracted)."""
    others = [k for k in range((p.size - 1) // 3) if k not in idx]
    fixed = np.concatenate(([0.0], *[p[1 + 3 * k : 4 + 3 * k] for k in others]))
    target = x - _model(fixed, x.size, fs) if others else x
    sub = np.concatenate(([p[0]], *[p[1 + 3 * k : 4 + 3 * k] for k in idx]))
    sub = _refine(target, fs, sub, f_lo, f_hi)
    out = p.copy()
    out[0] = sub[0]
    for j, k in enumerate(idx):
        out[1 + 3 * k : 4 + 3 * k] = sub[1 + 3 * j : 4 + 3 * j]
    return out


def _fold_negative_frequencies(p: np.ndarray) -> np.ndarray:
    """A sin(−2π f t + φ) = (−A) sin(2π f t − φ): make every frequency non-negative."""
    p = p.copy()
    for i in range(2, p.size, 3):
        if p[i] < 0:
            p[i] = -p[i]
            p[i - 1] = -p[i - 1]
            p[i + 1] = -p[i + 1]
    return p


def local_noise_variance(
    resid: np.ndarray,
    freqs_hz: np.ndarray,
    fs: float,
    *,
    half_bins: int = LOCAL_NOISE_BINS,
    notch_bins: int = LOCAL_NOTCH_BINS,
) -> np.ndarray:
    """σ²(f) = fs · S(f), S the two-sided PSD of ``resid`` at each of ``freqs_hz``: the white-noise variance that
    gives a sinusoid at f the same Cramér–Rao bound (Kay 1993 §3.11). The mean of the periodogram
    |X|²/N (rectangular window: independent bins, the narrowest look) over the bins within ``half_bins``
    of f, leaving out those within ``notch_bins`` of any of ``freqs_hz`` (the least-squares fit removes
    the noise there); mirrored about DC and Nyquist. A road response's spectrum can change five-fold
    within 0.5 Hz (a trough between two modes), so the look is kept narrow."""
    n = resid.size
    per = np.abs(scipy.fft.rfft(resid)) ** 2 / n
    df = fs / n
    lines = np.asarray(freqs_hz, dtype=float) / df
    out = np.empty(lines.size)
    overall = float(np.dot(resid, resid)) / n
    for j, k in enumerate(lines):
        idx = np.arange(int(round(k)) - half_bins, int(round(k)) + half_bins + 1)
        keep = np.all(np.abs(idx[:, None] - lines[None, :]) > notch_bins, axis=1)
        idx = np.abs(idx[keep])  # mirror at DC (the periodogram is even about 0)
        idx = np.where(idx > per.size - 1, 2 * (per.size - 1) - idx, idx)  # and at Nyquist
        idx = idx[(idx > 0) | (k < 0.5)]  # the mean-removed DC bin is empty unless it is the line
        out[j] = float(np.mean(per[idx])) if idx.size >= half_bins else overall
    return out


def _standard_errors(x, fs, p) -> tuple[np.ndarray, float]:
    """sqrt(diag(σ_i² (JᵀJ)⁻¹)) with σ_i² the residual's local spectral level at parameter i's line (the
    offset's at 0 Hz): the Gauss–Newton covariance at the optimum with the noise seen by each line (its
    asymptotic CRB in coloured noise; lines apart in frequency decouple). Also returns sqrt(RSS/(N − P))."""
    prob = _SumOfSines(x, fs)
    r = prob.residual(p)
    sigma2 = float(np.dot(r, r)) / max(x.size - p.size, 1)
    jac = prob.jacobian(p)
    gram = jac.T @ jac
    scale = np.sqrt(np.diag(gram))
    scale[scale == 0] = 1.0
    evals, evecs = np.linalg.eigh(gram / np.outer(scale, scale))
    evals = np.maximum(evals, evals[-1] * 1e-15)  # a degenerate direction gives a huge, not a NaN, error
    cov_diag = (evecs**2 / evals).sum(axis=1) / scale**2
    dof = x.size / max(x.size - p.size, 1)  # the same small-sample correction as RSS/(N - P)
    local = local_noise_variance(r, np.concatenate(([0.0], p[2::3])), fs) * dof
    per_param = np.concatenate(([local[0]], np.repeat(local[1:], 3)))
    return np.sqrt(per_param * cov_diag), math.sqrt(sigma2)


def _normalise(p: np.ndarray) -> np.ndarray:
    """A >= 0 and φ in (−π, π]."""
    p = p.copy()
    for k in range(1, p.size, 3):
        if p[k] < 0:
            p[k] = -p[k]
            p[k + 2] += math.pi
        p[k + 2] = math.pi - ((math.pi - p[k + 2]) % (2 * math.pi))
    return p


# ----------------------------------------------------------------------------------------------
# Peak search.


def _spectrum(resid: np.ndarray, fs: float):
    w = scipy.signal.get_window("hann", resid.size)
    power = np.abs(scipy.fft.rfft(resid * w)) ** 2
    freqs = scipy.fft.rfftfreq(resid.size, 1.0 / fs)
    amp = np.sqrt(power) * 2 / w.sum()
    return freqs, power, amp


def _noise_floor(power: np.ndarray) -> np.ndarray:
    """Mean noise power per bin from a running median (median of an exponential = ln 2 × mean)."""
    size = int(min(power.size, max(65, power.size // 100)) | 1)
    # Mirror at both ends: the spectrum is even about DC, and padding with the (mean-removed, near-zero)
    # DC bin would bias the floor low near 0 Hz.
    return scipy.ndimage.median_filter(power, size=size, mode="mirror") / math.log(2)


def _strongest_peak(resid, fs, f_lo, f_hi):
    """(frequency start, amplitude, significance) of the most significant local maximum in [f_lo, f_hi]."""
    freqs, power, amp = _spectrum(resid, fs)
    floor = np.maximum(_noise_floor(power), np.finfo(float).tiny)
    ratio = power / floor
    band = (freqs >= max(f_lo, 0.0)) & (freqs <= f_hi)
    # Local maxima (DC counts when it exceeds bin 1: a slow, unresolved term shows there).
    left = np.concatenate(([-np.inf], power[:-1]))
    right = np.concatenate((power[1:], [-np.inf]))
    cand = np.flatnonzero(band & (power >= left) & (power >= right))
    if cand.size == 0:
        return None
    k = int(cand[np.argmax(ratio[cand])])
    # Parabola through the log magnitudes at k-1, k, k+1 (Grandke 1983); mirror at DC.
    lm = np.log(np.maximum(amp, np.finfo(float).tiny))
    a, b, c = lm[abs(k - 1)], lm[k], lm[min(k + 1, lm.size - 1)]
    denom = a - 2 * b + c
    delta = 0.5 * (a - c) / denom if denom < 0 else 0.0
    f0 = (k + float(np.clip(delta, -0.5, 0.5))) * fs / resid.size
    return f0, float(amp[k]), float(ratio[k])


def _detection_threshold(n_bins: int) -> float:
    """Power ratio a noise bin exceeds with probability FALSE_ALARM/n_bins (exponential tail)."""
    return math.log(n_bins / FALSE_ALARM)


def _check_resolvability(
    comps: list[SineComponent], duration: float
) -> tuple[list[SineComponent], list[str]]:
    notes: list[str] = []
    out = []
    rayleigh = 1.0 / duration
    for i, c in enumerate(comps):
        reasons = []
        if c.period_s >= duration:
            reasons.append(
                f"component {i + 1} ({c.frequency_hz:.4g} Hz): period {c.period_s:.4g} s is not shorter than the "
                f"record ({duration:.4g} s, {c.frequency_hz * duration:.2f} cycles); its amplitude and frequency "
                "are not separately identifiable, it only describes a slow trend"
            )
        for j, other in enumerate(comps):
            if j != i and abs(other.frequency_hz - c.frequency_hz) < rayleigh:
                reasons.append(
                    f"component {i + 1} ({c.frequency_hz:.4g} Hz) is closer than 1/T = {rayleigh:.4g} Hz to "
                    f"component {j + 1} ({other.frequency_hz:.4g} Hz): the record cannot separate them"
                )
        if reasons:
            notes.extend(reasons)
            c = SineComponent(**{**c.__dict__, "resolvable": False})
        out.append(c)
    return out, notes


def _samples_of(x, fs: float | None, name: str) -> tuple[object, float, float]:
    """(samples, fs, t0_s) of an array and ``fs``, or of a ``toolkit.timeseries.Signal`` (its fs and time origin)."""
    from toolkit.timeseries import Signal

    if isinstance(x, Signal):
        if fs is not None and not math.isclose(float(fs), x.fs_hz, rel_tol=1e-12):
            raise SignalError(f"{name}: fs {fs!r} differs from the signal's {x.fs_hz:g} Hz; give one of them")
        return x.data, x.fs_hz, x.t0_s
    if fs is None:
        raise SignalError(f"{name}: give fs (Hz) with an array of samples, or a toolkit.timeseries.Signal")
    return x, fs, 0.0


def fit_sines(
    x,
    fs: float | None = None,
    *,
    n_sines: int | None = None,
    fmin_hz: float | None = None,
    fmax_hz: float | None = None,
    max_sines: int = MAX_SINES,
) -> SineFit:
    """Fit c + Σ A_k sin(2π f_k t + φ_k) by greedy spectral peak search and joint nonlinear least squares.

    ``x``: samples with ``fs`` (Hz), or a ``toolkit.timeseries.Signal``, whose ``t0_s`` becomes the fit's
    phase reference (``SineFit.t0_s``). Other arguments as :func:`_fit_sines`. BLAS runs single-threaded:
    the products are tall and thin (N × 3K), where threads cost more than they save, on a busy machine.
    """
    data, fs, t0_s = _samples_of(x, fs, "fit_sines")
    with threadpoolctl.threadpool_limits(limits=1, user_api="blas"):
        fit = _fit_sines(data, fs, n_sines=n_sines, fmin_hz=fmin_hz, fmax_hz=fmax_hz, max_sines=max_sines)
    return dataclasses.replace(fit, t0_s=t0_s) if t0_s else fit


def _fit_sines(
    x,
    fs: float,
    *,
    n_sines: int | None = None,
    fmin_hz: float | None = None,
    fmax_hz: float | None = None,
    max_sines: int = MAX_SINES,
) -> SineFit:
    """x (samples), fs (Hz); n_sines (None: automatic, at most max_sines); fmin_hz/fmax_hz limit the search."""
    arr, fs = as_signal(x, fs, name="fit_sines", min_n=16)
    n = arr.size
    t = np.arange(n) / fs
    duration = n / fs
    nyq = fs / 2
    f_lo = 0.0 if fmin_hz is None else float(fmin_hz)
    f_hi = nyq if fmax_hz is None else min(float(fmax_hz), nyq)
    if not (0 <= f_lo < f_hi):
        raise SignalError(
            f"fmin_hz {f_lo:g} / fmax_hz {f_hi:g}: expected 0 <= fmin_hz < fmax_hz <= fs/2 = {nyq:g} Hz"
        )
    if n_sines is not None and not (0 <= int(n_sines) <= n // 4):
        raise SignalError(f"n_sines {n_sines}: expected a count between 0 and {n // 4}")
    # Frequencies are bounded away from 0 (where A and f trade off without limit) and from Nyquist.
    bound_lo = max(f_lo, 0.02 / duration)
    bound_hi = f_hi if f_hi < nyq else nyq * (1 - 1e-9)
    threshold = _detection_threshold(n // 2 + 1)
    target = max_sines if n_sines is None else int(n_sines)
    notes: list[str] = []

    offset = float(np.mean(arr))
    p = np.array([offset])
    resid = arr - offset
    while (p.size - 1) // 3 < target:
        peak = _strongest_peak(resid, fs, f_lo, f_hi)
        if peak is None:
            notes.append(f"no spectral peak left between {f_lo:g} and {f_hi:g} Hz")
            break
        f0, a_peak, ratio = peak
        strongest = max([abs(a) for a in p[1::3]], default=0.0)
        if n_sines is None and (ratio < threshold or a_peak < NUMERICAL_FLOOR * strongest):
            break
        if n_sines is not None and ratio < threshold:
            notes.append(
                f"component {(p.size - 1) // 3 + 1} near {f0:.4g} Hz does not stand out of the noise "
                f"({10 * math.log10(max(ratio, 1e-300)):.1f} dB above the floor, detection needs "
                f"{10 * math.log10(threshold):.1f} dB): it may be fitted noise"
            )
        f0 = min(max(f0, bound_lo), bound_hi)
        c_new, a_new, ph_new = _linear_start(resid, t, f0)
        p_new = np.concatenate((p, [a_new, f0, ph_new]))
        p_new[0] += c_new
        if n * p_new.size**2 <= JOINT_BUDGET:  # every term jointly (about 0.1 s a fit at this size)
            p_new = _refine(arr, fs, p_new, bound_lo, bound_hi)
        else:
            # Long record: the new term alone on the residual, then jointly with the terms near it
            # (the nearest interact most; distant ones barely do).
            q = _refine(resid, fs, np.array([c_new, a_new, f0, ph_new]), bound_lo, bound_hi)
            p_new = np.concatenate((p, q[1:]))
            p_new[0] += q[0]
            for group in _clusters(p_new[2::3], COUPLING_BINS / duration):
                if len(group) > 1 and (p_new.size - 1) // 3 - 1 in group:
                    p_new = _refit_terms(arr, fs, p_new, group, bound_lo, bound_hi)
        p_new = _normalise(p_new)
        resid_new = arr - _model(p_new, n, fs)
        rss_new = float(np.dot(resid_new, resid_new))
        if n_sines is None and p.size > 1:
            # Global check (an F-test in spirit): the new term must remove more residual power than a
            # noise peak would, judged against the whole residual, not only the local spectral floor.
            rss_old = float(np.dot(resid, resid))
            gain = (rss_old - rss_new) / max(rss_new / max(n - p_new.size, 1), np.finfo(float).tiny)
            if gain < threshold:
                break
        p, resid = p_new, resid_new
    if p.size > 4 and n * p.size**2 > JOINT_BUDGET:  # long record: refit each group of interacting terms
        for group in _clusters(p[2::3], COUPLING_BINS / duration):
            p = _normalise(_refit_terms(arr, fs, p, group, bound_lo, bound_hi))

    se, _ = _standard_errors(arr, fs, p) if p.size > 1 else (np.array([np.std(arr) / math.sqrt(n)]), 0.0)
    order = np.argsort(-p[1::3]) if p.size > 1 else np.array([], dtype=int)
    comps = []
    for k in order:
        i = 1 + 3 * int(k)
        comps.append(
            SineComponent(
                amplitude=float(p[i]),
                frequency_hz=float(p[i + 1]),
                phase_rad=float(p[i + 2]),
                amplitude_se=float(se[i]),
                frequency_se_hz=float(se[i + 1]),
                phase_se_rad=float(se[i + 2]),
            )
        )
    for c in comps:
        if c.frequency_hz <= bound_lo * (1 + 1e-6) or c.frequency_hz >= bound_hi * (1 - 1e-6):
            notes.append(
                f"component at {c.frequency_hz:.4g} Hz ran to the frequency bound "
                f"[{bound_lo:.4g}, {bound_hi:.4g}] Hz: the record does not determine it"
            )
    comps, res_notes = _check_resolvability(comps, duration)
    notes = res_notes + notes
    for note in notes:
        warnings.warn(note, SignalWarning, stacklevel=2)
    return SineFit(
        components=tuple(comps),
        offset=float(p[0]),
        offset_se=float(se[0]),
        residual_rms=rms(arr - _model(p, n, fs)),
        fs=fs,
        n=n,
        method="nls",
        warnings=tuple(notes),
    )


def peak_interval_fit(x, fs: float | None = None, *, prominence: float | None = None) -> SineFit:
    """The paper's method (Meng et al. 2025 §2.1): one sine, A = mean peak height, T = median peak interval, φ = 0.

    ``x``: samples with ``fs``, or a ``toolkit.timeseries.Signal`` (its ``t0_s`` is the phase reference)."""
    x, fs, t0_s = _samples_of(x, fs, "peak_interval_fit")
    arr, fs = as_signal(x, fs, name="peak_interval_fit", min_n=16)
    offset = float(np.mean(arr))
    dev = arr - offset
    prom = 0.5 * float(np.std(dev)) if prominence is None else float(prominence)
    peaks, _ = scipy.signal.find_peaks(dev, prominence=prom)
    notes = ["paper's method: one component, amplitude from the peaks, period from adjacent peaks, zero phase; "
             "no standard errors"]  # fmt: skip
    if peaks.size < 2:
        raise SignalError(
            f"peak_interval_fit: found {peaks.size} peak(s); need two adjacent peaks for a period"
        )
    amplitude = float(np.mean(dev[peaks]))
    period = float(np.median(np.diff(peaks))) / fs
    comps, res_notes = _check_resolvability(
        [SineComponent(amplitude=amplitude, frequency_hz=1.0 / period, phase_rad=0.0)], arr.size / fs
    )
    fit = SineFit(components=tuple(comps), offset=offset, residual_rms=0.0, fs=fs, n=arr.size, t0_s=t0_s,
                  method="peak_interval", warnings=tuple(res_notes + notes))  # fmt: skip
    t = np.arange(arr.size) / fs
    return SineFit(**{**fit.__dict__, "residual_rms": rms(arr - fit.evaluate(t))})


# ----------------------------------------------------------------------------------------------
# Cramér–Rao bounds for one sine in white Gaussian noise (Rife & Boorstyn 1974; Kay 1993, eq. 3.41).


def cramer_rao_single_sine(amplitude: float, noise_std: float, n: int, fs: float) -> dict[str, float]:
    """CRB standard deviations of A, f (Hz), φ (rad, origin at the first sample) for A sin(2πft+φ) + N(0, σ²)."""
    snr = amplitude**2 / (2 * noise_std**2)
    var_a = 2 * noise_std**2 / n
    var_f = 12 / ((2 * np.pi) ** 2 * snr * n * (n**2 - 1)) * fs**2
    var_ph = 2 * (2 * n - 1) / (snr * n * (n + 1))
    return {"amplitude": math.sqrt(var_a), "frequency_hz": math.sqrt(var_f), "phase_rad": math.sqrt(var_ph)}


# ----------------------------------------------------------------------------------------------
# Saving a fit as an internal excitation source of a model file.


def source_toml(
    fit: SineFit,
    *,
    body: str,
    name: str,
    force_per_unit: float = 1.0,
    resolvable_only: bool = False,
    description: str | None = None,
) -> str:
    """A ``[[sources]]`` table of the model file (toolkit.model): terms A sin(2π f (t − t_ref) + φ) in N,
    with ``phase_reference_s`` = the fit's ``t0_s`` (the phases refer to the fitted window's start).

    Amplitudes are multiplied by ``force_per_unit`` (1 reproduces the paper, which used the measured
    amplitude as the force; a body mass in kg turns an acceleration fit into an inertial force).
    Terms the record cannot resolve are kept with a comment unless ``resolvable_only``.
    """
    terms = [c for c in fit.components if c.resolvable or not resolvable_only]
    if not terms:
        raise SignalError(
            f"source {name!r}: the fit has no {'resolvable ' if resolvable_only else ''}components"
        )
    if not (math.isfinite(force_per_unit) and force_per_unit != 0):
        raise SignalError(f"force_per_unit={force_per_unit!r}: expected a finite, non-zero factor")
    desc = description or (
        f"fitted by harvib fit-sines from a {fit.duration_s:g} s record at {fit.fs:g} Hz "
        f"(residual RMS {fit.residual_rms:.4g}, x {force_per_unit:g} N per signal unit)"
    )
    from toolkit.model import SineTerm, Source
    from toolkit.model_file import sources_toml

    source = Source(
        name=name,
        body=body,
        phase_reference_s=float(fit.t0_s),
        terms=tuple(
            SineTerm(
                amplitude=c.amplitude * force_per_unit, frequency_hz=c.frequency_hz, phase_rad=c.phase_rad
            )
            for c in terms
        ),
    )
    notes = tuple("" if c.resolvable else "not resolvable from the record" for c in terms)
    lines = ["", f"# {desc}"] + [f"# warning: {w}" for w in fit.warnings]
    return "\n".join(lines + sources_toml(source, description=desc, term_notes=notes)) + "\n"


def save_fit_as_source(
    fit: SineFit,
    model_toml_path,
    *,
    body: str,
    name: str,
    out_path,
    force_per_unit: float = 1.0,
    resolvable_only: bool = False,
) -> Path:
    """Write a copy of a model file with the fit appended as a ``[[sources]]`` table; check it loads first."""
    from toolkit.model import load_model_text

    src = Path(model_toml_path)
    out = Path(out_path)
    try:
        text = src.read_text(encoding="utf-8")
    except OSError as exc:
        raise SignalError(f"{src}: cannot read the model file ({exc.strerror})") from None
    table = source_toml(
        fit, body=body, name=name, force_per_unit=force_per_unit, resolvable_only=resolvable_only
    )
    new_text = text.rstrip("\n") + "\n" + table
    model = load_model_text(
        new_text, source=str(out)
    )  # raises ModelFileError (unknown body, bad number, ...)
    if sum(s.name == name for s in model.sources) > 1:
        raise SignalError(f"{src}: already has a source named {name!r}; choose another name")
    try:
        write_atomically(out, new_text)
    except OSError as exc:
        raise SignalError(f"{out}: cannot write the model file ({exc.strerror})") from None
    return out
