"""The one unit table: every unit string a loader meets becomes an SI scale and offset here.

Instrument software spells units in many ways (``°C``, ``øC`` from an OEM code page, ``›C`` from
NETZSCH ASCII files, ``�C`` after a lossy re-save, ``µ`` as U+00B5 or U+03BC). :func:`normalize`
maps all of them to one spelling before the table is consulted. Prefixes are case-sensitive:
``MPa`` and ``mPa`` differ by 1e9, so ``mpa`` is refused rather than guessed.

SI inside plgafit: Pa, s, K, Hz (cycles per second; angular frequency is derived), kg, N/m, m,
and the dimensionless fraction 1. Contact angles stay in degrees, the unit of the material card.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import UsageError

__all__ = ["DIMENSIONS", "MAX_TEMPERATURES", "Unit", "normalize", "parse_celsius",
           "parse_duration", "parse_length", "parse_temperatures", "parse_unit",
           "readable_duration", "to_si"]


@dataclass(frozen=True)
class Unit:
    """A unit as a linear map to the SI value of its dimension: ``si = value * scale + offset``."""

    symbol: str
    dimension: str
    scale: float
    offset: float = 0.0

    def to_si(self, values):
        """Convert values (scalar or array) in this unit to SI."""
        if self.scale == 1.0 and self.offset == 0.0:
            return values
        out = values * self.scale
        if self.offset != 0.0:
            out += self.offset
        return out

    def to_si_inplace(self, values: np.ndarray) -> np.ndarray:
        """Convert a writable float array to SI in place, and return it."""
        if self.scale != 1.0:
            np.multiply(values, self.scale, out=values)
        if self.offset != 0.0:
            np.add(values, self.offset, out=values)
        return values

    def from_si(self, values):
        """Convert SI values to this unit (used by the writers of the synthetic generator)."""
        return (values - self.offset) / self.scale


_PRESSURE = {
    "Pa": 1.0,
    "hPa": 1e2,
    "kPa": 1e3,
    "MPa": 1e6,
    "GPa": 1e9,
    "N/m²": 1.0,
    "N/m2": 1.0,
    "N/m^2": 1.0,
    "N/mm²": 1e6,
    "N/mm2": 1e6,
    "N/mm^2": 1e6,
    "dyn/cm²": 0.1,
    "dyn/cm2": 0.1,
    "bar": 1e5,
}
_TIME = {"s": 1.0, "sec": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0, "hr": 3600.0, "hrs": 3600.0}
_FREQUENCY = {"Hz": 1.0, "kHz": 1e3, "mHz": 1e-3, "rad/s": 1.0 / (2.0 * math.pi)}
_FRACTION = {"1": 1.0, "-": 1.0, "fraction": 1.0, "%": 1e-2, "mm/mm": 1.0, "m/m": 1.0, "‰": 1e-3}
_MASS = {"kg": 1.0, "g": 1e-3, "mg": 1e-6, "µg": 1e-9}
_LENGTH = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "µm": 1e-6, "nm": 1e-9}
_VOLUME = {"m³": 1.0, "m3": 1.0, "m^3": 1.0, "mm³": 1e-9, "mm3": 1e-9, "mm^3": 1e-9,
           "µm³": 1e-18, "µm3": 1e-18, "µm^3": 1e-18, "nm³": 1e-27, "nm3": 1e-27,
           "nm^3": 1e-27}
_TENSION = {"N/m": 1.0, "mN/m": 1e-3, "dyn/cm": 1e-3, "mJ/m²": 1e-3, "mJ/m2": 1e-3}
_ANGLE = {"°": 1.0, "deg": 1.0, "degree": 1.0, "degrees": 1.0, "rad": 180.0 / math.pi}

_TABLE: dict[str, dict[str, Unit]] = {
    "pressure": {k: Unit(k, "pressure", v) for k, v in _PRESSURE.items()},
    "time": {k: Unit(k, "time", v) for k, v in _TIME.items()},
    "frequency": {k: Unit(k, "frequency", v) for k, v in _FREQUENCY.items()},
    "fraction": {k: Unit(k, "fraction", v) for k, v in _FRACTION.items()},
    "mass": {k: Unit(k, "mass", v) for k, v in _MASS.items()},
    "length": {k: Unit(k, "length", v) for k, v in _LENGTH.items()},
    "volume": {k: Unit(k, "volume", v) for k, v in _VOLUME.items()},
    "surface_tension": {k: Unit(k, "surface_tension", v) for k, v in _TENSION.items()},
    "angle": {k: Unit(k, "angle", v) for k, v in _ANGLE.items()},
    "temperature": {
        "K": Unit("K", "temperature", 1.0),
        "°C": Unit("°C", "temperature", 1.0, ZERO_CELSIUS),
    },
}

#: The SI unit of each dimension, as written in cards and reports.
DIMENSIONS = {
    "pressure": "Pa",
    "time": "s",
    "frequency": "Hz",
    "fraction": "1",
    "mass": "kg",
    "length": "m",
    "volume": "m³",
    "surface_tension": "N/m",
    "angle": "deg",
    "temperature": "K",
}

# Spellings of the degree sign before C (or alone, for angles) in the wild: UTF-8 and cp1252 °,
# the masculine ordinal º, ring ˚, OEM 0xF8 read as Latin-1 (ø), NETZSCH ASCII 0x9B read as
# cp1252 (›), the replacement character of a lossy re-save, UTF-8 read as Latin-1 (Â°), and a
# full-width tilde seen in mojibake workbooks.
_DEGREE = re.compile(r"(?:Â°|[°º˚øø›\ufffd～])")
_CELSIUS = re.compile(r"^(?:deg\s*C|degC|Celsius|C|oC)$", re.IGNORECASE)


def normalize(text: str) -> str:
    """Return one canonical spelling of a unit string.

    Strips surrounding brackets and blanks, folds the micro sign, the degree-sign mojibake and
    superscripts. It does not change the case of prefixes.
    """
    s = text.strip()
    while len(s) >= 2 and (s[0], s[-1]) in {("[", "]"), ("(", ")"), ("{", "}")}:
        s = s[1:-1].strip()
    s = s.replace("\u03bc", "µ").replace("\u00b5", "µ")
    if s.startswith("u") and len(s) > 1 and s[1] in "mgsN":
        s = "µ" + s[1:]
    s = _DEGREE.sub("°", s)
    s = re.sub(r"\s+", "", s) if "°" in s or "/" in s else s
    if s in {"°K", "K"}:
        return "K"
    if s == "°C" or s == "°c" or _CELSIUS.match(s):
        return "°C"
    if s.lower() in {"%", "percent", "pct"}:
        return "%"
    return s


def parse_unit(text: str | None, dimension: str) -> Unit:
    """Look up ``text`` as a unit of ``dimension``.

    Raises
    ------
    ValueError
        If the string is empty or is not a unit of that dimension. The message lists what would
        have been accepted; loaders add the file, line and column.
    """
    table = _TABLE[dimension]
    if text is None or not text.strip():
        raise ValueError(f"missing unit; expected a unit of {dimension} ({_choices(dimension)})")
    key = normalize(text)
    if dimension == "temperature" and key == "°C":
        return table["°C"]
    unit = table.get(key)
    if unit is None:
        raise ValueError(
            f"unit {text!r} is not a unit of {dimension}; expected one of {_choices(dimension)}"
        )
    return unit


def _choices(dimension: str) -> str:
    return ", ".join(_TABLE[dimension])


def to_si(values, text: str | None, dimension: str) -> np.ndarray:
    """Convert an array in the unit ``text`` to the SI unit of ``dimension``."""
    return parse_unit(text, dimension).to_si(np.asarray(values, dtype=float))


def readable_duration(seconds: float) -> str:
    """A duration in the unit that reads best: 45 s, 12 min, 3.4 h, 2.1 d, 1.3 yr."""
    import math

    if not math.isfinite(seconds):
        return str(seconds)
    for limit, unit, size in ((120.0, "s", 1.0), (7200.0, "min", 60.0), (172800.0, "h", 3600.0),
                              (2 * 365.25 * 86400.0, "d", 86400.0)):
        if abs(seconds) < limit:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds / (365.25 * 86400.0):.3g} yr"


# ---- quantities typed by a user: 2.5um, 91.6um3, 24h, 45:65:5 (°C) -------------------------------

#: Most temperatures one ``--temperature`` asks for.
MAX_TEMPERATURES = 10_000
#: A number with an optional length unit and an optional cube: 2.5um, 91.6um3, 9e-17 m^3.
_QUANTITY = (r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-zµμ]+)?"
             r"\s*(\^?3|³)?\s*")
_DURATION_UNITS = {"s": 1.0, "min": 60.0, "h": 3600.0, "d": 86400.0}


def parse_length(text: str, option: str, power: int = 1) -> float:
    """A length in m (``power=3``: a volume in m³) from a number with its unit: 2.5um, 91.6um3.

    The unit is required (a bare 25 is not 25 m): nm, um (µm), mm, cm or m; a volume takes the
    cube, written um3, um^3 or µm³. Only the grammar is checked here: the plausible lengths are
    the rule of the types that hold them (:class:`plgafit.healing.PoreGeometry`,
    :class:`plgafit.healing.process.population.PorePopulation`), the same for the CLI and the
    library.

    Raises
    ------
    UsageError
        Naming ``option`` and the text, for a text that is not a positive finite length.
    """
    what = "volume" if power == 3 else "length"
    example = "91.6um3" if power == 3 else "2.5um"
    m = re.fullmatch(_QUANTITY, text)
    if not m:
        raise UsageError(f"{option}: a {what} with its unit such as {example} was expected, "
                     f"not {text!r}")
    if m.group(2) is None:
        raise UsageError(f"{option} {text}: the {what} has no unit; write it with one, such as "
                     f"{example} (nm, um, mm, cm or m{'³' if power == 3 else ''})")
    if (m.group(3) is not None) != (power == 3):
        raise UsageError(f"{option} {text}: a {what} was expected, such as {example}")
    try:
        unit = parse_unit(m.group(2), "length")
    except ValueError:
        raise UsageError(f"{option} {text}: unknown unit {m.group(2)!r}; expected nm, um, mm, "
                     "cm or m" + (" cubed (um3)" if power == 3 else "")) from None
    value = float(m.group(1)) * unit.scale**power
    if not (math.isfinite(value) and value > 0):
        raise UsageError(f"{option} {text}: a positive {what} was expected")
    return value


def parse_duration(text: str, option: str) -> float:
    """A duration in s from a number with its unit: 24h, 90min, 3600s, 2d."""
    m = re.fullmatch(r"\s*([0-9.eE+-]+)\s*(s|min|h|d)\s*", text or "")
    value = None
    if m:
        try:
            value = float(m.group(1)) * _DURATION_UNITS[m.group(2)]
        except ValueError:
            value = None
    if value is None or not (math.isfinite(value) and value > 0):
        raise UsageError(f"{option} takes a duration with its unit such as 24h, 90min, 3600s "
                     f"or 2d, not {text!r}")
    return value


def parse_celsius(text: str, option: str | None = None, span: tuple[float, float] | None = None
                  ) -> float:
    """A temperature typed in °C, in K; with ``span`` (K), inside it."""
    try:
        T = float(text) + ZERO_CELSIUS
    except ValueError:
        raise UsageError(f"a temperature in °C was expected, not {text!r}") from None
    if not math.isfinite(T) or T <= 0:
        raise UsageError(f"temperature {text} °C is not a finite temperature above 0 K")
    if span is not None and not span[0] <= T <= span[1]:
        lo, hi = span
        raise UsageError(f"{option} {text}: a temperature in °C within {lo - ZERO_CELSIUS:g} to "
                     f"{hi - ZERO_CELSIUS:g} °C, the range a card holds, was expected")
    return T


def parse_temperatures(text: str, option: str = "--temperature") -> list[float]:
    """Temperatures typed in °C, in K: one value, a comma list, or start:stop:step (stop
    included); at most :data:`MAX_TEMPERATURES`."""
    try:
        parts = [float(x) for x in text.split(":" if ":" in text else ",")]
    except ValueError:
        parts = []
    if not parts or (":" in text and not (len(parts) == 3 and parts[2] > 0
                                          and math.isfinite(parts[1] - parts[0])
                                          and parts[1] >= parts[0])):
        raise UsageError(f"{option}: one value, a list '37,45,53' or 'start:stop:step' in "
                     f"°C was expected, not {text!r}")
    if ":" in text:
        a, b, c = parts
        n = math.floor((b - a) / c + 0.5) + 1
        values = [a + i * c for i in range(n)] if n <= MAX_TEMPERATURES else []
    else:
        values, n = parts, len(parts)
    if n > MAX_TEMPERATURES:
        raise UsageError(f"{option} {text}: {n:.3g} temperatures; at most "
                     f"{MAX_TEMPERATURES} are computed in one run")
    return [parse_celsius(str(v)) for v in values]
