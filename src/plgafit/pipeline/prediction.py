"""The healing workflows: a card and a pore to healing times, their inverse, and process design.

Each is one call that the CLI (``heal``, ``fit-healing``, ``design``, ``table build``), the
report and a notebook share, so the annealing modes, the bands and the temperature rules are
decided here once:

- :func:`predict`: the healing times of one pore along isothermal holds or one history, in the
  annealing mode asked (``none``, ``full``, ``coupled``), with the bands of the card's
  uncertainties (PHYSICS.md §3, §4; paper Eqs. 13-14);
- :func:`fit_healing_times`: γ/μ0 (and Q) from observed healing times of one pore;
- :func:`design`: the hold that seals a share of a pore population with a stated confidence,
  and its files;
- :func:`build_table`: the master-curve table of the ``table`` level.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from plgafit.card.reader import read
from plgafit.constants import MAX_TIME, ZERO_CELSIUS
from plgafit.errors import LoaderError, UsageError
from plgafit.healing import FlowLaw, HealingResult, PoreGeometry, TemperatureHistory, heal
from plgafit.healing.material.annealing import annealing_mode
from plgafit.healing.material.property_model import (
    gap_to_measure,
    history_temperatures,
    non_monotone,
    outside_extremes,
)
from plgafit.healing.process.population import PorePopulation
from plgafit.units import readable_duration

__all__ = ["DESIGN_FILES", "MAX_PROFILES", "HealingPrediction", "HealingTimesFit", "PorePopulation",
           "build_table", "check_design_output", "check_temperatures", "design",
           "fit_healing_times", "material_card", "predict"]

#: Most surface profiles :func:`predict` writes (each is a full profile in the JSON and the
#: figure; 20,000 ran past 180 s).
MAX_PROFILES = 100
#: The files ``design(output=DIR)`` writes.
DESIGN_FILES = ("design.json", "window.csv", "window.png")
#: What a healing band is computed from, by annealing mode.
_BAND_SOURCE = {
    False: "the card's gamma, E_r, E_s and tau_m, tau_s groups with their correlations and dof; "
           "t = xi mu(T)/gamma",
    True: "every state's gamma, E_r, E_s and tau_m, tau_s groups and the solvent rate group of "
          "the card, with their correlations and dof; xi integrated along the coupled state "
          "X(t) for each draw",
}
#: What a healing band of the general model (a Prony series on a master curve) is computed from.
_GENERAL_BAND_SOURCE = ("the card's gamma, the ln moduli of its Prony series with their "
                        "covariance and the shift law's parameters with theirs; t = xi mu(T)/"
                        "gamma, mu(T) = a_T(T) mu(T_ref)")
_COUPLED_DEFINITION = ("gamma(X) linear and {law} linear in X between the card's {states}, "
                       "X(t) the solvent lost along the history (Eq. 14)")
_LAW_WORDS = {"ln_mu": "ln mu", "mu": "mu", "inverse_mu": "1/mu"}
#: How a note on states non-monotone beyond their errors begins
NON_MONOTONE_NOTE = "the states are not monotone in X beyond their errors: "


def material_card(path: str | os.PathLike, assume: dict[str, float] | None = None) -> dict:
    """The card at ``path``, with the relative stderrs ``assume`` given to inputs it states
    without one (:func:`plgafit.healing.uncertainty.bands.assume_stderrs`; BAD_INPUTS.md V16)."""
    from plgafit.card import load_card
    from plgafit.healing.uncertainty.bands import assume_stderrs

    return assume_stderrs(load_card(path), dict(assume or {}))


def check_temperatures(law: FlowLaw, temperatures, extrapolate: bool) -> None:
    """Refuse temperatures (K) outside the material's plausible range unless ``extrapolate``
    (``--extrapolate``): heal, design and export take the same rule (BAD_INPUTS.md V15)."""
    span = law.plausible_range()
    if span is None:
        return
    lo, hi = span
    bad = [T for T in temperatures if not lo <= T <= hi]
    if bad and not extrapolate:
        raise UsageError(f"temperature {bad[0] - ZERO_CELSIUS:.6g} °C is outside the plausible "
                         f"range {lo - ZERO_CELSIUS:.4g}-{hi - ZERO_CELSIUS:.4g} °C of this "
                         "material "
                         f"({law.plausible_range_text()}); give the temperature in °C, or pass "
                         "--extrapolate to compute it anyway")


def _check_profiles(profiles: Sequence[float]) -> list[float]:
    profiles = [float(t) for t in profiles]
    if len(profiles) > MAX_PROFILES:
        raise UsageError(f"--profile-times asks {len(profiles):,} profiles; at most "
                         f"{MAX_PROFILES} are written")
    bad = [t for t in profiles if not (0.0 < t <= MAX_TIME)]
    if bad:
        raise UsageError(f"--profile-times: {bad[0]!r} is not a time in (0, {MAX_TIME:g}] s")
    return profiles


@dataclass
class HealingPrediction:
    """What :func:`predict` returns: one entry per run (an isothermal hold or the history).

    ``entries`` are the JSON of ``plgafit heal --json``: each :meth:`HealingResult.summary`
    with its temperature, the fitted range and whether it is extrapolated, the annealing mode
    and, with bands, the ``band`` of each healing time.
    """

    geometry: PoreGeometry
    fractions: tuple[float, ...]
    mode: str
    entries: list[dict] = field(default_factory=list)
    results: list[HealingResult] = field(default_factory=list)

    def summary(self) -> list[dict]:
        """The entries (``heal --json``)."""
        return self.entries


def _runs(temperatures, history) -> list[tuple[float | None, TemperatureHistory]]:
    if (temperatures is None) == (history is None):
        raise UsageError("give --temperature (°C) or --history FILE")
    if history is not None:
        return [(None, history)]
    return [(float(T), TemperatureHistory.isothermal(T)) for T in temperatures]


def predict(geometry: PoreGeometry, *, card: dict | None = None, law: FlowLaw | None = None,
            temperatures: Sequence[float] | None = None,
            history: TemperatureHistory | None = None, fractions: Sequence[float] = (0.85,),
            mode: str | None = None, level: str = "auto", rtol: float = 0.01,
            profiles: Sequence[float] = (), datum: str = "initial",
            time_budget: float | None = 600.0, table: str | os.PathLike | None = None,
            bands: Sequence[float] = (), band_method: str = "mc", draws: int = 10_000,
            seed: int | None = 0, assume: dict[str, float] | None = None,
            between: str = "spread", monotone: bool = False,
            extrapolate: bool = False, curve: bool = True,
            progress: Callable[[float], None] | None = None) -> HealingPrediction:
    """The healing times of one pore from a card (or a flow law), along isothermal holds at
    ``temperatures`` (K) or along one ``history``.

    Parameters
    ----------
    geometry
        The pore.
    card, law
        The material: a card (μ(T) of Eq. 13, γ, and its annealed states), or a
        :class:`FlowLaw` without a card (no annealing, no bands).
    temperatures, history
        Isothermal holds (K), or one :class:`TemperatureHistory`; exactly one of them.
    fractions
        Healed fractions whose times are asked.
    mode
        Annealing mode for a card with annealed states: ``none`` (the as-made state),
        ``full`` (the most annealed state) or ``coupled`` (γ and μ along the solvent state
        X(t) of Eq. 14); default ``coupled`` when the card has states, else ``none``.
    level, rtol, profiles, datum, time_budget, table
        As for :func:`plgafit.healing.heal` (``table``: the path of a master-curve table).
    bands, band_method, draws, seed, assume
        Central bands (percent) of each time from the card's correlated uncertainties
        (:mod:`plgafit.healing.uncertainty.bands`): Monte Carlo (``mc``, ``draws`` draws, ``seed``)
        or first order (``linear``); ``assume`` gives relative stderrs to inputs the card states
        without one.
    between, monotone
        The coupled mode's law between the measured states (PHYSICS.md §4): ``spread`` (the
        default) gives the card's own time with ln μ linear in X and draws the law in the
        bands (μ^p linear, p uniform in [−1, 1]); ``ln_mu``, ``mu`` or ``inverse_mu`` holds it.
        ``monotone`` replaces the states by their weighted fit non-decreasing in X.
    extrapolate
        Compute at temperatures outside the material's plausible range.
    curve
        Give each entry its healing curve (``curve``: times and depths); without it only the
        fractions' times are computed (in the coupled mode, one integration instead of one
        over the curve's 200 points).
    progress
        Called with the done fraction of a long (nonlinear) run.

    Raises
    ------
    UsageError
        For a request that contradicts itself or the card (bands without a card, an annealing
        mode the card cannot give, temperatures outside the plausible range).
    """
    if law is None and card is None:
        raise UsageError("give the material: --card, or --gamma with --eta0 and --Q, or "
                         "--gamma-over-eta (with --Q for an Arrhenius law)")
    if law is None and _solid(card):
        return _solid_prediction(card, geometry, _runs(temperatures, history), fractions,
                                 bands=bool(bands), curve=curve)
    if law is None:
        law = FlowLaw.from_card(card)
    mode, annealed = annealing_mode(card, mode)
    if annealed is not None:
        annealed = annealed.with_law("ln_mu" if between == "spread" else between, monotone)
    if mode == "full":
        law = annealed.law("full")
    profiles = _check_profiles(profiles)
    runs = _runs(temperatures, history)
    check_temperatures(law, history.temperatures if history is not None else
                       [T for T, _ in runs], extrapolate)
    if bands and card is None:
        raise UsageError("--band needs --card: the bands come from the card's uncertainties")
    curves = None
    if table is not None:
        from plgafit.healing.levels import master_curves

        curves = master_curves.read(table)
    out = HealingPrediction(geometry, tuple(fractions), mode)
    for T, hist in runs:
        res = heal(geometry, law, hist, fractions=list(fractions), level=level, rtol=rtol,
                   profiles=profiles, progress=progress, datum=datum, time_budget=time_budget,
                   curves=curves)
        out.results.append(res)
        entry = {"temperature_C": None if T is None else round(T - ZERO_CELSIUS, 6),
                 **res.summary()}
        if not curve:
            del entry["curve"]
        if law.T_range is not None:
            # stated with the result, not only on stderr (issue 18 §5)
            entry["extrapolated"] = law.extrapolated(hist.temperatures if T is None else [T])
            entry["fitted_range_C"] = [round(x - ZERO_CELSIUS, 6) for x in law.T_range]
        if annealed is not None:
            _apply_annealing(entry, mode, annealed, law, hist, res)
        if T is not None and law.viscosity is not None:
            entry["material"] = dict(entry["material"],
                                     viscosity_Pa_s=math.exp(float(law.ln_viscosity(T))))
        out.entries.append(entry)
    if bands:
        material = annealed.fully_annealed(card) if mode == "full" else card
        coupled = {"between": between, "monotone": monotone, "material": annealed}
        _add_bands(material, runs, out, coupled=coupled if mode == "coupled" else None,
                   bands=list(bands), method=band_method, draws=draws, seed=seed,
                   assume=dict(assume or {}))
    return out


def _solid(card: dict) -> bool:
    """Whether the card is of the general model with an equilibrium modulus (no viscosity)."""
    view = read(card)
    return view.model == "spectrum" and view.general("healing", gamma=False).mu is None


#: How a solid's pore is healed: the only level that has an equilibrium modulus.
_SOLID_LEVEL = ("viscoelastic small-slope", "the card's material is a solid (E_inf > 0): the "
                "small-slope level with the full Prony series by the correspondence principle, "
                "the one level with an equilibrium modulus; the pore stops where E_inf balances "
                "the capillary stress (PHYSICS.md §1)")


def _solid_prediction(card: dict, geometry: PoreGeometry, runs, fractions, *, bands: bool,
                      curve: bool) -> HealingPrediction:
    """The pore of a solid card at each isothermal hold: the final depth ratio D(∞)
    (:func:`plgafit.healing.levels.correspondence.viscoelastic_plateau`), and the time of
    each fraction that healing reaches (1 − f > D(∞)), None for the others, by the
    small-slope viscoelastic level with the series at that temperature."""
    from plgafit.healing.levels.correspondence import (
        viscoelastic_depth_ratio,
        viscoelastic_healing_times,
        viscoelastic_plateau,
    )
    from plgafit.pipeline import general_series

    g = read(card).general("healing")
    gamma = g.gamma.value
    out = HealingPrediction(geometry, tuple(fractions), "none")
    for T, _ in runs:
        if T is None:
            raise UsageError("a solid's pore is healed at isothermal holds (--temperature), "
                             "not along a --history")
        series, _ = general_series(card, T)
        args = (series, gamma, geometry.a0, geometry.H0, geometry.base)
        final = viscoelastic_plateau(*args)
        reached = [f for f in fractions if 1.0 - f > final]
        times = dict(zip(reached, map(float, viscoelastic_healing_times(reached, *args)),
                         strict=True)) if reached else {}
        healing = [{"fraction": f, "t_s": times.get(f), "reached": f in times}
                   for f in fractions]
        notes = [f"healing stops at a depth of {final:.4g} of the initial depth "
                 f"({final * geometry.b0 * 1e6:.4g} um): at most {100 * (1 - final):.4g} % "
                 "healed"]
        if bands:
            notes.append("bands are not computed for a solid's pore")
        entry = {"temperature_C": round(T - ZERO_CELSIUS, 6), "level": _SOLID_LEVEL[0],
                 "reason": _SOLID_LEVEL[1], "datum": "initial",
                 "material": {"definition": f"a solid: E_inf = {series.E_inf:.4g} Pa (tensile) "
                                            "and its Prony series at T; no viscosity",
                              "gamma_N_m": gamma, "E_inf_Pa": series.E_inf},
                 "healing": healing, "final_depth": {"depth_ratio": final,
                                                     "depth_m": final * geometry.b0,
                                                     "healed_fraction_max": 1.0 - final},
                 "notes": notes}
        if curve:
            horizon = 10.0 * max([*times.values(), max(series.tau)])
            t = np.concatenate([[0.0], np.geomspace(horizon * 1e-9, horizon, 199)])
            entry["curve"] = {"t_s": t.tolist(),
                              "depth_ratio": np.asarray(viscoelastic_depth_ratio(t, *args),
                                                        dtype=float).tolist()}
        out.entries.append(entry)
    return out


def _apply_annealing(entry: dict, mode: str, annealed, law, history, res) -> None:
    """Record the mode; for ``coupled``, replace the times and the curve by the coupled
    prediction (the same reduced times, reached along X(t))."""
    found = non_monotone(annealed, history_temperatures(history))
    violations = found or []
    info = entry["annealing"] = {
        "mode": mode, "states": list(annealed.labels), "solvent_state_X": list(annealed.X),
        "between": annealed.between,
        "property_model": "monotone fit" if annealed.monotone else "the states as measured",
        # None: a state without stated uncertainties, so monotonicity cannot be judged
        "monotone_in_X": None if found is None else not violations,
        "non_monotone": violations, "notes": annealed.check(history)}
    T_hold = history.temperatures[0] if len(set(history.temperatures)) == 1 else None
    if T_hold is not None:   # each state's SLS arm's real share of its mu at the hold
        info["sls_share"] = {lab: float(law.viscosity.arm_share(T_hold))
                             for lab, law in zip(annealed.labels, annealed.laws, strict=True)
                             if hasattr(law.viscosity, "arm_share")}
    if violations:
        info["notes"].append(NON_MONOTONE_NOTE + "; ".join(v["words"] for v in violations))
    if mode != "coupled":
        return
    curve_t = np.asarray(entry["curve"]["t_s"]) if "curve" in entry else np.zeros(0)
    on = curve_t > 0
    xi = np.concatenate([np.asarray(res.xi), history.xi(law, curve_t[on])])
    times = annealed.time_at(history, xi)  # one integration for the fractions and the curve
    for h, t in zip(entry["healing"], times[:len(res.xi)], strict=True):
        h["t_s"] = float(t)
    info["extremes_s"] = {m: history.time_at(annealed.held(m), res.xi).tolist()
                          for m in ("none", "full")}
    why = outside_extremes(times[:len(res.xi)], info["extremes_s"]["none"],
                           info["extremes_s"]["full"], violations)
    info["outside_extremes"] = why is not None
    if why is not None:
        info["notes"].append(why)
    if "curve" in entry:
        coupled = np.zeros_like(curve_t)
        coupled[on] = times[len(res.xi):]
        entry["curve"]["t_s"] = coupled.tolist()
    entry["material"] = dict(entry["material"], definition=_COUPLED_DEFINITION.format(
        law=_LAW_WORDS[annealed.between],
        states="states' monotone fit" if annealed.monotone else "states"))


def _add_bands(card: dict, runs, out: HealingPrediction, *, coupled: dict | None, bands,
               method: str, draws: int, seed, assume: dict) -> None:
    """Each entry's ``band``: median and bands of its healing times (issue 11 §3), from the
    reduced times ξ of the run and the correlated uncertainties of ``card``
    (:func:`plgafit.healing.uncertainty.bands.healing_time_bands`, or along a history
    :func:`~plgafit.healing.uncertainty.bands.history_time_bands`; ``coupled`` (the law
    between the states, the property model and the annealed material): every state's and
    the solvent kinetics' uncertainties and the law's,
    :func:`~plgafit.healing.uncertainty.bands.coupled_time_bands`, with what the law makes up
    of the band and the gap that decides it, :func:`_interpolation_notes`).
    """
    from plgafit.healing.uncertainty.bands import (
        coupled_time_bands,
        healing_time_bands,
        history_time_bands,
    )

    options = {"method": method, "n": draws, "seed": seed, "bands": bands, "assume": assume}
    for (T, history), res, entry in zip(runs, out.results, out.entries, strict=True):
        # the same seed for every temperature: the bands of one run come from the same draws
        if coupled:
            band = coupled_time_bands(card, res.xi, history, between=coupled["between"],
                                      monotone=coupled["monotone"], **options)
            at = "" if T is None else f"at {T - ZERO_CELSIUS:g} °C: "
            band["notes"] += [at + n for n in _interpolation_notes(band, coupled["material"],
                                                                   history)]
        elif T is None:
            band = history_time_bands(card, res.xi, history, **options)
        else:
            band = healing_time_bands(card, res.xi, [T], **options)
            band = {**band, "median_s": band["median_s"][0],
                    "low_s": {b: v[0] for b, v in band["low_s"].items()},
                    "high_s": {b: v[0] for b, v in band["high_s"].items()}}
        entry["band"] = {
            "method": band["method"], "draws": band["n"], "bands_percent": band["bands"],
            "median_s": band["median_s"], "low_s": band["low_s"], "high_s": band["high_s"],
            "exact_inputs": band["exact"], "notes": band["notes"],
            "source": _GENERAL_BAND_SOURCE if read(card).model == "spectrum" else
            _BAND_SOURCE[coupled is not None],
        }
        if "interpolation" in band:
            entry["band"]["interpolation"] = band["interpolation"]


#: The share of a coupled band's variance above which the gap between measured states, not
#: the states' own errors, decides the time (issue 21 §3)
DECIDING_SHARE = 0.5


def _interpolation_notes(band: dict, material, history) -> list[str]:
    """What the law between the states makes up of a coupled band and, where it decides the
    time, the gap and the anneal that would close it most
    (:func:`plgafit.healing.material.property_model.gap_to_measure`)."""
    share = band["interpolation"]["share_of_variance"]
    if share is None:
        return []
    k = int(np.argmax(share))
    laws = ", ".join(f"{name} linear {v[k]:.4g} s"
                     for name, v in band["interpolation"]["times_s"].items())
    notes = [f"the law between the measured states (mu^p linear in X, p uniform in [-1, 1]) "
             f"makes up {100 * share[k]:.0f} % of the variance of ln t ({laws})"]
    if share[k] >= DECIDING_SHARE:
        gap = gap_to_measure(material, history, float(band["median_s"][k]))
        if gap is not None:
            a, b = gap["between"]
            notes.append(f"the gap between the states {a} and {b} decides this time "
                         f"({100 * gap['share']:.0f} % of the law's effect): a state annealed "
                         f"{readable_duration(3600 * gap['hours'])} at "
                         f"{gap['temperature_C']:g} °C (X = {gap['X']:.2f}) would close it most")
    return notes


# ---- the inverse: γ/μ0 and Q from observed healing times ----------------------------------------

@dataclass
class HealingTimesFit:
    """What :func:`fit_healing_times` returns: the fit of Eq. 13's law to the observed times,
    the healing result of the pore at a unit rate, and its reduced time at each fraction."""

    fit: Any
    geometry: PoreGeometry
    result: HealingResult
    xi: dict[float, float]

    def summary(self) -> dict:
        """The JSON of ``plgafit fit-healing --json``."""
        g = self.geometry
        return {"fit": self.fit.summary(), "level": self.result.level,
                "reason": self.result.reason,
                "geometry_m": {"a0": g.a0, "b0": g.b0, "H0": g.H0},
                "reduced_time_m": {str(f): x for f, x in self.xi.items()}}


def _check_observed(path, cols, Q: float | None) -> None:
    """Refuse observed healing times and temperatures no experiment gives, and a fixed Q
    outside heal's range, naming the file and the data row (issue 18 §2; V12, V15)."""
    from plgafit.card import TEMPERATURE_RANGE
    from plgafit.healing.material.flow import Q_RANGE

    lo, hi = TEMPERATURE_RANGE
    T, t = cols["temperature"], cols["time"]
    for bad, what in ((~((T >= lo) & (T <= hi)),
                       f"a temperature within {lo - ZERO_CELSIUS:g} to {hi - ZERO_CELSIUS:g} °C"),
                      (~(np.isfinite(t) & (t > 0) & (t <= MAX_TIME)),
                       f"a healing time above 0 and at most {MAX_TIME:g} s")):
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise LoaderError(path, f"data row {k + 1}: {T[k] - ZERO_CELSIUS:.6g} °C, "
                              f"{t[k]:.6g} s", expected=what)
    if Q is not None:
        lo_Q, hi_Q = Q_RANGE
        if not (math.isfinite(Q) and lo_Q <= Q <= hi_Q):
            raise UsageError(f"--Q {Q!r} is outside the plausible range {lo_Q:g}-{hi_Q:g} "
                             "J/mol")


