"""Pore healing: from a material card (or γ and η(T)) and a pore geometry to healing curves.

A surface pore in a film above Tg flows shut under its own surface tension: incompressible
Stokes flow of a Newtonian film with the shear viscosity μ(T), driven by the Young-Laplace
traction γ(κ1 + κ2) on the free surface (PHYSICS.md §3, paper §1.2.2-1.2.3). From a card μ is
(E_s τ_1 + E_r τ_m)/3 (PHYSICS.md §5), not the uniaxial η_m = E_m τ_m. Time enters only
through the reduced time ξ = ∫ γ/μ dt (:mod:`plgafit.healing.history`), so each level below
computes a dimensionless solution once and any temperature history is a quadrature.

Levels (``level=``), each a module of :mod:`plgafit.healing.levels` with its ``LEVEL``, found
through the registry :data:`plgafit.vocabulary.LEVEL_MODULES`; ``auto`` tries them in its order,
cheapest first, and takes the first whose estimated error for the pore is below ``rtol``:

``linear``
    Small-slope theory by Hankel transform (:mod:`~plgafit.healing.levels.small_slope`): exact
    as b0/a0 → 0, for any initial profile (:mod:`~plgafit.healing.levels.profiles`); free-slip
    or no-slip base; an unbounded film, whose far surface stays at H0. A viscoelastic film,
    given as a Prony series, heals by the correspondence principle
    (:mod:`~plgafit.healing.levels.correspondence`).
``table``
    Master curves precomputed with ``nonlinear`` and interpolated
    (:mod:`~plgafit.healing.levels.master_curves`).
``thinfilm``
    Long-wave theory of a wide pore in a thin film, a0/H0 >= 5
    (:mod:`~plgafit.healing.levels.thinfilm`): a stretching sheet on a free-slip base,
    lubrication on a no-slip one; any depth up to the film's.
``nonlinear``
    The full free-boundary problem by an axisymmetric boundary-integral method
    (:mod:`~plgafit.healing.levels.nonlinear`, solved by :mod:`~plgafit.healing.levels.film`):
    any slope for a0/b0 >= 0.3, free-slip substrate, free-slip wall at S0.
``sphere``
    The internal spherical void of Eq. 7, exact; asked for by name only.

The material laws are :mod:`plgafit.healing.material`, the temperature histories
:mod:`plgafit.healing.history`, the bands :mod:`plgafit.healing.uncertainty`, and populations
and process design :mod:`plgafit.healing.process`.

Depth datum (PHYSICS.md §5). With the wall at S0 the far surface sinks by V0/(π S0²) as the
pore fills. The depth is measured on the axis from the initial free surface z = H0 by default
(``datum="initial"``), the datum closest to an unbounded film (benchmarks/healing_datum.py), or
from the current surface at the wall (``datum="wall"``, nonlinear level only). Every result
says which (:attr:`HealingResult.datum`).

The integrator reads a material card, the same contract that outside simulators get.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from plgafit.errors import HealingError, UsageError
from plgafit.healing import levels
from plgafit.healing.history import TemperatureHistory
from plgafit.healing.material.flow import ArrheniusViscosity, FlowLaw, ShearViscosity
from plgafit.vocabulary import DATUMS as VOCABULARY_DATUMS
from plgafit.vocabulary import HEALING_LEVELS

__all__ = ["DATUMS", "LEVELS", "ArrheniusViscosity", "FlowLaw", "HealingResult", "PoreGeometry",
           "ShearViscosity", "TemperatureHistory", "heal"]

LEVELS = HEALING_LEVELS
#: Depth datums of the bounded levels (module docstring).
DATUMS = VOCABULARY_DATUMS


@dataclass(frozen=True)
class PoreGeometry:
    """A half-ellipsoidal surface pore of half-width a0 and depth b0 in a film of thickness H0.

    All lengths in m. ``base`` is the film-substrate condition: "free-slip" (a symmetry plane,
    the paper's choice) or "no-slip". ``S0`` is the outer radius (default 10 a0, the paper's).
    """

    a0: float
    b0: float
    H0: float
    base: str = "free-slip"
    S0: float | None = None

    def __post_init__(self) -> None:
        self._check(lengths=True)

    @classmethod
    def dimensionless(cls, aspect: float, thickness: float,
                      base: str = "free-slip") -> PoreGeometry:
        """The pore in units of its depth (b0 = 1, a0 = a0/b0, H0 = H0/b0): the form the levels
        compute in, outside the plausible lengths in m a pore given by a user must have."""
        g = object.__new__(cls)
        for name, v in (("a0", aspect), ("b0", 1.0), ("H0", thickness), ("base", base),
                        ("S0", None)):
            object.__setattr__(g, name, v)
        g._check(lengths=False)
        return g

    def _check(self, *, lengths: bool) -> None:
        from plgafit.constants import FILM_LENGTH_RANGE, PORE_LENGTH_RANGE

        for name in ("a0", "b0", "H0"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and not isinstance(v, bool)):
                raise UsageError(f"{name} must be a length in m (a number), not {v!r}")
            if not (math.isfinite(v) and v > 0):
                raise UsageError(f"{name} must be a positive length in m, not {v!r}")
            lo, hi = FILM_LENGTH_RANGE if name == "H0" else PORE_LENGTH_RANGE
            if lengths and not lo <= v <= hi:
                # the CLI's rule (BAD_INPUTS.md V12): H0 = 25.0 is 25 m, not 25 um
                raise UsageError(f"{name} = {v:g} m is outside the plausible range "
                                 f"{lo:g}-{hi:g} m (lengths are in m: 25 um is 25e-6)")
        if self.b0 >= self.H0:
            raise UsageError(f"the pore (b0 = {self.b0:g} m) must be shallower than the film "
                             f"(H0 = {self.H0:g} m)")
        if self.base not in ("free-slip", "no-slip"):
            raise UsageError(f"base must be 'free-slip' or 'no-slip', not {self.base!r}")

    #: Plausible pore volumes, m³ (1 nm³ to 1 mm³), and aspect ratios a0/b0 (BAD_INPUTS.md V12).
    VOLUME_RANGE = (1e-27, 1e-9)
    ASPECT_RANGE = (1e-3, 1e3)

    @classmethod
    def from_volume(cls, V0: float, aspect: float, H0: float, **kw) -> PoreGeometry:
        """From the pore volume V0 = (2/3) π a0² b0 (m³) and the aspect ratio a0/b0."""
        for name, value, (lo, hi), unit in (("V0", V0, cls.VOLUME_RANGE, " m3"),
                                            ("aspect a0/b0", aspect, cls.ASPECT_RANGE, "")):
            if not (isinstance(value, int | float) and math.isfinite(value)
                    and lo <= value <= hi):
                raise UsageError(f"{name} = {value!r}{unit} is outside the plausible range "
                                 f"{lo:g}-{hi:g}{unit}")
        b0 = (3.0 * V0 / (2.0 * math.pi * aspect**2)) ** (1.0 / 3.0)
        return cls(a0=aspect * b0, b0=b0, H0=H0, **kw)

    @property
    def V0(self) -> float:
        """Pore volume (2/3) π a0² b0, m³."""
        return 2.0 / 3.0 * math.pi * self.a0**2 * self.b0

    @property
    def slope(self) -> float:
        """b0/a0: how far from the small-slope limit the pore is."""
        return self.b0 / self.a0


@dataclass(frozen=True)
class HealingResult:
    """What :func:`heal` returns; ``summary()`` is the CLI's JSON for one temperature history."""

    level: str
    reason: str
    fractions: tuple[float, ...]
    t_s: tuple[float, ...]
    xi: tuple[float, ...]
    tau: tuple[float, ...]
    curve_t: np.ndarray = field(repr=False)
    curve_depth: np.ndarray = field(repr=False)
    notes: tuple[str, ...] = ()
    profiles: dict = field(default_factory=dict, repr=False)
    datum: str = ""
    material: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """``{"level", "reason", "datum", "material", "healing": [...], "curve", "notes"}``."""
        return {
            "level": self.level,
            "reason": self.reason,
            "datum": self.datum,
            "material": self.material,
            "healing": [{"fraction": f, "t_s": t, "tau": tau}
                        for f, t, tau in zip(self.fractions, self.t_s, self.tau, strict=True)],
            "curve": {"t_s": self.curve_t.tolist(), "depth_ratio": self.curve_depth.tolist()},
            **({"profiles": [{"t_s": t, "r_m": r.tolist(), "z_m": z.tolist()}
                             for t, (r, z) in sorted(self.profiles.items())]}
               if self.profiles else {}),
            "notes": list(self.notes),
        }


