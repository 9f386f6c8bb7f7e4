"""From fits to the material card: each card section, its stderr and dof, and the Prony series.

The translation the card contract (``docs/CARD.md``) needs: each fitted law becomes an
Arrhenius group with its correlation kept (:func:`_group_from_fit`), each modulus a quantity
with the dof of its stderr (Welch-Satterthwaite where sources combine, :func:`welch_dof`), and
the shear viscosity μ of Eq. 13 is formed from the correlated fit variables
(:func:`shear_viscosity_entry`).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import ExtrapolationWarning, PlgafitError, PlgafitWarning
from plgafit.fitting._result import require_setpoints

__all__ = ["build_sections", "card_arrhenius", "per_path", "prony_section", "series_at",
           "shear_viscosity_entry", "welch_dof"]


def per_path(options: dict | None, f: str | Path):
    """The value ``options`` gives file ``f``: ``{"*": value}`` for every file, ``{path:
    value}`` for a file or every file under a folder; the most specific path wins."""
    if not options:
        return None
    real = Path(f).resolve()
    best, depth = options.get("*"), -1
    for key, value in options.items():
        if key == "*":
            continue
        p = Path(key).resolve()
        if (p == real or p in real.parents) and len(p.parts) > depth:
            best, depth = value, len(p.parts)
    return best


@dataclasses.dataclass(frozen=True)
class _Arm:
    """The SLS arm's moduli, as :mod:`uncertainties` variables with their dof."""

    E_s: Any
    E_s_dof: float | None
    E0: Any
    E0_dof: float | None


def build_sections(groups: dict[str, list], *, tga_window: float | None = 3600.0,
                   hold_starts: dict | None = None, model: str = "auto",
                   terms: int | None = None, dry: dict | None = None) -> tuple[dict, dict]:
    """The card sections that the measurements support, and the fits behind them.

    Each kind feeds its own section (:func:`_relaxation`, :func:`_temperature_sweeps`,
    :func:`_frequency_sweeps`, :func:`_surface`, :func:`_solvent`); μ is formed last, from
    whichever of E_s, E_r, τ_s and τ_m the data give, or from the general model's spectrum.
    ``hold_starts`` gives TGA hold starts (s from the start of the run) by path, as
    :func:`per_path` reads it; by default each hold start is found from the readings.
    ``model`` is the viscoelastic model, ``"auto"``, ``"sls"`` or ``"spectrum"``
    (:func:`plgafit.pipeline.tts.choose_model`); ``terms`` fixes the number of Prony terms of
    the general model. ``dry`` is, for an annealed state, the dry film's τ_s fit and Tg
    (``{"tau_s": FitResult, "Tg": card thermal.Tg}``): a state measured by ramps but not by
    sweeps takes its τ_s from its Tg shift (:func:`plgafit.fitting.tg_shift.moved_by_tg`).
    """
    card: dict = {}
    fits: dict = {}
    visco: dict = {}
    relaxation = _relaxation(groups, visco, fits)
    arm = _temperature_sweeps(groups, relaxation, card, visco, fits)
    general = _frequency_sweeps(groups, arm, card, visco, fits, model, terms)
    if general and relaxation is not None:
        _relaxation_on_master_curve(groups["stress_relaxation"], card, visco, fits)
    if not general and dry is not None and arm is not None and "tau_s" not in visco:
        from plgafit.pipeline.state_arms import arm_from_tg

        arm_from_tg(card, visco, fits, dry, arm)
    if relaxation is not None and not general:
        rel, E_m, E_m_dof = relaxation
        sls = None
        if "tau_s" in visco and arm is not None:
            fit_s = fits.get("dma_frequency_sweep") or fits["tau_s_from_tg_shift"]
            sls = (arm.E_s, fit_s, [(arm.E0, arm.E0_dof)])
        visco["mu"] = shear_viscosity_entry(rel, (E_m, E_m_dof), sls)
    if visco:
        card["viscoelastic"] = visco
    if "contact_angle" in groups:
        card["surface"] = _surface(groups["contact_angle"], fits)
    if "tga_isothermal" in groups:
        solvent = _solvent(groups["tga_isothermal"], card, fits, tga_window, hold_starts)
        if solvent is not None:
            card["solvent"] = solvent
    card.setdefault("fits", {}).update({name: _fit_record(f) for name, f in fits.items()})
    return card, fits