def fit_healing_times(path: str | os.PathLike, geometry: PoreGeometry, *, healed: float = 0.85,
                      Q: float | None = None, level: str = "auto") -> HealingTimesFit:
    """γ/μ0 (and Q) from a CSV of observed healing times of one pore (issue 11 §2).

    The file has ``temperature [°C], time [s]`` and optionally ``stderr [s]`` and ``healed``
    (the fraction, default ``healed``). The pore's reduced time ξ_f at each fraction is
    computed once at a unit rate γ/μ = 1 m/s; then t = ξ_f μ(T)/γ is fitted by
    :func:`plgafit.fitting.healing.fit_healing` (``Q`` fixed if given).
    """
    from plgafit.fitting.healing import fit_healing
    from plgafit.io.user_tables import read_columns

    cols = read_columns(path, {"temperature": "temperature", "time": "time",
                               "stderr": "time", "healed": None},
                        required=("temperature", "time"),
                        expected="temperature [°C],time [s],stderr [s],healed",
                        what="a table of healing times")
    _check_observed(path, cols, Q)
    fractions = cols.get("healed", np.full(cols["time"].shape, healed))
    if not np.all((fractions > 0) & (fractions < 1)):
        raise UsageError(f"{path}: every healed fraction must lie in (0, 1)")
    unit = FlowLaw(gamma_over_eta=1.0)
    wanted = sorted(set(fractions.tolist()))
    res = heal(geometry, unit, TemperatureHistory.isothermal(300.0), fractions=wanted,
               level=level)
    xi = np.array([res.xi[wanted.index(f)] for f in fractions.tolist()])
    fit = fit_healing(cols["temperature"], cols["time"], xi, sigma_t=cols.get("stderr"), Q=Q)
    return HealingTimesFit(fit, geometry, res, dict(zip(wanted, res.xi, strict=True)))


