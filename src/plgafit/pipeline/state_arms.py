"""The SLS arm of an annealed state that has no frequency sweeps of its own.

A state measured by its own sweeps fits its τ_s law (:mod:`plgafit.pipeline.sections`). One
measured by ramps moves the dry law by its own Tg shift (:func:`arm_from_tg`,
:mod:`plgafit.fitting.tg_shift`). A state with only stress relaxation has neither, and its
μ = E_r τ_m/3 would leave out an arm that carries up to half of an annealed state's viscosity
(PHYSICS.md §4). It borrows one (:func:`borrow_arms`; issue 21 §1):

* Tg shift: interpolated linearly in the solvent state X between the states whose ramps
  measured one (the dry film at X = 0 with none), X_k from the card's own Eq. 14 kinetics;
  held at the last measured shift beyond it. The interpolation's own uncertainty is half the
  difference of the two neighbours' shifts, the same kind of spread the E″ and tan δ markers
  give a measured shift; the neighbours' stderrs enter with their weights.
* τ_s: the dry law moved by that shift, Q_s unchanged
  (:func:`~plgafit.fitting.tg_shift.moved_by_tg`).
* E_s: the dry film's, an assumption: the paper reports no modulus of its annealed states, and
  the glassy modulus the ramps measure changes little with a Tg a few K higher.

Nothing is dropped silently: a state that cannot borrow (no state measured a Tg, or the card
has no solvent kinetics to place it in X) keeps μ = E_r τ_m/3 with a warning and the reason in
its ``fits.skipped``.
"""

from __future__ import annotations

import math
import warnings

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import CardError, ExtrapolationWarning, PlgafitWarning

__all__ = ["arm_from_tg", "borrow_arms", "moved_arm"]

#: The marker of Tg that moves the law, and the one whose shift gives its spread
#: (:data:`plgafit.fitting.tg_shift.MARKERS`).
_LOSS, _TAN = "loss_modulus_peak", "tan_delta_peak"


def arm_from_tg(card: dict, visco: dict, fits: dict, dry: dict, arm) -> None:
    """τ_s (and η_s) of an annealed state measured by ramps but not by sweeps: the dry law
    moved by the state's own Tg shift (:func:`plgafit.fitting.tg_shift.state_law`), with the
    state's E_s (``arm``, :class:`plgafit.pipeline.sections._Arm`)."""
    from plgafit.fitting.tg_shift import state_law

    law = state_law(dry["tau_s"], dry["Tg"], card.get("thermal", {}).get("Tg", {}))
    if law is not None:
        moved_arm(visco, fits, law, arm.E_s, arm.E_s_dof)


def moved_arm(visco: dict, fits: dict, law, E_s, E_s_dof) -> None:
    """An annealed state's τ_s group from the dry law moved by a Tg shift (``law``), and η_s =
    E_s τ_s with the state's E_s (an :mod:`uncertainties` variable and its dof)."""
    from plgafit.pipeline.sections import _group_from_fit

    fits["tau_s_from_tg_shift"] = law
    visco["tau_s"] = _group_from_fit(law, "s")
    visco["eta_s"] = _group_from_fit(law, "Pa s", factor=(E_s, E_s_dof))


def borrow_arms(card: dict, built: list[tuple[dict, dict]], dry: dict) -> None:
    """Give each annealed state without τ_s and without a Tg of its own the borrowed arm.

    Parameters
    ----------
    card
        The dry card (its ``thermal.Tg``, ``viscoelastic.E_s`` and ``solvent``).
    built
        (state entry, its fits) of every annealed state, modified in place.
    dry
        The dry film's τ_s fit and Tg (``{"tau_s": FitResult, "Tg": thermal.Tg}``).
    """
    need = [(s, f) for s, f in built if "stress_relaxation" in f
            and "tau_s" not in s.get("viscoelastic", {}) and "thermal" not in s]
    if not need:
        return
    measured = [s for s, _ in built if "thermal" in s and "Tg" in s["thermal"]]
    try:
        from plgafit.healing.material.annealing import SolventKinetics

        kinetics = SolventKinetics.from_card(card)
    except CardError:
        kinetics = None
    if kinetics is None or not measured or "E_s" not in card.get("viscoelastic", {}):
        why = ("the SLS arm is left out: no state has a Tg of its own to interpolate its "
               "shift from" if not measured else "the SLS arm is left out: the card has no "
               "solvent kinetics (or no E_s) to place the state among those measured")
        for state, _ in need:
            label = f"{state['hours']:g} h at {state['temperature']['value'] - ZERO_CELSIUS:g} °C"
            state.setdefault("fits", {}).setdefault("skipped", {})["tau_s"] = why
            warnings.warn(f"annealed state {label}: {why}; its mu = E_r tau_m/3 is low by the "
                          "arm's share", PlgafitWarning, stacklevel=3)
        return

    def X_of(s: dict) -> float:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExtrapolationWarning)   # the anneal temperature
            return kinetics.state_of_anneal(s["hours"], s["temperature"]["value"])

    points = sorted([(0.0, 0.0, 0.0, 0.0)] + [
        (X_of(s), *_shift(card["thermal"]["Tg"], s["thermal"]["Tg"])) for s in measured])
    for state, fits in need:
        _give_arm(card, state, fits, dry, X_of(state), points)