#: The groups of Eq. 13 that a relaxation test gives (with E_s = E0 − E_m), which a card of
#: the general model leaves out: its series and shift law describe the same relaxation.
SLS_GROUPS = ("E_s", "E_r", "tau_m", "eta_m")


def _relaxation_on_master_curve(measurements: list, card: dict, visco: dict,
                                fits: dict) -> None:
    """A card of the general model with relaxation tests: the groups of Eq. 13 left out (their
    fit stays in ``fits.stress_relaxation``, for comparison), and, for a series from the
    sweeps, each test placed on their master curve
    (:func:`plgafit.pipeline.tts.place_relaxation`), kept in ``fits.relaxation_on_master_curve``;
    every test that does not follow the sweeps' law is flagged in ``shift.flags`` and warned."""
    from plgafit.pipeline.tts import PLACEMENT_LIMIT, place_relaxation

    for key in SLS_GROUPS:
        visco.pop(key, None)
    _skip(card, "SLS groups of the relaxation tests",
          "the card's model is the spectrum: E_s, E_r, tau_m and eta_m of Eq. 13 are left out "
          "(their fit is fits.stress_relaxation, for comparison only)")
    general = fits["master_curve"]
    if general.details["spectrum"]["domain"] != "frequency":
        return
    tests = place_relaxation(measurements, general)
    card.setdefault("fits", {})["relaxation_on_master_curve"] = {
        "rule": (f"each test's ln a_T fitted with the sweeps' series held fixed; it agrees "
                 f"when within {PLACEMENT_LIMIT:g} combined stderrs of the law's and its "
                 f"residual within {PLACEMENT_LIMIT:g}x its noise and the series' uncertainty"),
        "tests": tests}
    for test in tests:
        if not test["agrees"]:
            visco["shift"].setdefault("flags", []).append(test["reason"])
            warnings.warn(f"master curve: {test['reason']}", PlgafitWarning, stacklevel=3)


def relaxation_modulus(rel) -> tuple[Any, int]:
    """E_r = E_m of a stress-relaxation fit as an :mod:`uncertainties` variable, and its dof
    (one less than the temperatures)."""
    return (_uvalue(rel.values["E_m"], rel.stderr.get("E_m")),
            rel.statistics["n_temperatures"] - 1)


def _skip(card: dict, what: str, reason) -> None:
    card.setdefault("fits", {}).setdefault("skipped", {})[what] = reason


def _relaxation(groups: dict, visco: dict, fits: dict):
    """τ_m, E_r and η_m from the stress-relaxation files; returns (fit, E_m, its dof) or None."""
    from plgafit.card import quantity
    from plgafit.fitting.relaxation import fit_relaxation

    if "stress_relaxation" not in groups:
        return None
    rel = fit_relaxation(groups["stress_relaxation"])
    fits["stress_relaxation"] = rel
    visco["tau_m"] = _group_from_fit(rel, "s")
    E_m, E_m_dof = relaxation_modulus(rel)
    visco["E_r"] = quantity(E_m.n, "Pa", rel.stderr.get("E_m"), E_m_dof)
    visco["eta_m"] = _group_from_fit(rel, "Pa s", factor=(E_m, E_m_dof))
    return rel, E_m, E_m_dof


