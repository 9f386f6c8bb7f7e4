"""Physical-plausibility checks of measured columns (BAD_INPUTS.md V1-V8).

Each check takes SI values and the file lines they came from, and either raises a located
:class:`~plgafit.errors.LoaderError` (a value that cannot be a measurement) or records a
warning (a value that is possible but suspicious). The builders of :mod:`plgafit.io.build` call
them; they identify no columns and build nothing.
"""

from __future__ import annotations

import numpy as np

from plgafit.io.parsed import ParsedFile, error, warn

#: The hottest temperature (K) a reading may have: above any furnace of a thermal analyser
#: (the hottest TGAs reach 2,400 °C, about 2,700 K). A hotter value is a corrupt cell.
MAX_READING_TEMPERATURE = 5000.0

def check_monotonic(pf: ParsedFile, values, lines, name: str, column_index: int | None = None):
    """Raise unless ``values`` (a time column) strictly increase: a repeat or a step back."""
    if values.size < 2:
        return
    step_back = values[1:] <= values[:-1]
    if step_back.any():
        d = np.diff(values)
        k = int(np.argmax(step_back)) + 1
        what = "repeats" if d[k - 1] == 0 else "decreases"
        reset = " (a new run starting mid-file?)" if values[k] <= values[0] else ""
        raise error(
            pf, f"{name} {what} from {values[k - 1]:.6g} to {values[k]:.6g}{reset}",
            line=int(lines[k]), column=name, column_index=column_index,
            expected=f"strictly increasing {name}; split concatenated runs into separate files",
        )


def check_temperature(pf: ParsedFile, T, lines, column: str, column_index: int | None = None):
    """Raise for a temperature at or below 0 K or above :data:`MAX_READING_TEMPERATURE`; warn
    when all are below 200 K (°C as K?)."""
    if T.size and T.min() <= 0:
        k = int(np.argmax(T <= 0))
        raise error(pf, "temperature at or below 0 K", line=int(lines[k]), column=column,
                    column_index=column_index, found=float(T[k]), expected="T > 0 K")
    if T.size and T.max() > MAX_READING_TEMPERATURE:
        k = int(np.argmax(T > MAX_READING_TEMPERATURE))
        raise error(pf, f"temperature above {MAX_READING_TEMPERATURE:g} K, hotter than any "
                    "thermal analyser", line=int(lines[k]), column=column,
                    column_index=column_index, found=float(T[k]),
                    expected=f"0 K < T <= {MAX_READING_TEMPERATURE:g} K")
    if T.size and T.max() < 200.0:
        warn(pf, f"every temperature in '{column}' is below 200 K: are these °C labelled as K?")


def check_plausible(pf: ParsedFile, values, lines, column: str, low: float, high: float):
    """Warn (BAD_INPUTS.md V2) when |values| leave [low, high]: 1e308, subnormals, wrong units."""
    if not values.size:
        return
    a = np.abs(values)
    if np.nanmax(a) <= high and np.nanmin(a) >= low:
        return
    out = np.flatnonzero((a > high) | ((a < low) & (a > 0)))
    if out.size:
        k = int(out[0])
        warn(pf, f"column '{column}': {out.size} value(s) outside the physical range "
                 f"[{low:g}, {high:g}] (first on line {int(lines[k])}: {values[k]:g}); "
                 "check the unit")


def check_nonnegative(pf: ParsedFile, values, lines, column: str,
                      column_index: int | None = None):
    """E', E'' and tan δ cannot be negative; isolated negatives are phase noise.

    Real exports hold a few slightly negative E'' values where δ is near zero (the ARES-G2 files
    of FORMATS.md at -40 °C): they are kept, as dropping them would bias a fit, and reported. A
    column that is mostly negative is a sign or column mix-up, and an error (BAD_INPUTS.md V8).
    """
    bad = np.flatnonzero(values < 0)
    if not bad.size:
        return
    k = int(bad[0])
    if bad.size > 0.5 * values.size:
        raise error(pf, f"negative value ({bad.size} of {values.size} rows)", line=int(lines[k]),
                    column=column, column_index=column_index, found=float(values[k]),
                    expected="a value >= 0")
    shown = ", ".join(str(int(lines[j])) for j in bad[:5])
    warn(pf, f"column '{column}': {bad.size} negative value(s) kept as measured (phase noise?) "
             f"on line {shown}{', ...' if bad.size > 5 else ''}")


def check_angle(pf: ParsedFile, values, lines, column: str, column_index: int,
                unit: str | None, header_line: int | None):
    """Raise for a contact angle outside [0, 180]°, or a unitless column that looks like radians."""
    bad = np.flatnonzero((values < 0) | (values > 180))
    if bad.size:
        k = int(bad[0])
        raise error(pf, "contact angle outside [0, 180]°", line=int(lines[k]),
                    column=column, column_index=column_index, found=float(values[k]),
                    expected="an angle in degrees between 0 and 180")
    explicit = bool(unit and unit.strip())
    if not explicit and np.all(values <= np.pi):
        raise error(pf, "every angle is at most π and the column has no unit: these look "
                    "like radians", line=header_line, column=column,
                    column_index=column_index, expected="a unit in the header, e.g. 'angle [°]' "
                    "or 'angle [rad]'")


def check_mass_fraction(pf: ParsedFile, w, lines, column: str, column_index: int):
    """Raise for a remaining mass fraction below 0 (loss above 100 %) or above 1.5 (a unit)."""
    if np.any(w < 0):
        k = int(np.argmax(w < 0))
        raise error(pf, "mass loss above 100 %", line=int(lines[k]), column=column,
                    column_index=column_index, found=float(w[k]),
                    expected="a remaining mass fraction between 0 and 1")
    if np.any(w > 1.5):
        k = int(np.argmax(w > 1.5))
        raise error(pf, "mass more than 1.5 times the initial mass: wrong unit?",
                    line=int(lines[k]), column=column, column_index=column_index,
                    found=float(w[k]), expected="a mass fraction near 1")
