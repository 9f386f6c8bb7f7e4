"""Pore populations: the sealed fraction of a batch of pores (issue 12 §1).

A batch of films or microparticles holds pores of many sizes. Each pore heals on its own (they
are far apart next to their size), and each pore's healing time at a healing fraction f is
t = ξ_f(geometry) along the history, ξ = ∫ γ/μ dt (PHYSICS.md §3): the geometry fixes ξ_f, and
one quadrature of the material serves every pore. The sealed fraction at time t is then the
weighted share of the pores whose time is at most t:

* by number: Σ w_i [t_i ≤ t] / Σ w_i;
* by open volume: Σ w_i V0_i [t_i ≤ t] / Σ w_i V0_i, the share of the initial pore volume that
  sits in sealed pores.

Every pore goes to the cheapest level whose estimated error is within the tolerance
(:func:`pore_levels`): the master-curve table, the small-slope (linear) level, Eq. 7 for an
internal void, the thin-film level (one run per distinct thin geometry), and, when asked, the
nonlinear level once per distinct shape, on a Dask cluster for a large study. A pore no level
covers (walls that coalesce below a0/b0 = 0.3; a film too thin
under a wide pore; a surface pore not small against its particle) is counted and reported as
undetermined, never dropped: the sealed fraction counts it as not sealed, and
:attr:`PopulationHealing.undetermined` says how much of the population that is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from plgafit.constants import FILM_LENGTH_RANGE, PORE_LENGTH_RANGE
from plgafit.errors import UsageError

__all__ = ["LEVEL_NAMES", "PopulationHealing", "PorePopulation", "PoreReducedTimes",
           "heal_population", "nonlinear_tau", "pore_levels", "reduced_times"]

#: Most pores a table's counts may sum to: a bootstrap resamples that many (a multinomial
#: of at most 1e12 stays exact in integers), and no imaged sample holds more.
MAX_PORES = 1e12
#: The per-pore level codes of :func:`pore_levels`, in order (code = index).
LEVEL_NAMES = ("table", "linear", "sphere", "outside", "thinfilm", "nonlinear")
#: Most distinct thin-film geometries (a0/H0, b0/H0 to 4 digits) a population runs, about 1 s
#: each (:mod:`plgafit.healing.levels.thinfilm`); beyond it the thin pores are outside, and say so.
THIN_RUNS_MAX = 24
#: Most distinct pore shapes (a0/b0, H0/b0 to 4 digits) the nonlinear level runs for a
#: population (``nonlinear=True``), each seconds to minutes: a study for a cluster
#: (:mod:`plgafit.parallel`).
NONLINEAR_RUNS_MAX = 500
#: Narrowest pore any level follows: below it the walls meet and zip shut through a cusp
#: (:data:`plgafit.healing.levels.film.ASPECT_MIN`).
ASPECT_MIN = 0.3
#: A surface pore of a microparticle heals as in a flat film when a0 ≪ R: the particle's own
#: curvature 1/R adds a share of about a0/R to the driving curvature; beyond this a0/R the
#: approximation is not stated to hold and the pore is outside.
PARTICLE_A0_OVER_R_MAX = 0.05


@dataclass(frozen=True)
class PorePopulation:
    """Pores, each with a weight (a count, or a sampling weight).

    Parameters
    ----------
    a0, b0
        Half-width and depth of each surface pore (m); for an internal void (``void``), a0 is
        its radius and b0 is ignored.
    H0
        Film thickness under each pore (m); for a microparticle's surface pore, its radius R
        (the film model with a0 ≪ R, :data:`PARTICLE_A0_OVER_R_MAX`).
    weight
        Counts or weights, ≥ 0, not all 0.
    void
        True for an internal void (Eq. 7).
    particle
        True where H0 is a particle radius, not a film thickness.
    measured
        True for pores measured on a sample (read from a file): a design resamples them
        (:mod:`plgafit.healing.process.design`); a parametric population is exactly known.
    """

    a0: np.ndarray
    b0: np.ndarray
    H0: np.ndarray
    weight: np.ndarray
    void: np.ndarray
    particle: np.ndarray
    base: str = "free-slip"
    source: str = ""
    measured: bool = False

    def __post_init__(self) -> None:
        arrays = {}
        a0 = np.asarray(self.a0)
        if a0.ndim > 1:
            raise UsageError(f"a0 is one length per pore (1-D), not an array of shape {a0.shape}")
        n = a0.size
        for name in ("a0", "b0", "H0", "weight", "void", "particle"):
            given = np.asarray(getattr(self, name))
            if given.ndim > 1 or given.size not in (1, n):
                raise UsageError(f"{name} holds {given.size} values in shape {given.shape}; one "
                                 f"per pore ({n}, 1-D) or one for all was expected")
            arrays[name] = np.broadcast_to(given, (n,)).copy()
            object.__setattr__(self, name, arrays[name])
        if n == 0:
            raise UsageError("a population needs at least one pore")
        for name in ("a0", "b0", "H0", "weight"):
            if arrays[name].dtype.kind not in "biuf":
                what = "counts or weights" if name == "weight" else "lengths in m"
                raise UsageError(f"{name} must hold numbers ({what}), not {arrays[name][0]!r}")
        for name in ("a0", "b0", "H0"):
            v = arrays[name].astype(float)
            object.__setattr__(self, name, v)
            bad = ~(np.isfinite(v) & (v > 0))
            if bad.any():
                raise UsageError(f"pore {int(np.argmax(bad)) + 1}: {name} must be a positive "
                                 f"length in m, not {v[bad][0]!r}")
        w = arrays["weight"].astype(float)
        object.__setattr__(self, "weight", w)
        with np.errstate(over="ignore"):
            total = w.sum()  # inf when the weights overflow a float: refused below
        if np.any(~np.isfinite(w) | (w < 0)) or not total > 0:
            raise UsageError("pore weights must be finite, >= 0 and not all 0")
        if not np.isfinite(total):
            raise UsageError(f"pore weights sum to more than a float holds (largest "
                             f"{w.max():.3g}); give relative weights or counts")
        for name in ("void", "particle"):
            flags = arrays[name]
            if flags.dtype.kind not in "biuf" or not np.all((flags == 0) | (flags == 1)):
                raise UsageError(f"{name} must be True/False (or 1/0) for each pore, not "
                                 f"{flags[0]!r}")
        object.__setattr__(self, "void", arrays["void"].astype(bool))
        object.__setattr__(self, "particle", arrays["particle"].astype(bool))
        # PoreGeometry's and the CLI's plausible lengths (BAD_INPUTS.md V12, V15); a void has
        # no film (its H0 is nominal) and no depth
        for name, lo_hi, where in (("a0", PORE_LENGTH_RANGE, True),
                                   ("b0", PORE_LENGTH_RANGE, ~self.void),
                                   ("H0", FILM_LENGTH_RANGE, ~self.void)):
            v = getattr(self, name)
            far = where & ((v < lo_hi[0]) | (v > lo_hi[1]))
            if np.any(far):
                i = int(np.argmax(far))
                raise UsageError(f"pore {i + 1}: {name} = {v[i]:g} m is outside the plausible "
                                 f"range {lo_hi[0]:g}-{lo_hi[1]:g} m (lengths in m)")
        if self.base not in ("free-slip", "no-slip"):
            raise UsageError(f"base must be 'free-slip' or 'no-slip', not {self.base!r}")

    @property
    def n(self) -> int:
        """Number of pores (rows), whatever their weights."""
        return int(self.a0.size)

    @property
    def V0(self) -> np.ndarray:
        """Initial volume of each pore, m³: (2/3) π a0² b0 (surface), (4/3) π a0³ (void)."""
        return np.where(self.void, 4.0 / 3.0 * math.pi * self.a0**3,
                        2.0 / 3.0 * math.pi * self.a0**2 * self.b0)

    @classmethod
    def lognormal(cls, median_a0: float, gsd: float, *, aspect: float, H0: float,
                  aspect_gsd: float = 1.0, n: int = 10_000, seed: int | None = 0,
                  particle: bool = False, base: str = "free-slip") -> PorePopulation:
        """A sample of ``n`` surface pores with log-normal a0 (median, geometric SD) and
        log-normal aspect ratio a0/b0 (median ``aspect``, ``aspect_gsd``; 1 fixes it),
        independent, in a film of thickness ``H0`` (or on particles of radius ``H0``).

        ``seed`` None draws the quantiles (i + ½)/n of each, paired by one fixed permutation:
        a sample without sampling noise in its marginal distributions.
        """
        if not (median_a0 > 0 and gsd >= 1.0 and aspect > 0 and aspect_gsd >= 1.0):
            raise UsageError("a log-normal population needs median a0 > 0, aspect > 0 and "
                             "geometric SDs >= 1")
        for name, value, (lo, hi) in (("median a0", median_a0, PORE_LENGTH_RANGE),
                                      ("H0", H0, FILM_LENGTH_RANGE)):
            if not (math.isfinite(value) and lo <= value <= hi):
                raise UsageError(f"{name} {value!r} m is outside the plausible range "
                                 f"{lo:g}-{hi:g} m for a pore or film")
        if not (isinstance(n, int) and 1 <= n <= 10_000_000):
            raise UsageError(f"n must be a number of pores from 1 to 1e7, not {n!r}")
        from scipy.special import ndtri

        if seed is None:
            z1 = ndtri((np.arange(n) + 0.5) / n)
            z2 = np.random.default_rng(0).permutation(z1)
        else:
            rng = np.random.default_rng(seed)
            z1, z2 = rng.standard_normal(n), rng.standard_normal(n)
        a0 = median_a0 * np.exp(math.log(gsd) * z1)
        b0 = a0 / (aspect * np.exp(math.log(aspect_gsd) * z2))
        return cls(a0, b0, np.full(n, float(H0)), np.ones(n), np.zeros(n, bool),
                   np.full(n, bool(particle)), base=base,
                   source=f"log-normal a0 (median {median_a0:.4g} m, GSD {gsd:g}), a0/b0 "
                          f"(median {aspect:g}, GSD {aspect_gsd:g}), n = {n}")

    @classmethod
    def read(cls, path, *, H0: float | None = None, radius: float | None = None,
             base: str = "free-slip") -> PorePopulation:
        """Measured pores from a CSV, as image analysis exports them.

        Columns (each length with its unit in the header, e.g. ``a0 [um]``): ``a0`` and ``b0``,
        or ``volume`` (``[um3]``) and ``aspect`` (a0/b0); optionally ``count`` or ``weight``,
        ``H0`` (film thickness) or ``radius`` (particle radius), and ``void`` (1 for an
        internal void, whose ``a0`` is its radius). ``H0``/``radius`` given here apply to
        every pore without its own.

        Raises
        ------
        LoaderError
            For a bad file, column or row (the error names the line).
        UsageError
            Without a film thickness or particle radius, or with both.
        """
        from plgafit.errors import LoaderError
        from plgafit.io.user_tables import read_columns

        spec = {"a0": "length", "b0": "length", "volume": "volume", "aspect": None,
                "count": None, "weight": None, "h0": "length", "radius": "length",
                "void": None}
        cols = read_columns(path, spec, required=(),
                            expected="a0 [um],b0 [um][,count][,H0 [um]] or "
                                     "volume [um3],aspect[,count][,H0 [um]]",
                            what="a table of pores")
        if "a0" in cols and "b0" in cols and not {"volume", "aspect"} & cols.keys():
            a0, b0 = cols["a0"], cols["b0"]
        elif {"volume", "aspect"} <= cols.keys() and not {"a0", "b0"} & cols.keys():
            V, asp = cols["volume"], cols["aspect"]
            if np.any(~(V > 0)) or np.any(~(asp > 0)):
                raise LoaderError(path, "every volume and aspect ratio must be > 0")
            b0 = np.cbrt(3.0 * V / (2.0 * math.pi * asp**2))
            a0 = asp * b0
        else:
            raise LoaderError(path, "a table of pores gives a0 and b0, or volume and aspect "
                                    "(one pair)")
        if "count" in cols and "weight" in cols:
            raise LoaderError(path, "give count or weight, not both")
        weight = cols.get("count", cols.get("weight", np.ones(a0.size)))
        if "count" in cols:
            with np.errstate(over="ignore", invalid="ignore"):
                whole = np.isfinite(weight) & (weight >= 0) & (weight == np.round(weight))
            if not whole.all():
                i = int(np.argmax(~whole))
                raise LoaderError(path, f"data row {i + 1}: a count is a whole number of "
                                        f"pores >= 0, not {float(weight[i])!r}")
            if float(np.sum(weight)) > MAX_PORES:
                raise LoaderError(path, f"the counts sum to {float(np.sum(weight)):.3g} pores, "
                                        f"more than the {MAX_PORES:.0e} a design resamples; "
                                        "give relative weights in a 'weight' column instead")
        void = cols.get("void", np.zeros(a0.size)) != 0
        if "void" in cols and "b0" not in cols:
            b0 = np.where(void, a0, b0)
        n = a0.size
        film = cols.get("h0", np.full(n, np.nan if H0 is None else H0))
        R = cols.get("radius", np.full(n, np.nan if radius is None else radius))
        both = np.isfinite(film) & np.isfinite(R)
        if both.any():
            raise UsageError(f"{path}: pore {int(np.argmax(both)) + 1} has both a film "
                             "thickness and a particle radius")
        particle = np.isfinite(R)
        thick = np.where(particle, R, film)
        # an internal void needs no film: a nominal thickness keeps the arrays finite
        thick = np.where(void & ~np.isfinite(thick), 2.0 * a0, thick)
        if np.any(~np.isfinite(thick)):
            raise UsageError(f"{path}: pore {int(np.argmax(~np.isfinite(thick))) + 1} has no "
                             "film thickness: give an H0 column or --H0 (a radius column or "
                             "--radius for microparticles)")
        try:
            return cls(a0, b0, thick, weight, void, particle, base=base, source=str(path),
                       measured=True)
        except UsageError as exc:
            raise LoaderError(path, str(exc)) from None


@lru_cache(maxsize=32)
def _linear_curve(fraction: float, base: str, lo: float, hi: float):
    """ln τ_linear(ln H/a0) of the small-slope level at one fraction, on 33 points from H/a0
    = lo to hi (cubic spline; the deep limit held beyond), τ = ξ/a0."""
    from scipy.interpolate import CubicSpline

    from plgafit.healing.levels import small_slope as linear

    x = np.linspace(math.log(lo), math.log(hi), 33)
    y = np.log([linear.healing_times([fraction], math.exp(v), base=base)[0] for v in x])
    return CubicSpline(x, y)


def _linear_xi(a0, H0, fraction: float, base: str) -> np.ndarray:
    """ξ (m) of the linear level at ``fraction`` for every pore, by :func:`_linear_curve`."""
    h = H0 / a0
    # the grid spans the population's H/a0 on whole powers of 2, so nearby requests share it
    lo = 2.0 ** math.floor(math.log2(max(float(h.min()), 1e-3)))
    hi = 2.0 ** math.ceil(math.log2(min(max(float(h.max()), 2 * lo), 1e4)))
    spline = _linear_curve(float(fraction), base, lo, hi)
    return np.exp(spline(np.log(np.clip(h, lo, hi)))) * a0


def pore_levels(pop: PorePopulation, fraction: float = 0.85, rtol: float = 0.01, *,
                nonlinear: bool = False, client=None):
    """Each pore's level (code into :data:`LEVEL_NAMES`), its reduced time ξ_f (m; NaN where
    outside) and the reason of the pores outside, by code.

    The cheapest level whose estimated error is within ``rtol``: an internal void is exact
    (Eq. 7, ξ = 2 a0 f); a surface pore takes the table where it covers the pore (its measured
    error 0.72 %), a film deeper than the table (H0/b0 > 20) at the table's deepest film when
    the small-slope theory says the thickness no longer matters to within ``rtol``, else the
    linear level where its estimated error (0.2 b0/a0 + 0.45 b0/H0) is within ``rtol``, the
    thin-film level where its error is. With ``nonlinear``, the surface pores still left (on a
    free-slip base, a0/b0 >= 0.3, shallower than their film) run the nonlinear level, once per
    distinct shape, in process or on the Dask cluster of ``client``
    (:func:`plgafit.parallel.run_tasks`).
    """
    from plgafit.healing.levels import master_curves as table

    if not 0.0 < fraction < 1.0:
        raise UsageError(f"a healing fraction lies in (0, 1), not {fraction!r}")
    n = pop.n
    level = np.full(n, 3, dtype=np.int8)
    xi = np.full(n, np.nan)
    why = np.full(n, "", dtype=object)
    aspect = pop.a0 / pop.b0
    thick = pop.H0 / pop.b0
    L = np.cbrt(pop.V0)
    # Eq. 7: exact
    level[pop.void] = 2
    xi[pop.void] = 2.0 * pop.a0[pop.void] * fraction
    surface = ~pop.void
    too_wide = surface & pop.particle & (pop.a0 / pop.H0 > PARTICLE_A0_OVER_R_MAX)
    why[too_wide] = (f"a surface pore wider than {PARTICLE_A0_OVER_R_MAX:g} of its particle's "
                     "radius: the flat-film model does not hold")
    through = surface & ~too_wide & (pop.b0 >= pop.H0)
    why[through] = "deeper than the film under it (a hole through the film)"
    narrow = surface & ~too_wide & ~through & (aspect < ASPECT_MIN)
    why[narrow] = f"walls that coalesce (a0/b0 < {ASPECT_MIN:g}): no level follows the cusp"
    todo = surface & ~too_wide & ~through & ~narrow
    mc = table.load()
    if pop.base == "free-slip" and mc.error <= rtol and todo.any():
        deep_h = mc.thickness[-1]
        h_used = np.where(thick > deep_h, deep_h, thick)
        idx = np.flatnonzero(todo)
        tau = np.full(n, np.nan)
        tau[idx] = mc.tau_or_nan(aspect[idx], h_used[idx], fraction)
        covered = np.isfinite(tau)
        deep = covered & (thick > deep_h)
        if deep.any():
            # the small-slope theory's own thickness effect between the table's deepest film
            # and the real one bounds what clamping to it costs
            a = pop.a0[deep]
            err = np.abs(_linear_xi(a, pop.H0[deep], fraction, pop.base)
                         / _linear_xi(a, deep_h * pop.b0[deep], fraction, pop.base) - 1.0)
            bad = np.flatnonzero(deep)[err + mc.error > rtol]
            covered[bad] = False
        xi[covered] = tau[covered] * L[covered]
        level[covered] = 0
        todo &= ~covered
    lin_err = 0.2 / aspect + 0.45 / thick
    lin = todo & (lin_err <= rtol)
    if lin.any():
        xi[lin] = _linear_xi(pop.a0[lin], pop.H0[lin], fraction, pop.base)
        level[lin] = 1
    todo &= ~lin
    _thin_films(pop, fraction, rtol, todo, level, xi, why)
    if nonlinear:
        _nonlinear_shapes(pop, fraction, rtol, todo & (level == 3), level, xi, why, client)
    rest = todo & (level == 3)
    why[rest & (pop.a0 / pop.H0 >= 5.0) & (why == "")] = (
        "a thin film under a wide pore (a0/H0 >= 5): outside the table, too steep for the "
        "small-slope level and beyond the thin-film level's error or depth")
    why[rest & (why == "")] = "outside the table and too steep for the small-slope level"
    return level, xi, why


def _groups(mask, x, y, limit: int, what: str, why) -> list[np.ndarray] | None:
    """The pores of ``mask`` grouped by their shape (x, y) to 4 digits, one group per run of a
    level; None (each pore's reason set) when there are more than ``limit`` groups."""
    idx = np.flatnonzero(mask)
    keys = np.round(np.stack([x[idx], y[idx]], axis=1), 4)
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    if unique.shape[0] > limit:
        why[idx] = (f"{what}: {unique.shape[0]} distinct shapes, more than the {limit} a "
                    "population runs")
        return None
    return [idx[inverse.ravel() == k] for k in range(unique.shape[0])]


def _thin_films(pop, fraction, rtol, todo, level, xi, why) -> None:
    """The thin-film level for the pores left whose film is thin (a0/H0 >= 5) within its
    error: one run per distinct geometry, at most :data:`THIN_RUNS_MAX` of them."""
    from plgafit.healing.levels import thinfilm

    A, B = pop.a0 / pop.H0, pop.b0 / pop.H0
    err = (thinfilm.ERROR_FREE_SLIP if pop.base == "free-slip"
           else thinfilm.NO_SLIP_C / np.maximum(A, 1.0) ** 2)
    thin = todo & (A >= thinfilm.THIN_MIN) & (B <= 0.75) & (err <= rtol)
    groups = _groups(thin, np.log(A), B, THIN_RUNS_MAX, "a thin film under a wide pore", why) \
        if thin.any() else None
    for rows in groups or ():
        # the group's first pore stands for it: the others differ by under 5e-5 in a0/H0
        run = thinfilm.simulate(float(A[rows[0]]), float(B[rows[0]]), 1.0, base=pop.base,
                                fractions=(fraction,))
        xi[rows] = run.events[0] * pop.H0[rows]        # ξ scales with the film, lengths in H0
        level[rows] = 4


def nonlinear_tau(task: tuple) -> float:
    """τ = ξ_f/V0^(1/3) of one pore shape by the nonlinear level (a task for a worker)."""
    from plgafit.healing import FlowLaw, PoreGeometry, TemperatureHistory, heal

    aspect, thickness, fraction, rtol = task
    g = PoreGeometry.dimensionless(aspect, thickness)
    res = heal(g, FlowLaw(gamma_over_eta=1.0), TemperatureHistory.isothermal(300.0),
               fractions=(fraction,), level="nonlinear", rtol=rtol)
    return res.tau[0]


def _nonlinear_shapes(pop, fraction, rtol, left, level, xi, why, client) -> None:
    """The nonlinear level for the pores ``left``, once per distinct shape."""
    from plgafit.parallel import run_tasks

    ok = left & (pop.base == "free-slip") & (pop.a0 / pop.b0 >= ASPECT_MIN) & \
        (pop.b0 < pop.H0) & ~pop.void
    aspect, thick = pop.a0 / pop.b0, pop.H0 / pop.b0
    groups = _groups(ok, np.log(aspect), np.log(thick), NONLINEAR_RUNS_MAX,
                     "the nonlinear level", why) if ok.any() else None
    if not groups:
        return
    # each group's first pore stands for it: the others differ by under 5e-5 in shape
    tasks = [(float(aspect[g[0]]), float(thick[g[0]]), float(fraction), float(rtol))
             for g in groups]
    for rows, tau in zip(groups, run_tasks(nonlinear_tau, tasks, client=client), strict=True):
        xi[rows] = tau * np.cbrt(pop.V0[rows])
        level[rows] = 5


@dataclass
class PoreReducedTimes:
    """Each pore's level and reduced time ξ_f (m) at one healing fraction: computed once
    (:func:`reduced_times`), they serve every temperature and history (:meth:`along`)."""

    population: PorePopulation
    fraction: float
    level: np.ndarray
    xi: np.ndarray
    reasons: dict

    def share(self, by: str) -> np.ndarray:
        """Each pore's share of the population, by number or by open volume."""
        if by not in ("number", "volume"):
            raise UsageError(f"a sealed fraction is by 'number' or 'volume', not {by!r}")
        w = self.population.weight * (self.population.V0 if by == "volume" else 1.0)
        return w / w.sum()

    @property
    def undetermined(self) -> dict:
        """Share (by number and by volume) of the pores no level covers."""
        out = self.level == 3
        return {by: float(self.share(by)[out].sum()) for by in ("number", "volume")}

    @cached_property
    def order(self) -> np.ndarray:
        """The pores the levels cover, by increasing ξ: the order of their healing times
        along any history, since ξ(t) only grows (one sort serves every temperature)."""
        ok = np.flatnonzero(np.isfinite(self.xi))
        return ok[np.argsort(self.xi[ok], kind="stable")]

    def along(self, law, history) -> PopulationHealing:
        """Every pore's healing time (s) along ``history``: one quadrature of the flow law
        for all pores (:meth:`~plgafit.healing.history.TemperatureHistory.time_at`)."""
        t = np.full(self.population.n, np.nan)
        ok = np.isfinite(self.xi)
        if ok.any():
            t[ok] = history.time_at(law, self.xi[ok])
        return PopulationHealing(self, t)


def reduced_times(pop: PorePopulation, fraction: float = 0.85, rtol: float = 0.01, *,
                  nonlinear: bool = False, client=None) -> PoreReducedTimes:
    """:func:`pore_levels`, with the pores outside counted by reason (number and weight)."""
    level, xi, why = pore_levels(pop, fraction, rtol, nonlinear=nonlinear, client=client)
    reasons = {}
    for r in np.unique(why[level == 3]):
        sel = (level == 3) & (why == r)
        reasons[str(r)] = {"pores": int(sel.sum()), "weight": float(pop.weight[sel].sum())}
    return PoreReducedTimes(pop, float(fraction), level, xi, reasons)


@dataclass
class PopulationHealing:
    """The healing times of every pore of a population along one history.

    ``t_s`` is NaN for the pores outside every level. ``sealed(t)`` and the quantiles count
    those as not sealed (a lower bound), and :attr:`undetermined` is their share.
    """

    reduced: PoreReducedTimes
    t_s: np.ndarray

    @property
    def population(self) -> PorePopulation:
        return self.reduced.population

    @property
    def level(self) -> np.ndarray:
        return self.reduced.level

    @property
    def undetermined(self) -> dict:
        """Share (by number and by volume) of the pores no level covers."""
        return self.reduced.undetermined

    def sealed(self, t, by: str = "number") -> np.ndarray:
        """Sealed fraction at times ``t`` (s): the share of pores healed by the fraction."""
        t = np.asarray(t, dtype=float)
        if np.any(np.isnan(t) | (t < 0)):
            raise UsageError("sealed(t): t must be times in s, >= 0 (inf for the end), not "
                             f"{t.ravel()[np.argmax(np.isnan(t.ravel()) | (t.ravel() < 0))]!r}")
        share = self.reduced.share(by)
        order, cum = self._sorted(share)
        if order.size == 0:               # no pore a level covers: none is shown sealed
            return np.zeros_like(t)
        k = np.searchsorted(self.t_s[order], t, side="right")
        return np.where(k > 0, cum[np.maximum(k - 1, 0)], 0.0)

    def _sorted(self, share):
        order = self.reduced.order
        return order, np.cumsum(share[order])

    def time_to_seal(self, q, by: str = "number") -> np.ndarray:
        """Time (s) by which a share ``q`` (0-1) of the pores has sealed; inf where the pores
        the levels cover never add up to q."""
        q = np.atleast_1d(np.asarray(q, dtype=float))
        if np.any(~((q > 0) & (q <= 1))):
            raise UsageError("a sealed share lies in (0, 1]")
        order, cum = self._sorted(self.reduced.share(by))
        k = np.searchsorted(cum, q * (1 - 1e-12), side="left")
        t = self.t_s[order]
        if t.size == 0:  # no pore that a level covers: none ever seals
            return np.full(q.shape, np.inf)
        return np.where(k < t.size, t[np.minimum(k, t.size - 1)], np.inf)

    def largest_sealed(self, t) -> dict:
        """The widest a0 (m) and the largest V0 (m³) among the pores sealed by time t (s);
        None when none has."""
        done = np.isfinite(self.t_s) & (self.t_s <= float(t))
        if not done.any():
            return {"a0_m": None, "V0_m3": None}
        return {"a0_m": float(self.population.a0[done].max()),
                "V0_m3": float(self.population.V0[done].max())}


def heal_population(pop: PorePopulation, law, history, *, fraction: float = 0.85,
                    rtol: float = 0.01) -> PopulationHealing:
    """Every pore's time (s) to heal by ``fraction`` along ``history``
    (:func:`reduced_times`, then :meth:`PoreReducedTimes.along`)."""
    return reduced_times(pop, fraction, rtol).along(law, history)
