"""Time-domain statistics of one channel (MATLAB Signal Analyzer set plus std, crest factor, moments).

The RMS is ``harvib.base.numeric.rms`` (one implementation, shared with ``ingest``); :func:`rms` here is
that function raising ``SignalError``: import one of the two rather than re-implementing it.
Conventions, stated once:

- ``std`` is the population standard deviation (ddof = 0), so ``rms**2 == mean**2 + std**2``.
- ``kurtosis`` is Pearson's (fourth standardised moment, a normal distribution gives 3, a sine 1.5),
  not Fisher's excess kurtosis; ``skewness`` is the third standardised moment. Both are the
  biased (moment) estimators.
- ``crest_factor`` is ``max(|x|) / rms(x)`` with the RMS about zero (a sine gives sqrt(2)).
- Times (``start_s``, ``end_s``, ``t_max_s``, ``t_min_s``) are seconds from the first sample of the
  record, sample ``i`` being at ``i / fs``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass

import numpy as np

from harvib.base.errors import HarvibError, HarvibWarning
from harvib.base.numeric import rms as base_rms
from harvib.base.samples import SampleMoments, minmax_indices, sample_moments

DETREND_CHOICES = (None, "constant", "linear")
HIGHPASS_ORDER = 4


class SignalError(HarvibError):
    """A signal or an analysis option the toolkit cannot work with (names the option and what was expected)."""


class SignalWarning(HarvibWarning):
    """A signal analysis result that is valid but needs care (short record, clamped resolution, ...)."""


def as_signal(x, fs: float, *, name: str = "signal", min_n: int = 2) -> tuple[np.ndarray, float]:
    """Validate a 1-D finite sample array and a positive sample rate; return (float64 array, fs)."""
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim != 1:
        raise SignalError(f"{name}: expected a 1-D array of samples, got shape {arr.shape}")
    if arr.size < min_n:
        raise SignalError(f"{name}: expected at least {min_n} samples, got {arr.size}")
    try:
        fs = float(fs)
    except (TypeError, ValueError):
        raise SignalError(f"{name}: fs must be a number in Hz, got {fs!r}") from None
    if not (math.isfinite(fs) and fs > 0):
        raise SignalError(f"{name}: fs must be a positive number of Hz, got {fs!r}")
    if not np.isfinite(arr).all():
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        first = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise SignalError(
            f"{name}: {bad} non-finite sample(s) (NaN/inf), first at index {first} (t = {first / fs:g} s); "
            "remove or interpolate them first"
        )
    return arr, fs


def rms(x, axis=None):
    """Root mean square sqrt(mean(x²)) (the paper's eq. for the RMS of acceleration)."""
    try:
        return base_rms(x, axis=axis)
    except HarvibError as exc:
        raise SignalError(str(exc)) from None


def window_slice(n: int, fs: float, start_s: float | None, end_s: float | None) -> slice:
    """Sample range [start_s, end_s) of a record of n samples at fs (times from the first sample)."""
    duration = n / fs
    if start_s is not None and not (0 <= float(start_s) < duration):  # NaN fails the test too
        raise SignalError(f"start_s {start_s:g} s: expected 0 <= start_s < record duration {duration:g} s")
    if end_s is not None and not (0 < float(end_s) <= duration + 0.5 / fs):
        raise SignalError(f"end_s {end_s:g} s: expected 0 < end_s <= record duration {duration:g} s")
    i0 = 0 if start_s is None else int(round(float(start_s) * fs))
    i1 = n if end_s is None else int(round(float(end_s) * fs))
    i1 = min(i1, n)
    if i1 - i0 < 2:
        raise SignalError(
            f"time window [{start_s}, {end_s}) s holds {max(i1 - i0, 0)} samples; expected at least 2"
        )
    return slice(i0, i1)


def highpass(x, fs: float, cutoff_hz: float, *, order: int = HIGHPASS_ORDER) -> np.ndarray:
    """Zero-phase Butterworth high-pass (order ``order``, run forward and backward, so -6 dB at cutoff)."""
    arr, fs = as_signal(x, fs, name="highpass")
    cutoff_hz = float(cutoff_hz)
    if not (0 < cutoff_hz < fs / 2):
        raise SignalError(f"highpass_hz={cutoff_hz:g}: expected 0 < cutoff < fs/2 = {fs / 2:g} Hz")
    import scipy.signal  # here, not at import: scipy.signal costs ~0.5 s of every `harvib stats` start

    sos = scipy.signal.butter(order, cutoff_hz, btype="highpass", fs=fs, output="sos")
    return scipy.signal.sosfiltfilt(sos, arr)


def detrend(x, kind: str | None) -> np.ndarray:
    """Remove nothing (None), the mean ("constant") or the least-squares line ("linear")."""
    if kind not in DETREND_CHOICES:
        raise SignalError(f"detrend={kind!r}: expected one of None, 'constant', 'linear'")
    arr = np.asarray(x, dtype=np.float64)
    if kind is None:
        return arr
    import scipy.signal

    return scipy.signal.detrend(arr, type=kind)


def condition(
    x,
    fs: float,
    *,
    start_s: float | None = None,
    end_s: float | None = None,
    detrend_kind: str | None = None,
    highpass_hz: float | None = None,
) -> tuple[np.ndarray, int]:
    """High-pass the whole record (if asked), cut the window, then detrend it; return (samples, first index)."""
    arr, fs = as_signal(x, fs)
    if highpass_hz is not None:
        arr = highpass(arr, fs, highpass_hz)
    sl = window_slice(arr.size, fs, start_s, end_s)
    return detrend(arr[sl], detrend_kind), sl.start


@dataclass(frozen=True, kw_only=True)
class TimeStats:
    """Time-domain statistics of one channel over one window (units of the channel, times in s)."""

    max: float
    min: float
    mean: float
    median: float
    peak_to_peak: float
    rms: float
    std: float
    crest_factor: float
    kurtosis: float
    skewness: float
    n: int
    fs: float
    t_max_s: float
    t_min_s: float
    start_s: float
    end_s: float
    unit: str = ""
    detrend: str | None = None
    highpass_hz: float | None = None

    def __post_init__(self):
        if self.n < 2 or not self.fs > 0:
            raise SignalError(f"TimeStats: expected n >= 2 and fs > 0, got n={self.n}, fs={self.fs}")

    def to_dict(self) -> dict:
        """The docs/cli.md ``stats`` keys (max … fs) followed by the extras (times, unit, conditioning)."""
        return asdict(self)


STATS_JSON_KEYS = (
    "max", "min", "mean", "median", "peak_to_peak", "rms", "std",
    "crest_factor", "kurtosis", "skewness", "n", "fs",
)  # fmt: skip


CLIP_RUN = 3  # this many consecutive samples exactly at the extreme suggest an overloaded (clipped) channel


def time_stats(
    x,
    fs: float,
    *,
    start_s: float | None = None,
    end_s: float | None = None,
    detrend: str | None = None,
    highpass_hz: float | None = None,
    unit: str = "",
) -> TimeStats:
    """Max, min, mean, median, peak-to-peak, RMS, std, crest factor, Pearson kurtosis, skewness of a window."""
    seg, i0 = condition(x, fs, start_s=start_s, end_s=end_s, detrend_kind=detrend, highpass_hz=highpass_hz)
    return segment_stats(seg, fs, first_index=i0, unit=unit, detrend=detrend, highpass_hz=highpass_hz)


def segment_stats(
    seg: np.ndarray,
    fs: float,
    *,
    first_index: int = 0,
    unit: str = "",
    detrend: str | None = None,
    highpass_hz: float | None = None,
) -> TimeStats:
    """:func:`time_stats` of samples already conditioned by :func:`condition` (which returned
    ``first_index``); ``detrend`` and ``highpass_hz`` are recorded, not applied again."""
    return moments_stats(
        sample_moments(seg), fs, first_index=first_index, unit=unit, detrend=detrend, highpass_hz=highpass_hz
    )


def moments_stats(
    m: SampleMoments,
    fs: float,
    *,
    first_index: int = 0,
    unit: str = "",
    detrend: str | None = None,
    highpass_hz: float | None = None,
) -> TimeStats:
    """:func:`segment_stats` from the samples' moments (``harvib.base.samples.sample_moments``, e.g. as the
    store keeps them for a long record): std = sqrt(m2), skewness m3/m2^1.5, Pearson kurtosis m4/m2², crest
    factor peak/RMS; a warning when ``CLIP_RUN`` samples in a row sit exactly at an extreme."""
    i0 = first_index
    fs = float(fs)
    vmax, vmin, m2, r = m.max, m.min, m.m2, m.rms
    peak = max(abs(vmax), abs(vmin))
    for label, value, run in (("maximum", vmax, m.run_at_max), ("minimum", vmin, m.run_at_min)):
        if run >= CLIP_RUN:
            warnings.warn(
                f"{run} consecutive samples sit exactly at the {label} {value:g}{(' ' + unit) if unit else ''}: "
                "the channel may be clipped (range overload); its peak values and RMS are then too low",
                SignalWarning,
                stacklevel=4,
            )
    if m2**2 > 0:  # also guards underflow of m2² for denormal-sized signals
        skew = m.m3 / m2**1.5
        kurt = m.m4 / m2**2
    else:
        skew = kurt = float("nan")
    return TimeStats(
        max=vmax,
        min=vmin,
        mean=m.mean,
        median=m.median,
        peak_to_peak=vmax - vmin,
        rms=r,
        std=math.sqrt(m2),
        crest_factor=peak / r if r > 0 else float("nan"),
        kurtosis=kurt,
        skewness=skew,
        n=m.n,
        fs=fs,
        t_max_s=(i0 + m.i_max) / fs,
        t_min_s=(i0 + m.i_min) / fs,
        start_s=i0 / fs,
        end_s=(i0 + m.n) / fs,
        unit=str(unit),
        detrend=detrend,
        highpass_hz=None if highpass_hz is None else float(highpass_hz),
    )


def minmax_envelope(t, x, max_points: int = 4000) -> tuple[np.ndarray, np.ndarray]:
    """Min/max envelope decimation (:func:`minmax_indices`): at most ``max_points`` samples of (t, x).

    A record of n <= max_points samples is returned unchanged.
    """
    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    if t.shape != x.shape or t.ndim != 1:
        raise ValueError(
            f"minmax_envelope: t and x must be 1-D arrays of the same length, got {t.shape} and {x.shape}"
        )
    if max_points < 2:
        raise ValueError(f"minmax_envelope: max_points must be >= 2, got {max_points}")
    if x.size <= max_points:
        return t, x
    idx = minmax_indices(x, max_points)
    return t[idx], x[idx]


def minmax_band(t, x, max_points: int = 4000) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The :func:`minmax_envelope` of a long record as a band: (bin time, bin minimum, bin maximum).

    Each bin's time is the mean of its two extreme samples' times. None when the record is short
    enough (n <= ``max_points``) to be drawn sample by sample.
    """
    te, xe = minmax_envelope(t, x, max_points)
    if te.size == np.asarray(t).size:
        return None
    te, xe = te.reshape(-1, 2), xe.reshape(-1, 2)
    return te.mean(axis=1), xe.min(axis=1), xe.max(axis=1)
