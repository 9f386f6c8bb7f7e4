"""Signal analysis of a TGA run: its temperature programme as ramps and isothermal holds.

:func:`tga_segments` splits the time and temperature arrays of a run into segments from the
smoothed heating rate, honouring the segment boundaries a file marks and the set points it
states. It knows nothing of files or columns.
"""

from __future__ import annotations

import itertools

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.types import TGASegment


def tga_segments(t: np.ndarray, T: np.ndarray, hints: list[int] | None = None,
                 rate_threshold: float = 0.5 / 60.0, min_duration: float = 60.0,
                 setpoints: list[float] | None = None):
    """Split a TGA run into ramps and isothermal holds.

    A hold is a stretch where the temperature rate, smoothed over about a minute, stays below
    ``rate_threshold`` (K/s; 0.5 K/min by default) for at least ``min_duration`` seconds.
    ``hints`` are row indices where the file marks a segment boundary (UA marker rows, a NETZSCH
    segment column); a hold never spans one, and a marked segment that is still for at least 80 %
    of its rows is one hold as a whole. ``setpoints`` (K) are the programmed temperatures the
    file states; a segment within 2 K of one takes it as its nominal temperature.
    """
    n = t.size
    if n < 3:
        return [TGASegment(0, n, "ramp", float(np.median(T)) if n else float("nan"), 0.0)]
    setpoints = setpoints or []
    span = max(float(t[-1] - t[0]), 1e-12)
    dt_med = max(float(np.median(np.diff(t))), span / n * 1e-3, 1e-9)
    half = max(1, round(30.0 / dt_med))
    idx = np.arange(n)
    lo = np.clip(idx - half, 0, n - 1)
    hi = np.clip(idx + half, 0, n - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = (T[hi] - T[lo]) / (t[hi] - t[lo])
    still = np.abs(np.nan_to_num(rate, nan=np.inf)) < rate_threshold
    cuts = sorted({0, n, *[h for h in (hints or []) if 0 < h < n]})
    segments: list[TGASegment] = []
    for a, b in itertools.pairwise(cuts):
        if hints and still[a:b].mean() >= 0.8 and t[b - 1] - t[a] >= min_duration:
            # A segment the file itself marks, and still for most of its length: the programmed
            # hold, including the settling after the ramp's overshoot.
            segments.append(_segment(t, T, a, b, "isothermal", setpoints))
            continue
        edges = np.flatnonzero(np.diff(np.r_[False, still[a:b], False].astype(np.int8)))
        runs = [(a + s, a + e) for s, e in zip(edges[::2], edges[1::2], strict=True)]
        runs = [(s, e) for s, e in runs if t[e - 1] - t[s] >= min_duration]
        pos = a
        for s, e in runs:
            if s > pos:
                segments.append(_segment(t, T, pos, s, "ramp", setpoints))
            segments.append(_segment(t, T, s, e, "isothermal", setpoints))
            pos = e
        if pos < b:
            segments.append(_segment(t, T, pos, b, "ramp", setpoints))
    return segments


def _segment(t, T, a, b, kind, setpoints=None):
    """Rows ``a:b`` as one segment of ``kind``.

    The nominal temperature is the set point within 2 K of the median temperature, else the
    median to the nearest 0.5 °C.
    """
    med = float(np.median(T[a:b]))
    near = [sp for sp in setpoints or () if abs(sp - med) <= 2.0]
    if near:
        nominal = min(near, key=lambda sp: abs(sp - med))
    else:
        nominal = round(2.0 * (med - ZERO_CELSIUS)) / 2.0 + ZERO_CELSIUS
    return TGASegment(start=int(a), stop=int(b), kind=kind, temperature=med,
                      duration=float(t[b - 1] - t[a]), nominal=nominal)
