"""The timing loop the benchmarks share: best of ``repeat`` wall-clock runs (``time.perf_counter``)."""

from __future__ import annotations

import time


def best_time(fn, repeat: int) -> tuple[float, object]:
    """``(seconds, output)``: the fastest of ``repeat`` calls of ``fn()`` and the last call's result."""
    best, out = float("inf"), None
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out
