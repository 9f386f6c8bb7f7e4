"""The ``nonlinear`` level: a surface pore in a film, by an axisymmetric boundary-integral method.

The full free-boundary problem of PHYSICS.md §3 (paper §1.2.2, Fig. 2): incompressible Stokes
flow of a Newtonian film on a free-slip substrate, inside a free-slip wall at r = S0 (the
paper's outer boundary, S0 = 10 a0 by default), driven by the Young-Laplace traction
γ(κ1 + κ2) on the free surface. Everything here is dimensionless, γ = μ = 1: lengths are in
units of ℓ = max(a0, b0), velocities in γ/μ and time is the reduced time ξ = ∫ γ/μ dt in
units of ℓ.

Formulation
-----------
The boundary-integral equation of the film and its mirror image, its kernels and its
collocation are in :mod:`plgafit.healing.levels._stokes`; this module moves the surface with the
velocity it returns.

With free slip on the substrate and the wall the liquid volume is conserved exactly, and the
far surface sinks by about V0/(π S0²) as the pore fills. The depth is measured on the axis
(HEALING_NUMERICS.md: say which datum) from the initial free surface z = H0 by default
(``datum="initial"``; it tends to V0/(π S0²), b0/150 at S0 = 10 a0), or from the current
surface at the wall (``datum="wall"``; it tends to 0). An unbounded film keeps its far surface
at H0, and the initial datum is the closer to it: for the Fig. 5a pore τ85 moves by −0.085 %
from S0 = 40 a0 to 10 a0 with it, by −0.67 % with the wall datum
(benchmarks/results/healing_datum.txt; in small-slope theory +0.11 % against −0.54 % from the
unbounded film). :func:`plgafit.healing.levels.bounded.depth_ratio_bounded` is the small-slope limit
of either.

Discretisation
--------------
- The surface and the fields are quintic splines, collocated at the nodes
  (:mod:`plgafit.healing.levels._stokes`).
- Nodes are placed by equidistribution of a spacing field: the base spacing ℓ/n at the pore,
  growing by ε = 4/n per unit length beyond the rim, at most α/|κ_m| with α = 4/n rad where
  the meridional curvature κ_m is large, at most the distance to the substrate image and
  half the ring radius on a steep wall. The nodes move with the normal velocity and are
  placed afresh when the spacing drifts from the field by more than 50 %: Stokes flow has no
  memory, so remeshing transfers only the geometry (HEALING_NUMERICS.md).
- Time: the capillary operator is stiff (its spectrum reaches ≈ 1.5 γ/(η h_min)), which
  limits an explicit step to dt ~ η h/γ (HEALING_NUMERICS.md). The second-order
  Runge-Kutta-Chebyshev method takes as many stages as the square root of the stiffness
  needs, with error control on the node positions; the healing fractions are located as
  events on the cubic Hermite interpolant of the depth.
- The rim: the ideal half-ellipsoid has a right-angled edge at r = a0, whose curvature is a
  line force. It is rounded by a circular fillet tangent to the pore wall and to the flat
  surface, of radius ``fillet`` × min(a0, b0) (default 0.03: for the paper's deep pores
  0.03 a0, within the 0.025-0.05 a0 of HEALING_NUMERICS.md); the tests measure its effect on
  the healing times.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from plgafit.errors import HealingError, UsageError
from plgafit.healing.levels._stokes import Surface, place_nodes, solve_velocity
from plgafit.vocabulary import DATUMS as VOCABULARY_DATUMS

__all__ = ["FilmRun", "Resolution", "resolution_for", "simulate", "solve_velocity"]

log = logging.getLogger(__name__)

# --------------------------------------------------------------------------------------------
# initial shape and node placement


@dataclass(frozen=True)
class Resolution:
    """Discretisation parameters of the ``nonlinear`` level.

    Parameters
    ----------
    n : int
        Nodes per pore length ℓ = max(a0, b0) at the base spacing; ``α = 4/n`` rad per element
        on curved parts and the growth ε = 4/n per node into the far film follow it.
    rtol : float
        Local error tolerance of the time stepper per step, relative to the pore depth b0 for
        nodes at the base spacing ℓ/n, and proportionally less where the nodes are denser.
    """

    n: int = 24
    rtol: float = 1e-4

    def __post_init__(self) -> None:
        if not (int(self.n) == self.n and 6 <= self.n <= 1000 and 0 < self.rtol < 0.1):
            raise UsageError(f"resolution needs 6 <= n <= 1000 and 0 < rtol < 0.1, not "
                             f"n = {self.n!r}, rtol = {self.rtol!r}")


def _fillet_point(a: float, b: float, H: float, rho: float):
    """Tangent points and centre of the rim fillet of radius ρ (all in the same units)."""
    def centre(th):
        nr, nz = math.sin(th) / a, -math.cos(th) / b
        norm = math.hypot(nr, nz)
        return (a * math.sin(th) + rho * nr / norm, H - b * math.cos(th) + rho * nz / norm)

    th = brentq(lambda th: centre(th)[1] - (H - rho), 1e-9, 0.5 * math.pi)
    cr, cz = centre(th)
    return th, cr, cz


def _initial_curve(a: float, b: float, H: float, R: float, rho: float, m: int = 4000):
    """Dense samples (s, r, z, κ_m) of the filleted half-ellipsoid pore, and an evaluator.

    Returns ``s`` (arc length of the samples) and a function mapping arc lengths to exact
    points (r, z) on the curve (the parameter of each piece is interpolated in s, so the
    points lie on the curve itself).
    """
    th_f, cr, cz = _fillet_point(a, b, H, rho) if rho > 0 else (0.5 * math.pi, a, H)
    pieces = []
    th = np.linspace(0.0, th_f, m)
    pieces.append((th, lambda p: (a * np.sin(p), H - b * np.cos(p)),
                   lambda p: a * b / (a**2 * np.cos(p) ** 2 + b**2 * np.sin(p) ** 2) ** 1.5))
    if rho > 0:
        # from the wall tangent point round to the top of the fillet circle
        start = math.atan2((H - b * math.cos(th_f)) - cz, a * math.sin(th_f) - cr)
        ph = np.linspace(start, 0.5 * math.pi, max(m // 8, 50))
        pieces.append((ph, lambda p: (cr + rho * np.cos(p), cz + rho * np.sin(p)),
                       lambda p: np.full_like(p, -1.0 / rho)))
    x = np.linspace(cr, R, max(m // 4, 50))
    pieces.append((x, lambda p: (p, np.full_like(p, H)), lambda p: np.zeros_like(p)))
    s_all, k_all, par, off = [], [], [], 0.0
    for i, (p, fn, kfn) in enumerate(pieces):
        r_, z_ = fn(p)
        s = off + np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(r_), np.diff(z_)))])
        off = s[-1]
        first = 1 if i else 0            # each piece starts where the last one ended
        s_all.append(s[first:])
        k_all.append(kfn(p)[first:])
        par.append((s, p, fn))

    def points(sq):
        sq = np.asarray(sq, dtype=float)
        r_out, z_out = np.empty_like(sq), np.empty_like(sq)
        for s, p, fn in par:
            sel = (sq >= s[0]) & (sq <= s[-1])
            if np.any(sel):
                r_out[sel], z_out[sel] = fn(np.interp(sq[sel], s, p))
        return r_out, z_out

    s = np.concatenate(s_all)
    return s, np.abs(np.concatenate(k_all)), points


def _spacing(s, r, z, nr, km_abs, H: float, res: Resolution, s_rim: float):
    """The target node spacing along the curve, lengths in units of ℓ (module docstring)."""
    n = res.n
    alpha = eps = 4.0 / n
    h = np.minimum(1.0 / n + eps * np.maximum(s - s_rim, 0.0), 0.5 * max(H, 1.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        h = np.minimum(h, alpha / km_abs)
        ring = np.where(np.abs(nr) > 0.05, 0.5 * r / np.abs(nr), np.inf)
    h = np.minimum(h, np.maximum(z, 1e-3))       # the image is 2z away
    h = np.minimum(h, np.maximum(ring, 1e-3))    # neighbouring rings on a narrow wall
    h = np.maximum(np.where(np.isfinite(h), h, 1.0 / n), 2e-5)
    return _lipschitz(s, h, eps)


def _lipschitz(s: np.ndarray, h: np.ndarray, eps: float) -> np.ndarray:
    """min over s' of h(s') + ε|s − s'|: a running minimum from each side."""
    fwd = eps * s + np.minimum.accumulate(h - eps * s)
    bwd = -eps * s + np.minimum.accumulate((h + eps * s)[::-1])[::-1]
    return np.minimum(fwd, bwd)


