"""Numeric helpers every layer needs (nothing here imports scipy)."""

from __future__ import annotations

import math

import numpy as np

from harvib.base.errors import HarvibError


def rms(x, axis=None):
    """Root mean square sqrt(mean(x²)) (the paper's eq. for the RMS of acceleration)."""
    arr = np.asarray(x, dtype=np.float64)
    if axis is None:
        flat = arr.ravel()
        if flat.size == 0:
            raise HarvibError("rms: empty array")
        return float(math.sqrt(float(np.dot(flat, flat)) / flat.size))
    return np.sqrt(np.mean(np.square(arr), axis=axis))


def format_with_se(value, se, *, se_digits: int = 2, fallback_digits: int = 4, max_decimals: int = 12) -> str:
    """``value`` printed to the decimal place of the ``se_digits``-th significant digit of its standard
    error (15.362 ± 0.00012 -> "15.36200"); without a finite positive SE, ``fallback_digits``
    significant digits. (The GUM's rule, JCGM 100:2008 7.2.6: an uncertainty with at most two
    significant digits, the result rounded to match.)"""
    v = float(value)
    if not math.isfinite(v):
        return "n/a"
    s = float(se) if se is not None else math.nan
    if not (math.isfinite(s) and s > 0):
        return f"{v:.{fallback_digits}g}"
    decimals = min(max_decimals, se_digits - 1 - math.floor(math.log10(s)))
    if decimals >= 0:
        return f"{v:.{decimals}f}"
    step = 10.0 ** (-decimals)
    return f"{round(v / step) * step:.0f}"


def format_se(se, *, se_digits: int = 2) -> str:
    """A standard error to ``se_digits`` significant digits ("n/a" when not finite)."""
    s = float(se) if se is not None else math.nan
    return f"{s:.{se_digits}g}" if math.isfinite(s) else "n/a"
