"""From parsed tables to measurements: column identification, kind detection, SI conversion, checks.

Format modules only split a file into steps (name, column names and units, a numeric block).
Everything that is the same for every format lives here: which column is which quantity (one alias
table), which of the five kinds a file holds, unit conversion through :mod:`plgafit.units`, and the
physical-plausibility checks of BAD_INPUTS.md V1-V8.
"""

from __future__ import annotations

import itertools
import logging
import re
import warnings
from dataclasses import dataclass, field

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import LoaderError, LoaderWarning, UnknownKindError
from plgafit.io._table import Block, ParsedBlock
from plgafit.io._text import TextFile
from plgafit.types import (
    Column,
    ContactAngle,
    DMAFrequencySweep,
    DMATemperatureSweep,
    DroppedRow,
    FrequencySweepStep,
    Measurement,
    Metadata,
    RelaxationStep,
    Source,
    StressRelaxation,
    TemperatureSweepStep,
    TGAIsothermal,
    TGASegment,
    _ContactAngleStep,
    _TGAStep,
)
from plgafit.units import DIMENSIONS, parse_unit

logger = logging.getLogger(__name__)

# quantity -> (dimension, aliases in order of preference). Names are compared after _norm().
QUANTITIES: dict[str, tuple[str, tuple[str, ...]]] = {
    "time": ("time", ("step time", "time", "elapsed time", "t", "run time")),
    "temperature": (
        "temperature",
        ("temperature", "temp.", "temp", "t", "ts", "sample temperature", "temperature (sample)"),
    ),
    "stress": ("pressure", ("stress", "stress (step)", "tensile stress", "sigma", "σ")),
    "strain": ("fraction", ("strain", "strain (step)", "tensile strain", "epsilon", "ε")),
    "modulus": (
        "pressure",
        ("modulus", "relaxation modulus", "e(t)", "stress relaxation modulus", "tensile modulus"),
    ),
    "storage": (
        "pressure",
        ("storage modulus", "e'", "e_stor", "estor", "storage", "g'", "e_storage"),
    ),
    "loss": ("pressure", ("loss modulus", "e''", "e_loss", "eloss", "loss", "g''", "e_loss")),
    "tan_delta": (
        "fraction",
        ("tan(delta)", "tan delta", "tan δ", "tanδ", "tan_delta", "loss tangent", "tan d"),
    ),
    "frequency": ("frequency", ("frequency", "f", "freq", "freq.", "osc. frequency")),
    "angular_frequency": ("frequency", ("angular frequency", "omega", "ω")),
    "mass": ("mass", ("weight", "mass", "sample mass", "value")),
    "mass_fraction": ("fraction", ("mass fraction", "weight fraction", "weight", "mass", "value")),
    "angle_left": (
        "angle",
        ("theta(l)", "theta (l)", "theta l", "theta left", "ca(l)", "ca (l)", "ca l", "ca left",
         "angle left", "left angle", "contact angle left", "left", "θl", "θ(l)", "ca_left",
         "theta_left", "angle_left", "cal"),
    ),
    "angle_right": (
        "angle",
        ("theta(r)", "theta (r)", "theta r", "theta right", "ca(r)", "ca (r)", "ca r", "ca right",
         "angle right", "right angle", "contact angle right", "right", "θr", "θ(r)", "ca_right",
         "theta_right", "angle_right", "car"),
    ),
    "angle": (
        "angle",
        ("angle", "contact angle", "ca", "theta", "θ", "mean", "ca mean", "mean angle",
         "theta(m)", "ca(m)", "ca(m)", "average", "mean ca", "theta mean", "contact angle mean"),
    ),
}
LABELS = {
    "step": ("step", "set", "segment", "run"),
    "sample": ("sample", "sample name", "specimen", "film", "sample id"),
    "position": ("position", "spot", "location", "drop", "no.", "point", "site", "drop no."),
    "liquid": ("liquid", "probe liquid", "test liquid", "medium"),
}
#: quantities that may carry no unit: a bare name means dimensionless (tan δ) or degrees (angles).
_UNITLESS_OK = {"tan_delta": "1", "angle_left": "°", "angle_right": "°", "angle": "°"}

_FLOAT_MAX = float(np.finfo(np.float64).max)
#: TRIOS writes this temperature when no temperature system is fitted (FORMATS.md §7.14).
TEMPERATURE_SENTINEL = 32768.0

_NOMINAL_T = re.compile(r"(-?\d+(?:[.,]\d+)?)\s*(?:°|º|˚|ø|›|\ufffd|deg)?\s*C\b")
_NOMINAL_F = re.compile(r"(\d+(?:\.\d+)?)\s*Hz\b")