def _initial_nodes(a, b, H, S0, rho, res: Resolution):
    """Nodes on the filleted half-ellipsoid, placed by the spacing field; and s at the rim."""
    s, km, points = _initial_curve(a, b, H, S0, rho)
    r, z = points(s)
    nr = np.gradient(z, s)           # n_r = dz/ds along the curve
    s_rim = float(np.interp(a + rho, r, s))
    h = _spacing(s, r, z, nr, km, H, res, s_rim)
    r, z = points(place_nodes(s, h))
    r[0], r[-1] = 0.0, S0
    return r, z, s_rim


def _remesh(surf: Surface, H: float, res: Resolution, s_rim: float, force: bool = False):
    """New nodes on the current spline if the spacing has drifted from its field, else None."""
    t = surf.t
    m = 16
    tq = np.concatenate([(t[:-1, None] + np.diff(t)[:, None] * (np.arange(m) / m)).ravel(),
                         t[-1:]])
    g = surf.at(tq)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (g["jac"][1:] + g["jac"][:-1]) * np.diff(tq))])
    h = _spacing(s, g["r"], g["z"], g["nr"], np.abs(g["km"]), H, res, s_rim)
    s_nodes = s[::m]
    q = np.diff(s_nodes) / np.interp(0.5 * (s_nodes[1:] + s_nodes[:-1]), s, h)
    if not force and 0.5 < q.min() and q.max() < 1.5:
        return None
    p = surf.geom(np.interp(place_nodes(s, h), s, tq))
    r, z = p[:, 0].copy(), p[:, 1].copy()
    r[0], r[-1] = 0.0, surf.S0
    return r, z


