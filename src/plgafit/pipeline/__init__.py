"""Named workflows that the CLI and notebooks call: files → fits → card → consumers.

The workflows live here; :mod:`plgafit.pipeline.sections` turns fits into card sections and
:mod:`plgafit.pipeline.text_report` writes the human report.
"""

from __future__ import annotations

import logging
import math
import warnings
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from plgafit.card import quantity
from plgafit.card.reader import read
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import (
    CardFitError,
    ExtrapolationWarning,
    FitError,
    PlgafitError,
    PlgafitWarning,
    UsageError,
)
from plgafit.io import iter_data_files, load
from plgafit.pipeline.sections import (
    build_sections,
    card_arrhenius,
    per_path,
    prony_section,
    series_at,
    shear_viscosity_entry,
    welch_dof,
)
from plgafit.pipeline.state_arms import borrow_arms
from plgafit.pipeline.text_report import card_report

logger = logging.getLogger(__name__)

__all__ = [
    "ANNEALED_KINDS",
    "REFERENCE_PORE",
    "Anneal",
    "annealed_state",
    "build_sections",
    "card_arrhenius",
    "card_report",
    "characterize",
    "export_prony",
    "fragment",
    "inspect_paths",
    "load_all",
    "long_term_modulus_effect",
    "per_path",
    "prony_at",
    "shear_viscosity_entry",
    "welch_dof",
]


def inspect_paths(paths: Iterable[str | Path], *, kind: str | None = None,
                  format: str | None = None,
                  units: dict[str, str] | None = None) -> list[dict[str, Any]]:
    """Load every file named or found in the folders named, and summarise each.

    A file that cannot be read gives an entry with ``kind`` None and an ``error`` message,
    so that one bad file does not hide the others. ``units`` as for :func:`load_all`.
    """
    out = []
    for f in iter_data_files(paths):
        with warnings.catch_warnings():
            # Every loader warning is also in the summary's "warnings" list.
            warnings.simplefilter("ignore", PlgafitWarning)
            try:
                out.append(load(f, kind=kind, format=format, units=units).summary())
            except PlgafitError as exc:
                logger.debug("cannot read %s: %s", f, exc)
                out.append({"path": str(f), "kind": None, "format": None, "n_points": 0,
                            "temperatures_C": [], "warnings": [], "error": str(exc)})
    return out


