r"""The thin-film level: a wide pore in a thin film (a0/H0 ≳ 5), by long-wave theory.

When the pore is wide against the film under it, the flow is long-wave: the film's thickness
h(r, t) carries the problem, and the pore may be as deep as the film (the linear level needs
b0 ≪ a0 and b0 ≪ H0; the nonlinear level needs many elements along a long, thin film and is
slow). The capillary pressure under the free surface is p = −γ ∇²h (small slopes). Each base
condition has its own long-wave limit (the thin-film limits of the linear level's factor F,
:mod:`plgafit.healing.levels.small_slope`):

``no-slip`` (lubrication)
    Poiseuille flux under the pressure gradient, q = −h³ ∂p/∂r / (3μ), and

        ∂h/∂t = −(γ/3μ) (1/r) ∂/∂r [ r h³ ∂(∇²h)/∂r ],

    whose small-amplitude modes decay at s = γ k⁴ H³/(3μ): F = (2/3)(kH)³.
``free-slip`` (a stretching sheet)
    The film slides on the base as a plug, u(r, t), with the depth-integrated membrane forces
    of a viscous sheet, N_rr = 2μh(2u_r + u/r) and N_θθ = 2μh(u_r + 2u/r), in balance with
    the pressure: ∂N_rr/∂r + (N_rr − N_θθ)/r = h ∂p/∂r; then ∂h/∂t = −(1/r) ∂(r h u)/∂r. Its
    small-amplitude modes decay at s = γ k² H/(4μ): F = kH/2.

Both are solved in reduced time ξ = ∫ γ/μ dt with lengths in H0, on r ∈ [0, S0] (S0 = 10 a0,
no flux at S0 as the nonlinear level's wall), by finite volumes of uniform width and stiff
implicit integration (:func:`scipy.integrate.solve_ivp`, ``Radau``). The depth is read on the
axis from the initial free surface (the default datum). The error against the nonlinear level
on thin films is measured in ``tests/healing/test_thinfilm.py`` and stated as
:data:`ERROR_FREE_SLIP`; at small amplitude the level reduces to the linear one (same test),
which for the no-slip base leaves the long-wave error :data:`NO_SLIP_C` (H0/a0)².
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from plgafit.errors import HealingError, UsageError
from plgafit.healing.levels import Level, Solution

__all__ = ["ERROR_FREE_SLIP", "MODEL", "THIN_MIN", "ThinFilmRun", "error_estimate", "simulate"]

#: Smallest a0/H0 for which the long-wave theory is offered; below it the film is not thin
#: against the pore.
THIN_MIN = 5.0
#: Relative error of the free-slip (sheet) level's healing times (50-85 %) for a0/H0 >= 5,
#: any depth up to 0.75 H0: bounds the departures from the nonlinear level measured in
#: tests/healing/test_thinfilm.py (largest 1.1 %, at a0/H0 = 5, b0/H0 = 0.5).
ERROR_FREE_SLIP = 0.02
#: The no-slip (lubrication) level's long-wave error, ≈ C (H0/a0)²: its t50 falls short of the
#: linear level's at small slope by 23 % at a0/H0 = 5 and 6 % at 10 (the next term of
#: F = (2/3)(kH)³ (1 − (9/5)(kH)² + …) over the pore's spectrum), so C = 6. The nonlinear
#: level has no no-slip base, so at large depth this is not checked beyond the linear limit.
NO_SLIP_C = 6.0
#: The model of each base, in words.
MODEL = {"free-slip": "a stretching sheet on a free-slip base",
         "no-slip": "lubrication on a no-slip base"}


def error_estimate(geometry) -> float | None:
    """The level's estimated relative error for this pore, None outside its domain (a0/H0 <
    :data:`THIN_MIN`, or a pore as deep as the film)."""
    A = geometry.a0 / geometry.H0
    if A < THIN_MIN or geometry.b0 > 0.75 * geometry.H0:
        return None
    return ERROR_FREE_SLIP if geometry.base == "free-slip" else NO_SLIP_C / A**2


@dataclass(frozen=True)
class ThinFilmRun:
    """One thin-film solution: reduced times (m) of the fractions, and the healing curve."""

    events: np.ndarray
    xi: np.ndarray
    depth: np.ndarray
    cells: int


def _grid(S: float, n: int):
    edges = np.linspace(0.0, S, n + 1)
    return edges, 0.5 * (edges[:-1] + edges[1:]), edges[1] - edges[0]


def _laplacian(h: np.ndarray, edges: np.ndarray, rc: np.ndarray, dr: float) -> np.ndarray:
    """∇²h at the cell centres, with zero slope at r = 0 and at the wall."""
    g = np.zeros(h.size + 1)
    g[1:-1] = np.diff(h) / dr
    return np.diff(edges * g) / (rc * dr)


def _rhs_no_slip(h, edges, rc, dr):
    lap = _laplacian(h, edges, rc, dr)
    he = 0.5 * (h[:-1] + h[1:])
    flux = np.zeros(h.size + 1)
    # q = (h³/3) ∂(∇²h)/∂r at the inner faces; none through the axis or the wall
    flux[1:-1] = he**3 / 3.0 * np.diff(lap) / dr
    return -np.diff(edges * flux) / (rc * dr)


def _sheet_velocity(h, edges, rc, dr):
    """The plug velocity u at the faces (0 at the axis and the wall) from the sheet's force
    balance (1/r) ∂(r N_rr)/∂r − N_θθ/r = h ∂p/∂r, p = −∇²h: a tridiagonal system.

    N_rr = 2h (2 u_r + u/r) at each cell centre (u_r and u from its two faces), and
    N_θθ = 2h (u_r + 2u/r) at each inner face (u_r centred on it).
    """
    from scipy.linalg import solve_banded

    n = h.size
    lap = _laplacian(h, edges, rc, dr)
    ri = edges[1:-1]                               # inner faces 1..n-1
    hi = 0.5 * (h[:-1] + h[1:])
    # N_rr,c = cl_c u_c + cr_c u_{c+1} (faces c and c+1 of cell c)
    cl = 2 * h * (-2 / dr + 0.5 / rc)
    cr = 2 * h * (2 / dr + 0.5 / rc)
    right, left = rc[1:] / (ri * dr), rc[:-1] / (ri * dr)   # weights of cells i and i-1
    sub = -left * cl[:-1] + hi / (ri * dr)                  # coefficient of u_{i-1}
    diag = right * cl[1:] - left * cr[:-1] - 4 * hi / ri**2  # of u_i
    sup = right * cr[1:] - hi / (ri * dr)                   # of u_{i+1}
    ab = np.zeros((3, n - 1))
    ab[0, 1:] = sup[:-1]
    ab[1] = diag
    ab[2, :-1] = sub[1:]
    rhs = -hi * np.diff(lap) / dr
    u = np.zeros(n + 1)
    u[1:-1] = solve_banded((1, 1), ab, rhs)
    return u


def _rhs_free_slip(h, edges, rc, dr):
    u = _sheet_velocity(h, edges, rc, dr)
    he = np.zeros(h.size + 1)
    he[1:-1] = 0.5 * (h[:-1] + h[1:])
    return -np.diff(edges * he * u) / (rc * dr)


def simulate(a0: float, b0: float, H0: float, *, base: str = "free-slip", fractions=(0.85,),
             S0: float | None = None, cells: int | None = None,
             rtol: float = 1e-6) -> ThinFilmRun:
    """The thin-film solution of one half-ellipsoidal pore: reduced times ξ_f (m) at which
    the axis depth from the initial surface has fallen to (1 − f) b0, and the curve.

    Raises
    ------
    UsageError
        For a pore as deep as the film, or a base that is not free-slip or no-slip.
    HealingError
        If the film ruptures (its thickness reaches 0) or a fraction is not reached.
    """
    from scipy.integrate import solve_ivp

    if not (0 < b0 < H0):
        raise UsageError(f"the pore (b0 = {b0:g} m) must be shallower than the film "
                         f"(H0 = {H0:g} m)")
    if base not in ("free-slip", "no-slip"):
        raise UsageError(f"base must be 'free-slip' or 'no-slip', not {base!r}")
    fr = np.sort(np.atleast_1d(np.asarray(fractions, dtype=float)))
    A, B = a0 / H0, b0 / H0
    S = (10.0 * a0 if S0 is None else S0) / H0
    # 40 cells per pore half-width (the convergence study of tests/healing/test_thinfilm.py)
    n = cells or round(40 * S / A)
    edges, rc, dr = _grid(S, n)
    h0 = 1.0 - B * np.sqrt(np.clip(1.0 - (rc / A) ** 2, 0.0, None))
    rhs = _rhs_no_slip if base == "no-slip" else _rhs_free_slip

    def axis_depth(h):
        return (1.0 - (9.0 * h[0] - h[1]) / 8.0) / B

    events = []
    for f in fr:
        def ev(t, h, f=f):
            return axis_depth(h) - (1.0 - f)
        ev.terminal = bool(f == fr[-1])
        ev.direction = -1
        events.append(ev)
    # the slowest mode sets the end: a generous bound, never reached before the last event
    t_end = 1e3 * (S**4 if base == "no-slip" else S**2)
    band = None
    if base == "no-slip":
        from scipy.sparse import diags

        band = diags([np.ones(n - abs(k)) for k in range(-3, 4)], range(-3, 4))
    sol = solve_ivp(lambda t, h: rhs(h, edges, rc, dr), (0.0, t_end), h0, method="Radau",
                    events=events, rtol=rtol, atol=1e-10, jac_sparsity=band, dense_output=False)
    if np.min(sol.y) <= 0:
        raise HealingError("the film ruptures under the pore (its thickness reaches 0)")
    got = [e[0] if e.size else np.nan for e in sol.t_events]
    if not np.all(np.isfinite(got)):
        raise HealingError(f"the thin-film solution stops (solve_ivp: {sol.message}) before "
                           "every healing fraction is reached")
    depth = np.array([axis_depth(y) for y in sol.y.T])
    return ThinFilmRun(events=np.asarray(got) * H0, xi=sol.t * H0, depth=depth, cells=n)


#: The thin-film runs of the last geometries: every temperature history reuses one.
_CACHE: dict = {}
#: The depth datum of the level: its outer edge holds no wall, its boundary condition is no
#: flux.
DATUM_TEXT = "depth on the axis from the initial free surface z = H0 (no flux at S0 = {S:g} a0)"


def _solve(geometry, request) -> Solution:
    key = (geometry, request.fractions)
    run = _CACHE.get(key)
    if run is None:
        run = simulate(geometry.a0, geometry.b0, geometry.H0, base=geometry.base,
                       fractions=request.fractions, S0=geometry.S0)
        if len(_CACHE) >= 8:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = run
    S = (geometry.S0 or 10 * geometry.a0) / geometry.a0
    return Solution(run.events, run.xi, run.depth, DATUM_TEXT.format(S=S),
                    (f"long-wave theory of a thin film ({MODEL[geometry.base]}), {run.cells} "
                     "cells",))


#: The level ``thinfilm``: long-wave theory of a wide pore in a thin film, a0/H0 >= 5, either
#: base, any depth up to 0.75 H0.
LEVEL = Level("thinfilm", bases=("free-slip", "no-slip"), datums=("initial",), profiles=False,
              auto=True, error_estimate=lambda geometry, curves=None: error_estimate(geometry),
              solve=_solve,
              accepted=lambda geometry, err, rtol: (
                  f"a thin film (a0/H0 = {geometry.a0 / geometry.H0:.3g}): long-wave theory "
                  f"with error {err:.2g}"),
              rejected=lambda geometry, err, rtol: (
                  f"not a thin film (a0/H0 = {geometry.a0 / geometry.H0:.3g})" if err is None
                  else f"thin-film error {err:.2g} > tolerance"),
              outside=lambda geometry: (
                  f"the thinfilm level's domain is a0/H0 >= {THIN_MIN:g} and b0 <= 0.75 H0; "
                  f"this pore has a0/H0 = {geometry.a0 / geometry.H0:.3g}, b0/H0 = "
                  f"{geometry.b0 / geometry.H0:.3g}: use --level auto (or nonlinear)"))