# --------------------------------------------------------------------------------------------
# time integration


@dataclass
class FilmRun:
    """The healing of one pore, in the units of the lengths given to :func:`simulate`.

    ``xi`` are the reduced times ξ = ∫ γ/μ dt of the accepted steps and ``depth`` the depth
    over b0 there, measured on the axis from the ``datum`` (module docstring); ``events``
    holds the ξ at
    which each requested fraction is reached and ``profiles`` the surfaces (r, z) at the
    requested ξ. ``volume_drift`` is the largest change of the liquid volume over V0.
    """

    fractions: tuple[float, ...]
    events: np.ndarray
    xi: np.ndarray
    depth: np.ndarray
    volume_drift: float
    profiles: dict = field(default_factory=dict)
    steps: int = 0
    rejected: int = 0
    solves: int = 0
    max_nodes: int = 0
    remeshes: int = 0
    stages: int = 0
    stopped: str = ""
    datum: str = "initial"


def _hermite_root(d0, d1, m0, m1, target):
    """θ in [0, 1] where the cubic Hermite interpolant of (d0, m0), (d1, m1) equals target."""
    def herm(th):
        return ((2 * th**3 - 3 * th**2 + 1) * d0 + (th**3 - 2 * th**2 + th) * m0
                + (-2 * th**3 + 3 * th**2) * d1 + (th**3 - th**2) * m1) - target
    if herm(0.0) <= 0.0:
        return 0.0
    if herm(1.0) > 0.0:              # the interpolant overshoots: fall back to linear
        return (d0 - target) / (d0 - d1)
    return brentq(herm, 0.0, 1.0, xtol=1e-14)


#: Depth datums: the initial free surface z = H0 (the default), or the surface at the wall.
DATUMS = VOCABULARY_DATUMS

#: Narrowest pore the level accepts: below it the walls zip shut through a cusp (a0/b0 = 0.2
#: sharpens its tip below 2e-4 b0 by a depth of 0.84 b0; 0.3 passes at 2.7e-4 b0).
ASPECT_MIN = 0.3
#: Smallest tip radius (over b0) and neck radius (over a0) the level follows.
TIP_RADIUS_MIN = 2e-4
NECK_RADIUS_MIN = 2e-2


