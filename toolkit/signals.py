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


def longest_run_at(x: np.ndarray, value: float) -> int:
    """Length of the longest run of consecutive samples equal to ``value``."""
    idx = np.flatnonzero(x == value)
    if idx.size == 0:
        return 0
    breaks = np.flatnonzero(np.diff(idx) != 1)
    starts = np.concatenate(([0], breaks + 1))
    ends = np.concatenate((breaks, [idx.size - 1]))
    return int((ends - starts).max() + 1)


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
    i0 = first_index
    fs = float(fs)
    n = seg.size
    i_max = int(np.argmax(seg))
    i_min = int(np.argmin(seg))
    vmax = float(seg[i_max])
    vmin = float(seg[i_min])
    mean = float(np.mean(seg))
    dev = seg - mean
    dev2 = dev * dev
    m2 = float(np.mean(dev2))
    m3 = float(np.dot(dev2, dev)) / n
    m4 = float(np.dot(dev2, dev2)) / n
    r = rms(seg)
    peak = max(abs(vmax), abs(vmin))
    if vmax > vmin:
        for label, value in (("maximum", vmax), ("minimum", vmin)):
            run = longest_run_at(seg, value)
            if run >= CLIP_RUN:
                warnings.warn(
                    f"{run} consecutive samples sit exactly at the {label} {value:g}{(' ' + unit) if unit else ''}: "
                    "the channel may be clipped (range overload); its peak values and RMS are then too low",
                    SignalWarning,
                    stacklevel=3,
                )
    if m2**2 > 0:  # also guards underflow of m2² for denormal-sized signals
        skew = m3 / m2**1.5
        kurt = m4 / m2**2
    else:
        skew = kurt = float("nan")
    return TimeStats(
        max=vmax,
        min=vmin,
        mean=mean,
        median=float(np.median(seg)),
        peak_to_peak=vmax - vmin,
        rms=r,
        std=math.sqrt(m2),
        crest_factor=peak / r if r > 0 else float("nan"),
        kurtosis=kurt,
        skewness=skew,
        n=n,
        fs=fs,
        t_max_s=(i0 + i_max) / fs,
        t_min_s=(i0 + i_min) / fs,
        start_s=i0 / fs,
        end_s=(i0 + n) / fs,
        unit=str(unit),
        detrend=detrend,
        highpass_hz=None if highpass_hz is None else float(highpass_hz),
    )


def minmax_indices(x, max_points: int = 4000) -> np.ndarray:
    """Indices of the samples a min/max decimation keeps: at most ``max_points``, each bucket's extremes in time order.

    ``x`` of n <= max_points samples: every index. Otherwise buckets of k = ceil(n / (max_points // 2))
    consecutive samples (the last one shorter) each give the index of their minimum and of their maximum,
    the earlier first, so every peak of the record is kept. The full buckets are one reshaped view
    (no copy): a 36-million-sample record takes tens of milliseconds.
    """
    x = np.asarray(x)
    if x.ndim != 1:
        raise ValueError(f"minmax_indices: x must be 1-D, got shape {x.shape}")
    if max_points < 2:
        raise ValueError(f"minmax_indices: max_points must be >= 2, got {max_points}")
    n = x.size
    if n <= max_points:
        return np.arange(n)
    k = -(-n // (max_points // 2))  # bucket length: ceil
    full = n // k
    body = x[: full * k].reshape(full, k)
    starts = np.arange(full) * k
    i_min, i_max = starts + body.argmin(axis=1), starts + body.argmax(axis=1)
    if full * k < n:  # the last, shorter bucket
        tail = x[full * k :]
        i_min = np.append(i_min, full * k + int(tail.argmin()))
        i_max = np.append(i_max, full * k + int(tail.argmax()))
    return np.column_stack([np.minimum(i_min, i_max), np.maximum(i_min, i_max)]).ravel()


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
