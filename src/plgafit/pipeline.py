"""Named workflows that the CLI and notebooks call."""

from __future__ import annotations

import dataclasses
import logging
import math
import warnings
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import ExtrapolationWarning, PlgafitError, PlgafitWarning
from plgafit.fitting._result import require_setpoints
from plgafit.io import iter_data_files, load

logger = logging.getLogger(__name__)

__all__ = ["build_sections", "card_arrhenius", "card_report", "characterize", "export_prony",
           "fragment", "inspect_paths", "load_all", "long_term_modulus_effect", "per_path",
           "prony_at", "shear_viscosity_entry"]


def inspect_paths(paths: Iterable[str | Path], *, kind: str | None = None,
                  format: str | None = None) -> list[dict[str, Any]]:
    """Load every file named or found in the folders named, and summarise each.

    A file that cannot be read gives an entry with ``kind`` None and an ``error`` message,
    so that one bad file does not hide the others.
    """
    out = []
    for f in iter_data_files(paths):
        with warnings.catch_warnings():
            # Every loader warning is also in the summary's "warnings" list.
            warnings.simplefilter("ignore", PlgafitWarning)
            try:
                out.append(load(f, kind=kind, format=format).summary())
            except PlgafitError as exc:
                logger.debug("cannot read %s: %s", f, exc)
                out.append({"path": str(f), "kind": None, "format": None, "n_points": 0,
                            "temperatures_C": [], "warnings": [], "error": str(exc)})
    return out


# ----------------------------------------------------------------------------------------------
# characterization: files -> fits -> material card


def load_all(paths: Iterable[str | Path], *, kinds: dict[str, str] | None = None,
             skipped: dict[str, str] | None = None) -> dict[str, list]:
    """Load every data file named or found in the folders named, grouped by kind.

    ``kinds`` names the kind of files whose content does not tell it: ``{"*": kind}`` for
    every file, or ``{path: kind}`` for a file (or every file under a folder). A file found by
    a folder walk that holds none of the five kinds (notes, a creep test) is skipped with a
    warning, and listed in ``skipped`` (path → reason) when given; a file named alone is an
    error. Loader warnings are collected into each measurement's ``meta.warnings``.
    """
    from plgafit.errors import LoaderWarning, UnknownKindError

    paths = [Path(p) for p in paths]
    named = {p.resolve() for p in paths if not p.is_dir()}
    groups: dict[str, list] = {}
    for f in iter_data_files(paths):
        kind = per_path(kinds, f)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PlgafitWarning)
                m = load(f, kind=kind)
        except UnknownKindError as exc:
            if kind is not None or f.resolve() in named:
                raise
            warnings.warn(f"{f}: skipped: {exc.reason}", LoaderWarning, stacklevel=2)
            if skipped is not None:
                skipped[str(f)] = f"not a measurement plgafit reads: {exc.reason}"
            continue
        groups.setdefault(m.kind, []).append(m)
    return groups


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
        entry["note"] = ("no SLS arm in the card (no E_s or tau_s): mu = E_r tau_m/3, "
                         "1-3 % below the full mu of dry PLGA between 37 and 50 °C")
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


def characterize(paths: Iterable[str | Path], *, prony_temperature: float | None = None,
                 E_inf: float = 0.0, kinds: dict[str, str] | None = None,
                 hold_starts: dict | None = None) -> tuple[dict, dict]:
    """Run every fitter on the files found and build the material card.

    Parameters
    ----------
    paths
        Files and folders (searched recursively) of instrument exports.
    prony_temperature
        Temperature (K) at which the card's Prony series is exact; default: the T_ref of τ_m.
    E_inf
        Long-term modulus (Pa) for FE codes that need one (PHYSICS.md §1); default 0.
    kinds
        Kinds of files whose content does not tell it (:func:`load_all`).
    hold_starts
        TGA hold starts, s from the start of each run (:func:`build_sections`).

    Returns
    -------
    card, fits
        The validated card (a dict) and the FitResult of each fitter, by name.
    """
    from plgafit.card import new_card, validate_card

    skipped: dict[str, str] = {}
    groups = load_all(paths, kinds=kinds, skipped=skipped)
    if not groups:
        raise PlgafitError("no instrument files found")
    card = new_card(_inputs(groups))
    sections, fits = build_sections(groups, hold_starts=hold_starts)
    card.update(sections)
    if skipped:
        card.setdefault("fits", {}).setdefault("skipped", {}).update(skipped)
    prony = _prony_section(card, prony_temperature, E_inf)
    if prony is not None:
        card["prony"] = prony
    validate_card(card)
    return card, fits


