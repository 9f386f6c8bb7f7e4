"""plgafit: from raw polymer-characterization files to a fitted PLGA material card.

The pipeline, one subpackage per stage (see ``docs/CONTRIBUTING.md``)::

    io        instrument files -> Measurement (SI inside)
    models    pure physics: Arrhenius, SLS + dashpot (paper Eq. 13), Berthelot, solvent escape
    fitting   Measurement (or arrays) -> FitResult with correlated uncertainties
    card      the versioned material card and its JSON Schema
    export    Prony series for FE codes
    synth     seeded synthetic instrument files of every kind
    pipeline  named workflows for the CLI and notebooks

Importing ``plgafit`` is cheap: the names below are loaded on first use (PEP 562), so neither
pandas, scipy nor matplotlib is imported until a loader or fitter needs it.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_LAZY = {
    "load": "plgafit.io",
    "parse": "plgafit.io",
    "inspect_paths": "plgafit.pipeline",
    "generate_dataset": "plgafit.synth",
    "fit_arrhenius": "plgafit.fitting.arrhenius",
    "fit_solvent_escape": "plgafit.fitting.solvent",
    "fit_tga": "plgafit.fitting.solvent",
    "fit_relaxation": "plgafit.fitting.relaxation",
    "fit_temperature_sweeps": "plgafit.fitting.dma",
    "fit_contact_angle": "plgafit.fitting.contact_angle",
    "characterize": "plgafit.pipeline",
    "load_card": "plgafit.card",
    "write_card": "plgafit.card",
    "LoaderError": "plgafit.errors",
    "PlgafitError": "plgafit.errors",
    "UsageError": "plgafit.errors",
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
