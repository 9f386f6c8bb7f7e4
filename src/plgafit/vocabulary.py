"""The names the layers share, in a module that imports nothing.

The CLI builds its parser (``plgafit --help``) from these without importing the loaders, the
fitters or numpy; each layer takes its list from here and a test checks that every registry
(:data:`plgafit.types.KINDS`, :data:`plgafit.export.FORMATS`, ...) holds exactly these names.
"""

from __future__ import annotations

__all__ = ["BASES", "BETWEEN_LAWS", "DATUMS", "EXPORT_FORMATS", "FILE_FORMATS", "FIT_KINDS",
           "HEALING_LEVELS",
           "KIND_NAMES", "LEVEL_MODULES"]

#: The five measurement kinds (:data:`plgafit.types.KINDS`).
KIND_NAMES = ("stress_relaxation", "dma_temperature_sweep", "dma_frequency_sweep",
              "contact_angle", "tga_isothermal")

#: File formats the loaders read (:mod:`plgafit.io`).
FILE_FORMATS = ("trios_lims", "trios_text", "trios_csv", "trios_json", "trios_excel", "eplexor",
                "ta_universal", "netzsch", "plgafit_tidy", "table")

#: Prony-series export formats (:data:`plgafit.export.FORMATS`).
EXPORT_FORMATS = ("abaqus", "ansys", "lsdyna", "csv", "json")

#: The healing levels and the module of :mod:`plgafit.healing.levels` that holds each, in the
#: order ``level="auto"`` tries them (cheapest first): the one registry of the levels.
LEVEL_MODULES = {"linear": "small_slope", "table": "master_curves", "thinfilm": "thinfilm",
                 "nonlinear": "nonlinear", "sphere": "sphere"}
#: Healing levels (:func:`plgafit.healing.heal`).
HEALING_LEVELS = ("auto", *LEVEL_MODULES)

#: Depth datums of the bounded healing levels (:mod:`plgafit.healing`).
DATUMS = ("initial", "wall")
#: Annealing modes of ``plgafit heal --annealing`` (:mod:`plgafit.healing.material.annealing`):
#: the card as measured, its last annealed state, or the properties following the solvent lost.
ANNEALING_MODES = ("none", "full", "coupled")
#: The laws between two measured annealed states of ``plgafit heal --between``
#: (:data:`plgafit.models.between_states.INTERPOLATION_EXPONENTS`), and ``spread``: all of them
#: as an uncertain input of the bands.
BETWEEN_LAWS = ("spread", "ln_mu", "mu", "inverse_mu")

#: Film-substrate conditions of the healing levels.
BASES = ("free-slip", "no-slip")

#: The fit-* verbs of the CLI and the measurement kinds each fits.
FIT_KINDS = {
    "fit-relaxation": ("stress_relaxation",),
    "fit-dma": ("dma_temperature_sweep", "dma_frequency_sweep"),
    "fit-contact-angle": ("contact_angle",),
    "fit-tga": ("tga_isothermal",),
}