def load_all(paths: Iterable[str | Path], *, kinds: dict[str, str] | None = None,
             skipped: dict[str, str] | None = None,
             units: dict[str, str] | None = None) -> dict[str, list]:
    """Load every data file named or found in the folders named, grouped by kind.

    ``kinds`` names the kind of files whose content does not tell it: ``{"*": kind}`` for
    every file, or ``{path: kind}`` for a file (or every file under a folder). A file found by
    a folder walk that holds none of the five kinds (notes, a creep test) is skipped with a
    warning, and listed in ``skipped`` (path → reason) when given; a file named alone is an
    error. Loader warnings are collected into each measurement's ``meta.warnings``.
    ``units`` (column name → unit) is given to every file, for files that state none
    (:func:`plgafit.io.load`).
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
                m = load(f, kind=kind, units=units)
        except UnknownKindError as exc:
            if kind is not None or f.resolve() in named:
                raise
            warnings.warn(f"{f}: skipped: {exc.reason}", LoaderWarning, stacklevel=2)
            if skipped is not None:
                skipped[str(f)] = f"not a measurement plgafit reads: {exc.reason}"
            continue
        groups.setdefault(m.kind, []).append(m)
    return groups


@dataclass(frozen=True)
class Anneal:
    """An annealed material state to measure: ``hours`` at ``temperature`` (K), whose films'
    measurements are the files found under ``paths`` (PHYSICS.md §4)."""

    hours: float
    temperature: float
    paths: tuple[str | Path, ...]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.hours) and 0.0 < self.hours <= 1e4):
            raise UsageError(f"an anneal lasts more than 0 and at most 10,000 h, not "
                             f"{self.hours!r} h (0 h is the film as measured: the card's PATH)")
        if not (math.isfinite(self.temperature) and 50.0 <= self.temperature <= 1000.0):
            raise UsageError(f"an anneal temperature must lie in 50-1000 K, not "
                             f"{self.temperature!r} K")
        if not self.paths:
            raise UsageError("an annealed state needs the folder of its measurements")

    def label(self) -> str:
        """``0.5 h at 65 °C``, for messages."""
        return f"{self.hours:g} h at {self.temperature - ZERO_CELSIUS:g} °C"


#: The kinds an annealed state is measured by: η_m (relaxation), Tg (ramps), τ_s and E_s
#: (sweeps) and γ (contact angles). TGA of an annealed film is left out (listed in its fits).
ANNEALED_KINDS = ("stress_relaxation", "dma_temperature_sweep", "dma_frequency_sweep",
                  "contact_angle")


def _distinct_states(annealed: Iterable[Anneal]) -> list[Anneal]:
    """The states, refused before any work when two are the same state or share a folder."""
    states = list(annealed)
    at: dict[tuple[float, float], Anneal] = {}
    folders: dict[Path, Anneal] = {}
    for a in states:
        if (a.hours, a.temperature) in at:
            raise UsageError(f"the annealed state {a.label()} is given twice")
        at[(a.hours, a.temperature)] = a
        for p in a.paths:
            other = folders.setdefault(Path(p).resolve(), a)
            if other is not a:
                raise UsageError(f"{p}: the files of two annealed states ({other.label()} and "
                                 f"{a.label()}); each state is measured on its own films")
    return states


def annealed_state(anneal: Anneal, *, kinds: dict[str, str] | None = None,
                   exclude: set[Path] = frozenset(), dry: dict | None = None) -> dict:
    """The card entry of one annealed state: its inputs and the sections its files support.
    ``dry`` is the dry film's τ_s fit and Tg (:func:`build_sections`), for a state whose
    fast arm its ramps' Tg shift gives.

    Raises
    ------
    UsageError
        When a file of the state is also an input of the card itself (``exclude``), or the
        state's folders hold none of :data:`ANNEALED_KINDS`.
    CardFitError
        When a fit of the state fails (its message names the state).
    """
    return _annealed_state(anneal, kinds=kinds, exclude=exclude, dry=dry)[0]


def _annealed_state(anneal: Anneal, *, kinds, exclude, dry) -> tuple[dict, dict]:
    """:func:`annealed_state` and the fits behind it."""
    groups = load_all(anneal.paths, kinds=kinds)
    shared = sorted(str(m.meta.source.path) for ms in groups.values() for m in ms
                    if Path(m.meta.source.path).resolve() in exclude)
    if shared:
        raise UsageError(f"{shared[0]} is an input of the card and of the annealed state "
                         f"{anneal.label()}: give each state a folder of its own")
    wanted = {k: v for k, v in groups.items() if k in ANNEALED_KINDS}
    if not wanted:
        raise UsageError(f"the annealed state {anneal.label()} has no relaxation, DMA or "
                         f"contact-angle files under {', '.join(map(str, anneal.paths))}")
    try:
        sections, fits = build_sections(wanted, dry=dry)
    except FitError as exc:
        raise CardFitError(f"annealed state {anneal.label()}: {exc}", _inputs(groups)) from None
    state: dict[str, Any] = {"hours": float(anneal.hours),
                             "temperature": quantity(anneal.temperature, "K"),
                             "inputs": _inputs(wanted)}
    for key in ("viscoelastic", "thermal", "surface", "fits"):
        if key in sections:
            state[key] = sections[key]
    left = sorted(str(m.meta.source.path) for k, ms in groups.items() if k not in wanted
                  for m in ms)
    if left:
        state.setdefault("fits", {}).setdefault("skipped", {}).update(
            {p: "not a measurement of an annealed state's properties" for p in left})
    return state, fits


def characterize(paths: Iterable[str | Path], *, prony_temperature: float | None = None,
                 E_inf: float = 0.0, kinds: dict[str, str] | None = None,
                 hold_starts: dict | None = None,
                 annealed: Iterable[Anneal] = (), model: str = "auto",
                 terms: int | None = None,
                 units: dict[str, str] | None = None) -> tuple[dict, dict]:
    """Run every fitter on the files found and build the material card.

    Parameters
    ----------
    paths
        Files and folders (searched recursively) of instrument exports.
    prony_temperature
        Temperature (K) at which the card's Prony series is exact; default: the T_ref of τ_m.
    E_inf
        Long-term modulus (Pa) for FE codes that need one (PHYSICS.md §1); default 0.
    kinds, units
        Kinds of files whose content does not tell it, and units of columns that state
        none (:func:`load_all`).
    hold_starts
        TGA hold starts, s from the start of each run (:func:`build_sections`).
    annealed
        Annealed states (:class:`Anneal`), each measured by its own files: the card's
        ``annealed`` list (:func:`annealed_state`), in the order of their hours.
    model, terms
        The viscoelastic model (``"auto"``, ``"sls"`` or ``"spectrum"``) and a fixed number
        of Prony terms for the general one (:func:`build_sections`).

    Returns
    -------
    card, fits
        The validated card (a dict) and the FitResult of each fitter, by name.
    """
    from plgafit.card import new_card, validate_card

    annealed = _distinct_states(annealed)

    skipped: dict[str, str] = {}
    groups = load_all(paths, kinds=kinds, skipped=skipped, units=units)
    if not groups:
        where = ", ".join(str(p) for p in paths) or "(no path given)"
        raise PlgafitError(f"{where}: no instrument files found (expected exports ending in "
                           ".txt, .csv, .tsv, .dat, .json, .xls, .xlsx or .asc)")
    card = new_card(_inputs(groups, units))
    try:
        sections, fits = build_sections(groups, hold_starts=hold_starts, model=model,
                                        terms=terms)
    except FitError as exc:
        raise CardFitError(str(exc), card["inputs"]) from None
    card.update(sections)
    if skipped:
        card.setdefault("fits", {}).setdefault("skipped", {}).update(skipped)
    prony = prony_section(card, prony_temperature, E_inf)
    if prony is not None:
        card["prony"] = prony
    own = {Path(e["path"]).resolve() for e in card["inputs"]}
    # the dry film's fast arm, which a state without sweeps moves by its own Tg shift
    dry = ({"tau_s": fits["dma_frequency_sweep"], "Tg": card["thermal"]["Tg"]}
           if "dma_frequency_sweep" in fits and "Tg" in card.get("thermal", {}) else None)
    built = [_annealed_state(a, kinds=kinds, exclude=own, dry=dry)
             for a in sorted(annealed, key=lambda a: (a.temperature, a.hours))]
    if dry is not None:   # a state with neither sweeps nor ramps borrows its arm
        borrow_arms(card, built, dry)
    if built:
        card["annealed"] = [state for state, _ in built]
    validate_card(card)
    return card, fits


#: Dropped rows listed by line in a card's ``inputs`` (all are counted).
_DROPPED_LISTED = 100


def _inputs(groups: dict[str, list], units: dict[str, str] | None = None) -> list[dict]:
    """Each input file as the card records it (BAD_INPUTS.md O1): its hash, how it was parsed
    (with the units given for it, so that a report reads it again the same way), and the rows
    used and dropped."""
    out = []
    for ms in groups.values():
        for m in ms:
            src = m.meta.source
            out.append({
                "path": src.path, "sha256": src.sha256, "kind": m.kind, "format": src.format,
                **({"units": dict(units)} if units else {}),
                "parser": {"encoding": src.encoding, "delimiter": src.delimiter,
                           "decimal": src.decimal, "thousands": src.thousands},
                "rows": m.n_points, "dropped_rows": len(m.meta.dropped),
                "dropped": [{"line": int(d.line), "reason": d.reason}
                            for d in m.meta.dropped[:_DROPPED_LISTED]],
            })
    return out


def fragment(paths: Iterable[str | Path], wanted: tuple[str, ...], *,
             kinds: dict[str, str] | None = None, **options) -> tuple[dict, dict]:
    """A card fragment (the same paths as a card) from the files of the ``wanted`` kinds only."""
    groups = {k: v for k, v in load_all(paths, kinds=kinds).items() if k in wanted}
    if not groups:
        raise PlgafitError("no file of kind " + " or ".join(wanted) + " among the paths given")
    sections, fits = build_sections(groups, **options)
    return dict(sections, inputs=_inputs(groups)), fits


def prony_at(card: dict, temperature: float | None = None):
    """The card's Prony series at ``temperature`` (K), from its τ_s and τ_m laws, or for the
    general model its series shifted by a_T (:func:`general_series`).

    Without a temperature the card's own ``prony`` section is returned as it is (the general
    model's series at its T_ref).
    """
    from plgafit.models.prony import PronySeries

    if read(card).model == "spectrum":
        return general_series(card, temperature)[0]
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
    view = read(card)
    m = view.material("a Prony series", arm=True)
    E_inf = view.find("/prony/E_inf")
    for key, group in (("tau_s", m.tau_s), ("tau_m", m.tau_m)):
        lo, hi = group.T_range or (temperature, temperature)
        if not lo - 1e-9 <= temperature <= hi + 1e-9:
            warnings.warn(f"{key}: {temperature:.2f} K is outside the fitted range "
                          f"{lo:.2f}-{hi:.2f} K", ExtrapolationWarning, stacklevel=2)
    return series_at(card["viscoelastic"], temperature, 0.0 if E_inf is None else E_inf.value)


def general_series(card: dict, temperature: float | None = None):
    """The general model's Prony series (tensile: E_i = 3 G_i for a shear card, the card's
    ν = 0.5) at ``temperature`` (K; default its T_ref), every τ_i times a_T(T), and its shift
    law referred to that temperature.

    Warns (:class:`~plgafit.errors.ExtrapolationWarning`) outside the shift law's fitted
    range.
    """
    from plgafit.models.prony import PronySeries

    g = read(card).general("a Prony series", gamma=False)
    T = g.T_ref if temperature is None else float(temperature)
    lo, hi = g.shift_T_range
    if not lo - 1e-9 <= T <= hi + 1e-9:
        warnings.warn(f"shift law: {T:.2f} K is outside the fitted range {lo:.2f}-{hi:.2f} K",
                      ExtrapolationWarning, stacklevel=2)
    factor = 3.0 if g.modulus == "G" else 1.0
    a = math.exp(float(g.shift.ln_aT(T)))
    series = PronySeries(
        E=tuple(factor * E for E in g.E), tau=tuple(a * t for t in g.tau),
        E_inf=factor * g.E_inf, temperature=T,
        note=(f"general model: the Prony series of the master curve at T_ref = {g.T_ref:.2f} K"
              + (f", times a_T = {a:.6g} ({g.shift.law})" if temperature is not None else "")
              + ("; tensile E_i = 3 G_i of the card's shear series" if factor != 1.0 else "")))
    return series, g.shift.at(T)


def _export_shift(card: dict, fmt: str, shift, provenance: dict):
    """The shift law an FE format is given: the card's, or its WLF alternative where the
    format writes WLF only (ABAQUS, ANSYS), said in ``provenance``."""
    from plgafit.models.shift import ShiftFunction

    if shift.law == "WLF" or fmt not in ("abaqus", "ansys"):
        return shift
    node = card["viscoelastic"]["shift"]
    alt = (node.get("alternatives") or {}).get("WLF")
    if alt is None:
        raise PlgafitError(f"the card's shift law is {shift.law}, and {fmt} is written with a "
                           "WLF law only; the card has no WLF alternative")
    provenance["shift_law_choice"] = (
        f"the card's shift law is {shift.law} (lowest AICc); {fmt} takes WLF only, so its WLF "
        f"alternative is written (AICc {alt['delta_aicc']:+.4g} above the chosen law)")
    warnings.warn(provenance["shift_law_choice"], PlgafitWarning, stacklevel=3)
    wlf = ShiftFunction("WLF", float(node["T_ref"]["value"]),
                        {k: float(alt["params"][k]) for k in ("C1", "C2")})
    return wlf.at(shift.T_ref)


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
        85 % healing time (:func:`long_term_modulus_effect`); the file's header says it. None
        for ABAQUS means :data:`ABAQUS_E_INF_RATIO` E0 (0 writes the exact series).
    effects
        If a list is given, the effect (a dict) is appended to it.
    """
    import dataclasses as _dc

    from plgafit.export import FORMATS, write

    if fmt not in FORMATS:
        raise PlgafitError(f"unknown export format {fmt!r}; expected one of {', '.join(FORMATS)}")
    provenance: dict = {}
    options = None
    if read(card).model == "spectrum":
        series, shift = general_series(card, temperature)
        shift = _export_shift(card, fmt, shift, provenance)
        options = {"shift": shift, "shift_T_range": tuple(card["viscoelastic"]["shift"].get(
            "T_range") or ()) or None}
    else:
        series = prony_at(card, temperature)
    if E_inf is None and fmt == "abaqus" and series.E_inf == 0.0:
        # the sources on ABAQUS say 0 <= sum(g_i) <= 1 without saying whether 1 itself is
        # accepted (docs: export/abaqus.py): a long-term modulus this small keeps the sum
        # below 1, and its effect on healing is measured and written below
        E_inf = ABAQUS_E_INF_RATIO * series.E0
        provenance["E_inf_default"] = (
            f"E_inf = {ABAQUS_E_INF_RATIO:g} E0 by default for ABAQUS, so that sum(g_i) < 1: "
            "the sources consulted do not say whether ABAQUS accepts sum(g_i) = 1 exactly; "
            "a long-term modulus of 0 given on the command line writes the exact series of "
            "Eq. 13")
    if E_inf is not None:
        if not (math.isfinite(E_inf) and E_inf >= 0):
            raise PlgafitError(f"E_inf must be a finite modulus >= 0 Pa, not {E_inf!r}")
        series = _dc.replace(series, E_inf=float(E_inf))
    if series.E_inf > 0 and "gamma" not in card.get("surface", {}):
        # a solid measured without contact angles (the Eplexor example): the series is
        # exported all the same, and the file says what was not judged
        provenance["E_inf_healing_effect"] = (
            f"E_inf = {series.E_inf:.4g} Pa; its effect on healing is not judged: the card has "
            "no /surface/gamma (no contact angles)")
    elif series.E_inf > 0:
        effect = long_term_modulus_effect(card, series)
        provenance["E_inf_healing_effect"] = effect["text"]
        if effects is not None:
            effects.append(effect)
    return write(series, fmt, output, provenance=provenance, **(options or {}))