def _temperature_sweeps(groups: dict, relaxation, card: dict, visco: dict,
                        fits: dict) -> _Arm | None:
    """E0 and Tg from the tensile DMA ramps, and E_s = E0 − E_m when E_m is known."""
    from plgafit.card import quantity
    from plgafit.fitting.dma import fit_temperature_sweeps

    sweeps = groups.get("dma_temperature_sweep", [])
    ramps = [m for m in sweeps if m.meta.geometry != "shear"]
    for m in sweeps:
        if m.meta.geometry == "shear":
            # TRIOS names G' and E' alike (FORMATS.md §7.17): a shear ramp measures G ≈ E/3,
            # and the card's E(0) is tensile.
            _skip(card, m.meta.source.path,
                  "shear geometry: G', not the tensile E' the card's E(0) needs")
            warnings.warn(f"{m.meta.source.path}: a shear (G') temperature sweep is left out of "
                          "E(0) and Tg, which need tensile E'", PlgafitWarning, stacklevel=3)
    if not ramps:
        return None
    dma = fit_temperature_sweeps(ramps)
    fits["dma_temperature_sweep"] = dma
    v, e = dma.values, dma.stderr
    dof = dma.statistics["nfree"] or None
    visco["E0"] = quantity(v["E0"], "Pa", e.get("E0"), dof)
    card["thermal"] = {"Tg": {
        "tan_delta_peak": quantity(v["Tg_tan_delta_peak"], "K", e.get("Tg_tan_delta_peak"), dof),
        "loss_modulus_peak": quantity(v["Tg_loss_modulus_peak"], "K",
                                      e.get("Tg_loss_modulus_peak"), dof),
        "storage_onset": quantity(v["Tg_storage_onset"], "K", e.get("Tg_storage_onset"), dof),
        "frequency": quantity(float(np.median([s["frequency_Hz"] for s in
                                               dma.details["specimens"]])), "Hz", None),
    }}
    if relaxation is None:
        return None
    rel, E_m, E_m_dof = relaxation
    E0 = _uvalue(v["E0"], e.get("E0"))
    E_s = E0 - E_m
    known = e.get("E0") is not None and rel.stderr.get("E_m") is not None
    E_s_dof = welch_dof([(E0.s**2, dof), (E_m.s**2, E_m_dof)]) if known else None
    visco["E_s"] = quantity(E_s.n, "Pa", E_s.s if known else None, E_s_dof)
    return _Arm(E_s, E_s_dof, E0, dof)


def _frequency_sweeps(groups: dict, arm: _Arm | None, card: dict, visco: dict,
                      fits: dict, model: str = "auto", terms: int | None = None) -> bool:
    """τ_s (and η_s = E_s τ_s) from the SLS loss peaks of the frequency sweeps (Eq. 12), or
    the general model where the sweeps do not support the SLS one; True for the general model.
    """
    from plgafit.fitting.dma import loss_peaks
    from plgafit.pipeline.tts import choose_model, choose_relaxation_model

    if "dma_frequency_sweep" not in groups:
        if "stress_relaxation" not in groups:
            return False
        chosen, why = choose_relaxation_model(model, fits["stress_relaxation"])
        if chosen == "spectrum":
            _general(groups["stress_relaxation"], "stress_relaxation", card, visco, fits, terms,
                     why)
            return True
        card.setdefault("fits", {}).setdefault("model", {}).update(chosen="sls", reason=why)
        return False
    sweeps = groups["dma_frequency_sweep"]
    peaks = [p for m in sweeps for p in loss_peaks(m)]
    chosen, why = choose_model(model, peaks)
    if chosen == "compare":
        chosen, why = _compared(sweeps, card, terms, why)
    if chosen == "spectrum":
        card.setdefault("fits", {})["loss_peaks"] = {"peaks": peaks}
        _general(sweeps, "dma_frequency_sweep", card, visco, fits, terms, why)
        return True
    card.setdefault("fits", {}).setdefault("model", {}).update(chosen="sls", reason=why)
    found = [p for p in peaks if p["in_range"]]
    left_out = [p for p in peaks if not p["in_range"]]
    if left_out:
        # every temperature without a loss peak is named, in the card and as a warning
        _skip(card, "tau_s temperatures",
              [f"{p['T'] - ZERO_CELSIUS:g} °C: {p['reason']}" for p in left_out])
        warnings.warn("tau_s: no loss peak in range at " + ", ".join(
            f"{p['T'] - ZERO_CELSIUS:g}" for p in left_out) + " °C (left out of the Arrhenius "
            "fit)", PlgafitWarning, stacklevel=3)
    arr = _arrhenius_or_skip(card, "tau_s", [p["T"] for p in found],
                             [p["T_measured"] for p in found], [p["tau_s"] for p in found],
                             name="tau_s")
    if arr is not None:
        fits["dma_frequency_sweep"] = dataclasses.replace(
            arr, details={**arr.details, "loss_peaks": peaks})
        visco["tau_s"] = _group_from_fit(arr, "s")
        if arm is not None:
            visco["eta_s"] = _group_from_fit(arr, "Pa s", factor=(arm.E_s, arm.E_s_dof))
    card.setdefault("fits", {})["loss_peaks"] = {"peaks": peaks}
    return False