def _check_tip(surf: Surface, a: float, b: float, depth: float) -> None:
    """Stop with a clear error where the sharp-interface model meets a singularity.

    A narrow pore (a0/b0 below about 0.3) closes its walls faster than its bottom rises: the
    walls zip shut from the bottom up through a tip whose radius falls without bound, and a
    waist on the wall would pinch off a void. Both are topology changes (coalescence of the
    walls) outside this model.
    """
    g = surf.at(surf.t)
    if abs(g["km"][0]) * TIP_RADIUS_MIN * b > 1.0:
        raise HealingError(f"the pore tip has sharpened to a radius below {TIP_RADIUS_MIN:g} "
                           f"b0 at depth {depth:.3g} b0: the walls of this narrow pore zip shut "
                           "from the bottom (a coalescence the nonlinear level does not model)")
    r = surf.r
    down = np.nonzero(np.diff(r) < 0)[0]          # an overhang: the wall has a waist
    if down.size:
        i = int(down[0]) + int(np.argmin(r[down[0]:]))
        if r[i] < NECK_RADIUS_MIN * a:
            raise HealingError(f"the pore wall necks to r = {r[i]:.3g} at depth {depth:.3g} "
                               "b0: it would pinch off a void (a topology change the nonlinear "
                               "level does not model)")


def resolution_for(rtol: float) -> Resolution:
    """The cheapest resolution whose error in the healing times is below rtol.

    From the work-precision study (benchmarks/results/healing_work_precision.txt): the worst
    error of τ15/50/85 over the Fig. 5a pore, a0/b0 = 1 and the shallow a0/b0 = 20 pore is
    5.3e-3 at (12, 2e-3), 1.6e-3 at (16, 3e-4), 6.4e-4 at (24, 1e-4) and 2.6e-4 at
    (24, 3e-5).
    """
    if rtol >= 1e-2:
        return Resolution(n=12, rtol=2e-3)
    if rtol >= 3e-3:
        return Resolution(n=16, rtol=3e-4)
    if rtol >= 1e-3:
        return Resolution(n=24, rtol=1e-4)
    if rtol >= 3e-4:
        return Resolution(n=24, rtol=3e-5)
    return Resolution(n=32, rtol=1e-5)


_RHO_H = 2.0


def _rkc_coefficients(m: int):
    """Coefficients of the m-stage second-order Runge-Kutta-Chebyshev method (damping 2/13).

    Sommeijer, Shampine & Verwer (1997): stable on the negative real axis up to about
    0.653 m² in h·ρ, so the stage count grows as the square root of the stiffness.
    """
    w0 = 1.0 + (2.0 / 13.0) / m**2
    T, dT, d2T = np.zeros(m + 1), np.zeros(m + 1), np.zeros(m + 1)
    T[0], T[1], dT[1] = 1.0, w0, 1.0
    for j in range(2, m + 1):
        T[j] = 2.0 * w0 * T[j - 1] - T[j - 2]
        dT[j] = 2.0 * T[j - 1] + 2.0 * w0 * dT[j - 1] - dT[j - 2]
        d2T[j] = 4.0 * dT[j - 1] + 2.0 * w0 * d2T[j - 1] - d2T[j - 2]
    w1 = dT[m] / d2T[m]
    bj = np.empty(m + 1)
    bj[2:] = d2T[2:] / dT[2:] ** 2
    bj[0] = bj[1] = bj[2]
    aj = 1.0 - bj * T
    mu_t = np.zeros(m + 1)
    mu, nu, gam = np.zeros(m + 1), np.zeros(m + 1), np.zeros(m + 1)
    mu_t[1] = bj[1] * w1
    for j in range(2, m + 1):
        mu[j] = 2.0 * w0 * bj[j] / bj[j - 1]
        nu[j] = -bj[j] / bj[j - 2]
        mu_t[j] = 2.0 * w1 * bj[j] / bj[j - 1]
        gam[j] = -aj[j - 1] * mu_t[j]
    return mu, nu, mu_t, gam


def _rkc_step(f, y, f0, h: float, rho: float):
    """One RKC step of size h for a spectral radius ρ: (y1, f(y1), its surface, stages)."""
    m = max(2, 1 + int(math.sqrt(1.0 + 1.54 * h * rho)))
    mu, nu, mu_t, gam = _rkc_coefficients(m)
    y_prev, y_cur = y, y + mu_t[1] * h * f0
    for j in range(2, m + 1):
        fj, _ = f(y_cur)
        y_next = ((1.0 - mu[j] - nu[j]) * y + mu[j] * y_cur + nu[j] * y_prev
                  + mu_t[j] * h * fj + gam[j] * h * f0)
        y_prev, y_cur = y_cur, y_next
    f1, surf1 = f(y_cur)
    return y_cur, f1, surf1, m