def choose_level(geometry: PoreGeometry, level: str, rtol: float = 0.01,
                 datum: str = "initial", curves=None) -> tuple[str, str]:
    """The level to use and why: ``auto`` takes the first level of the registry
    (:mod:`plgafit.healing.levels`, cheapest first) that has the pore's base and datum and
    whose estimated error is below ``rtol``, and says why it passed the others by.

    A level asked for by name must have the base and the datum, and a pore inside its domain;
    the reason then states its estimated error for the pore.
    """
    if level not in LEVELS:
        raise UsageError(f"unknown level {level!r}; expected one of {', '.join(LEVELS)}")
    if datum not in DATUMS:
        raise UsageError(f"unknown datum {datum!r}; expected one of {', '.join(DATUMS)}")
    if not (0 < rtol < 1):
        raise UsageError(f"the tolerance is a relative error in (0, 1), not {rtol!r}")
    if level != "auto":
        return level, _requested(levels.get(level), geometry, rtol, datum, curves)
    passed = []
    for name in levels.names():
        lv = levels.get(name)
        if not lv.auto or geometry.base not in lv.bases or datum not in lv.datums:
            continue
        err = lv.error_estimate(geometry, curves)
        if err is not None and err <= rtol:
            why = lv.accepted(geometry, err, rtol)
            if datum != "initial":
                why = f"depth from the surface at the wall: {why}"
            return name, "; ".join([", ".join(passed), why] if passed else [why])
        passed.append(lv.rejected(geometry, err, rtol))
    return _fallback(geometry, rtol, datum, passed)