def _fit_general(measurements: list, kind: str, card: dict, terms: int | None,
                 parts: str = "auto"):
    from plgafit.pipeline.tts import fit_general

    Tg = card.get("thermal", {}).get("Tg", {}).get("loss_modulus_peak")
    return fit_general(measurements, kind, Tg=None if Tg is None else Tg["value"], terms=terms,
                       parts=parts)


def _compared(sweeps: list, card: dict, terms: int | None, counted: str):
    """``auto`` with loss peaks enough for the SLS model: the general model fitted too, and
    the two weighed by AICc (:func:`plgafit.pipeline.tts.compare_models`, kept in the card's
    ``fits.model``). Returns the choice and its reason.

    The master curve compared shifts E′ and E″ together (the comparison is on both), once;
    where the general model wins, :func:`_general` fits it again with ``parts="auto"``, which
    may keep E′'s shifts alone."""
    from plgafit.errors import FitError
    from plgafit.pipeline.tts import compare_models

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlgafitWarning)
            general = _fit_general(sweeps, "dma_frequency_sweep", card, terms, parts="both")
    except FitError as exc:
        return "sls", f"{counted}: the SLS model of Eq. 13 (auto; no master curve: {exc})"
    c = compare_models(sweeps, general)
    words = (f"{counted}; AICc on ln E' and ln E'' of {c['points']} points: SLS per sweep "
             f"RMS {c['sls']['rms_log']:.3g} with {c['sls']['parameters']} parameters, spectrum "
             f"RMS {c['spectrum']['rms_log']:.3g} with {c['spectrum']['parameters']}; "
             f"AICc(SLS) - AICc(spectrum) = {c['delta_aicc']:+.4g}")
    card.setdefault("fits", {})["model"] = {"comparison": c}
    if c["chosen"] == "sls":
        return "sls", f"{words}: the SLS model of Eq. 13 (auto)"
    return "spectrum", f"{words}: the data reject the SLS model (auto)"


def _general(measurements: list, kind: str, card: dict, visco: dict, fits: dict,
             terms: int | None, why: str) -> None:
    """The general model (master curve, shift law, Prony series) of ``measurements``, its
    card entries, and the reason it was chosen (``fits.model``)."""
    from plgafit.pipeline.tts import general_section

    fit = _fit_general(measurements, kind, card, terms)
    fits["master_curve"] = fit
    visco.update(general_section(fit))
    card.setdefault("fits", {}).setdefault("model", {}).update(chosen="spectrum", reason=why)
    for verdict in fit.details["verdicts"]:
        warnings.warn(f"master curve: {verdict}", PlgafitWarning, stacklevel=4)


def _surface(measurements: list, fits: dict) -> dict:
    """The water contact angle and γ (Berthelot, Eq. 10; OWRK with a second liquid)."""
    from plgafit.card import quantity
    from plgafit.fitting.contact_angle import fit_contact_angles

    ca = fit_contact_angles(measurements)
    fits["contact_angle"] = ca
    dof = ca.statistics["nfree"] or None
    surface = {
        "contact_angle": quantity(ca.values["contact_angle"], "deg", ca.stderr["contact_angle"],
                                  dof),
        "gamma": quantity(ca.values["gamma"], "N/m", ca.stderr["gamma"], dof),
        "method": ca.details["method"],
    }
    for key in ("gamma_d", "gamma_p"):
        if key in ca.values:
            surface[key] = quantity(ca.values[key], "N/m", None)
    return surface


