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