def _shift(dry: dict, state: dict) -> tuple[float, float, float]:
    """(E″ shift, its stderr, tan δ shift) of a state's Tg against the dry film's (K)."""
    se = math.hypot(dry[_LOSS]["stderr"] or 0.0, state[_LOSS]["stderr"] or 0.0)
    return (state[_LOSS]["value"] - dry[_LOSS]["value"], se,
            state[_TAN]["value"] - dry[_TAN]["value"])


def _interpolated(points, X: float) -> tuple[float, float, float, str]:
    """The Tg shift at X (K), its stderr from the neighbours', the interpolation's spread,
    and in words where it came from."""
    Xs = [p[0] for p in points]
    if X >= Xs[-1]:    # beyond the last measured state: held there
        a, b = points[-2], points[-1]
        w, lo, hi = 1.0, a, b
        where = f"held at the last measured state's (X = {b[0]:.3f})"
    else:
        k = max(i for i, x in enumerate(Xs) if x <= X)
        lo, hi = points[k], points[k + 1]
        w = (X - lo[0]) / (hi[0] - lo[0])
        where = f"interpolated in X between X = {lo[0]:.3f} and {hi[0]:.3f}"
    shift = (1 - w) * lo[1] + w * hi[1]
    se = math.hypot((1 - w) * lo[2], w * hi[2])
    # half the neighbours' difference, and the E''/tan delta markers' own spread there
    spread = math.hypot(0.5 * abs(hi[1] - lo[1]),
                        0.5 * abs((1 - w) * (lo[3] - lo[1]) + w * (hi[3] - hi[1])))
    return shift, se, spread, where


def _give_arm(card: dict, state: dict, fits: dict, dry: dict, X: float, points) -> None:
    """τ_s, E_s, η_s and μ of one state from the borrowed Tg shift."""
    from uncertainties import ufloat

    from plgafit.fitting.tg_shift import moved_by_tg
    from plgafit.pipeline.sections import (
        _fit_record,
        _uvalue,
        relaxation_modulus,
        shear_viscosity_entry,
    )

    shift, se, spread, where = _interpolated(points, X)
    Tg_dry = ufloat(dry["Tg"][_LOSS]["value"], dry["Tg"][_LOSS]["stderr"] or 0.0)
    law = moved_by_tg(dry["tau_s"], Tg_dry, Tg_dry + ufloat(shift, se, "Tg shift"), spread)
    route = (f"no sweeps or ramps of its own: Tg shift {shift:+.3g} ± "
             f"{math.hypot(se, spread):.2g} K {where} (X = {X:.3f}), the dry tau_s law moved "
             "by it with Q_s unchanged, and the dry film's E_s")
    E_s_card = card["viscoelastic"]["E_s"]
    E_s, E_s_dof = _uvalue(E_s_card["value"], E_s_card.get("stderr")), E_s_card.get("dof")
    visco = state["viscoelastic"]
    visco["E_s"] = dict(E_s_card)
    moved_arm(visco, fits, law, E_s, E_s_dof)
    rel = fits["stress_relaxation"]
    visco["mu"] = shear_viscosity_entry(rel, relaxation_modulus(rel),
                                        (E_s, law, [(E_s, E_s_dof)]))
    record = _fit_record(law)
    record["route"] = route
    state.setdefault("fits", {})["tau_s_from_tg_shift"] = record
