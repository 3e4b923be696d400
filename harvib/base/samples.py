"""Sample reductions both the store (at write time) and the toolkit (on any window) compute, defined once so
the two give the same bits: the min/max decimation of a plot and the moments of ``toolkit.signals.time_stats``."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from harvib.base.numeric import rms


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


def longest_run_at(x: np.ndarray, value: float) -> int:
    """Length of the longest run of consecutive samples equal to ``value``."""
    idx = np.flatnonzero(x == value)
    if idx.size == 0:
        return 0
    breaks = np.flatnonzero(np.diff(idx) != 1)
    starts = np.concatenate(([0], breaks + 1))
    ends = np.concatenate((breaks, [idx.size - 1]))
    return int((ends - starts).max() + 1)


@dataclass(frozen=True, kw_only=True)
class SampleMoments:
    """What ``toolkit.signals.segment_stats`` derives its statistics from, for n samples: the extremes and where
    they are (first occurrence), the mean, the central moments m2, m3, m4 (1/n sums), the RMS, the median, and
    the longest runs of samples exactly at the maximum and at the minimum (0 for a constant signal)."""

    n: int
    i_max: int
    i_min: int
    max: float
    min: float
    mean: float
    m2: float
    m3: float
    m4: float
    rms: float
    median: float
    run_at_max: int
    run_at_min: int

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> SampleMoments:
        """Back from :meth:`to_dict` (``ValueError``/``TypeError``/``KeyError`` when a field is missing or wrong)."""
        ints = {"n", "i_max", "i_min", "run_at_max", "run_at_min"}
        out = {}
        for name in cls.__dataclass_fields__:
            v = d[name]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise TypeError(f"{name}: expected a number, got {type(v).__name__}")
            if name in ints and (not isinstance(v, int) or v < 0):
                raise ValueError(f"{name}: expected a count >= 0, got {v!r}")
            out[name] = v if name in ints else float(v)
        if out["n"] < 1 or not (out["i_max"] < out["n"] and out["i_min"] < out["n"]):
            raise ValueError(
                f"n={out['n']}, i_max={out['i_max']}, i_min={out['i_min']}: expected indices < n"
            )
        return cls(**out)


def sample_moments(seg: np.ndarray) -> SampleMoments:
    """The moments of 1-D float64 samples (at least one), in the one order of operations every caller shares."""
    seg = np.asarray(seg)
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
    del dev, dev2
    runs = (longest_run_at(seg, vmax), longest_run_at(seg, vmin)) if vmax > vmin else (0, 0)
    return SampleMoments(
        n=n, i_max=i_max, i_min=i_min, max=vmax, min=vmin, mean=mean, m2=m2, m3=m3, m4=m4,
        rms=rms(seg), median=float(np.median(seg)), run_at_max=runs[0], run_at_min=runs[1],
    )  # fmt: skip
