"""TA Instruments TRIOS plain-text (TAB) and CSV exports (FORMATS.md §1.2).

Layout: un-sectioned ``key<TAB>value`` lines (``Filename``, ``Instrument name``, ``Procedure name``
with continuation lines whose key is empty, ``proceduresegments``), bracketed sections such as
``[File Parameters]`` (keys can repeat), optional ``[Analysis]`` result blocks, then data blocks::

    [step]
    Stress relaxation - 7
    Torque<TAB>Displacement<TAB>Step time ...
    µN.m<TAB>rad<TAB>s ...
    1533.98<TAB>-0.000685<TAB>0 ...

separated by blank lines. The CSV variant uses commas throughout.
"""

from __future__ import annotations

import itertools
import re

from plgafit.io._blocks import Block
from plgafit.io._text import TextFile, bracket_lines
from plgafit.io.detect import geometry_from
from plgafit.io.parsed import ParsedFile, RawStep

NAMES = ("trios_text", "trios_csv")
_STEP = re.compile(rb"^\[step\]\r?$", re.M | re.I)


def sniff(text: TextFile) -> bool:
    """A TRIOS text/CSV export: a top key-value block and at least one ``[step]`` line."""
    head = text.data[:4096]
    if head.startswith(b"[Version]"):
        return False
    top = head.split(b"\n", 1)[0]
    return bool(re.match(rb"^(Filename|Instrument name)[\t,]", top)) and bool(
        _STEP.search(text.data)
    )


def read(text: TextFile) -> ParsedFile:
    """Split a TRIOS text or CSV export into steps; read the header key-values."""
    first = text.data[: text.data.find(b"\n", 0, 1 << 16)]
    delim = "\t" if b"\t" in first else ","
    starts = bracket_lines(text.data, _STEP)
    header: dict[str, str] = {}
    section = ""
    for _, _, line in text.iter_lines(0, starts[0]):
        if line.startswith("[") and line.strip().endswith("]"):
            section = line.strip()[1:-1]
            continue
        key, _, value = line.partition(delim)
        if key.strip():
            header.setdefault(f"{section}: {key.strip()}" if section else key.strip(),
                              value.strip())
    instrument_type = header.get("File Parameters: Instrument type")
    pf = ParsedFile(
        text=text, path=str(text.path), sha256=text.digest, size=text.size,
        format=NAMES[0] if delim == "\t" else NAMES[1], encoding=text.encoding, steps=[],
        instrument=instrument_type or header.get("Instrument name"), software="TRIOS",
        software_version=header.get("File Parameters: Trios version"),
        sample=header.get("Sample name"),
        geometry=geometry_from(instrument_type, header.get("Geometry name"),
                               header.get("Geometry Parameters: Geometry Type")),
        run_date=header.get("File Parameters: Run date") or header.get("rundate"),
        extra={k: v for k, v in header.items() if k in ("Procedure name", "proceduresegments")},
    )
    bounds = [*starts, len(text.data)]
    for a, b in itertools.pairwise(bounds):
        pf.steps.append(_read_step(text, a, b, delim))
    return pf


def _read_step(text: TextFile, start: int, stop: int, delim: str) -> RawStep:
    it = text.iter_lines(start, stop)
    next(it)  # [step]
    rows = []
    for lineno, offset, line in it:
        rows.append((lineno, offset, line))
        if len(rows) == 3:
            break
    if len(rows) < 3:
        raise text.error("incomplete [step] block: expected a step name, a names row and a units "
                         "row", line=text.line_number(start))
    (_, _, name), (names_line, _, names), (units_line, units_off, units) = rows
    names_list = [n.strip() for n in names.split(delim)]
    units_list = [u.strip() for u in units.split(delim)]
    while names_list and not names_list[-1] and len(names_list) > len(units_list) - 1:
        names_list.pop()
    units_list += [""] * (len(names_list) - len(units_list))
    data_start = text.data.find(b"\n", units_off) + 1 or stop
    block = Block(text, data_start, stop, units_line + 1, names_list, delim,
                  header_line=names_line, decimal=".")
    return RawStep(name=name.strip(), block=block, units=units_list[: len(names_list)],
                   units_line=units_line)