def _norm(name: str) -> str:
    s = name.strip().replace("′", "'").replace("’", "'").replace("″", "''").replace('"', "''")
    s = re.sub(r"\s+", " ", s.replace("_", " ")).lower()
    return s


def nominal_temperature_from_name(name: str) -> float | None:
    """A nominal temperature in K from a step title such as ``Frequency sweep (150.0 °C)``."""
    m = _NOMINAL_T.search(name)
    return float(m.group(1).replace(",", ".")) + ZERO_CELSIUS if m else None


def nominal_frequency_from_name(name: str) -> float | None:
    """A nominal frequency in Hz from a step title such as ``Temperature ramp (1.0 Hz)``."""
    m = _NOMINAL_F.search(name)
    return float(m.group(1)) if m else None


@dataclass
class RawStep:
    """One table of a file as a format module found it."""

    name: str
    block: Block
    units: list[str | None]
    units_line: int | None = None
    nominal_temperature: float | None = None
    nominal_frequency: float | None = None
    labels: dict[str, list[str]] | None = None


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


def _err(pf: ParsedFile, message: str, **kw) -> LoaderError:
    return LoaderError(pf.path, message, **kw)


def find_column(names: list[str], quantity: str, exclude: set[int] | None = None) -> int | None:
    """Index of the first column whose name is an alias of ``quantity`` (aliases in order)."""
    aliases = QUANTITIES[quantity][1] if quantity in QUANTITIES else LABELS[quantity]
    normed = [_norm(n) for n in names]
    for alias in map(_norm, aliases):
        for i, n in enumerate(normed):
            if exclude and i in exclude:
                continue
            if len(alias) == 1:  # single letters are case-sensitive: t is time, T temperature
                want = "t" if quantity == "time" else "T" if quantity == "temperature" else alias
                if names[i].strip() == want or (alias not in "t" and n == alias):
                    return i
            elif n == alias:
                return i
    return None


class _StepColumns:
    """Identified columns of one step, converted to SI on demand."""

    def __init__(self, pf: ParsedFile, step: RawStep, column_map: dict[str, str] | None):
        self.pf = pf
        self.step = step
        self.names = step.block.names
        self.found: dict[str, int] = {}
        self.column_map = column_map or {}
        self.used: list[Column] = []

    def locate(self, quantity: str, required: bool = False, dims: tuple[str, ...] | None = None):
        if quantity in self.column_map:
            wanted = self.column_map[quantity]
            idx = [i for i, n in enumerate(self.names) if n.strip() == wanted]
            if not idx:
                raise _err(
                    self.pf,
                    f"column_map names column '{wanted}' for {quantity}, but the file has no such "
                    "column",
                    line=self.step.block.header_line, found=wanted,
                    expected="one of " + ", ".join(repr(n) for n in self.names),
                )
            self.found[quantity] = idx[0]
            return idx[0]
        i = None
        exclude = set(self.found.values())
        while True:
            cand = find_column(self.names, quantity, exclude)
            if cand is None:
                break
            if dims is None or self._unit_dimension(cand) in dims:
                i = cand
                break
            exclude.add(cand)
        if i is None and required:
            raise _err(
                self.pf,
                f"step '{self.step.name}' has no {quantity.replace('_', ' ')} column",
                line=self.step.block.header_line,
                expected="one of the names " + ", ".join(repr(a) for a in QUANTITIES.get(
                    quantity, ("",))[1][:4]) + f"; columns found: {', '.join(self.names)}",
            )
        if i is not None:
            self.found[quantity] = i
        return i

    def _unit_dimension(self, i: int) -> str | None:
        unit = self.step.units[i]
        for dim in ("mass", "fraction", "pressure", "time", "temperature", "frequency", "angle"):
            try:
                parse_unit(unit, dim)
                return dim
            except ValueError:
                continue
        return None

    def si(self, quantity: str, parsed: ParsedBlock, dimension: str | None = None) -> np.ndarray:
        i = self.found[quantity]
        dim = dimension or QUANTITIES[quantity][0]
        unit_text = self.step.units[i]
        if (unit_text is None or not unit_text.strip()) and quantity in _UNITLESS_OK:
            unit_text = _UNITLESS_OK[quantity]
            if quantity.startswith("angle"):
                self.pf.warnings.append(
                    f"column '{self.names[i]}' has no unit: read as degrees"
                )
        try:
            unit = parse_unit(unit_text, dim)
        except ValueError as exc:
            raise _err(
                self.pf, f"column '{self.names[i]}' ({quantity.replace('_', ' ')}): {exc}",
                line=self.step.units_line or self.step.block.header_line,
                column=self.names[i], column_index=i + 1,
            ) from None
        raw = parsed.columns[i]
        if unit.scale > 1.0 and raw.size and max(raw.max(), -raw.min()) > _FLOAT_MAX / unit.scale:
            k = int(np.argmax(np.abs(raw) > _FLOAT_MAX / unit.scale))
            raise _err(self.pf, f"value {raw[k]:g} {unit_text} overflows when converted to "
                       f"{DIMENSIONS[dim]}", line=int(parsed.lines[k]), column=self.names[i],
                       column_index=i + 1, found=float(raw[k]), expected="a finite SI value")
        # Columns fresh from the parser are converted in place; anything else is copied.
        out = unit.to_si_inplace(raw) if raw.flags.writeable else unit.to_si(raw)
        out.setflags(write=False)  # the containers keep read-only arrays without copying
        self.used.append(Column(quantity, self.names[i], unit_text or "", i + 1, DIMENSIONS[dim]))
        return out

    def index(self, quantity: str) -> int:
        """1-based column index of a located quantity, for messages."""
        return self.found[quantity] + 1