def _fallback(geometry: PoreGeometry, rtol: float, datum: str, passed: list[str]):
    """``auto`` when no level meets ``rtol``: the nonlinear level, the most accurate, refuses
    a tolerance below its finest; a no-slip base has the small-slope level alone."""
    from plgafit.healing.levels import nonlinear

    if datum != "initial" and geometry.base != "free-slip":
        raise UsageError(f"datum={datum!r} needs the nonlinear level, which has a free-slip "
                         "base only")
    if geometry.base != "free-slip":
        err = levels.get("linear").error_estimate(geometry)
        return "linear", ("no-slip base: only the small-slope level has it "
                          f"(estimated error {err:.2g})")
    nonlinear.check_rtol(rtol)
    return "nonlinear", ", ".join(passed)


def _requested(lv, geometry: PoreGeometry, rtol: float, datum: str, curves) -> str:
    """Why a level asked for by name runs, with its estimated error for this pore (said to
    exceed ``rtol`` where it does, where ``auto`` would not take it); a level without the
    pore's base or datum, or with the pore outside its domain, refuses it."""
    if geometry.base not in lv.bases:
        raise UsageError(f"the {lv.name} level has a {' or '.join(lv.bases)} substrate only; "
                         "level='linear' has the no-slip base")
    if datum not in lv.datums:
        raise UsageError(f"datum={datum!r} is the nonlinear level's; the {lv.name} level has "
                         "none (the linear level is an unbounded film, the table holds the "
                         "initial datum)")
    if lv.name == "nonlinear":
        from plgafit.healing.levels import nonlinear

        nonlinear.check_rtol(rtol)
        return "requested"
    err = lv.error_estimate(geometry, curves)
    if err is None:
        if not lv.auto:
            return "requested"
        raise UsageError(lv.outside(geometry))
    if err > rtol:
        return (f"requested; its estimated error here is {err:.2g}, above the tolerance "
                f"{rtol:g} (level auto would take another)")
    return f"requested; estimated error {err:.2g}"


