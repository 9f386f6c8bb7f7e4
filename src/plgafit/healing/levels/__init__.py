"""The healing levels: each a module with a :data:`LEVEL`, found through one registry.

A level computes, for one pore, the reduced times ξ (m) at which the healing fractions are
reached and the healing curve depth(ξ), once for every temperature history (PHYSICS.md §3:
time enters only through ξ = ∫ γ/μ dt). :func:`plgafit.healing.heal` and
:func:`plgafit.healing.choose_level` loop over the registry,
:data:`plgafit.vocabulary.LEVEL_MODULES` (name → module, in the order ``auto`` tries them,
cheapest first), so adding a level is one module here and one entry there
(docs/CONTRIBUTING.md).

Each module's ``LEVEL`` is a :class:`Level`: its bases and depth datums, whether it gives
surface profiles, its ``error_estimate`` for a pore (None outside its domain) and its
``solve``. Modules are imported when a level is first asked for, so ``import plgafit.healing``
stays light.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import import_module
from typing import Any

import numpy as np

from plgafit.errors import UsageError
from plgafit.vocabulary import LEVEL_MODULES

__all__ = ["Level", "Request", "Solution", "check_profiles_reached", "get", "names"]


@dataclass(frozen=True)
class Request:
    """What a level is asked, the same for every history: the fractions (sorted), the
    tolerance, the depth datum, the points of the healing curve, the surface profiles (their
    times in s and reduced times in m), and a long run's progress callback, time budget and
    master-curve table."""

    fractions: tuple[float, ...]
    rtol: float = 0.01
    datum: str = "initial"
    curve_points: int = 200
    profile_t: tuple[float, ...] = ()
    profile_xi: tuple[float, ...] = ()
    progress: Callable[[float], None] | None = None
    time_budget: float | None = None
    curves: Any = None


@dataclass(frozen=True)
class Solution:
    """A level's answer for one pore: ξ (m) at each fraction, the healing curve as depth
    ratio against ξ, the depth datum in words, notes, and surface profiles {t: (r, z)} in m."""

    xi: np.ndarray
    xi_curve: np.ndarray
    depth: np.ndarray
    datum: str
    notes: tuple[str, ...] = ()
    profiles: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Level:
    """One healing level.

    Parameters
    ----------
    name
        Its name in :data:`plgafit.vocabulary.HEALING_LEVELS`.
    bases, datums
        The film-substrate conditions and the depth datums it computes.
    profiles
        Whether it gives surface profiles.
    auto
        Whether ``level="auto"`` may take it (the internal void of Eq. 7 is another problem,
        asked for by name only).
    error_estimate
        ``(geometry, curves) -> float | None``: its relative error in the 50-85 % healing times
        of this pore, None outside its domain.
    solve
        ``(geometry, request) -> Solution``.
    accepted, rejected
        ``(geometry, error, rtol) -> str``: why ``auto`` takes it, or passes it by (error None:
        outside its domain).
    outside
        ``geometry -> str``: why it refuses a pore outside its domain when asked by name.
    """

    name: str
    bases: tuple[str, ...]
    datums: tuple[str, ...]
    profiles: bool
    auto: bool
    error_estimate: Callable[..., float | None]
    solve: Callable[..., Solution]
    accepted: Callable[..., str]
    rejected: Callable[..., str]
    outside: Callable[..., str]


def names() -> tuple[str, ...]:
    """The levels, in the order ``auto`` tries them."""
    return tuple(LEVEL_MODULES)


def get(name: str) -> Level:
    """The level called ``name`` (its module imported on first use)."""
    return import_module(f"{__name__}.{LEVEL_MODULES[name]}").LEVEL


def check_profiles_reached(profile_t, profile_xi, xi_last: float, last: float) -> None:
    """Refuse profile times after the last requested fraction, where the run stops."""
    late = [t for t, x in zip(profile_t, profile_xi, strict=True) if x > xi_last * (1 + 1e-9)]
    if late:
        raise UsageError(f"profile time {late[0]:g} s lies after the pore reaches {last:g} "
                         "healing, where the computation stops (only what is asked is "
                         "computed); ask for a later fraction with --healed, or an earlier "
                         "profile time")
