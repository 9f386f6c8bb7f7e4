"""The level ``nonlinear``: the full free-boundary problem of :mod:`.film` as a level.

Any slope for a0/b0 >= 0.3, a free-slip substrate, the free-slip wall at S0, either depth
datum, with surface profiles. Its estimated error is the finest its measured resolutions reach
(:func:`plgafit.healing.levels.film.resolution_for`); a run is cached, so every temperature
history of one pore reuses it.
"""

from __future__ import annotations

import numpy as np

from plgafit.errors import UsageError
from plgafit.healing.levels import Level, Solution, check_profiles_reached
from plgafit.healing.levels.film import resolution_for, simulate

__all__ = ["DATUM_TEXT", "FINEST", "LEVEL", "check_rtol"]


#: The smallest error of the healing times the finest measured resolution reaches (2.6e-4 at
#: n = 24, rtol = 3e-5; :func:`resolution_for`).
FINEST = 2.6e-4
#: How each depth datum reads in an output.
DATUM_TEXT = {
    "initial": "depth on the axis from the initial free surface z = H0 (free-slip wall at "
               "S0 = {S:g} a0)",
    "wall": "depth on the axis from the free surface at the wall (free-slip wall at "
            "S0 = {S:g} a0)",
}
#: The runs of the last geometries: every temperature history reuses one.
_CACHE: dict = {}


def check_rtol(rtol: float) -> None:
    """Refuse a tolerance finer than the finest measured resolution reaches."""
    if rtol < FINEST:
        raise UsageError(f"a tolerance of {rtol:g} is below the {FINEST:g} that the "
                         "nonlinear level's finest measured resolution reaches")


def _solve(geometry, request) -> Solution:
    check_rtol(request.rtol)
    key = (geometry, request.fractions, request.rtol, request.profile_xi, request.datum)
    run = _CACHE.get(key)
    if run is None:
        run = simulate(geometry.a0, geometry.b0, geometry.H0, S0=geometry.S0,
                       fractions=request.fractions, resolution=resolution_for(request.rtol),
                       profiles=request.profile_xi, progress=request.progress,
                       datum=request.datum, time_budget=request.time_budget)
        if len(_CACHE) >= 8:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = run
    check_profiles_reached(request.profile_t, request.profile_xi, float(np.max(run.events)),
                           request.fractions[-1])
    shapes = {t: run.profiles[min(run.profiles, key=lambda k, x=x: abs(k - x))]
              for t, x in zip(request.profile_t, request.profile_xi, strict=True)}
    S = (geometry.S0 or 10 * geometry.a0) / geometry.a0
    return Solution(run.events, run.xi, run.depth, DATUM_TEXT[request.datum].format(S=S),
                    (f"volume drift {run.volume_drift:.1e} V0; {run.steps} steps, up to "
                     f"{run.max_nodes} nodes",), shapes)


#: The level ``nonlinear``: the full free-boundary problem by boundary integrals, any slope for
#: a0/b0 >= 0.3, free-slip substrate, free-slip wall at S0, either depth datum, with surface
#: profiles. Its estimated error is the finest its measured resolutions reach.
LEVEL = Level("nonlinear", bases=("free-slip",), datums=("initial", "wall"), profiles=True,
              auto=True, error_estimate=lambda geometry, curves=None: FINEST, solve=_solve,
              accepted=lambda geometry, err, rtol: "the full free-boundary problem",
              rejected=lambda geometry, err, rtol: "beyond the nonlinear level",
              outside=lambda geometry: "")
