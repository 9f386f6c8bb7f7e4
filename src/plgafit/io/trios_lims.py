"""TA Instruments TRIOS "Export to LIMS" text (FORMATS.md §1.1).

Layout: ``[Version]`` and ``TA Instruments LIMS export format version``, bracketed metadata
sections of ``key<TAB>value`` lines, then one ``[Step]`` block per result step::

    [Step]
    Step name<TAB>Frequency sweep (150.0 °C)
    Number of points<TAB>17
    Variables<TAB>Run time<TAB>Temperature<TAB>...
    Units<TAB>s<TAB>°C<TAB>...
    Data point<TAB>552.17<TAB>149.98<TAB>...

Every data row starts with the label cell ``Data point``; units are per block.
"""

from __future__ import annotations

import itertools
import re

from plgafit.io._blocks import Block
from plgafit.io._text import TextFile, bracket_lines
from plgafit.io.detect import geometry_from
from plgafit.io.parsed import ParsedFile, RawStep

NAME = "trios_lims"
_STEP = re.compile(rb"^\[Step\]\r?$", re.M)


def sniff(text: TextFile) -> bool:
    """True for a file whose second line is the LIMS format fingerprint."""
    head = text.data[:400]
    return head.startswith(b"[Version]") and b"LIMS export format" in head


def read(text: TextFile) -> ParsedFile:
    """Split a LIMS export into its steps and header sections."""
    starts = bracket_lines(text.data, _STEP)
    header_end = starts[0] if starts else len(text.data)
    sections: dict[str, dict[str, str]] = {}
    section = ""
    for _, _, line in text.iter_lines(0, header_end):
        if line.startswith("[") and line.rstrip().endswith("]"):
            section = line.strip()[1:-1]
            sections.setdefault(section, {})
        elif "\t" in line:
            key, _, value = line.partition("\t")
            sections.setdefault(section, {}).setdefault(key.strip(), value.strip())
    files = sections.get("Parameters: File Parameters", {})
    geometry_name = sections.get("Geometry: Standard", {}).get("Name")
    pf = ParsedFile(
        text=text, path=str(text.path), sha256=text.digest, size=text.size, format=NAME,
        encoding=text.encoding, steps=[],
        instrument=files.get("Instrument type") or sections.get("Header", {}).get(
            "Instrument name"),
        software="TRIOS", software_version=files.get("Trios version"),
        sample=sections.get("Sample", {}).get("Name"),
        geometry=geometry_from(files.get("Instrument type"), geometry_name),
        run_date=files.get("Run date") or sections.get("Header", {}).get("Run date"),
        extra={f"Procedure: {k}": v for k, v in sections.get("Procedure", {}).items()},
    )
    bounds = [*starts, len(text.data)]
    for a, b in itertools.pairwise(bounds):
        pf.steps.append(_read_step(text, a, b))
    return pf


def _read_step(text: TextFile, start: int, stop: int) -> RawStep:
    name, names, units, units_line, names_line, data_start = "", None, None, None, None, None
    for lineno, offset, line in text.iter_lines(start, stop):
        key, _, rest = line.partition("\t")
        if key == "Step name":
            name = rest.strip()
        elif key == "Variables":
            names = rest.split("\t")
            names_line = lineno
        elif key == "Units":
            units = rest.split("\t")
            units_line = lineno
        elif key == "Data point" or (
            names is not None and units is not None and key != "Number of points"
        ):
            data_start = offset
            first_line = lineno
            break
    if names is None:
        raise text.error(f"step '{name}' has no 'Variables' line", line=text.line_number(start),
                         expected="Variables<TAB>name<TAB>...")
    if units is None:
        raise text.error(f"step '{name}' has no 'Units' line", line=names_line,
                         expected="Units<TAB>unit<TAB>... after the Variables line")
    units += [""] * (len(names) - len(units))
    if data_start is None:
        data_start, first_line = stop, (units_line or names_line) + 1
    block = Block(text, data_start, stop, first_line, names, "\t", header_line=names_line,
                  skip_first_field=True, decimal=".")
    return RawStep(name=name or f"step at line {names_line}", block=block, units=units,
                   units_line=units_line)