def _inputs(groups: dict[str, list]) -> list[dict]:
    return [{"path": m.meta.source.path, "sha256": m.meta.source.sha256, "kind": m.kind,
             "format": m.meta.source.format} for ms in groups.values() for m in ms]


def fragment(paths: Iterable[str | Path], wanted: tuple[str, ...], *,
             kinds: dict[str, str] | None = None, **options) -> tuple[dict, dict]:
    """A card fragment (the same paths as a card) from the files of the ``wanted`` kinds only."""
    groups = {k: v for k, v in load_all(paths, kinds=kinds).items() if k in wanted}
    if not groups:
        raise PlgafitError("no file of kind " + " or ".join(wanted) + " among the paths given")
    sections, fits = build_sections(groups, **options)
    return dict(sections, inputs=_inputs(groups)), fits


def build_sections(groups: dict[str, list], *, tga_window: float | None = 3600.0,
                   hold_starts: dict | None = None) -> tuple[dict, dict]:
    """The card sections that the measurements support, and the fits behind them.

    ``hold_starts`` gives TGA hold starts (s from the start of the run) by path, as
    :func:`per_path` reads it; by default each hold start is found from the readings.
    """
    import math

    from plgafit.card import quantity
    from plgafit.fitting.contact_angle import fit_contact_angles
    from plgafit.fitting.dma import fit_temperature_sweeps, loss_peaks
    from plgafit.fitting.relaxation import fit_relaxation
    from plgafit.fitting.solvent import fit_tga

    card: dict = {}
    fits: dict = {}
    visco: dict = {}
    if "stress_relaxation" in groups:
        rel = fit_relaxation(groups["stress_relaxation"])
        fits["stress_relaxation"] = rel
        visco["tau_m"] = _group_from_fit(rel, "s")
        n_rel = rel.statistics["n_temperatures"]
        E_m, E_m_dof = _uvalue(rel.values["E_m"], rel.stderr.get("E_m")), n_rel - 1
        visco["E_r"] = quantity(E_m.n, "Pa", rel.stderr.get("E_m"), E_m_dof)
        visco["eta_m"] = _group_from_fit(rel, "Pa s", factor=(E_m, E_m_dof))
    ramps = [m for m in groups.get("dma_temperature_sweep", []) if m.meta.geometry != "shear"]
    for m in groups.get("dma_temperature_sweep", []):
        if m.meta.geometry == "shear":
            # TRIOS names G' and E' alike (FORMATS.md §7.17): a shear ramp measures G ≈ E/3,
            # and the card's E(0) is tensile.
            card.setdefault("fits", {}).setdefault("skipped", {})[m.meta.source.path] = (
                "shear geometry: G', not the tensile E' the card's E(0) needs")
            warnings.warn(f"{m.meta.source.path}: a shear (G') temperature sweep is left out of "
                          "E(0) and Tg, which need tensile E'", PlgafitWarning, stacklevel=2)
    if ramps:
        dma = fit_temperature_sweeps(ramps)
        fits["dma_temperature_sweep"] = dma
        v, e = dma.values, dma.stderr
        dof = dma.statistics["nfree"] or None
        visco["E0"] = quantity(v["E0"], "Pa", e.get("E0"), dof)
        card["thermal"] = {"Tg": {
            "tan_delta_peak": quantity(v["Tg_tan_delta_peak"], "K", e.get("Tg_tan_delta_peak"),
                                       dof),
            "loss_modulus_peak": quantity(v["Tg_loss_modulus_peak"], "K",
                                          e.get("Tg_loss_modulus_peak"), dof),
            "storage_onset": quantity(v["Tg_storage_onset"], "K", e.get("Tg_storage_onset"),
                                      dof),
            "frequency": quantity(float(np.median([s["frequency_Hz"] for s in
                                                   dma.details["specimens"]])), "Hz", None),
        }}
        if "E_r" in visco:
            E0 = _uvalue(v["E0"], e.get("E0"))
            E_s_u = E0 - E_m
            known = e.get("E0") is not None and rel.stderr.get("E_m") is not None
            E_s_dof = welch_dof([(E0.s**2, dof), (E_m.s**2, E_m_dof)]) if known else None
            visco["E_s"] = quantity(E_s_u.n, "Pa", E_s_u.s if known else None, E_s_dof)
    if "dma_frequency_sweep" in groups:
        peaks = [p for m in groups["dma_frequency_sweep"] for p in loss_peaks(m)]
        found = [p for p in peaks if p["in_range"]]
        left_out = [p for p in peaks if not p["in_range"]]
        if left_out:
            # every temperature without a loss peak is named, in the card and as a warning
            card.setdefault("fits", {}).setdefault("skipped", {})["tau_s temperatures"] = [
                f"{p['T'] - ZERO_CELSIUS:g} °C: {p['reason']}" for p in left_out]
            warnings.warn("tau_s: no loss peak in range at " + ", ".join(
                f"{p['T'] - ZERO_CELSIUS:g}" for p in left_out) + " °C (left out of the Arrhenius "
                "fit)", PlgafitWarning, stacklevel=2)
        arr = _arrhenius_or_skip(card, "tau_s", [p["T"] for p in found],
                                 [p["T_measured"] for p in found], [p["tau_s"] for p in found],
                                 name="tau_s")
        if arr is not None:
            fits["dma_frequency_sweep"] = dataclasses.replace(
                arr, details={**arr.details, "loss_peaks": peaks})
            visco["tau_s"] = _group_from_fit(arr, "s")
            if "E_s" in visco:
                visco["eta_s"] = _group_from_fit(arr, "Pa s", factor=(E_s_u, E_s_dof))
        card.setdefault("fits", {})["loss_peaks"] = {"peaks": peaks}
    if "tau_m" in visco:
        arm = None
        if "tau_s" in visco and "E_s" in visco:
            arm = (E_s_u, fits["dma_frequency_sweep"], [(E0, dof)])
        visco["mu"] = shear_viscosity_entry(rel, (E_m, E_m_dof), arm)
    if visco:
        card["viscoelastic"] = visco
    if "contact_angle" in groups:
        ca = fit_contact_angles(groups["contact_angle"])
        fits["contact_angle"] = ca
        dof = ca.statistics["nfree"] or None
        card["surface"] = {
            "contact_angle": quantity(ca.values["contact_angle"], "deg",
                                      ca.stderr["contact_angle"], dof),
            "gamma": quantity(ca.values["gamma"], "N/m", ca.stderr["gamma"], dof),
            "method": ca.details["method"],
        }
        for key in ("gamma_d", "gamma_p"):
            if key in ca.values:
                card["surface"][key] = quantity(ca.values[key], "N/m", None)
    if "tga_isothermal" in groups:
        tga = [fit_tga(m, window=tga_window,
                       hold_start_s=per_path(hold_starts, m.meta.source.path))
               for m in groups["tga_isothermal"]]
        fits["tga"] = tga
        good = [r for r in tga if r.success]
        if good:
            C1 = [r.values["C1"] for r in good]
            n = len(C1)
            sd = float(np.std(C1, ddof=1)) if n > 1 else None
            resid = [r.details["residual_solvent"] for r in good]
            dof = n - 1 if n > 1 else None
            solvent = {
                "C1": quantity(float(np.mean(C1)), "1", sd / math.sqrt(n) if sd else None, dof),
                "residual": quantity(float(np.mean(resid)), "1",
                                     float(np.std(resid, ddof=1)) / math.sqrt(n) if n > 1
                                     else None, dof),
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
                warnings.warn("solvent: left out " + ", ".join(refused) + " (fit not "
                              "trustworthy)", PlgafitWarning, stacklevel=2)
            card["solvent"] = solvent
    card.setdefault("fits", {}).update({name: _fit_record(f) for name, f in fits.items()})
    return card, fits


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
        card.setdefault("fits", {}).setdefault("skipped", {})[section] = str(exc)
        warnings.warn(f"{section} left out of the card: {exc}", PlgafitWarning, stacklevel=3)
        return None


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


def _prony_section(card: dict, T: float | None, E_inf: float) -> dict | None:
    """The exact two-term Prony series of Eq. 13 at one temperature (PHYSICS.md §1)."""
    v = card.get("viscoelastic", {})
    if not all(k in v for k in ("E_s", "E_r", "tau_s", "tau_m")):
        return None
    from plgafit.card import quantity
    from plgafit.models.prony import PronySeries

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
    try:
        series = PronySeries.from_plga(v["E_s"]["value"], v["E_r"]["value"],
                                       card_arrhenius(v["tau_s"], T),
                                       card_arrhenius(v["tau_m"], T), T, E_inf=E_inf)
    except ValueError as exc:
        raise PlgafitError(f"prony series at {T:.2f} K: {exc}") from None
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
    from plgafit.card import arrhenius_parameters
    from plgafit.models.arrhenius import ln_tau

    return math.exp(ln_tau(T, *arrhenius_parameters(group)))


#: How the human report shows each card path: (label, SI→display factor, display unit).
_DISPLAY = [
    ("viscoelastic.E0", "E(0), glassy E'", 1e-9, "GPa"),
    ("viscoelastic.E_s", "E_s", 1e-9, "GPa"),
    ("viscoelastic.E_r", "E_r = E_m", 1e-6, "MPa"),
    ("thermal.Tg.storage_onset", "Tg, E' onset", 1.0, "°C"),
    ("thermal.Tg.loss_modulus_peak", "Tg, E'' peak", 1.0, "°C"),
    ("thermal.Tg.tan_delta_peak", "Tg, tan delta peak", 1.0, "°C"),
    ("surface.contact_angle", "water contact angle", 1.0, "deg"),
    ("surface.gamma", "gamma (Berthelot, water only)", 1e3, "mN/m"),
    ("solvent.C1", "solvent C1", 100.0, "%"),
    ("solvent.residual", "residual solvent (plateau)", 100.0, "%"),
]
_GROUPS = [("viscoelastic.tau_m", "tau_m", "s"),
           ("viscoelastic.eta_m", "eta_m (uniaxial, = 3 mu_m)", "Pa s"),
           ("viscoelastic.tau_s", "tau_s", "s"),
           ("viscoelastic.eta_s", "eta_s (uniaxial)", "Pa s"),
           ("solvent.rate", "solvent rate A", "1/s")]


def _mu_terms(parts) -> str:
    return " + ".join(t for p, t in (("E_s", "E_s tau_1"), ("E_r", "E_r tau_m")) if p in parts)


def _get(card: dict, dotted: str):
    node = card
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def card_report(card: dict, fits: dict | None = None) -> str:
    """A human report of a card (and, when given, the fit reports behind it)."""
    from plgafit import __version__
    from plgafit.atomic import MARKER

    what = (f"plgafit material card (schema version {card['schema_version']})"
            if "schema_version" in card else "plgafit card fragment (fitted sections only)")
    lines = [f"{what}, {len(card.get('inputs', []))} input file(s); {MARKER} {__version__}",
             "",
             "  ± is the card's stderr: the standard error scaled by t(dof)/z so that ± 2 stderr",
             "  is a 95.4 % interval; the fit reports further down print unscaled standard errors.",
             ""]
    for path, label, k, unit in _DISPLAY:
        q = _get(card, path)
        if q is None:
            continue
        se = q["stderr"]
        err = f" ± {se * k:.3g}" if se is not None else " (no stderr)"
        value = q["value"] * k - (ZERO_CELSIUS if unit == "°C" else 0.0)
        lines.append(f"  {label:<32} {value:.4g}{err} {unit}")
    for path, label, unit in _GROUPS:
        g = _get(card, path)
        if g is None:
            continue
        Q, T_ref, at = g["Q"], g["T_ref"]["value"], g["at_T_ref"]
        qse = f" ± {Q['stderr'] / 1e3:.3g}" if Q["stderr"] is not None else ""
        lse = g.get("ln_at_T_ref_stderr")
        rel = f" (± {100 * lse:.2g} % in ln)" if lse is not None else ""
        corr = "n/a" if g["correlation"] is None else f"{g['correlation']:+.2f}"
        lines.append(f"  {label:<32} Q = {Q['value'] / 1e3:.4g}{qse} kJ/mol; "
                     f"{at['value']:.4g} {unit} at {T_ref:.2f} K{rel}; "
                     f"prefactor {g['prefactor']['value']:.3g} {unit}; "
                     f"corr(ln ref, Q) = {corr}")
    mu = _get(card, "viscoelastic.mu")
    if mu:
        q, lse = mu["at_T_ref"], mu["ln_at_T_ref_stderr"]
        rel = f" (± {100 * lse:.2g} % in ln)" if lse is not None else " (no stderr)"
        lines.append(f"  {'mu (shear, heals pores)':<32} {q['value']:.4g} Pa s at "
                     f"{mu['T_ref']['value']:.2f} K{rel}; = ({_mu_terms(mu['from'])})/3, SLS "
                     f"share {100 * mu['sls_share_at_T_ref']:.2g} %")
    skipped = card.get("fits", {}).get("skipped", {})
    if skipped:
        lines.append("")
        lines.append("  left out:")
        for what, why in skipped.items():
            for reason in why if isinstance(why, list) else [why]:
                lines.append(f"    {what}: {reason}")
    pr = card.get("prony")
    if pr:
        terms = ", ".join(f"E={t['E']['value']:.4g} Pa tau={t['tau']['value']:.4g} s"
                          for t in pr["terms"])
        lines.append(f"  Prony at {pr['reference_temperature']['value']:.2f} K: E_inf = "
                     f"{pr['E_inf']['value']:.3g} Pa; {terms}")
    for name, fit in (fits or {}).items():
        for f in fit if isinstance(fit, list) else [fit]:
            source = f.details.get("source_path")
            lines += ["", f"== {name}" + (f": {source}" if source else "")
                      + " (unscaled standard errors) ==", f.report()]
            start = f.details.get("hold_start")
            if start:
                lines.append(f"[[Hold]] starts at {start['time_s']:.4g} s ({start['method']}; "
                             f"the set point is crossed at {start['setpoint_reached_s']:.4g} s),"
                             f" {start['temperature_K'] - ZERO_CELSIUS:.2f} °C; C1 is the loss "
                             "from there")
            if f.model == "stress_relaxation":
                lines += ["[[Per temperature]]",
                          "    T [°C]   tau_m [s]  ±ln     E_m [MPa]  window [s]        "
                          "n     redchi  curv. z  flags"]
                for s in f.details["steps"]:
                    t0, t1 = s["window_s"]
                    lines.append(
                        f"    {s['T'] - 273.15:6.1f}  {s['tau_m']:10.4g}  "
                        f"{s['ln_tau_m_stderr']:.1e}  {s['E_m'] / 1e6:8.4g}   "
                        f"{t0:7.3g}-{t1:<8.4g} {s['n_points']:5d}"
                        f"  {s['redchi']:7.3g}  {s['curvature_z']:6.2f}   "
                        f"{','.join(s['flags']) or '-'}")
    return "\n".join(lines) + "\n"


def prony_at(card: dict, temperature: float | None = None):
    """The card's Prony series at ``temperature`` (K), from its τ_s and τ_m laws.

    Without a temperature the card's own ``prony`` section is returned as it is.
    """
    from plgafit.models.prony import PronySeries

    if temperature is None:
        pr = card.get("prony")
        if pr is None:
            raise PlgafitError("the card has no prony section; give a temperature")
        try:
            return PronySeries(E=tuple(t["E"]["value"] for t in pr["terms"]),
                               tau=tuple(t["tau"]["value"] for t in pr["terms"]),
                               E_inf=pr["E_inf"]["value"],
                               temperature=pr["reference_temperature"]["value"],
                               note=pr.get("note", ""))
        except ValueError as exc:
            raise PlgafitError(f"/prony: {exc}") from None
    v = card.get("viscoelastic", {})
    missing = [k for k in ("E_s", "E_r", "tau_s", "tau_m") if k not in v]
    if missing:
        raise PlgafitError("the card lacks /viscoelastic/" + ", /viscoelastic/".join(missing)
                           + ": a Prony series needs E_s, E_r, tau_s and tau_m")
    E_inf = card.get("prony", {}).get("E_inf", {}).get("value", 0.0)
    for key in ("tau_s", "tau_m"):
        lo, hi = v[key].get("T_range", (temperature, temperature))
        if not lo - 1e-9 <= temperature <= hi + 1e-9:
            warnings.warn(f"{key}: {temperature:.2f} K is outside the fitted range "
                          f"{lo:.2f}-{hi:.2f} K", ExtrapolationWarning, stacklevel=2)
    try:
        return PronySeries.from_plga(v["E_s"]["value"], v["E_r"]["value"],
                                     card_arrhenius(v["tau_s"], temperature),
                                     card_arrhenius(v["tau_m"], temperature), temperature,
                                     E_inf=E_inf)
    except ValueError as exc:
        raise PlgafitError(f"prony series at {temperature:.2f} K: {exc}") from None


def export_prony(card: dict, fmt: str, *, temperature: float | None = None,
                 output: str | Path | None = None, E_inf: float | None = None,
                 effects: list | None = None) -> str:
    """Write the card's Prony series in an FE format; returns the text (and writes ``output``).

    Parameters
    ----------
    card
        A validated material card.
    fmt
        One of the export formats (:data:`plgafit.export.FORMATS`).
    temperature
        K; default the card's own ``prony`` section.
    output
        File to write (atomically); none by default.
    E_inf
        A long-term modulus, Pa, in place of the card's (the paper's small E_3 for FE codes
        that need one). When it is > 0, the healing integrator measures what it does to the
        85 % healing time (:func:`long_term_modulus_effect`); the file's header says it.
    effects
        If a list is given, the effect (a dict) is appended to it.
    """
    import dataclasses as _dc

    from plgafit.export import FORMATS, write

    if fmt not in FORMATS:
        raise PlgafitError(f"unknown export format {fmt!r}; expected one of {', '.join(FORMATS)}")
    series = prony_at(card, temperature)
    provenance = {}
    if E_inf is not None:
        if not (math.isfinite(E_inf) and E_inf >= 0):
            raise PlgafitError(f"E_inf must be a finite modulus >= 0 Pa, not {E_inf!r}")
        series = _dc.replace(series, E_inf=float(E_inf))
    if series.E_inf > 0:
        effect = long_term_modulus_effect(card, series)
        provenance["E_inf_healing_effect"] = effect["text"]
        if effects is not None:
            effects.append(effect)
    return write(series, fmt, output, provenance=provenance)


#: The pore on which an export's long-term modulus is judged: the paper's Fig. 9 pore
#: (V0 = 91.6 µm³, a0/b0 = 2.5/7) in a 25 µm film.
REFERENCE_PORE = {"V0": 91.6e-18, "aspect": 2.5 / 7.0, "H0": 25e-6}


def long_term_modulus_effect(card: dict, series, fraction: float = 0.85) -> dict:
    """What a long-term modulus E_inf does to the healing time, by the healing integrator.

    The small-slope viscoelastic level (:func:`plgafit.healing.linear.viscoelastic_healing_times`,
    correspondence principle, G = E/3) heals :data:`REFERENCE_PORE` with ``series`` as exported
    and with the same series at E_inf = 0; a non-zero long-term modulus stops the healing where
    it balances the capillary stress (PHYSICS.md §1). Returns ``{"E_inf_Pa", "t_exact_s",
    "t_s" (None if the fraction is never reached), "rel_change", "plateau", "text"}``.
    """
    import dataclasses as _dc

    from plgafit.healing import PoreGeometry
    from plgafit.healing.linear import viscoelastic_healing_times, viscoelastic_plateau
    from plgafit.units import readable_duration

    gamma = card.get("surface", {}).get("gamma", {}).get("value")
    if gamma is None:
        raise PlgafitError("the card has no /surface/gamma: the effect of E_inf on healing "
                           "needs the surface tension")
    g = PoreGeometry.from_volume(REFERENCE_PORE["V0"], REFERENCE_PORE["aspect"],
                                 REFERENCE_PORE["H0"])
    exact = _dc.replace(series, E_inf=0.0)
    t0 = float(viscoelastic_healing_times(fraction, exact, gamma, g.a0, g.H0)[0])
    plateau = float(viscoelastic_plateau(series, gamma, g.a0, g.H0))
    where = (f"Fig. 9 pore a0 {g.a0 * 1e6:.3g} um, b0 {g.b0 * 1e6:.3g} um, H0 "
             f"{g.H0 * 1e6:.3g} um, {series.temperature - ZERO_CELSIUS:.2f} degC, small-slope "
             "viscoelastic level")
    if plateau >= 1.0 - fraction:
        t, rel = None, math.inf
        text = (f"E_inf = {series.E_inf:.4g} Pa stops healing at {100 * (1 - plateau):.3g} % "
                f"of the depth: t{100 * fraction:g} is never reached ({where})")
        warnings.warn(text, PlgafitWarning, stacklevel=3)
    else:
        t = float(viscoelastic_healing_times(fraction, series, gamma, g.a0, g.H0)[0])
        rel = t / t0 - 1.0
        text = (f"E_inf = {series.E_inf:.4g} Pa: t{100 * fraction:g} {100 * rel:+.3g} % "
                f"({readable_duration(t0)} -> {readable_duration(t)}), healing stops at depth "
                f"{plateau:.3g} b0 ({where})")
    return {"E_inf_Pa": series.E_inf, "fraction": fraction, "t_exact_s": t0, "t_s": t,
            "rel_change": rel, "plateau": plateau, "text": text}
