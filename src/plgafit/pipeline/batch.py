"""A lab's archive: one card per sample folder (``plgafit card --batch SAMPLES_DIR``).

Every sub-folder of the archive is one sample, characterized on its own
(:func:`plgafit.pipeline.characterize`), in process or on a Dask cluster
(:mod:`plgafit.parallel`). A sample whose files cannot be read or fitted gets its error in the
summary and never stops the others. Workers only compute: every file is written here, by the
process that asked, atomically, as each sample finishes.
"""

from __future__ import annotations

import logging
import warnings
from pathlib import Path

from plgafit.card.reader import read
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import PlgafitError, PlgafitWarning, UsageError

logger = logging.getLogger(__name__)

__all__ = ["SUMMARY_COLUMNS", "characterize_sample", "samples_of", "summary_row"]

#: The columns of the batch summary (units in the headers).
SUMMARY_COLUMNS = ("sample", "status", "card", "inputs", "Tg E'' peak [°C]", "E_r [MPa]",
                   "tau_m Q [kJ/mol]", "mu at T_ref [Pa s]", "T_ref [°C]", "gamma [mN/m]",
                   "error")


def samples_of(root: str | Path) -> list[Path]:
    """The sample folders of an archive: its sub-folders, in name order.

    Raises
    ------
    UsageError
        When ``root`` is not a folder or holds none.
    """
    root = Path(root)
    if not root.is_dir():
        raise UsageError(f"{root}: --batch takes a folder of sample folders")
    samples = sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))
    if not samples:
        raise UsageError(f"{root}: no sample folders in it (one sub-folder per sample)")
    return samples


def characterize_sample(folder: str) -> dict:
    """One sample's card and report, or its error: ``{"sample", "card", "report"}`` or
    ``{"sample", "error"}``. Runs on a worker; returns plain data only."""
    from plgafit.pipeline import card_report, characterize

    name = Path(folder).name
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlgafitWarning)
            card, fits = characterize([folder])
        return {"sample": name, "card": card, "report": card_report(card, fits)}
    except PlgafitError as exc:
        return {"sample": name, "error": " ".join(str(exc).split())}


def summary_row(result: dict, card_path: Path | None) -> dict:
    """The summary line of one sample: its key quantities in display units, or its error."""
    row = dict.fromkeys(SUMMARY_COLUMNS, "")
    row["sample"] = result["sample"]
    if "error" in result:
        row.update(status="error", error=result["error"])
        return row
    card = read(result["card"])

    def value(pointer, k=1.0, offset=0.0):
        q = card.find(pointer)
        return "" if q is None else f"{q.value * k + offset:.6g}"

    row.update(status="ok", card=str(card_path), inputs=str(len(card.doc.get("inputs", []))))
    row["Tg E'' peak [°C]"] = value("/thermal/Tg/loss_modulus_peak", offset=-ZERO_CELSIUS)
    row["E_r [MPa]"] = value("/viscoelastic/E_r", k=1e-6)
    row["tau_m Q [kJ/mol]"] = value("/viscoelastic/tau_m/Q", k=1e-3)
    row["mu at T_ref [Pa s]"] = value("/viscoelastic/mu/at_T_ref")
    row["T_ref [°C]"] = value("/viscoelastic/mu/T_ref", offset=-ZERO_CELSIUS)
    row["gamma [mN/m]"] = value("/surface/gamma", k=1e3)
    return row
