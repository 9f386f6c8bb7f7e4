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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.synth import trios
from plgafit.synth._lines import (
    OPERATOR,
    celsius,
    check_newline,
    col,
    file_stem,
    rows,
    seed_label,
    with_units,
    write_text,
)
from plgafit.synth.generate import SynthData, SynthStep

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

#: The measurement kinds each format can hold.
FORMATS = {
    "trios_lims": trios.KINDS,
    "trios_text": trios.KINDS,
    "trios_csv": trios.KINDS,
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


_TIDY_COLUMNS = {
    "stress_relaxation": (
        col("time", "time", "s", "time"),
        col("stress", "stress", "MPa", "pressure"),
        col("strain", "strain", "%", "fraction"),
        col("modulus", "modulus", "MPa", "pressure"),
        col("temperature", "temperature", "°C", "temperature"),
    ),
    "dma_temperature_sweep": (
        col("time", "time", "s", "time"),
        col("temperature", "temperature", "°C", "temperature"),
        col("frequency", "frequency", "Hz", "frequency"),
        col("storage", "storage modulus", "MPa", "pressure"),
        col("loss", "loss modulus", "MPa", "pressure"),
        col("tan_delta", "tan delta", "1", "fraction"),
    ),
    "dma_frequency_sweep": (
        col("frequency", "frequency", "Hz", "frequency"),
        col("storage", "storage modulus", "MPa", "pressure"),
        col("loss", "loss modulus", "MPa", "pressure"),
        col("tan_delta", "tan delta", "1", "fraction"),
        col("temperature", "temperature", "°C", "temperature"),
        col("strain", "strain", "%", "fraction"),
        col("time", "time", "s", "time"),
    ),
    "contact_angle": (
        col("sample", "sample", "", "text"),
        col("position", "position", "", "text"),
        col("liquid", "liquid", "", "text"),
        col("angle_left", "angle left", "°", "angle"),
        col("angle_right", "angle right", "°", "angle"),
        col("angle", "angle", "°", "angle"),
    ),
    "tga_isothermal": (
        col("time", "time", "s", "time"),
        col("temperature", "temperature", "°C", "temperature"),
        col("mass", "mass", "mg", "mass"),
        col("mass_fraction", "mass fraction", "1", "fraction"),
    ),
}

_TIDY_INSTRUMENT = {
    "stress_relaxation": "TA Instruments RSA-G2 (synthetic)",
    "dma_temperature_sweep": "TA Instruments RSA-G2 (synthetic)",
    "dma_frequency_sweep": "TA Instruments RSA-G2 (synthetic)",
    "contact_angle": "goniometer (synthetic)",
    "tga_isothermal": "TA Instruments TGA Q500 (synthetic)",
}


def _check_kind(data: SynthData, fmt: str) -> None:
    if data.kind not in FORMATS[fmt]:
        raise ValueError(
            f"format {fmt!r} cannot hold {data.kind!r}; it holds {', '.join(FORMATS[fmt])}"
        )


# ----------------------------------------------------------------------------------------------
# writers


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
    stem = file_stem(data)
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
        f"Operator\t{OPERATOR}",
        f"File\tC:\\TA\\Data\\{stem}.001",
        "FurnaceType\tStandard",
        f"Sample\t{data.sample}",
        f"Size\t{m0 * 1e6:.4f}\tmg",
        f"ProcName\tIsothermal {celsius(T_hold, 'g')} C",
        f"Method\tIsothermal {celsius(T_hold, 'g')} C",
        f"Comment\tSynthetic data from plgafit.synth, seed {seed_label(data.seed)}",
        "Xcomment\tPan: Platinum",
        "Xcomment\tSample Gas: Nitrogen 60.0 ml/min",
        "Nsig\t3",
        "Sig1\tTime (min)",
        "Sig2\tTemperature (°C)",
        "Sig3\tWeight (mg)",
        f"Date\t{run:%Y-%m-%d}",
        f"Time\t{run:%H:%M:%S}",
        f"OrgMethod\t1: Ramp {p.tga_rate * 60:.2f} °C/min to {celsius(T_hold, '.2f')} °C",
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
    write_text(path, lines, newline, encoding)
    return dict(encoding=encoding, delimiter="\t", decimal=".", newline=newline)


def _write_plgafit_tidy(data, path, *, delimiter=",", decimal=".", newline="\n", units=None):
    if decimal not in (".", ","):
        raise ValueError(f"decimal must be '.' or ','; got {decimal!r}")
    if delimiter not in (",", ";", "\t") or delimiter == decimal:
        raise ValueError(f"delimiter {delimiter!r} does not work with decimal {decimal!r}")
    columns = with_units(_TIDY_COLUMNS[data.kind], units)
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
        lines += [prefix + row for row in rows(step, columns, _tidy_number, delimiter, decimal)]
    write_text(path, lines, newline, "utf-8")
    return dict(encoding="utf-8", delimiter=delimiter, decimal=decimal, newline=newline)


_GONIOMETER_COLUMNS = (
    col("sample", "Sample", "", "text"),
    col("position", "Spot", "", "text"),
    col("liquid", "Liquid", "", "text"),
    col("angle_left", "Theta(L) [°]", "°", "angle"),
    col("angle_right", "Theta(R) [°]", "°", "angle"),
    col("angle", "Mean [°]", "°", "angle"),
)


def _write_table(data, path, *, encoding="utf-8-sig", newline="\r\n"):
    columns = _GONIOMETER_COLUMNS
    lines = [";".join(c.name for c in columns)]
    for step in data.steps:
        lines += rows(step, columns, _goniometer_number, ";", ",")
    write_text(path, lines, newline, encoding)
    return dict(encoding=encoding, delimiter=";", decimal=",", newline=newline)


_WRITERS = {
    "trios_lims": trios.write_lims,
    "trios_text": trios.write_text_export,
    "trios_csv": trios.write_csv,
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
    check_newline(options.get("newline", "\n"))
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