def _check_monotonic(pf: ParsedFile, values, lines, name: str, strict: bool = True,
                     column_index: int | None = None):
    if values.size < 2:
        return
    step_back = values[1:] <= values[:-1] if strict else values[1:] < values[:-1]
    if step_back.any():
        d = np.diff(values)
        k = int(np.argmax(step_back)) + 1
        what = "repeats" if d[k - 1] == 0 else "decreases"
        reset = " (a new run starting mid-file?)" if values[k] <= values[0] else ""
        raise _err(
            pf, f"{name} {what} from {values[k - 1]:.6g} to {values[k]:.6g}{reset}",
            line=int(lines[k]), column=name, column_index=column_index,
            expected=f"strictly increasing {name}; split concatenated runs into separate files",
        )


def _check_temperature(pf: ParsedFile, T, lines, column: str, column_index: int | None = None):
    if T.size and T.min() <= 0:
        k = int(np.argmax(T <= 0))
        raise _err(pf, "temperature at or below 0 K", line=int(lines[k]), column=column,
                   column_index=column_index, found=float(T[k]), expected="T > 0 K")
    if T.size and T.max() < 200.0:
        _warn(pf, f"every temperature in '{column}' is below 200 K: are these °C labelled as K?")


def _temperature(pf: ParsedFile, c: _StepColumns, parsed: ParsedBlock) -> np.ndarray | None:
    """The temperature column in K, or None when it holds only the TRIOS 32768 sentinel."""
    if "temperature" not in c.found:
        return None
    raw = parsed.columns[c.found["temperature"]]
    name = _column_name(c, "temperature")
    sentinel = raw == TEMPERATURE_SENTINEL if raw.size and raw.max() >= TEMPERATURE_SENTINEL \
        else np.zeros(0, dtype=bool)
    if sentinel.size and sentinel.all():
        pf.warnings.append(f"column '{name}' holds only the sentinel 32768 (no temperature "
                           "system fitted): temperature taken as unknown")
        return None
    if sentinel.any():
        k = int(np.argmax(sentinel))
        raise _err(pf, "temperature sentinel 32768 (no reading) inside a measured column",
                   line=int(parsed.lines[k]), column=name, expected="a measured temperature")
    T = c.si("temperature", parsed)
    _check_temperature(pf, T, parsed.lines, name, c.index("temperature"))
    return T