def _scaled_lengths(a0: float, b0: float, H0: float, S0: float | None, fractions,
                    fillet: float):
    """Check the arguments of :func:`simulate` and scale its lengths by ℓ = max(a0, b0).

    Returns the sorted fractions, ℓ, the wall radius S0 in the given unit (10 a0 by default),
    and a0, b0, H0, S0 over ℓ.
    """
    fr = np.sort(np.asarray(fractions, dtype=float))
    if fr.size == 0 or np.any((fr <= 0) | (fr >= 1)):
        raise UsageError(f"healing fractions must lie in (0, 1), not {fractions!r}")
    if not (0 < fillet <= 0.2):
        raise UsageError(f"the fillet radius is a fraction of a0 in (0, 0.2], not {fillet!r}")
    ell = max(a0, b0)
    S0 = 10.0 * a0 if S0 is None else S0
    a, b, H, S = a0 / ell, b0 / ell, H0 / ell, S0 / ell
    if not (b < H and S > 1.5 * a):
        raise UsageError("need b0 < H0 (the pore inside the film) and S0 > 1.5 a0")
    if a0 / b0 < ASPECT_MIN * (1 - 1e-9):
        raise UsageError(f"a0/b0 = {a0 / b0:.3g} is below {ASPECT_MIN}: the walls of so narrow "
                         "a pore close before its bottom rises and zip shut through a cusp "
                         "(a coalescence of the walls), which the nonlinear level does not "
                         "model")
    return fr, ell, S0, a, b, H, S


def _velocity(S: float, wall: tuple[float, float], stats: dict, max_solves: int,
              time_budget: float | None, thin: float, where):
    """The node velocity ``f(y) -> (v, surface)`` of the capillary flow, within the budgets.

    ``stats["solves"]`` counts the calls; the clock of ``time_budget`` starts here. A budget
    message reports ``where() -> (depth over b0, ξ in the length unit)`` and ``thin`` = a0/H0.
    """
    started = time.perf_counter()

    def f(y):
        stats["solves"] += 1
        if time_budget is not None and time.perf_counter() - started > time_budget:
            depth, xi = where()
            raise HealingError(
                f"the nonlinear run exceeded its time budget of {time_budget:g} s (depth "
                f"{depth:.3g} b0 at xi = {xi:.4g}); raise the budget, loosen the "
                "tolerance, or use the table or linear level")
        if stats["solves"] > max_solves:
            depth, xi = where()
            raise HealingError(
                f"the nonlinear run needs more than {max_solves} Stokes solves (depth "
                f"{depth:.3g} b0 at xi = {xi:.4g}): with a0/H0 = {thin:.3g} the film "
                "is thin under a wide pore and heals by slow lubrication flow while its "
                "shortest waves stay stiff; loosen the tolerance, or use level='linear' "
                "where b0/H0 is small")
        u, surf = solve_velocity(y[0], y[1], S, wall)
        g = surf.at(surf.t)
        un = u[0] * g["nz"] + u[1] * g["nr"]
        v = np.stack([un * g["nr"], un * g["nz"]])
        v[0, 0] = v[0, -1] = 0.0          # the axis and the corner stay on their lines
        if not np.all(np.isfinite(v)):
            raise HealingError("the nonlinear solver produced a non-finite velocity")
        return v, surf

    return f


def _depth_on_axis(datum: str, H: float, b: float):
    """``depth(z)`` and ``depth_rate(v)`` on the axis over b0, measured from the datum.

    ``z`` are the node heights and ``v`` the (2, N) node velocities. Raises UsageError for a
    datum not in :data:`DATUMS`.
    """
    if datum not in DATUMS:
        raise UsageError(f"datum must be one of {', '.join(DATUMS)}, not {datum!r}")
    # the depth on the axis: from the surface at the wall (index -1), or from the initial
    # free surface z = H
    def depth(zz):
        return ((zz[-1] if datum == "wall" else H) - zz[0]) / b

    def depth_rate(kk):
        return ((kk[1, -1] if datum == "wall" else 0.0) - kk[1, 0]) / b

    return depth, depth_rate