# ---- process design -----------------------------------------------------------------------------

def check_design_output(folder: str | os.PathLike) -> Path:
    """Create ``folder`` and refuse it if a design file there would overwrite an input, before
    any work (:func:`plgafit.atomic.check_output`)."""
    from plgafit.atomic import check_output

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name in DESIGN_FILES:
        check_output(folder / name)
    return folder


def design(card: dict, population, *, temperatures: Sequence[float], extrapolate: bool = False,
           mode: str | None = None, output: str | os.PathLike | None = None, client=None,
           **options):
    """The hold time at each temperature (K) that seals a share of ``population`` with a stated
    confidence (:func:`plgafit.healing.process.design.design_process`, whose ``options`` it takes),
    under heal's temperature rule, in the annealing ``mode`` (default ``coupled`` for a card
    with annealed states). With ``output`` the folder gets ``design.json``, the process
    window ``window.csv`` and its figure ``window.png``, written together atomically.
    """
    from plgafit.healing.process.design import design_process

    mode, _ = annealing_mode(card, mode)
    check_temperatures(FlowLaw.from_card(card), temperatures, extrapolate)  # heal's rule (V15)
    folder = None if output is None else check_design_output(output)
    result = design_process(card, population, temperatures=temperatures, mode=mode,
                            client=client, **options)
    if folder is not None:
        _write_design(result, folder)
    return result


