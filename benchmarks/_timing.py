"""The timing helper the benchmark scripts share (each runs as ``python benchmarks/NAME.py``,
so this folder is on ``sys.path``)."""

from __future__ import annotations

import time


def best_of(fn, repeat: int = 5):
    """Best wall time (s) of ``fn()`` over ``repeat`` runs, and its (last) result."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out