def _median(values: np.ndarray) -> float:
    """Median of at most ~10,000 evenly spaced samples: a nominal value, not a statistic."""
    return float(np.nanmedian(values[:: max(1, values.size // 10_000)]))


def _check_plausible(pf: ParsedFile, values, lines, column: str, low: float, high: float):
    """Warn (BAD_INPUTS.md V2) when |values| leave [low, high]: 1e308, subnormals, wrong units."""
    if not values.size:
        return
    a = np.abs(values)
    if np.nanmax(a) <= high and np.nanmin(a) >= low:
        return
    out = np.flatnonzero((a > high) | ((a < low) & (a > 0)))
    if out.size:
        k = int(out[0])
        _warn(pf, f"column '{column}': {out.size} value(s) outside the physical range "
                  f"[{low:g}, {high:g}] (first on line {int(lines[k])}: {values[k]:g}); "
                  "check the unit")


def _check_nonnegative(pf: ParsedFile, values, lines, column: str,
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
        raise _err(pf, f"negative value ({bad.size} of {values.size} rows)", line=int(lines[k]),
                   column=column, column_index=column_index, found=float(values[k]),
                   expected="a value >= 0")
    shown = ", ".join(str(int(lines[j])) for j in bad[:5])
    _warn(pf, f"column '{column}': {bad.size} negative value(s) kept as measured (phase noise?) "
              f"on line {shown}{', ...' if bad.size > 5 else ''}")


def _warn(pf: ParsedFile, message: str) -> None:
    pf.warnings.append(message)
    warnings.warn(f"{pf.path}: {message}", LoaderWarning, stacklevel=4)


def _nominal_T(pf: ParsedFile, step: RawStep, temperature: np.ndarray | None) -> float:
    if step.nominal_temperature is not None:
        return step.nominal_temperature
    from_name = nominal_temperature_from_name(step.name)
    if from_name is not None:
        return from_name
    if temperature is not None and temperature.size:
        med = _median(temperature)
        nominal = round(2.0 * (med - ZERO_CELSIUS)) / 2.0
        pf.warnings.append(
            f"step '{step.name}': no nominal temperature in the file; using the median of the "
            f"measured temperature ({med - ZERO_CELSIUS:.2f} °C) to the nearest 0.5 °C"
        )
        return nominal + ZERO_CELSIUS
    return float("nan")


def _column_name(cols: _StepColumns, q: str) -> str:
    return cols.names[cols.found[q]]


# ----------------------------------------------------------------------------------------------
# kind detection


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
        expected="columns of a stress relaxation, DMA sweep, contact angle or TGA run; "
        f"found {', '.join(names) or 'no columns'}; name the kind with --kind (command "
        "line) or kind= (Python)",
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


# ----------------------------------------------------------------------------------------------
# builders, one per kind


def build(pf: ParsedFile, kind: str | None, *, nan_policy: str = "raise",
          column_map: dict[str, str] | None = None) -> Measurement:
    """Turn a parsed file into the measurement of ``kind`` (detected when None)."""
    if not pf.steps:
        raise _err(pf, "no data rows: the file holds no data table", expected="a data block")
    kind = kind or detect_kind(pf)
    select_steps(pf, kind)
    builder = _BUILDERS.get(kind)
    if builder is None:
        raise _err(pf, f"unknown kind {kind!r}", expected="one of " + ", ".join(_BUILDERS))
    steps, columns, dropped = builder(pf, nan_policy, column_map)
    if pf.skipped_steps:
        pf.warnings.append(
            f"skipped {len(pf.skipped_steps)} step(s) that are not a {kind.replace('_', ' ')}: "
            + ", ".join(f"'{s}'" for s in pf.skipped_steps)
        )
    reasons: dict[str, int] = {}
    for d in dropped:
        key = "missing values (nan_policy='omit')" if d.reason.startswith("missing") else d.reason
        reasons[key] = reasons.get(key, 0) + 1
    for reason, count in reasons.items():
        pf.warnings.append(f"dropped {count} row(s): {reason}")
    meta = Metadata(
        source=Source(
            path=pf.path, format=pf.format, encoding=pf.encoding,
            digest=pf.sha256,
            delimiter=pf.steps[0].block.delimiter if pf.steps[0].block else None,
            decimal=_number_format(pf)[0], thousands=_number_format(pf)[1], size_bytes=pf.size,
        ),
        instrument=pf.instrument, software=pf.software, software_version=pf.software_version,
        sample=pf.sample, geometry=pf.geometry, run_date=pf.run_date,
        columns=tuple(_unique_columns(columns)), dropped=tuple(dropped),
        warnings=tuple(pf.warnings), extra=pf.extra,
    )
    return steps(meta)


def _number_format(pf: ParsedFile) -> tuple[str, str | None]:
    return pf.steps[0].block.number_format()


def _unique_columns(columns: list[Column]) -> list[Column]:
    seen, out = set(), []
    for c in columns:
        key = (c.quantity, c.name, c.unit)
        if key not in seen:
            seen.add(key)
            out.append(c)
    return out


def _dropped(pf: ParsedFile, parsed: ParsedBlock) -> list[DroppedRow]:
    return [DroppedRow(line, reason) for line, reason in parsed.dropped]


def _build_relaxation(pf, nan_policy, column_map):
    out, columns, dropped = [], [], []
    for step in pf.steps:
        c = _StepColumns(pf, step, column_map)
        c.locate("time", required=True)
        has_stress = c.locate("stress") is not None
        has_mod = c.locate("modulus") is not None
        has_strain = c.locate("strain") is not None
        has_T = c.locate("temperature") is not None
        if not (has_stress or has_mod):
            c.locate("stress", required=True)
        parsed = step.block.read(list(c.found.values()), nan_policy)
        lines = parsed.lines
        t = c.si("time", parsed)
        _check_monotonic(pf, t, lines, _column_name(c, "time"), column_index=c.index("time"))
        strain = c.si("strain", parsed) if has_strain else None
        nominal_strain = pf.nominal_strain
        if nominal_strain is None and strain is not None:
            nominal_strain = _median(strain)
        stress = c.si("stress", parsed) if has_stress else None
        modulus = c.si("modulus", parsed) if has_mod else None
        if modulus is None:
            if strain is None and nominal_strain is None:
                raise _err(pf, f"step '{step.name}': stress without strain: E(t) = σ/ε needs a "
                           "strain column or a nominal strain", line=step.block.header_line,
                           expected="a strain column")
            eps = strain if strain is not None else np.full_like(stress, nominal_strain)
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                modulus = np.where(eps != 0, stress / eps, np.nan)
            if np.isinf(modulus).any():
                k = int(np.argmax(np.isinf(modulus)))
                raise _err(pf, "E(t) = stress/strain overflows", line=int(lines[k]),
                           column=_column_name(c, "stress"), column_index=c.index("stress"),
                           found=float(stress[k]), expected="a finite modulus")
            undefined = int(np.isnan(modulus).sum())
            if undefined:
                pf.warnings.append(f"step '{step.name}': E(t) undefined (NaN) on {undefined} "
                                   "row(s) where the strain is 0")
        if stress is None:
            if strain is None and nominal_strain is None:
                stress = np.full_like(modulus, np.nan)
                pf.warnings.append(f"step '{step.name}': no stress or strain column; stress "
                                   "unknown")
            else:
                stress = modulus * (strain if strain is not None else nominal_strain)
        if strain is None:
            strain = np.full_like(t, np.nan if nominal_strain is None else nominal_strain)
        T = _temperature(pf, c, parsed) if has_T else None
        nominal = _nominal_T(pf, step, T)
        if T is None:
            if not np.isfinite(nominal):
                raise _err(pf, f"step '{step.name}' has no temperature column and no nominal "
                           "temperature", line=step.block.header_line,
                           expected="a temperature column or a step title with '(40 °C)'")
            T = np.full_like(t, nominal)
        _check_plausible(pf, modulus, lines, "modulus", 1e-2, 1e12)
        out.append(RelaxationStep(
            name=step.name, nominal_temperature=nominal, lines=lines, time=t, stress=stress,
            strain=strain, modulus=modulus, temperature=T,
            nominal_strain=float("nan") if nominal_strain is None else nominal_strain,
        ))
        columns += c.used
        dropped += _dropped(pf, parsed)
    return (lambda meta: StressRelaxation(meta=meta, relaxations=tuple(out))), columns, dropped


def _dma_moduli(pf, c, parsed, lines):
    storage = c.si("storage", parsed)
    loss = c.si("loss", parsed)
    _check_nonnegative(pf, loss, lines, _column_name(c, "loss"), c.index("loss"))
    _check_nonnegative(pf, storage, lines, _column_name(c, "storage"), c.index("storage"))
    if "tan_delta" in c.found:
        tan = c.si("tan_delta", parsed)
        _check_nonnegative(pf, tan, lines, _column_name(c, "tan_delta"), c.index("tan_delta"))
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            tan = loss / storage
    for q, arr in (("storage", storage), ("loss", loss)):
        _check_plausible(pf, arr, lines, _column_name(c, q), 1e-2, 1e12)
    return storage, loss, tan


def _frequency(c, parsed):
    if "frequency" in c.found:
        return c.si("frequency", parsed)
    if "angular_frequency" in c.found:
        return c.si("angular_frequency", parsed)
    return None


def _build_temperature_sweep(pf, nan_policy, column_map):
    out, columns, dropped = [], [], []
    for step in pf.steps:
        c = _StepColumns(pf, step, column_map)
        c.locate("temperature", required=True)
        c.locate("storage", required=True)
        c.locate("loss", required=True)
        c.locate("tan_delta")
        if c.locate("frequency") is None:
            c.locate("angular_frequency")
        c.locate("time")
        parsed = step.block.read(list(c.found.values()), nan_policy)
        lines = parsed.lines
        T = c.si("temperature", parsed)
        _check_temperature(pf, T, lines, _column_name(c, "temperature"), c.index("temperature"))
        storage, loss, tan = _dma_moduli(pf, c, parsed, lines)
        f = _frequency(c, parsed)
        if f is None:
            f0 = step.nominal_frequency or nominal_frequency_from_name(step.name)
            if f0 is None:
                raise _err(pf, f"step '{step.name}': no frequency column and no frequency in the "
                           "step title", line=step.block.header_line,
                           expected="a frequency column or a title such as '(1.0 Hz)'")
            f = np.full_like(T, f0)
        t = c.si("time", parsed) if "time" in c.found else np.full_like(T, np.nan)
        if np.any(np.diff(T) < 0) and np.all(np.diff(T) <= 0):
            pf.warnings.append(f"step '{step.name}': descending temperature ramp")
        nominal = float(np.median(f))
        out.append(TemperatureSweepStep(
            name=step.name, nominal_temperature=float("nan"), lines=lines, temperature=T,
            frequency=f, storage=storage, loss=loss, tan_delta=tan, time=t,
        ))
        pf.extra.setdefault("frequency_Hz", f"{nominal:g}")
        columns += c.used
        dropped += _dropped(pf, parsed)
    return (lambda meta: DMATemperatureSweep(meta=meta, ramps=tuple(out))), columns, dropped


def _build_frequency_sweep(pf, nan_policy, column_map):
    out, columns, dropped = [], [], []
    for step in pf.steps:
        c = _StepColumns(pf, step, column_map)
        if c.locate("frequency") is None and c.locate("angular_frequency") is None:
            c.locate("frequency", required=True)
        c.locate("storage", required=True)
        c.locate("loss", required=True)
        c.locate("tan_delta")
        has_T = c.locate("temperature") is not None
        parsed = step.block.read(list(c.found.values()), nan_policy)
        lines = parsed.lines
        f = _frequency(c, parsed)
        storage, loss, tan = _dma_moduli(pf, c, parsed, lines)
        T = _temperature(pf, c, parsed) if has_T else None
        nominal = _nominal_T(pf, step, T)
        if T is None:
            T = np.full_like(f, nominal)
        order = np.argsort(f, kind="stable")
        if np.any(np.diff(f) < 0):
            if np.all(np.diff(f) < 0):
                pf.warnings.append(f"step '{step.name}': descending sweep, sorted by frequency")
            else:
                pf.warnings.append(f"step '{step.name}': frequencies out of order, sorted")
        fs = f[order]
        dup = np.flatnonzero(np.diff(fs) == 0)
        if dup.size:
            k = order[dup[0] + 1]
            raise _err(pf, f"step '{step.name}': frequency {fs[dup[0]]:g} Hz measured twice",
                       line=int(lines[k]), column=_column_name(c, "frequency" if "frequency" in
                                                               c.found else "angular_frequency"),
                       expected="each frequency once per temperature")
        if f.size < 1:
            raise _err(pf, "no data rows", line=step.block.first_line)
        out.append(FrequencySweepStep(
            name=step.name, nominal_temperature=nominal, lines=lines[order], frequency=fs,
            storage=storage[order], loss=loss[order], tan_delta=tan[order], temperature=T[order],
        ))
        columns += c.used
        dropped += _dropped(pf, parsed)
    return (lambda meta: DMAFrequencySweep(meta=meta, sweeps=tuple(out))), columns, dropped


def _build_contact_angle(pf, nan_policy, column_map):
    columns, dropped = [], []
    steps = []
    for step in pf.steps:
        c = _StepColumns(pf, step, column_map)
        left = c.locate("angle_left")
        right = c.locate("angle_right")
        mean = c.locate("angle")
        if left is None and right is None and mean is None:
            c.locate("angle", required=True)
        label_idx = {}
        for lab in ("sample", "position", "liquid"):
            i = column_map.get(lab) if column_map and lab in column_map else None
            if i is not None:
                i = step.block.names.index(i) if i in step.block.names else None
            if i is None:
                i = find_column(step.block.names, lab)
            if i is not None:
                label_idx[lab] = i
        numeric = [i for i in (left, right, mean) if i is not None]
        parsed = step.block.read(numeric, nan_policy)
        lines = parsed.lines
        n = len(lines)
        nanarr = np.full(n, np.nan)
        L = c.si("angle_left", parsed) if left is not None else nanarr
        Rt = c.si("angle_right", parsed) if right is not None else nanarr
        if mean is not None:
            A = c.si("angle", parsed)
        elif left is not None and right is not None:
            A = 0.5 * (L + Rt)
        else:
            A = L if left is not None else Rt
        for arr, q in ((L, "angle_left"), (Rt, "angle_right"), (A, "angle")):
            if q not in c.found:
                continue
            i = c.found[q]
            bad = np.flatnonzero((arr < 0) | (arr > 180))
            if bad.size:
                k = int(bad[0])
                raise _err(pf, "contact angle outside [0, 180]°", line=int(lines[k]),
                           column=c.names[i], column_index=i + 1, found=float(arr[k]),
                           expected="an angle in degrees between 0 and 180")
            unit = step.units[i]
            explicit = bool(unit and unit.strip())
            if not explicit and np.all(arr <= np.pi):
                raise _err(pf, "every angle is at most π and the column has no unit: these look "
                           "like radians", line=step.block.header_line, column=c.names[i],
                           column_index=i + 1, expected="a unit in the header, e.g. 'angle [°]' "
                           "or 'angle [rad]'")
        labels = {}
        if label_idx:
            raw = step.block.read_labels(list(label_idx.values()))
            for lab, i in label_idx.items():
                vals = raw[i]
                if len(vals) != n:  # rows dropped by nan_policy='omit': realign by line
                    all_lines = step.block._line_numbers(len(vals))
                    pos = {ln: k for k, ln in enumerate(all_lines)}
                    vals = [vals[pos[ln]] for ln in lines]
                labels[lab] = tuple(vals)
                columns.append(Column(lab, step.block.names[i], "", i + 1, ""))
        blank = ("",) * n
        liquid = labels.get("liquid", ("water",) * n if "liquid" not in label_idx else blank)
        if "liquid" not in label_idx:
            pf.warnings.append("no liquid column: the drops are taken to be water")
        steps.append(_ContactAngleStep(
            name=step.name, nominal_temperature=float("nan"), lines=lines, angle=A,
            angle_left=L, angle_right=Rt, sample=labels.get("sample", blank),
            position=labels.get("position", blank), liquid=liquid,
        ))
        columns += c.used
        dropped += _dropped(pf, parsed)
    if len(steps) != 1:
        merged = _merge_contact_steps(steps)
    else:
        merged = steps[0]
    return (lambda meta: ContactAngle(meta=meta, drops=merged)), columns, dropped


def _merge_contact_steps(steps):
    cat = np.concatenate
    return _ContactAngleStep(
        name="drops", nominal_temperature=float("nan"),
        lines=cat([s.lines for s in steps]), angle=cat([s.angle for s in steps]),
        angle_left=cat([s.angle_left for s in steps]),
        angle_right=cat([s.angle_right for s in steps]),
        sample=sum((s.sample for s in steps), ()), position=sum((s.position for s in steps), ()),
        liquid=sum((s.liquid for s in steps), ()),
    )


def _build_tga(pf, nan_policy, column_map):
    times, temps, masses, fracs, lines_all, columns, dropped = [], [], [], [], [], [], []
    for step in pf.steps:
        c = _StepColumns(pf, step, column_map)
        c.locate("time", required=True)
        c.locate("temperature", required=True)
        c.locate("mass", dims=("mass",))
        c.locate("mass_fraction", dims=("fraction",))
        if "mass" not in c.found and "mass_fraction" not in c.found:
            i = find_column(c.names, "mass")
            raise _err(pf, f"step '{step.name}' has no mass column with a mass or % unit",
                       line=step.units_line or step.block.header_line,
                       column=c.names[i] if i is not None else None,
                       column_index=i + 1 if i is not None else None,
                       found=step.units[i] if i is not None else None,
                       expected="a 'Weight'/'Mass' column in mg, g or %")
        mass_col = (c.names[c.found.get("mass", c.found.get("mass_fraction"))],
                    c.found.get("mass", c.found.get("mass_fraction")) + 1)
        parsed = step.block.read(list(c.found.values()), nan_policy)
        times.append(c.si("time", parsed))
        temps.append(c.si("temperature", parsed))
        time_col = (_column_name(c, "time"), c.index("time"))
        temp_col = (_column_name(c, "temperature"), c.index("temperature"))
        n = len(parsed.lines)
        masses.append(c.si("mass", parsed) if "mass" in c.found else np.full(n, np.nan))
        fracs.append(c.si("mass_fraction", parsed) if "mass_fraction" in c.found
                     else np.full(n, np.nan))
        lines_all.append(parsed.lines)
        columns += c.used
        dropped += _dropped(pf, parsed)
    t = np.concatenate(times)
    T = np.concatenate(temps)
    m = np.concatenate(masses)
    w = np.concatenate(fracs)
    lines = np.concatenate(lines_all)
    _check_monotonic(pf, t, lines, time_col[0], column_index=time_col[1])
    _check_temperature(pf, T, lines, temp_col[0], temp_col[1])
    m0 = pf.initial_mass
    if np.isnan(w).all():
        m0 = m0 if m0 is not None else float(m[0])
        w = m / m0
    elif np.isnan(m).all() and m0 is not None:
        m = w * m0
    if m0 is None:
        m0 = float(m[0]) if np.isfinite(m[0]) else float("nan")
    if np.any(w < 0):
        k = int(np.argmax(w < 0))
        raise _err(pf, "mass loss above 100 %", line=int(lines[k]), column=mass_col[0],
                   column_index=mass_col[1], found=float(w[k]),
                   expected="a remaining mass fraction between 0 and 1")
    if np.any(w > 1.5):
        k = int(np.argmax(w > 1.5))
        raise _err(pf, "mass more than 1.5 times the initial mass: wrong unit?",
                   line=int(lines[k]), column=mass_col[0], column_index=mass_col[1],
                   found=float(w[k]), expected="a mass fraction near 1")
    segments = tga_segments(t, T, pf.segment_hints, setpoints=pf.setpoints)
    iso = [i for i, s in enumerate(segments) if s.kind == "isothermal"]
    if not iso:
        raise UnknownKindError(pf.path, "TGA run without an isothermal hold (plgafit reads "
                               "isothermal TGA; this run only ramps)",
                               expected="a hold at constant temperature of at least 1 min")
    heated = [i for i in iso if segments[i].temperature > T[0] + 5.0]
    chosen = heated[0] if heated else max(iso, key=lambda i: segments[i].duration)
    seg = segments[chosen]
    wseg = w[seg.start:seg.stop]
    if wseg.size > 10 and np.median(wseg[-max(3, wseg.size // 10):]) > np.median(
            wseg[: max(3, wseg.size // 10)]) + 1e-4:
        _warn(pf, "mass increases during the isothermal hold (buoyancy or balance drift?)")
    run = _TGAStep(name=pf.steps[0].name if len(pf.steps) == 1 else "run",
                   nominal_temperature=seg.temperature, lines=lines, time=t, temperature=T,
                   mass=m, mass_fraction=w)
    return (lambda meta: TGAIsothermal(meta=meta, run=run, segments=tuple(segments),
                                       isothermal=chosen, initial_mass=m0)), columns, dropped


def tga_segments(t: np.ndarray, T: np.ndarray, hints: list[int] | None = None,
                 rate_threshold: float = 0.5 / 60.0, min_duration: float = 60.0,
                 setpoints: list[float] | None = None):
    """Split a TGA run into ramps and isothermal holds.

    A hold is a stretch where the temperature rate, smoothed over about a minute, stays below
    ``rate_threshold`` (K/s; 0.5 K/min by default) for at least ``min_duration`` seconds.
    ``hints`` are row indices where the file marks a segment boundary (UA marker rows, a NETZSCH
    segment column); a hold never spans one, and a marked segment that is still for at least 80 %
    of its rows is one hold as a whole. ``setpoints`` (K) are the programmed temperatures the
    file states; a segment within 2 K of one takes it as its nominal temperature.
    """
    n = t.size
    if n < 3:
        return [TGASegment(0, n, "ramp", float(np.median(T)) if n else float("nan"), 0.0)]
    setpoints = setpoints or []
    span = max(float(t[-1] - t[0]), 1e-12)
    dt_med = max(float(np.median(np.diff(t))), span / n * 1e-3, 1e-9)
    half = max(1, round(30.0 / dt_med))
    idx = np.arange(n)
    lo = np.clip(idx - half, 0, n - 1)
    hi = np.clip(idx + half, 0, n - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = (T[hi] - T[lo]) / (t[hi] - t[lo])
    still = np.abs(np.nan_to_num(rate, nan=np.inf)) < rate_threshold
    cuts = sorted({0, n, *[h for h in (hints or []) if 0 < h < n]})
    segments: list[TGASegment] = []
    for a, b in itertools.pairwise(cuts):
        if hints and still[a:b].mean() >= 0.8 and t[b - 1] - t[a] >= min_duration:
            # A segment the file itself marks, and still for most of its length: the programmed
            # hold, including the settling after the ramp's overshoot.
            segments.append(_segment(t, T, a, b, "isothermal", setpoints))
            continue
        edges = np.flatnonzero(np.diff(np.r_[False, still[a:b], False].astype(np.int8)))
        runs = [(a + s, a + e) for s, e in zip(edges[::2], edges[1::2], strict=True)]
        runs = [(s, e) for s, e in runs if t[e - 1] - t[s] >= min_duration]
        pos = a
        for s, e in runs:
            if s > pos:
                segments.append(_segment(t, T, pos, s, "ramp", setpoints))
            segments.append(_segment(t, T, s, e, "isothermal", setpoints))
            pos = e
        if pos < b:
            segments.append(_segment(t, T, pos, b, "ramp", setpoints))
    return segments


def _segment(t, T, a, b, kind, setpoints=None):
    med = float(np.median(T[a:b]))
    near = [sp for sp in setpoints or () if abs(sp - med) <= 2.0]
    if near:
        nominal = min(near, key=lambda sp: abs(sp - med))
    else:
        nominal = round(2.0 * (med - ZERO_CELSIUS)) / 2.0 + ZERO_CELSIUS
    return TGASegment(start=int(a), stop=int(b), kind=kind, temperature=med,
                      duration=float(t[b - 1] - t[a]), nominal=nominal)


_BUILDERS = {
    "stress_relaxation": _build_relaxation,
    "dma_temperature_sweep": _build_temperature_sweep,
    "dma_frequency_sweep": _build_frequency_sweep,
    "contact_angle": _build_contact_angle,
    "tga_isothermal": _build_tga,
}