def heal(geometry: PoreGeometry, law: FlowLaw, history: TemperatureHistory, *,
         fractions=(0.85,), level: str = "auto", rtol: float = 0.01, profiles=(),
         curve_points: int = 200, progress=None, datum: str = "initial",
         time_budget: float | None = None, curves=None) -> HealingResult:
    """Times to the requested healing fractions, and the healing curve, for one history.

    Parameters
    ----------
    geometry
        The pore and film.
    law
        γ/μ(T), μ the shear viscosity: from a card (:meth:`FlowLaw.from_card`, μ of Eq. 13)
        or explicit parameters.
    history
        T(t) (:class:`TemperatureHistory`).
    fractions
        Healing fractions, e.g. 0.85 means the depth has fallen to 0.15 b0 (the paper's
        definition, §3.2). The computation stops at the last one: only what is asked is
        computed.
    level
        One of :data:`LEVELS`; ``"auto"`` picks the cheapest level whose estimated error in the
        healing times is below ``rtol``, and says why.
    rtol
        Requested relative error of the healing times (``auto``, and the resolution of
        ``nonlinear``).
    profiles
        Times (s) at which to return the surface profile (paper Fig. 4b); none by default.
    progress
        Called with the fraction done (0-1) during a long nonlinear run.
    datum
        Depth datum of the bounded levels: ``"initial"`` (default) or ``"wall"`` (module
        docstring).
    time_budget
        Wall-clock seconds a nonlinear run may take before it stops with a clear error
        (its memory is bounded by the node budget of :mod:`plgafit.healing.levels.film`).
    curves
        Master curves for the table level (:func:`plgafit.healing.levels.master_curves.read`, from
        ``plgafit table build``); default: the shipped ones.

    Returns
    -------
    HealingResult
        ``tau`` = ξ / V0^(1/3), the paper's normalised time (Fig. 4a) for an isothermal hold.
    """
    fr = tuple(sorted(float(f) for f in np.atleast_1d(fractions)))
    if not fr or any(not 0 < f < 1 for f in fr):
        raise UsageError(f"healing fractions must lie in (0, 1), not {fractions!r}")
    if isinstance(curve_points, bool) or not isinstance(curve_points, int | np.integer) \
            or not 2 <= curve_points <= MAX_CURVE_POINTS:
        raise UsageError(f"curve_points is a number of points in 2-{MAX_CURVE_POINTS}, not "
                         f"{curve_points!r}")
    try:
        prof_t = tuple(float(t) for t in np.atleast_1d(np.asarray(profiles, dtype=float)))
    except (TypeError, ValueError):
        raise UsageError(f"profile times are times in s, not {profiles!r}") from None
    if any(not (math.isfinite(t) and t > 0) for t in prof_t):
        raise UsageError(f"profile times must be finite and after 0 s, not {profiles!r}")
    chosen, reason = choose_level(geometry, level, rtol, datum, curves)
    prof_xi = tuple(float(x) for x in history.xi(law, np.asarray(prof_t))) if prof_t else ()
    if prof_t and not levels.get(chosen).profiles:
        if level != "auto":
            raise UsageError(f"the {chosen} level has no surface profiles; use level="
                             "'nonlinear' (or 'linear' for a shallow pore)")
        from plgafit.healing.levels import nonlinear

        nonlinear.check_rtol(rtol)
        chosen, reason = "nonlinear", reason + "; surface profiles asked: the nonlinear level"
    sol = levels.get(chosen).solve(geometry, levels.Request(
        fractions=fr, rtol=rtol, datum=datum, curve_points=curve_points, profile_t=prof_t,
        profile_xi=prof_xi, progress=progress, time_budget=time_budget, curves=curves))
    xi, xi_curve, d_curve = sol.xi, sol.xi_curve, sol.depth
    levels.check_profiles_reached(prof_t, prof_xi, float(np.max(xi)), fr[-1])
    t = history.time_at(law, xi)
    if not np.all(np.isfinite(t) & (t > 0)):
        raise HealingError(f"the healing times {', '.join(f'{v:.4g}' for v in t)} s are not "
                           "finite and positive: the flow law or the history leaves the range "
                           "a time can be computed in")
    t_curve = history.time_at(law, xi_curve)
    tau = xi / geometry.V0 ** (1.0 / 3.0)
    return HealingResult(
        level=chosen, reason=reason, fractions=fr, t_s=tuple(map(float, t)),
        xi=tuple(map(float, xi)), tau=tuple(map(float, tau)), curve_t=t_curve,
        curve_depth=np.asarray(d_curve, dtype=float), notes=sol.notes, profiles=sol.profiles,
        datum=sol.datum, material=law.describe(),
    )


#: Most points of a healing curve: a curve of 10⁵ points resolves any figure.
MAX_CURVE_POINTS = 100_000