def _write_design(result, folder: Path) -> None:
    import json

    from plgafit import __version__
    from plgafit.atomic import MARKER, write_all_atomic
    from plgafit.plotting import figure_png, plot_process_window

    csv = (f"# process window: {MARKER} {__version__}\n"
           "temperature [°C],time [s],probability of sealing the share,median share "
           "sealed\n" + "".join(f"{r['temperature_C']:.6g},{r['time_s']:.6g},"
                                f"{r['probability']:.6g},{r['sealed_median']:.6g}\n"
                                for r in result.window_rows()))
    doc = {"format": "plgafit.process-design", "written_by": f"{MARKER} {__version__}",
           **result.summary()}
    write_all_atomic([(folder / "design.json", json.dumps(doc, indent=2).encode()),
                      (folder / "window.csv", csv.encode()),
                      (folder / "window.png", figure_png(plot_process_window(result)))])


def build_table(grid_path: str | os.PathLike, out: str | os.PathLike, *, client=None):
    """The master-curve table of the ``table`` level from the grid file at ``grid_path``,
    written to ``out`` (:func:`plgafit.healing.levels.table_build.build_table`, resumable from its
    checkpoint). Returns the grid and the table's content."""
    from plgafit.atomic import check_output
    from plgafit.healing.levels.table_build import Grid
    from plgafit.healing.levels.table_build import build_table as build

    grid = Grid.read(grid_path)
    check_output(out)  # before any work: never over an input
    return grid, build(grid, out, client=client)