def _solvent(measurements: list, card: dict, fits: dict, window: float | None,
             hold_starts: dict | None) -> dict | None:
    """C1, the residual solvent and the Arrhenius rate A(T) from the TGA holds (Eq. 14)."""
    from plgafit.card import quantity
    from plgafit.fitting.tga import fit_tga

    tga = [fit_tga(m, window=window, hold_start_s=per_path(hold_starts, m.meta.source.path))
           for m in measurements]
    fits["tga"] = tga
    good = [r for r in tga if r.success]
    if not good:
        return None
    C1 = [r.values["C1"] for r in good]
    n = len(C1)
    sd = float(np.std(C1, ddof=1)) if n > 1 else None
    resid = [r.details["residual_solvent"] for r in good]
    dof = n - 1 if n > 1 else None
    solvent = {
        "C1": quantity(float(np.mean(C1)), "1", sd / math.sqrt(n) if sd else None, dof),
        "residual": quantity(float(np.mean(resid)), "1",
                             float(np.std(resid, ddof=1)) / math.sqrt(n) if n > 1 else None, dof),
    }
    arr = _arrhenius_or_skip(
        card, "solvent.rate", [r.details["hold_temperature_nominal_K"] for r in good],
        [r.details["hold_temperature_mean_K"] for r in good],
        [r.values["A"] for r in good], kind="rate", name="A_solvent")
    if arr is not None:
        fits["tga_arrhenius"] = arr
        solvent["rate"] = _group_from_fit(arr, "1/s", sign=-1)
    refused = [r.details.get("source_path", "?") for r in tga if not r.success]
    if refused:
        solvent["excluded_inputs"] = refused
        warnings.warn("solvent: left out " + ", ".join(refused) + " (fit not trustworthy)",
                      PlgafitWarning, stacklevel=3)
    return solvent


def _arrhenius_or_skip(card: dict, section: str, nominal, measured, y, **kw):
    """Arrhenius across set points, or None with the reason in ``fits.skipped`` and a warning.

    A card stays useful when one section lacks temperatures (say, one loss peak in range);
    the section is then left out, loudly, instead of failing the whole card.
    """
    from plgafit.errors import FitError
    from plgafit.fitting.arrhenius import fit_arrhenius

    try:
        require_setpoints(nominal, section)
        return fit_arrhenius(measured, y, **kw)
    except FitError as exc:
        _skip(card, section, str(exc))
        warnings.warn(f"{section} left out of the card: {exc}", PlgafitWarning, stacklevel=4)
        return None


def _group_from_fit(fit, unit: str, sign: int = 1, factor=None) -> dict:
    """The card's Arrhenius group of a fitted law, optionally times an independent ``factor``.

    ``factor`` is ``(variable, dof)``: an :mod:`uncertainties` variable (a fitted modulus, to
    turn τ into η = E τ) and the dof of its stderr. The group is formed from the fit's
    correlated variables, so every correlation is kept and no stderr is combined by hand.
    """
    from uncertainties import correlation_matrix, umath

    from plgafit.card import arrhenius_group

    u = fit.uvars
    ln_ref, Q, ln_pref = u["ln_at_T_ref"], u["Q"], u["ln_prefactor"]
    known = fit.covariance is not None
    dof = Q_dof = fit.statistics.get("nfree") or None
    # the value's stderr is known when the fit's is and the factor's is (one DMA specimen
    # gives E_s without a stderr: then η_s has none either, while Q keeps its own)
    known_value = known
    if factor is not None:
        factor, factor_dof = factor
        ln_f = umath.log(factor)
        known_value = known and math.isfinite(ln_f.s)
        ln_ref, ln_pref = ln_ref + ln_f, ln_pref + ln_f
        dof = (welch_dof([(ln_ref.s**2 - ln_f.s**2, dof), (ln_f.s**2, factor_dof)])
               if known_value else None)
    corr = (float(correlation_matrix([ln_ref, Q])[0, 1]) if Q.s > 0 and ln_ref.s > 0 else 0.0) \
        if known_value else None
    pref = math.exp(ln_pref.n)
    return arrhenius_group(
        Q=Q.n, Q_stderr=Q.s if known else None, T_ref=fit.values["T_ref"],
        at_T_ref=math.exp(ln_ref.n), ln_at_T_ref_stderr=ln_ref.s if known_value else None,
        prefactor=pref, prefactor_stderr=pref * ln_pref.s if known_value else None,
        correlation=corr, unit=unit, T_range=tuple(fit.details["T_range"]), sign=sign,
        flags=fit.flags, dof=dof, Q_dof=Q_dof,
    )