#: The long-term modulus of an ABAQUS export by default, relative to E0: keeps Σ g_i = 1 − 1e-9
#: below 1, and changes the 85 % healing time of the reference pore by 1.4e-4 relative
#: (measured by :func:`long_term_modulus_effect` and written in the file).
ABAQUS_E_INF_RATIO = 1e-9

#: The pore on which an export's long-term modulus is judged: the paper's Fig. 9 pore
#: (V0 = 91.6 µm³, a0/b0 = 2.5/7) in a 25 µm film.
REFERENCE_PORE = {"V0": 91.6e-18, "aspect": 2.5 / 7.0, "H0": 25e-6}


def long_term_modulus_effect(card: dict, series, fraction: float = 0.85) -> dict:
    """What a long-term modulus E_inf does to the healing time, by the healing integrator.

    The small-slope viscoelastic level
    (:func:`plgafit.healing.levels.correspondence.viscoelastic_healing_times`, correspondence
    principle, G = E/3) heals :data:`REFERENCE_PORE` with ``series`` as exported
    and with the same series at E_inf = 0; a non-zero long-term modulus stops the healing where
    it balances the capillary stress (PHYSICS.md §1). Returns ``{"E_inf_Pa", "t_exact_s",
    "t_s" (None if the fraction is never reached), "rel_change", "plateau", "text"}``.
    """
    import dataclasses as _dc

    from plgafit.healing import PoreGeometry
    from plgafit.healing.levels.correspondence import (
        viscoelastic_healing_times,
        viscoelastic_plateau,
    )
    from plgafit.units import readable_duration

    gamma = read(card).quantity("/surface/gamma", "the effect of E_inf on healing").value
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
