"""The ``table`` level: master curves of the nonlinear level, interpolated.

Stokes flow is linear in γ/μ and has no intrinsic length, so the healing of a half-ellipsoidal
pore inside a free-slip wall at S0 = 10 a0 depends on the geometry only through a0/b0 and
H0/b0, and on time only through τ = ξ/V0^(1/3) = t γ/(μ V0^(1/3)) (paper Fig. 4a; ξ = ∫ γ/μ dt).
``plgafit table build`` (:mod:`plgafit.healing.levels.table_build`, with the grid of
``scripts/master_curves_grid.json``) runs :func:`plgafit.healing.levels.film.simulate` over a grid
of a0/b0 and H0/b0 and stores, for each, τ at a fixed list of healing fractions f (the depth on the
axis, from the initial free surface H0, has fallen to (1 − f) b0) in
``healing/levels/data/master_curves.json``, together with the measured error of the interpolation
against fresh nonlinear runs off the grid.

Interpolation is tricubic in (ln a0/b0, ln H0/b0, q) of ln τ, with q = −ln(1 − f), in which
ln τ is smooth and nearly linear late in the healing. It is vectorised: one call serves any
number of geometries and fractions (≥ 10⁵ lookups/s, see benchmarks/healing_work_precision.py).
The grid runs from a0/b0 = 0.35, not 0.2: pores narrower than a0/b0 = 0.3 zip shut through a
cusp that the nonlinear level does not follow (:data:`plgafit.healing.levels.film.ASPECT_MIN`), and
at 0.3 a single run costs minutes. Cells the nonlinear level could not fill would be absent,
and a request that needs them is outside the table.
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from importlib import resources

import numpy as np

from plgafit.errors import UsageError
from plgafit.healing.levels import Level, Solution

__all__ = ["MasterCurves", "datum_text", "depth_ratio", "error_estimate", "healing_tau",
           "healing_xi", "load", "read"]

_FILE = "master_curves.json"


class MasterCurves:
    """The tabulated τ(a0/b0, H0/b0, f) and its interpolant.

    Parameters
    ----------
    data : dict
        The content of ``master_curves.json`` (see ``scripts/make_healing_table.py``).
    """

    def __init__(self, data: dict) -> None:
        from scipy.interpolate import RegularGridInterpolator

        self.meta = {k: v for k, v in data.items() if k != "tau"}
        self.aspect = np.asarray(data["aspect"], dtype=float)         # a0/b0
        self.thickness = np.asarray(data["thickness"], dtype=float)   # H0/b0
        self.fractions = np.asarray(data["fractions"], dtype=float)
        tau = np.array([[[np.nan if v is None else v for v in row] for row in plane]
                        for plane in data["tau"]], dtype=float)
        self.tau = tau
        self.S0_over_a0 = float(data["S0_over_a0"])
        self.error = float(data["interpolation_error"])
        self._q = -np.log1p(-self.fractions)
        # tricubic where every axis has the 4 nodes it needs; a smaller (user) grid, trilinear
        self.method = "cubic" if min(self.aspect.size, self.thickness.size,
                                     self.fractions.size) >= 4 else "linear"
        self._interp = RegularGridInterpolator(
            (np.log(self.aspect), np.log(self.thickness), self._q), np.log(tau),
            method=self.method, bounds_error=False, fill_value=np.nan)

    def covers(self, aspect, thickness, fraction=None) -> np.ndarray:
        """Whether each point lies inside the grid and away from its empty cells."""
        aspect, thickness = np.asarray(aspect, float), np.asarray(thickness, float)
        f = self.fractions[-1] if fraction is None else np.asarray(fraction, float)
        return np.isfinite(self._log_tau(aspect, thickness, f))

    def _log_tau(self, aspect, thickness, fraction):
        a, h, f = np.broadcast_arrays(np.log(aspect), np.log(thickness),
                                      -np.log1p(-np.asarray(fraction, dtype=float)))
        pts = np.stack([a.ravel(), h.ravel(), f.ravel()], axis=-1)
        return self._interp(pts).reshape(a.shape)

    def tau_or_nan(self, aspect, thickness, fraction) -> np.ndarray:
        """τ at each broadcast point, NaN where the table does not cover it (one
        interpolation for the lookup and the coverage of many pores)."""
        return np.exp(self._log_tau(aspect, thickness, fraction))

    def tau_at(self, aspect, thickness, fraction) -> np.ndarray:
        """τ85-style normalised times (ξ/V0^(1/3)), vectorised over broadcast inputs.

        Raises
        ------
        UsageError
            If any point lies outside the table.
        """
        out = np.exp(self._log_tau(aspect, thickness, fraction))
        if not np.all(np.isfinite(out)):
            a, h, f = np.broadcast_arrays(aspect, thickness, fraction)
            bad = np.argwhere(~np.isfinite(out))[0]
            idx = tuple(bad)
            raise UsageError(
                f"a0/b0 = {float(a[idx]):.4g}, H0/b0 = {float(h[idx]):.4g}, fraction "
                f"{float(f[idx]):.4g} is outside the master-curve table (a0/b0 "
                f"{self.aspect[0]:g}-{self.aspect[-1]:g}, H0/b0 {self.thickness[0]:g}-"
                f"{self.thickness[-1]:g}, fractions {self.fractions[0]:g}-"
                f"{self.fractions[-1]:g}, minus the cells of narrow pores that zip shut); "
                "use level='nonlinear'")
        return out


@lru_cache(maxsize=1)
def _shipped() -> MasterCurves:
    text = resources.files("plgafit.healing.levels").joinpath("data", _FILE).read_text("utf-8")
    return MasterCurves(json.loads(text))


def load(curves: MasterCurves | None = None) -> MasterCurves:
    """``curves``, or the master curves shipped with the package."""
    return _shipped() if curves is None else curves


def read(path) -> MasterCurves:
    """Master curves from a file ``plgafit table build`` wrote (``heal --table FILE``).

    Raises
    ------
    LoaderError
        For a file that is not such a table (the error names the key).
    """

    from plgafit.atomic import read_input
    from plgafit.errors import LoaderError

    raw = read_input(path, cap=64 << 20, fail=lambda why: LoaderError(path, why))
    try:
        data = json.loads(raw.decode("utf-8"))
    except (ValueError, RecursionError) as exc:
        raise LoaderError(path, f"not a master-curve table: {exc}") from None
    if not isinstance(data, dict) or data.get("schema") != "plgafit.master-curves/1":
        raise LoaderError(path, "/schema: 'plgafit.master-curves/1' (from plgafit table "
                                "build) was expected")
    try:
        return MasterCurves(data)
    except (KeyError, TypeError, ValueError) as exc:
        raise LoaderError(path, f"not a complete master-curve table ({exc})") from None


def _key(geometry):
    S0 = geometry.S0 if geometry.S0 is not None else 10.0 * geometry.a0
    return geometry.a0 / geometry.b0, geometry.H0 / geometry.b0, S0 / geometry.a0


def error_estimate(geometry, fraction: float = 0.85, curves=None) -> float | None:
    """The table's relative error in the healing times for this geometry, None if outside."""
    table = load(curves)
    aspect, thickness, s0 = _key(geometry)
    if geometry.base != "free-slip" or not math.isclose(s0, table.S0_over_a0, rel_tol=1e-9):
        return None
    if not bool(table.covers(aspect, thickness, fraction)):
        return None
    return table.error


