"""plgafit: from raw polymer-characterization files to a fitted PLGA material card.

The pipeline, one subpackage per stage (see ``docs/CONTRIBUTING.md``)::

    io        instrument files -> Measurement (SI inside)
    models    pure physics: Arrhenius, SLS + dashpot (paper Eq. 13), Berthelot, solvent escape
    fitting   Measurement (or arrays) -> FitResult with correlated uncertainties
    card      the versioned material card and its JSON Schema
    export    Prony series for FE codes
    healing   the card's flow law along a temperature history -> pore healing times
    synth     seeded synthetic instrument files of every kind
    pipeline  named workflows for the CLI and notebooks

The names below are the public API of a notebook session, from files to a healing time::

    load, parse, inspect_paths                 read instrument files
    fit_relaxation, fit_temperature_sweeps,    one fitter per measurement kind
    fit_complex_modulus, fit_contact_angle,
    fit_tga, fit_solvent_escape, fit_arrhenius
    characterize                               every fitter at once -> (card, fits)
    load_card, write_card, validate_card       the material card
    export_prony                               the card's Prony series for an FE code
    heal, PoreGeometry, FlowLaw,               a pore's healing along a history
    TemperatureHistory
    healing_time_bands                         the card's uncertainty in healing times
    generate_dataset                           synthetic files with a known truth
    PlgafitError and its subclasses            what a user catches

Importing ``plgafit`` is cheap: the names are loaded on first use (PEP 562), so neither
numpy, pandas, scipy nor matplotlib is imported until a loader, fitter or prediction needs it.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_LAZY = {
    "load": "plgafit.io",
    "parse": "plgafit.io",
    "inspect_paths": "plgafit.pipeline",
    "fit_relaxation": "plgafit.fitting.relaxation",
    "fit_temperature_sweeps": "plgafit.fitting.dma",
    "fit_complex_modulus": "plgafit.fitting.dma",
    "fit_contact_angle": "plgafit.fitting.contact_angle",
    "fit_tga": "plgafit.fitting.tga",
    "fit_solvent_escape": "plgafit.fitting.solvent",
    "fit_arrhenius": "plgafit.fitting.arrhenius",
    "characterize": "plgafit.pipeline",
    "load_card": "plgafit.card",
    "write_card": "plgafit.card",
    "validate_card": "plgafit.card",
    "export_prony": "plgafit.pipeline",
    "heal": "plgafit.healing",
    "PoreGeometry": "plgafit.healing",
    "FlowLaw": "plgafit.healing",
    "TemperatureHistory": "plgafit.healing",
    "healing_time_bands": "plgafit.healing.uncertainty.bands",
    "generate_dataset": "plgafit.synth",
    "PlgafitError": "plgafit.errors",
    "LoaderError": "plgafit.errors",
    "FitError": "plgafit.errors",
    "CardError": "plgafit.errors",
    "HealingError": "plgafit.errors",
    "UsageError": "plgafit.errors",
    "ExtrapolationWarning": "plgafit.errors",
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name: str) -> object:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'plgafit' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
