"""The search interval of one model parameter, shared by the model file, the optimiser and calibration.

Validated once, here: finite, ``0 <= low < high`` (stiffness and damping cannot be negative),
and ``low > 0`` on a log scale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harvib.base.errors import HarvibError

SCALES = ("linear", "log")


class RangeError(HarvibError):
    """A parameter range that cannot be searched (the message names the parameter and the rule)."""


@dataclass(frozen=True, kw_only=True)
class ParameterRange:
    """A search interval [low, high] of one model parameter, searched on a linear or log scale."""

    name: str
    low: float
    high: float
    scale: str = "linear"

    def __post_init__(self):
        try:
            low, high = float(self.low), float(self.high)
        except (TypeError, ValueError):
            raise RangeError(f"parameter {self.name}: range {self.low!r}:{self.high!r}: expected numbers") from None
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise RangeError(f"parameter {self.name}: range {low:g}:{high:g}: expected low < high, both finite")
        if low < 0:
            raise RangeError(f"parameter {self.name}: range {low:g}:{high:g}: stiffness and damping cannot be negative")
        if self.scale not in SCALES:
            raise RangeError(f"parameter {self.name}: scale {self.scale!r}: expected linear or log")
        if self.scale == "log" and low <= 0:
            raise RangeError(f"parameter {self.name}: a log scale needs low > 0, got {low:g}")

    def from_unit(self, u):
        """Map u in [0, 1] to the range (uniform in the value, or in its logarithm)."""
        u = np.asarray(u, dtype=float)
        if self.scale == "log":
            lo, hi = math.log(self.low), math.log(self.high)
            return np.clip(np.exp(lo + u * (hi - lo)), self.low, self.high)
        return self.low + u * (self.high - self.low)

    def to_unit(self, x):
        """The inverse of :meth:`from_unit`."""
        x = np.asarray(x, dtype=float)
        if self.scale == "log":
            lo, hi = math.log(self.low), math.log(self.high)
            return (np.log(x) - lo) / (hi - lo)
        return (x - self.low) / (self.high - self.low)

    def to_dict(self) -> dict:
        return {"name": self.name, "low": self.low, "high": self.high, "scale": self.scale}


def parse_range(text: str) -> ParameterRange:
    """``"k4=2000:4000"`` or ``"k4=2000:4000:log"``."""
    name, sep, rest = text.partition("=")
    parts = rest.split(":")
    if not sep or not name.strip() or len(parts) not in (2, 3):
        raise RangeError(f"parameter range {text!r}: expected NAME=LOW:HIGH or NAME=LOW:HIGH:log, e.g. k4=2000:4000")
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise RangeError(f"parameter range {text!r}: LOW and HIGH must be numbers") from None
    scale = parts[2].strip().lower() if len(parts) == 3 else "linear"
    return ParameterRange(name=name.strip(), low=low, high=high, scale=scale)