def shear_viscosity_entry(rel, E_m, arm=None) -> dict:
    """The card's ``viscoelastic.mu``: the shear viscosity μ of Eq. 13 at τ_m's T_ref.

    μ = (E_s τ_1 + E_r τ_m)/3 (:func:`plgafit.models.viscoelastic.ln_shear_viscosity`), the
    viscosity every healing level uses (PHYSICS.md §5). Consumers evaluate μ(T) from the
    card's own E_s, E_r, τ_s and τ_m groups; this entry states it, with its stderr, at one
    temperature.

    Parameters
    ----------
    rel
        The stress-relaxation FitResult (τ_m's Arrhenius law).
    E_m
        ``(ufloat, dof)`` of E_r = E_m.
    arm
        ``(E_s ufloat, τ_s FitResult, [(ufloat, dof), ...])`` of the SLS arm, the list giving
        the moduli behind E_s besides E_m (E0 of the DMA ramps) and their dof; None without
        the arm.

    Notes
    -----
    The stderr of ln μ is propagated from the correlated fit variables; its dof is the
    Welch-Satterthwaite combination of the parts each source contributes.
    """
    from uncertainties import umath

    from plgafit.card import coverage_factor, quantity
    from plgafit.models.arrhenius import ln_tau
    from plgafit.models.viscoelastic import ln_shear_viscosity, viscous_weight

    u = rel.uvars
    T = float(rel.values["T_ref"])
    ln_m = u["ln_at_T_ref"]
    E_m, E_m_dof = E_m
    sources = [(list(u.values()), rel.statistics.get("nfree") or None), ([E_m], E_m_dof)]
    E_s, ln_s, parts = 0.0, None, ["E_r", "tau_m"]
    if arm is not None:
        E_s, fit_s, moduli = arm
        us = fit_s.uvars
        ln_s = ln_tau(T, us["Q"], us["ln_at_T_ref"], fit_s.values["T_ref"])
        sources += [(list(us.values()), fit_s.statistics.get("nfree") or None), *(
            ([m], d) for m, d in moduli)]
        parts = ["E_s", "E_r", "tau_s", "tau_m"]
    ln_mu = ln_shear_viscosity(E_s, E_m, ln_s, ln_m, exp=umath.exp, log=umath.log)
    share = 1.0 - E_m.n / viscous_weight(E_s, E_m, ln_s, ln_m, exp=umath.exp).n
    se = ln_mu.s if math.isfinite(ln_mu.s) else None
    dof = None
    if se is not None:
        comp = ln_mu.error_components()
        variance, seen = [], set()
        for values, d in sources:
            own = {v for x in values for v in x.error_components()} - seen
            seen |= own
            variance.append((sum(comp.get(v, 0.0) ** 2 for v in own), d))
        dof = welch_dof(variance)
    value = math.exp(ln_mu.n)
    entry = {
        "definition": "mu = (E_s tau_1 + E_r tau_m)/3, tau_1 = (1/tau_s + 1/tau_m)^-1: the "
                      "shear viscosity integral_0^inf G(t) dt of Eq. 13 with G = E/3",
        "poisson_ratio": 0.5,
        "from": parts,
        "T_ref": quantity(T, "K", 0.0),
        "at_T_ref": quantity(value, "Pa s", None if se is None else value * se, dof),
        "ln_at_T_ref_stderr": None if se is None else se * coverage_factor(dof),
        "sls_share_at_T_ref": share,
        "T_range": [float(x) for x in rel.details["T_range"]],
    }
    if arm is None:
        entry["note"] = ("no SLS arm in the card (no E_s or tau_s): mu = E_r tau_m/3, low by "
                         "the arm's share (1-3 % for dry PLGA at 37-50 °C; an annealed state's "
                         "arm, moved up with Tg, carries more)")
    return entry


def welch_dof(parts: list[tuple[float, float | None]]) -> float | None:
    """Welch-Satterthwaite degrees of freedom of a sum of variances ``[(variance, dof), ...]``.

    A part without dof (None) counts as known exactly (infinite dof).
    """
    total = sum(v for v, _ in parts)
    denom = sum(v * v / d for v, d in parts if d)
    if total <= 0 or denom <= 0:
        return None
    return total * total / denom