def _check_reachable(last, vol0: float, H: float, S: float, b: float, datum: str,
                     S0_a0: float) -> None:
    """Raise UsageError if the depth never reaches that of the healing fraction ``last``.

    ``vol0`` is the initial liquid volume and ``S0_a0`` the wall radius over a0, for the
    message; the other lengths are over ℓ.
    """
    # volume conservation: the surface ends flat at vol0/(π S²), below H by about V0/(π S²)
    final = (H - vol0 / (math.pi * S * S)) / b if datum == "initial" else 0.0
    if 1.0 - last <= final:
        raise UsageError(f"healing fraction {last:g} is never reached with the wall at "
                         f"S0 = {S0_a0:g} a0 and the depth measured from the initial "
                         f"surface: the depth tends to {final:.3g} b0 as the surface sinks by "
                         "V0/(pi S0^2); use datum='wall' or a wider S0")


def _step_error(y, y1, k1, k4, step: float, gap, res: Resolution, b: float):
    """The error of an RKC step over its tolerance (accept at most 1), and the step factor.

    ``k1`` and ``k4`` are the velocities at the start and the end of the step and ``gap`` the
    node spacings at its start.
    """
    err = 0.8 * (y - y1) + 0.4 * step * (k1 + k4)
    # error per node against rtol × b0 × its spacing × n: rtol b0 at the base spacing,
    # less where the nodes are denser (the fillet, a narrow tip), so no node overtakes
    # another
    h_node = np.minimum(np.concatenate([gap[:1], gap]), np.concatenate([gap, gap[-1:]]))
    en = float(np.max(np.hypot(*err) / (res.rtol * res.n * b * h_node)))
    fac = min(4.0, max(0.2, 0.8 * max(en, 1e-12) ** (-1.0 / 3.0)))
    return en, fac


