"""The shared base of the loaders: what a format module returns, and how problems are reported.

Every other module of :mod:`plgafit.io` imports this one, and it imports none of them. It holds
:class:`ParsedFile` and :class:`RawStep` (a file split into steps, before any column is
identified), :func:`error` and :func:`warn` (a located :class:`~plgafit.errors.LoaderError`, a
recorded :class:`~plgafit.errors.LoaderWarning`), the float limits, and the parsers of a nominal
temperature or frequency in a step title.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import LoaderError, LoaderWarning
from plgafit.io._blocks import Block
from plgafit.io._text import TextFile

#: The largest float64: a value that converts to SI above it overflows.
FLOAT_MAX = float(np.finfo(np.float64).max)
#: TRIOS writes this temperature when no temperature system is fitted (FORMATS.md §7.14).
TEMPERATURE_SENTINEL = 32768.0

# A number starts only where no digit or mark precedes it, and its quantifiers are possessive:
# a search through a title of a million digits is one pass, not one pass per start.
_NOMINAL_T = re.compile(
    r"(?<![\d.,])(-?\d++(?:[.,]\d++)?+)\s*+(?:°|º|˚|ø|›|\ufffd|deg)?\s*+C\b")
_NOMINAL_F = re.compile(r"(?<![\d.])(\d++(?:\.\d++)?+)\s*+Hz\b")


def nominal_temperature_from_name(name: str) -> float | None:
    """A nominal temperature in K from a step title such as ``Frequency sweep (150.0 °C)``.

    A number beyond the float range (400 digits) or at or below 0 K is no temperature: None.
    """
    m = _NOMINAL_T.search(name)
    if m is None:
        return None
    T = float(m.group(1).replace(",", ".")) + ZERO_CELSIUS
    return T if 0.0 < T < FLOAT_MAX else None


def nominal_frequency_from_name(name: str) -> float | None:
    """A nominal frequency in Hz from a step title such as ``Temperature ramp (1.0 Hz)``.

    A number beyond the float range or 0 is no frequency: None.
    """
    m = _NOMINAL_F.search(name)
    if m is None:
        return None
    f = float(m.group(1))
    return f if 0.0 < f < FLOAT_MAX else None


@dataclass
class RawStep:
    """One table of a file as a format module found it."""

    name: str
    block: Block
    units: list[str | None]
    units_line: int | None = None
    nominal_temperature: float | None = None
    nominal_frequency: float | None = None

    def __post_init__(self) -> None:
        # One unit per column name: a units line with fewer cells leaves the rest without a
        # unit (an error when such a column is used), extra cells name no column.
        n = len(self.block.names)
        self.units = [*self.units[:n], *[""] * (n - len(self.units))]


@dataclass
class ParsedFile:
    """What a format module returns: steps plus header information."""

    text: TextFile | None
    path: str
    sha256: object  # the hex digest, or a LazyDigest of a large file
    size: int
    format: str
    encoding: str
    steps: list[RawStep]
    kind_hint: str | None = None
    instrument: str | None = None
    software: str | None = None
    software_version: str | None = None
    sample: str | None = None
    geometry: str | None = None
    run_date: str | None = None
    initial_mass: float | None = None
    nominal_strain: float | None = None
    segment_hints: list[int] = field(default_factory=list)
    setpoints: list[float] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    extra: dict[str, str] = field(default_factory=dict)
    skipped_steps: list[str] = field(default_factory=list)


def error(pf: ParsedFile, message: str, **kw) -> LoaderError:
    """A :class:`~plgafit.errors.LoaderError` about ``pf``'s file, for the caller to raise.

    ``kw`` are the error's location and diagnosis (``line``, ``column``, ``column_index``,
    ``found``, ``expected``).
    """
    return LoaderError(pf.path, message, **kw)


def warn(pf: ParsedFile, message: str) -> None:
    """Record ``message`` in the measurement's warnings and issue it as a LoaderWarning.

    ``stacklevel`` points past the check and the builder that found the problem, as before the
    loaders were split into modules: call it from a check or a builder, not through a helper.
    """
    pf.warnings.append(message)
    warnings.warn(f"{pf.path}: {message}", LoaderWarning, stacklevel=4)