def _uvalue(value: float, stderr: float | None):
    from uncertainties import ufloat

    return ufloat(value, stderr if stderr is not None else float("nan"))


def _fit_record(fit) -> dict:
    from plgafit.fitting._result import json_safe

    if isinstance(fit, list):
        return {"files": [_fit_record(f) for f in fit]}
    s = fit.summary()
    return json_safe({"model": s["model"], "success": s["success"], "message": s["message"],
                      "flags": s["flags"], "statistics": s["statistics"],
                      "values": s["values"], "stderr": s["stderr"],
                      "details": _without_arrays(s["details"])})


_BULKY = {"curve", "curve_storage", "curve_loss", "data", "points", "onset_tangents"}


def _without_arrays(node):
    """Details for the card and --json: everything but the curves and raw data of figures."""
    if isinstance(node, dict):
        return {k: _without_arrays(v) for k, v in node.items() if k not in _BULKY}
    if isinstance(node, list):
        return [_without_arrays(v) for v in node]
    return node


def prony_section(card: dict, T: float | None, E_inf: float) -> dict | None:
    """The exact two-term Prony series of Eq. 13 at one temperature (PHYSICS.md §1)."""
    v = card.get("viscoelastic", {})
    if not all(k in v for k in ("E_s", "E_r", "tau_s", "tau_m")):
        return None
    from plgafit.card import quantity

    (a0, a1), (b0, b1) = v["tau_s"]["T_range"], v["tau_m"]["T_range"]
    if T is None:
        # Inside both fitted ranges where they overlap (1/T at the middle of the overlap),
        # else at tau_m's T_ref: the law that controls healing.
        lo, hi = max(a0, b0), min(a1, b1)
        T = 2.0 / (1.0 / lo + 1.0 / hi) if lo <= hi else v["tau_m"]["T_ref"]["value"]
    outside = [k for k, (lo, hi) in (("tau_s", (a0, a1)), ("tau_m", (b0, b1)))
               if not lo - 1e-9 <= T <= hi + 1e-9]
    for k in outside:
        lo, hi = v[k]["T_range"]
        warnings.warn(f"prony: {k} evaluated at {T:.2f} K, outside its fitted range "
                      f"{lo:.2f}-{hi:.2f} K", ExtrapolationWarning, stacklevel=3)
    series = series_at(v, T, E_inf)
    section = {
        "reference_temperature": quantity(T, "K", None),
        "E_inf": quantity(series.E_inf, "Pa", None),
        "terms": [{"E": quantity(E, "Pa", None), "tau": quantity(tau, "s", None)}
                  for E, tau in zip(series.E, series.tau, strict=True)],
        "note": "exact conversion of Eq. 13 at this temperature; the two mechanisms have "
                "different activation energies, so no single shift function is exact",
    }
    if outside:
        section["flags"] = ["extrapolated"]
        section["note"] += "; extrapolated: " + ", ".join(outside) + " outside its fitted range"
    return section


def card_arrhenius(group: dict, T: float) -> float:
    """Evaluate a card's Arrhenius group at T (K), in log space (paper Eq. 2)."""
    from plgafit.card.reader import Arrhenius
    from plgafit.models.arrhenius import ln_tau

    return math.exp(ln_tau(T, *Arrhenius.of(group, "").law()))


def series_at(viscoelastic: dict, T: float, E_inf: float = 0.0):
    """The exact Prony series of Eq. 13 at T (K) from a card's ``viscoelastic`` section.

    Raises
    ------
    PlgafitError
        When the moduli and times give no valid series (the message names the temperature).
    """
    from plgafit.models.prony import PronySeries

    v = viscoelastic
    try:
        return PronySeries.from_plga(v["E_s"]["value"], v["E_r"]["value"],
                                     card_arrhenius(v["tau_s"], T),
                                     card_arrhenius(v["tau_m"], T), T, E_inf=E_inf)
    except ValueError as exc:
        raise PlgafitError(f"prony series at {T:.2f} K: {exc}") from None
