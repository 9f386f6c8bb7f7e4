"""Kind detection: which of the five measurement kinds a parsed file holds, and which steps.

:func:`detect_kind` decides from step titles, the format's hint and the columns present;
:func:`select_steps` keeps the steps of the chosen kind (a TRIOS file may hold several tests);
:func:`geometry_from` tells tension from shear by the instrument or geometry name.
"""

from __future__ import annotations

import re

import numpy as np

from plgafit.errors import UnknownKindError
from plgafit.io.columns import LABELS, QUANTITIES, find_column
from plgafit.io.parsed import ParsedFile

_TITLE_KINDS = {
    "stress_relaxation": re.compile(r"relaxation", re.I),
    "dma_frequency_sweep": re.compile(r"frequency sweep|freq\. sweep", re.I),
    "dma_temperature_sweep": re.compile(r"temperature (ramp|sweep)|temp\. ramp", re.I),
}
_UNSUPPORTED = re.compile(
    r"\b(creep|amplitude|strain sweep|stress sweep|flow ramp|flow sweep|peak hold|time sweep|"
    r"recovery)\b", re.I,
)


def geometry_from(*texts: str | None) -> str | None:
    """'tension' or 'shear' from an instrument type or geometry name, None if they do not say.

    TRIOS names shear and tensile moduli alike (FORMATS.md §7.17): RSA and DMA instruments and
    film or tension clamps mean E; rotational rheometers (ARES, DHR, AR) and plates mean G.
    """
    joined = " ".join(t for t in texts if t).lower()
    if re.search(r"rsa|dma|q800|tension|tensile|film|eplexor|cantilever|bending", joined):
        return "tension"
    if re.search(r"ares|dhr|\bhr|ar-?g2|ar2000|discovery hybrid|parallel|plate|cone|couette",
                 joined):
        return "shear"
    return None


def select_steps(pf: ParsedFile, kind: str) -> None:
    """Keep the steps of ``kind``; steps whose titles name another test are skipped and noted."""
    pattern = _TITLE_KINDS.get(kind)
    if pattern is None or not any(pattern.search(s.name) for s in pf.steps):
        return
    keep = [s for s in pf.steps if pattern.search(s.name)]
    pf.skipped_steps += [s.name for s in pf.steps if not pattern.search(s.name)]
    pf.steps = keep


def detect_kind(pf: ParsedFile) -> str:
    """Which of the five kinds the file holds, from step titles, header hints and columns."""
    if pf.kind_hint:
        return pf.kind_hint
    for kind, pattern in _TITLE_KINDS.items():
        if any(pattern.search(s.name) for s in pf.steps):
            return kind
    other = [s.name for s in pf.steps if _UNSUPPORTED.search(s.name)]
    if other:
        raise UnknownKindError(
            pf.path, f"the file holds {', '.join(repr(o) for o in other)}, which is not one of "
            "the five measurement kinds plgafit reads",
            expected="stress relaxation, DMA temperature or frequency sweep, contact angle or "
            "isothermal TGA",
        )
    names = pf.steps[0].block.names if pf.steps else []
    has = {q for q in QUANTITIES if find_column(names, q) is not None}
    has |= {q for q in LABELS if find_column(names, q) is not None}
    if has & {"angle_left", "angle_right"} or ("angle" in has and "liquid" in has | {"sample"}):
        return "contact_angle"
    if "mass" in has:
        return "tga_isothermal"
    if "storage" in has and "loss" in has:
        if "frequency" in has or "angular_frequency" in has:
            return _sweep_kind(pf, names)
        return "dma_temperature_sweep"
    if "time" in has and ("stress" in has or "modulus" in has):
        return "stress_relaxation"
    if "angle" in has:
        return "contact_angle"
    raise UnknownKindError(
        pf.path, "cannot tell which measurement this file holds",
        line=pf.steps[0].block.header_line if pf.steps else None,
        expected="columns of a stress relaxation, DMA sweep, contact angle or TGA run, or the "
        "kind named with --kind (command line) or kind= (Python)",
        found=", ".join(names) or "no columns",
    )


def _sweep_kind(pf: ParsedFile, names: list[str]) -> str:
    """A DMA table with a frequency column: a frequency sweep if frequency varies within steps."""
    step = pf.steps[0]
    i = find_column(names, "frequency")
    if i is None:
        i = find_column(names, "angular_frequency")
    f = step.block.read([i], nan_policy="omit").columns[i]
    if np.unique(f).size > 2:
        return "dma_frequency_sweep"
    return "dma_temperature_sweep"