def datum_text(curves=None) -> str:
    """The depth datum of the tabulated curves, in words."""
    meta = load(curves).meta
    return meta.get("datum_text", meta.get("datum", "?")) + (
        f" (free-slip wall at S0 = {load(curves).S0_over_a0:g} a0)")


def healing_tau(geometry, fractions, curves=None) -> np.ndarray:
    """τ = ξ/V0^(1/3) at which each healing fraction is reached."""
    aspect, thickness, _ = _key(geometry)
    return load(curves).tau_at(aspect, thickness, np.asarray(fractions, dtype=float))


def healing_xi(geometry, fractions, curves=None) -> np.ndarray:
    """Reduced times ξ (m) at which each healing fraction is reached."""
    return healing_tau(geometry, fractions, curves) * geometry.V0 ** (1.0 / 3.0)


def depth_ratio(geometry, xi, curves=None) -> np.ndarray:
    """Depth over b0 at reduced times ξ (m), from the tabulated curve of this geometry."""
    table = load(curves)
    aspect, thickness, _ = _key(geometry)
    f = table.fractions
    tau = table.tau_at(aspect, thickness, f)
    x = np.asarray(xi, dtype=float) / geometry.V0 ** (1.0 / 3.0)
    # before the first tabulated fraction the depth falls from 1 at τ = 0
    tt = np.concatenate([[0.0], tau])
    dd = np.concatenate([[1.0], 1.0 - f])
    if np.any(x > tt[-1] * (1 + 1e-12)):
        raise UsageError(f"the table stops at {f[-1]:g} healing (tau = {tt[-1]:.4g})")
    return np.interp(x, tt, dd)


def _solve(geometry, request) -> Solution:
    curves = request.curves
    xi = healing_xi(geometry, np.array(request.fractions), curves)
    xi_curve = np.linspace(0.0, float(np.max(xi)), request.curve_points)
    return Solution(xi, xi_curve, depth_ratio(geometry, xi_curve, curves), datum_text(curves),
                    ("master curves of the nonlinear level, interpolated"
                     + ("" if curves is None else " (a table given)"),))


def _shape(geometry) -> str:
    return f"a0/b0 = {1 / geometry.slope:.3g}, H0/b0 = {geometry.H0 / geometry.b0:.3g}"


#: The level ``table``: master curves of the nonlinear level, interpolated (free-slip base,
#: the initial datum, the wall at the table's S0).
LEVEL = Level("table", bases=("free-slip",), datums=("initial",), profiles=False, auto=True,
              error_estimate=lambda geometry, curves=None: error_estimate(geometry,
                                                                          curves=curves),
              solve=_solve,
              accepted=lambda geometry, err, rtol: (
                  f"the master-curve table covers {_shape(geometry)} with error {err:.2g}"),
              rejected=lambda geometry, err, rtol: (
                  "outside the table" if err is None else f"table error {err:.2g} > tolerance"),
              outside=lambda geometry: (
                  f"the master-curve table does not cover {_shape(geometry)} ({geometry.base} "
                  "base): use --level auto (or nonlinear)"))
