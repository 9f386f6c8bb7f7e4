"""SI arrays → real-looking instrument files.

Each writer takes a :class:`~plgafit.synth.generate.SynthData`, converts its SI arrays to the
units the format uses (:func:`plgafit.units.parse_unit` ``.from_si``) and prints every number
with a fixed number of significant digits per format (:data:`DIGITS`), never with ``repr``.
:func:`printed_precision` tells, for a written file, the relative precision of its numbers, so
that a round-trip test can compare to exactly what was printed.

Formats (FORMATS.md sections in brackets)
-----------------------------------------
Each format is named as the loaders name it (:data:`plgafit.vocabulary.FILE_FORMATS`), and
:attr:`FileRecord.format` is the name :func:`plgafit.io.load` reports for the file
(``meta.source.format``).

``trios_lims``
    TA TRIOS "Export to LIMS" text [§1.1]: UTF-8 without BOM, TAB, ``[Step]`` blocks whose rows
    start with ``Data point``. 15 significant digits, .NET ``G15`` style (``3.02912361860308E-09``),
    as the real ARES-G2 exports.
``trios_text``
    TA TRIOS plain text export [§1.2]: top key/value block, ``[File Parameters]``,
    ``[Geometry Parameters]``, then ``[step]`` blocks (step name with a running index, names
    row, units row, data) separated by blank lines, TAB-separated. 6 significant digits with
    unpadded exponents (``1.25336e-6``), the reduced precision of the AR-G2 export.
``trios_csv``
    The same export comma-separated [§1.2]. ``trios_text`` with ``delimiter=","`` writes it too
    (and records it as ``trios_csv``).
``ta_universal``
    TA Universal Analysis signal export of a TGA run [§3]: UTF-16 LE with BOM (or an 8-bit code
    page), CRLF, ``SigN`` header lines, ``StartOfData``, marker rows with a negative first
    field. 7 significant digits, as the Q500 file, including its quirks: no leading zero
    where the field would exceed 10 characters (``.004166667``) and 6-digit E notation below
    that (``6.66667E-4``).
``plgafit_tidy``
    plgafit's documented hand-written table: ``#`` comment lines, one ``name [unit]`` header
    row, a leading ``step`` column in multi-step files. 10 significant digits.
``table``
    A contact-angle table as a European lab's goniometer software would export it (no real
    export was found, FORMATS.md §6): ``;`` separated, decimal comma, UTF-8 with BOM, CRLF.
    4 significant digits (0.01° at 10-99°). The loaders read it with their generic ``table``
    reader, hence the name.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from plgafit.atomic import write_bytes_atomic
from plgafit.constants import ZERO_CELSIUS
from plgafit.synth.generate import SynthData, SynthStep
from plgafit.units import parse_unit

__all__ = [
    "DIGITS",
    "FORMATS",
    "RTOL",
    "FileRecord",
    "printed_precision",
    "write",
]

#: Significant digits each format prints its data with.
DIGITS = {"trios_lims": 15, "trios_text": 6, "trios_csv": 6, "ta_universal": 7, "plgafit_tidy": 10,
          "table": 4}

_EPS = float(np.finfo(float).eps)

# UA falls back to 6 significant digits in E notation for values below 1e-3 (see _ua_number).
_MIN_DIGITS = {**DIGITS, "ta_universal": 6}

#: Relative precision of the printed data, for comparing what a loader reads with the SI arrays:
#: half a unit in the last of d significant digits is at most 0.5·10^(1−d) of the value, and
#: 8 ulps (8·2.2e-16) more cover the unit conversion on writing and on reading (Pa → MPa → Pa).
#: Scale-only conversions carry the bound over to SI unchanged; °C → K does too, since the
#: absolute error is the same and |T in K| > |T in °C| above −136 °C.
RTOL = {fmt: 0.5 * 10.0 ** (1 - d) + 8 * _EPS for fmt, d in _MIN_DIGITS.items()}

_TRIOS_KINDS = ("stress_relaxation", "dma_temperature_sweep", "dma_frequency_sweep")

#: The measurement kinds each format can hold.
FORMATS = {
    "trios_lims": _TRIOS_KINDS,
    "trios_text": _TRIOS_KINDS,
    "trios_csv": _TRIOS_KINDS,
    "ta_universal": ("tga_isothermal",),
    "plgafit_tidy": (
        "stress_relaxation",
        "dma_temperature_sweep",
        "dma_frequency_sweep",
        "contact_angle",
        "tga_isothermal",
    ),
    "table": ("contact_angle",),
}

_TRIOS_VERSION = "5.1.1.46572"
_INSTRUMENT_TYPE = "RSAG2"
_INSTRUMENT_SERIAL = "4080-0123"
_INSTRUMENT_NAME = "RSA-G2 (synthetic)"
_OPERATOR = "plgafit.synth"
_GEOMETRY = "Film tension"


@dataclass(frozen=True, eq=False)
class FileRecord:
    """A written file and what is in it.

    Attributes
    ----------
    path : Path
        Where the file is.
    kind, format : str
        Measurement kind and file format: a key of :data:`FORMATS`, and the name the loaders
        report for the file (``trios_csv`` for ``trios_text`` written with ``delimiter=","``).
    sample : str
        Specimen label written to the file.
    steps : tuple of SynthStep
        The steps with their SI arrays (measured and true), nominal temperatures and parameters.
    rtol : float
        Relative precision to which the numbers were printed (:data:`RTOL`).
    encoding, delimiter, decimal, newline : str
        How the text was encoded and laid out.
    seed : int or tuple of int
        Seed of the generator that made the arrays.
    """

    path: Path
    kind: str
    format: str
    sample: str
    steps: tuple[SynthStep, ...]
    rtol: float
    encoding: str
    delimiter: str
    decimal: str
    newline: str
    seed: int | tuple[int, ...]

    def to_dict(self, relative_to: Path | None = None) -> dict[str, object]:
        """A JSON-safe summary (no arrays): file, format, layout, steps with their parameters."""
        path = self.path.relative_to(relative_to) if relative_to is not None else self.path
        return {
            "path": path.as_posix(),
            "kind": self.kind,
            "format": self.format,
            "sample": self.sample,
            "rtol": self.rtol,
            "encoding": self.encoding,
            "delimiter": self.delimiter,
            "decimal": self.decimal,
            "newline": self.newline,
            "seed": list(self.seed) if isinstance(self.seed, tuple) else self.seed,
            "steps": [
                {
                    "name": s.name,
                    "nominal_temperature_K": None
                    if math.isnan(s.nominal_temperature)
                    else s.nominal_temperature,
                    "n_points": s.n_points,
                    "params": dict(s.params),
                }
                for s in self.steps
            ],
        }


# ----------------------------------------------------------------------------------------------
# number formatting


def _lims_number(x: float) -> str:
    return format(x, ".15G")


def _text_number(x: float) -> str:
    s = format(x, ".6g")
    if "e" in s:
        mantissa, exponent = s.split("e")
        s = f"{mantissa}e{int(exponent)}"
    return s


def _tidy_number(x: float) -> str:
    return format(x, ".10g")


def _goniometer_number(x: float) -> str:
    return format(x, "#.4g")


def _ua_number(x: float) -> str:
    """Universal Analysis style: 7 significant digits in a field of at most 10 characters."""
    if x == 0.0:
        return "0.0000000"
    decimals = max(0, 6 - math.floor(math.log10(abs(x))))
    s = f"{x:.{decimals}f}"
    sign, body = ("-", s[1:]) if s.startswith("-") else ("", s)
    if len(body) > 10 and body.startswith("0."):
        body = body[1:]
    if len(body) > 10:
        mantissa, exponent = f"{abs(x):.5E}".split("E")
        body = f"{mantissa}E{int(exponent)}"
    return sign + body


# ----------------------------------------------------------------------------------------------
# columns


@dataclass(frozen=True)
class _Column:
    key: str
    name: str
    unit: str
    dimension: str | None
    source: str | None = None


def _col(key, name, unit, dimension, source=None) -> _Column:
    return _Column(key, name, unit, dimension, source)


_TRIOS_COLUMNS = {
    "dma_frequency_sweep": (
        _col("run_time", "Run time", "s", "time"),
        _col("temperature", "Temperature", "°C", "temperature"),
        _col("angular_frequency", "Angular frequency", "rad/s", "frequency", "frequency"),
        _col("frequency", "Frequency", "Hz", "frequency"),
        _col("strain", "Oscillation strain", "%", "fraction"),
        _col("storage", "Storage modulus", "MPa", "pressure"),
        _col("loss", "Loss modulus", "MPa", "pressure"),
        _col("tan_delta", "Tan(delta)", "", None),
        _col("time", "Step time", "s", "time"),
    ),
    "dma_temperature_sweep": (
        _col("temperature", "Temperature", "°C", "temperature"),
        _col("frequency", "Frequency", "Hz", "frequency"),
        _col("storage", "Storage modulus", "MPa", "pressure"),
        _col("loss", "Loss modulus", "MPa", "pressure"),
        _col("tan_delta", "Tan(delta)", "", None),
        _col("time", "Step time", "s", "time"),
    ),
    "stress_relaxation": (
        _col("time", "Step time", "s", "time"),
        _col("temperature", "Temperature", "°C", "temperature"),
        _col("strain", "Strain", "%", "fraction"),
        _col("stress", "Stress", "MPa", "pressure"),
        _col("modulus", "Modulus", "MPa", "pressure"),
    ),
}

_TIDY_COLUMNS = {
    "stress_relaxation": (
        _col("time", "time", "s", "time"),
        _col("stress", "stress", "MPa", "pressure"),
        _col("strain", "strain", "%", "fraction"),
        _col("modulus", "modulus", "MPa", "pressure"),
        _col("temperature", "temperature", "°C", "temperature"),
    ),
    "dma_temperature_sweep": (
        _col("time", "time", "s", "time"),
        _col("temperature", "temperature", "°C", "temperature"),
        _col("frequency", "frequency", "Hz", "frequency"),
        _col("storage", "storage modulus", "MPa", "pressure"),
        _col("loss", "loss modulus", "MPa", "pressure"),
        _col("tan_delta", "tan delta", "1", "fraction"),
    ),
    "dma_frequency_sweep": (
        _col("frequency", "frequency", "Hz", "frequency"),
        _col("storage", "storage modulus", "MPa", "pressure"),
        _col("loss", "loss modulus", "MPa", "pressure"),
        _col("tan_delta", "tan delta", "1", "fraction"),
        _col("temperature", "temperature", "°C", "temperature"),
        _col("strain", "strain", "%", "fraction"),
        _col("time", "time", "s", "time"),
    ),
    "contact_angle": (
        _col("sample", "sample", "", "text"),
        _col("position", "position", "", "text"),
        _col("liquid", "liquid", "", "text"),
        _col("angle_left", "angle left", "°", "angle"),
        _col("angle_right", "angle right", "°", "angle"),
        _col("angle", "angle", "°", "angle"),
    ),
    "tga_isothermal": (
        _col("time", "time", "s", "time"),
        _col("temperature", "temperature", "°C", "temperature"),
        _col("mass", "mass", "mg", "mass"),
        _col("mass_fraction", "mass fraction", "1", "fraction"),
    ),
}

_TIDY_INSTRUMENT = {
    "stress_relaxation": "TA Instruments RSA-G2 (synthetic)",
    "dma_temperature_sweep": "TA Instruments RSA-G2 (synthetic)",
    "dma_frequency_sweep": "TA Instruments RSA-G2 (synthetic)",
    "contact_angle": "goniometer (synthetic)",
    "tga_isothermal": "TA Instruments TGA Q500 (synthetic)",
}


def _with_units(columns: Sequence[_Column], units: Mapping[str, str] | None) -> tuple[_Column, ...]:
    if not units:
        return tuple(columns)
    known = {c.key for c in columns}
    unknown = set(units) - known
    if unknown:
        raise ValueError(f"no column {sorted(unknown)} in this format; columns are {sorted(known)}")
    return tuple(replace(c, unit=units[c.key]) if c.key in units else c for c in columns)


def _column_text(step: SynthStep, column: _Column, number: Callable[[float], str]) -> list[str]:
    values = step.arrays[column.source or column.key]
    if column.dimension == "text":
        return [str(v) for v in values.tolist()]
    values = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(values)):
        raise ValueError(f"step {step.name!r}: column {column.key!r} has non-finite values")
    if column.dimension is not None:
        values = parse_unit(column.unit, column.dimension).from_si(values)
    if column.key == "time" and values.size > 1:
        number = _resolving(values, number)
    return [number(v) for v in values.tolist()]


def _resolving(values: np.ndarray, number: Callable[[float], str]) -> Callable[[float], str]:
    """The format's number, or one with enough digits that no two sampling times print alike.

    A format's fixed digits (6 in TRIOS text) cannot separate times 1 ms apart beyond 1000 s;
    the loaders then refuse the repeated times. Two digits beyond the ratio of the largest time
    to the smallest interval resolve every interval to 1 %.
    """
    steps = np.diff(values)
    steps = steps[steps > 0]
    if steps.size == 0:
        return number
    texts = [number(v) for v in values.tolist()]
    if len(set(texts)) == len(texts):
        return number
    digits = math.ceil(math.log10(float(np.max(np.abs(values))) / float(steps.min()))) + 2
    return lambda x: format(x, f".{digits}g")


def _rows(
    step: SynthStep,
    columns: Sequence[_Column],
    number: Callable[[float], str],
    delimiter: str,
    decimal: str = ".",
) -> list[str]:
    cells = []
    for c in columns:
        text = _column_text(step, c, number)
        if decimal != "." and c.dimension != "text":
            text = [s.replace(".", decimal) for s in text]
        cells.append(text)
    return [delimiter.join(row) for row in zip(*cells, strict=True)]


def _write_text(path: Path, lines: Sequence[str], newline: str, encoding: str) -> None:
    text = newline.join(lines) + newline
    if encoding == "utf-16":
        data = b"\xff\xfe" + text.encode("utf-16-le")
    else:
        data = text.encode(encoding)
    write_bytes_atomic(path, data)


def _check_newline(newline: str) -> None:
    if newline not in ("\n", "\r\n"):
        raise ValueError(f"newline must be '\\n' or '\\r\\n'; got {newline!r}")


def _seed_label(seed: int | tuple[int, ...]) -> str:
    if isinstance(seed, tuple):
        return " ".join(str(s) for s in seed)
    return str(seed)


def _us_date(data: SynthData, with_time: bool) -> str:
    d = data.protocol.run_date
    date = f"{d.month}/{d.day}/{d.year}"
    if not with_time:
        return date
    hour = d.hour % 12 or 12
    return f"{date} {hour}:{d.minute:02d}:{d.second:02d} {'AM' if d.hour < 12 else 'PM'}"


def _c(T: float, fmt: str = ".1f") -> str:
    return format(T - ZERO_CELSIUS, fmt)


def _procedure(data: SynthData) -> tuple[str, list[str]]:
    """Procedure name and one free-text line per programmed step, TRIOS style."""
    p = data.protocol
    amp = f"{p.dma_amplitude * 100:g}%"
    if data.kind == "stress_relaxation":
        name = f"Stress relaxation {_c(p.relaxation_temperatures[0], 'g')}-"
        name += f"{_c(p.relaxation_temperatures[-1], 'g')} °C"
        lines = []
        for T in p.relaxation_temperatures:
            lines.append(
                f"Conditioning-Sample : Temperature {_c(T)} °C Soak Time 60.0 s "
                "Wait For Temperature: On"
            )
            lines.append(
                f"Transient-Stress Relaxation : Strain {p.relaxation_strain * 100:g} % "
                f"Strain rise time {p.relaxation_rise_time * 1e3:g} ms "
                f"Duration {p.relaxation_duration(T, data.truth):.1f} s "
                f"Sampling interval {p.relaxation_dt:g} s"
            )
    elif data.kind == "dma_temperature_sweep":
        name = f"Temperature ramp {p.dma_frequency:g} Hz"
        lines = [
            f"Oscillation-Temperature Ramp : Start temperature {_c(p.dma_T_start)} °C "
            f"End temperature {_c(p.dma_T_end)} °C Ramp rate {p.dma_rate * 60:g} °C/min "
            f"Frequency {p.dma_frequency:g} Hz Strain % {amp} Soak time 30.0 s"
        ]
    else:
        name = f"Frequency sweeps {_c(p.sweep_temperatures[0], 'g')}-"
        name += f"{_c(p.sweep_temperatures[-1], 'g')} °C"
        lines = [
            f"Oscillation-Frequency Sweep : Temperature {_c(T)} °C Soak time {p.sweep_soak:.1f} s "
            f"Frequency {p.sweep_f_min:g} to {p.sweep_f_max:g}Hz "
            f"Points per decade {p.sweep_points_per_decade} Strain % {amp} Logarithmic sweep"
            for T in p.sweep_temperatures
        ]
    lines.append("End Of Test-Instrument : Environmental Control: On")
    return name, lines


def _file_stem(data: SynthData) -> str:
    return f"{data.sample} {data.kind.replace('_', ' ')}"


def _geometry_lines() -> list[str]:
    return ["Width\t10.000 mm", "Length\t20.000 mm", "Thickness\t16.0 µm"]


def _check_kind(data: SynthData, fmt: str) -> None:
    if data.kind not in FORMATS[fmt]:
        raise ValueError(
            f"format {fmt!r} cannot hold {data.kind!r}; it holds {', '.join(FORMATS[fmt])}"
        )


# ----------------------------------------------------------------------------------------------
# writers


def _write_trios_lims(data, path, *, newline="\n", units=None):
    columns = _with_units(_TRIOS_COLUMNS[data.kind], units)
    proc_name, proc_steps = _procedure(data)
    stem = _file_stem(data)
    lines = [
        "[Version]",
        "TA Instruments LIMS export format version\t0",
        "[Header]",
        f"Document ID\t{stem}",
        f"File path\tC:\\TA\\Data\\{stem}.tri",
        f"Instrument serial number\t{_INSTRUMENT_SERIAL}",
        f"Instrument name\t{_INSTRUMENT_NAME}",
        f"Logged-in user at run start\t{_OPERATOR}",
        f"Run date\t{_us_date(data, with_time=False)}",
        "[Sample]",
        f"Name\t{data.sample}",
        f"Operator\t{_OPERATOR}",
        "Project\tplgafit synthetic data",
        f"Notes\tSynthetic data from plgafit.synth, seed {_seed_label(data.seed)}",
        f"File name\t{stem}",
        "[Geometry]",
        "[Geometry: Standard]",
        f"Name\t{_GEOMETRY}",
        *_geometry_lines(),
        "[Procedure]",
        f"Procedure name\t{proc_name}",
        "[Procedure: Steps]",
        *(f"Step {i}\t{s}" for i, s in enumerate(proc_steps, start=1)),
        "[Parameters]",
        "[Parameters: File Parameters]",
        f"Name\t{stem}",
        f"Instrument type\t{_INSTRUMENT_TYPE}",
        f"Instrument serial number\t{_INSTRUMENT_SERIAL}",
        f"Instrument name\t{_INSTRUMENT_NAME}",
        f"Trios version\t{_TRIOS_VERSION}",
        f"File name\tC:\\TA\\Data\\{stem}.tri",
        f"Run date\t{_us_date(data, with_time=True)}",
    ]
    for step in data.steps:
        lines += [
            "[Step]",
            f"Step name\t{step.name}",
            f"Number of points\t{step.n_points}",
            "Variables\t" + "\t".join(c.name for c in columns),
            "Units\t" + "\t".join(c.unit for c in columns),
        ]
        lines += ["Data point\t" + row for row in _rows(step, columns, _lims_number, "\t")]
    _write_text(path, lines, newline, "utf-8")
    return dict(encoding="utf-8", delimiter="\t", decimal=".", newline=newline)


def _write_trios_text(data, path, *, delimiter="\t", newline="\n", units=None):
    if delimiter not in ("\t", ","):
        raise ValueError(f"TRIOS text export delimiter must be TAB or ','; got {delimiter!r}")
    columns = _with_units(_TRIOS_COLUMNS[data.kind], units)
    proc_name, _ = _procedure(data)
    stem = _file_stem(data)
    d = delimiter
    segments = [s.name for s in data.steps] + ["End of test"]
    lines = [
        f"Filename{d}{stem}",
        f"Instrument name{d}{_INSTRUMENT_SERIAL}",
        f"Operator{d}{_OPERATOR}",
        f"rundate{d}{_us_date(data, with_time=False)}",
        f"Sample name{d}{data.sample}",
        f"Geometry name{d}{_GEOMETRY}",
        f"Procedure name{d}{proc_name}",
        *(f"{d}{s}" for s in segments),
        f"proceduresegments{d}{'#'.join(segments)}",
        "[File Parameters]",
        f"Name{d}{stem}",
        f"Instrument serial number{d}{_INSTRUMENT_SERIAL}",
        f"Instrument name{d}{_INSTRUMENT_NAME}",
        f"Company name{d}plgafit",
        f"Trios version{d}{_TRIOS_VERSION}",
        f"Instrument type{d}{_INSTRUMENT_TYPE}",
        f"Run date{d}{_us_date(data, with_time=True)}",
        f"File name{d}C:\\TA\\Data\\{stem}.tri",
        "[Geometry Parameters]",
        f"Geometry Type{d}{_GEOMETRY}",
        f"Name{d}{_GEOMETRY}",
        *(g.replace("\t", d) for g in _geometry_lines()),
    ]
    for i, step in enumerate(data.steps, start=1):
        lines += [
            "[step]",
            f"{step.name} - {i}",
            d.join(c.name for c in columns),
            d.join(c.unit for c in columns),
            *_rows(step, columns, _text_number, d),
            "",
        ]
    _write_text(path, lines, newline, "utf-8")
    return dict(format="trios_text" if delimiter == "\t" else "trios_csv", encoding="utf-8",
                delimiter=delimiter, decimal=".", newline=newline)


def _write_trios_csv(data, path, *, newline="\n", units=None):
    """The TRIOS text export with commas: ``trios_text`` with ``delimiter=","``."""
    return _write_trios_text(data, path, delimiter=",", newline=newline, units=units)


_UA_ENCODINGS = ("utf-16", "cp1252", "cp437", "cp850")


def _write_ta_universal(data, path, *, encoding="utf-16", newline="\r\n"):
    if encoding not in _UA_ENCODINGS:
        raise ValueError(f"UA encoding must be one of {_UA_ENCODINGS}; got {encoding!r}")
    if len(data.steps) != 1:
        raise ValueError(f"a Universal Analysis file holds one run; got {len(data.steps)} steps")
    step = data.steps[0]
    p = data.protocol
    T_hold = step.nominal_temperature
    m0 = step.params["initial_mass"]
    stem = _file_stem(data)
    run = p.run_date
    time_min = step.arrays["time"] / 60.0
    T_c = step.arrays["temperature"] - ZERO_CELSIUS
    mass_mg = step.arrays["mass"] * 1e6
    for name, values in (("time", time_min), ("temperature", T_c), ("mass", mass_mg)):
        if not np.all(np.isfinite(values)):
            raise ValueError(f"step {step.name!r}: column {name!r} has non-finite values")
    lines = [
        "CLOSED",
        "Version\t2.0",
        "Language\tEnglish",
        "Mode\tTGA 1000 °C",
        "Run\t1",
        "Instrument\tTGA Q500 V20.13 Build 39",
        "Module\tTGA",
        "InstSerial\t0500-0000",
        f"Operator\t{_OPERATOR}",
        f"File\tC:\\TA\\Data\\{stem}.001",
        "FurnaceType\tStandard",
        f"Sample\t{data.sample}",
        f"Size\t{m0 * 1e6:.4f}\tmg",
        f"ProcName\tIsothermal {_c(T_hold, 'g')} C",
        f"Method\tIsothermal {_c(T_hold, 'g')} C",
        f"Comment\tSynthetic data from plgafit.synth, seed {_seed_label(data.seed)}",
        "Xcomment\tPan: Platinum",
        "Xcomment\tSample Gas: Nitrogen 60.0 ml/min",
        "Nsig\t3",
        "Sig1\tTime (min)",
        "Sig2\tTemperature (°C)",
        "Sig3\tWeight (mg)",
        f"Date\t{run:%Y-%m-%d}",
        f"Time\t{run:%H:%M:%S}",
        f"OrgMethod\t1: Ramp {p.tga_rate * 60:.2f} °C/min to {_c(T_hold, '.2f')} °C",
        f"OrgMethod\t2: Isothermal for {p.tga_hold / 60:.2f} min",
        f"OrgFile\tC:\\TA\\Data\\{stem}.001",
        "StartOfData",
        "-3.000000\t1.000000\t0.0000000",
    ]
    lines += [
        f"{_ua_number(a)}\t{_ua_number(b)}\t{_ua_number(c)}"
        for a, b, c in zip(time_min.tolist(), T_c.tolist(), mass_mg.tolist(), strict=True)
    ]
    lines.append(f"-1.000000\t{_ua_number(float(T_c[-1]))}\t0.0000000")
    _write_text(path, lines, newline, encoding)
    return dict(encoding=encoding, delimiter="\t", decimal=".", newline=newline)


def _write_plgafit_tidy(data, path, *, delimiter=",", decimal=".", newline="\n", units=None):
    if decimal not in (".", ","):
        raise ValueError(f"decimal must be '.' or ','; got {decimal!r}")
    if delimiter not in (",", ";", "\t") or delimiter == decimal:
        raise ValueError(f"delimiter {delimiter!r} does not work with decimal {decimal!r}")
    columns = _with_units(_TIDY_COLUMNS[data.kind], units)
    multi = len(data.steps) > 1
    header = [c.name if c.dimension == "text" else f"{c.name} [{c.unit}]" for c in columns]
    lines = [
        "# plgafit tidy csv v1",
        f"# kind: {data.kind}",
        f"# sample: {data.sample}",
        f"# instrument: {_TIDY_INSTRUMENT[data.kind]}",
        delimiter.join((["step"] if multi else []) + header),
    ]
    for step in data.steps:
        prefix = f"{step.name}{delimiter}" if multi else ""
        lines += [prefix + row for row in _rows(step, columns, _tidy_number, delimiter, decimal)]
    _write_text(path, lines, newline, "utf-8")
    return dict(encoding="utf-8", delimiter=delimiter, decimal=decimal, newline=newline)


_GONIOMETER_COLUMNS = (
    _col("sample", "Sample", "", "text"),
    _col("position", "Spot", "", "text"),
    _col("liquid", "Liquid", "", "text"),
    _col("angle_left", "Theta(L) [°]", "°", "angle"),
    _col("angle_right", "Theta(R) [°]", "°", "angle"),
    _col("angle", "Mean [°]", "°", "angle"),
)


def _write_table(data, path, *, encoding="utf-8-sig", newline="\r\n"):
    columns = _GONIOMETER_COLUMNS
    lines = [";".join(c.name for c in columns)]
    for step in data.steps:
        lines += _rows(step, columns, _goniometer_number, ";", ",")
    _write_text(path, lines, newline, encoding)
    return dict(encoding=encoding, delimiter=";", decimal=",", newline=newline)


_WRITERS = {
    "trios_lims": _write_trios_lims,
    "trios_text": _write_trios_text,
    "trios_csv": _write_trios_csv,
    "ta_universal": _write_ta_universal,
    "plgafit_tidy": _write_plgafit_tidy,
    "table": _write_table,
}


def write(data: SynthData, path: str | os.PathLike, fmt: str, **options) -> FileRecord:
    """Write one synthetic measurement in one format.

    Parameters
    ----------
    data : SynthData
        From :func:`plgafit.synth.generate.generate`.
    path : path-like
        Output file (written to a temporary name and renamed).
    fmt : str
        A key of :data:`FORMATS`; ``data.kind`` must be one it holds.
    **options
        Per format:

        * ``trios_lims``: ``newline`` (``"\\n"`` default, or ``"\\r\\n"``), ``units``
          (mapping of array key to unit string, e.g. ``{"storage": "Pa"}``).
        * ``trios_text``: ``delimiter`` (``"\\t"`` default or ``","``), ``newline``, ``units``.
        * ``trios_csv``: ``newline``, ``units``.
        * ``ta_universal``: ``encoding`` (``"utf-16"`` = UTF-16 LE with BOM, default; or
          ``"cp1252"``, ``"cp437"``, ``"cp850"``), ``newline`` (``"\\r\\n"`` default).
        * ``plgafit_tidy``: ``delimiter`` (``","`` default, ``";"``, TAB), ``decimal`` (``"."``
          default or ``","``), ``newline``, ``units``.
        * ``table``: ``encoding`` (``"utf-8-sig"`` default), ``newline`` (CRLF default).

    Returns
    -------
    FileRecord

    Raises
    ------
    ValueError
        For an unknown format, a kind the format cannot hold, or an invalid option value.
    """
    if fmt not in _WRITERS:
        raise ValueError(f"unknown format {fmt!r}; expected one of {', '.join(_WRITERS)}")
    _check_kind(data, fmt)
    _check_newline(options.get("newline", "\n"))
    path = Path(path)
    layout = _WRITERS[fmt](data, path, **options)
    written = layout.pop("format", fmt)
    return FileRecord(
        path=path,
        kind=data.kind,
        format=written,
        sample=data.sample,
        steps=data.steps,
        rtol=RTOL[written],
        seed=data.seed,
        **layout,
    )


def _sniff_text(raw: bytes) -> str:
    if raw.startswith(b"\xff\xfe"):
        return raw[2:].decode("utf-16-le", errors="replace")
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    return raw.decode("utf-8", errors="replace")


def printed_precision(path: str | os.PathLike) -> float:
    """Relative precision to which a file written here printed its numbers.

    Parameters
    ----------
    path : path-like
        A file written by :func:`write`.

    Returns
    -------
    float
        ``rtol`` such that every printed data value x satisfies |x_printed − x| ≤ rtol·|x|, in
        the file's unit and, after a loader's conversion, in SI (see :data:`RTOL`).

    Raises
    ------
    ValueError
        If the file is not in one of the formats of :data:`FORMATS`.
    """
    with open(path, "rb") as fh:
        head = _sniff_text(fh.read(512))
    first = head.lstrip().split("\n", 1)[0].rstrip("\r")
    if first == "CLOSED":
        fmt = "ta_universal"
    elif first == "[Version]":
        fmt = "trios_lims"
    elif first.startswith("Filename\t"):
        fmt = "trios_text"
    elif first.startswith("Filename,"):
        fmt = "trios_csv"
    elif first.startswith("# plgafit tidy csv"):
        fmt = "plgafit_tidy"
    elif first.startswith("Sample;Spot;"):
        fmt = "table"
    else:
        raise ValueError(
            f"{os.fspath(path)}: not a file written by plgafit.synth (first line {first!r})"
        )
    return RTOL[fmt]