def simulate(a0: float, b0: float, H0: float, *, S0: float | None = None, fractions=(0.85,),
             resolution: Resolution | None = None, fillet: float = 0.03, profiles=(),
             xi_max: float | None = None, progress=None, partial: bool = False,
             max_solves: int = 20000, datum: str = "initial",
             time_budget: float | None = None) -> FilmRun:
    """Heal a half-ellipsoidal surface pore in a free-slip film, by the axisymmetric BIM.

    Parameters
    ----------
    a0, b0, H0 : float
        Pore half-width and depth and film thickness, in any one length unit.
    S0 : float, optional
        Radius of the free-slip outer wall (default 10 a0, the paper's).
    fractions : sequence of float
        Healing fractions to locate (0.85: the depth has fallen to 0.15 b0); the run stops
        at the last one.
    resolution : Resolution
        Node density and time-step tolerance.
    fillet : float
        Radius of the rim fillet in units of min(a0, b0) (0 is not allowed: the sharp edge is
        a line force). Relative to the smaller semi-axis, so that it stays inside the rim of
        a shallow pore and its volume, of order fillet² min(a0, b0)² a0, stays negligible.
    profiles : sequence of float
        Reduced times ξ (in the length unit) at which to keep the surface.
    xi_max : float, optional
        Give up (HealingError) if the last fraction is not reached by this ξ.
    progress : callable, optional
        Called with the fraction of the work done (0-1) after each step.
    max_solves : int
        Work budget: give up (HealingError) beyond this many Stokes solves.
    time_budget : float, optional
        Wall-clock budget, s: give up (HealingError) when a step ends beyond it. Memory is
        bounded by the node budget (:data:`MAX_NODES` per surface).
    partial : bool
        At a singularity the model cannot pass (a zipping tip, a pinching waist), return
        what was computed (unreached events NaN, the reason in ``stopped``) instead of
        raising HealingError.
    datum : {"initial", "wall"}
        Where the depth is measured from: the initial free surface z = H0 (default, the
        closer to an unbounded film), or the current surface at the wall.

    Returns
    -------
    FilmRun

    Raises
    ------
    HealingError
        At such a singularity (unless ``partial``), when the node, work or time budget runs
        out, or if the last fraction is not reached by ``xi_max``.
    UsageError
        For arguments the level does not take (fractions outside (0, 1), the fillet, a0/b0
        below :data:`ASPECT_MIN`, an unknown datum), and for a fraction that the depth,
        measured from the initial surface, never reaches with the wall at S0.
    """
    res = resolution or Resolution()
    fr, ell, S0, a, b, H, S = _scaled_lengths(a0, b0, H0, S0, fractions, fillet)
    rho = fillet * min(a, b)
    r, z, s_rim = _initial_nodes(a, b, H, S, rho, res)
    wall = (0.5 * max(H, 1.0), 4.0 / res.n)
    prof_xi = sorted(float(p) / ell for p in profiles)
    limit = (xi_max / ell) if xi_max else 400.0 * max(1.0, a) * (1.0 + 1.0 / b)
    stats = {"steps": 0, "rejected": 0, "solves": 0, "max_nodes": r.size, "remeshes": 0,
             "stages": 0}

    # the state that f's budget messages report: a budget can run out at the first solve
    xi, ds = 0.0, [1.0]
    f = _velocity(S, wall, stats, max_solves, time_budget, a0 / H0, lambda: (ds[-1], xi * ell))
    depth, depth_rate = _depth_on_axis(datum, H, b)

    y = np.stack([r, z])
    k1, surf = f(y)
    vol0 = surf.volume()
    _check_reachable(fr[-1], vol0, H, S, b, datum, S0 / a0)
    V0 = 2.0 / 3.0 * math.pi * a * a * b
    drift = 0.0
    xs, ds = [0.0], [depth(y[1])]
    events = np.full(fr.size, np.nan)
    n_ev = 0
    kept: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    stopped = ""
    dt = 0.5 * float(np.min(np.hypot(*np.diff(y, axis=1))))
    while n_ev < fr.size:
        if xi > limit:
            raise HealingError(f"the pore did not reach {fr[-1]:.3g} healing by xi = "
                               f"{limit * ell:.4g} (depth {ds[-1]:.4g} b0)")
        nxt = next((p for p in prof_xi if p > xi * (1 + 1e-12)), None)
        step = min(dt, nxt - xi) if nxt is not None else dt
        gap = np.hypot(*np.diff(y, axis=1))
        # the capillary operator is a gradient flow: real spectrum up to ≈ 1.5/h_min (power
        # iteration on the discretised operator gives 1.47-1.52 for n = 12-24); 2/h_min bounds it
        y1, k4, surf1, stages = _rkc_step(f, y, k1, step, _RHO_H / float(gap.min()))
        en, fac = _step_error(y, y1, k1, k4, step, gap, res, b)
        if en > 1.0:
            stats["rejected"] += 1
            dt = step * fac
            continue
        stats["steps"] += 1
        d0, d1 = depth(y[1]), depth(y1[1])
        stats["stages"] += stages
        m0, m1 = step * depth_rate(k1), step * depth_rate(k4)
        while n_ev < fr.size and d1 <= 1.0 - fr[n_ev]:
            events[n_ev] = xi + step * _hermite_root(d0, d1, m0, m1, 1.0 - fr[n_ev])
            n_ev += 1
        xi += step
        y, k1, surf = y1, k4, surf1
        xs.append(xi)
        ds.append(d1)
        drift = max(drift, abs(surf.volume() - vol0) / V0)
        if nxt is not None and abs(xi - nxt) <= 1e-12 * max(1.0, nxt):
            kept[nxt * ell] = (y[0] * ell, y[1] * ell)
        dt = step * fac
        if progress is not None:
            progress(min(1.0, (1.0 - d1) / fr[-1]))
        try:
            _check_tip(surf, a, b, d1)
        except HealingError as exc:
            if not partial:
                raise
            stopped = str(exc)
            break
        new = _remesh(surf, H, res, s_rim)
        if new is not None and n_ev < fr.size:
            y = np.stack(new)
            stats["remeshes"] += 1
            stats["max_nodes"] = max(stats["max_nodes"], y.shape[1])
            k1, surf = f(y)
    log.debug("nonlinear: %s", stats)
    return FilmRun(fractions=tuple(fr), events=events * ell, xi=np.asarray(xs) * ell,
                   depth=np.asarray(ds), volume_drift=drift, profiles=kept, stopped=stopped,
                   datum=datum, **stats)
