"""NETZSCH Proteus ASCII export, TGA/STA (FORMATS.md §4.1).

``#KEY:value`` header lines that declare the layout (``#DECIMAL:POINT|COMMA``,
``#SEPARATOR:SEMICOLON|TAB``), then a ``##`` column line of ``name/unit`` pairs (units may hold
``/`` inside parentheses: ``Gas Flow(purge2)/(ml/min)``), then right-aligned numbers. TG mass is
relative, in %; the absolute mass is ``#SAMPLE MASS /mg``. ``DATA ALL`` exports add a ``Segment``
column, whose changes are kept as segment boundaries.
"""

from __future__ import annotations

import numpy as np

from plgafit.io._blocks import Block
from plgafit.io._text import TextFile
from plgafit.io.parsed import ParsedFile, RawStep

NAME = "netzsch"
_SEPARATORS = {"SEMICOLON": ";", "TAB": "\t", "COMMA": ",", "SPACE": None}


def sniff(text: TextFile) -> bool:
    """A Proteus export starts with ``#`` header lines that include ``#FORMAT:NETZSCH``."""
    head = text.data[:4096]
    return head.startswith(b"#") and (b"#FORMAT:NETZSCH" in head or b"#EXPORTTYPE:" in head)


def split_name_unit(label: str) -> tuple[str, str]:
    """``'Temp./°C'`` → ``('Temp.', '°C')``; ``'Flow(purge2)/(ml/min)'`` keeps the unit whole."""
    depth = 0
    for i, ch in enumerate(label):
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        elif ch == "/" and depth == 0:
            return label[:i].strip(), label[i + 1 :].strip()
    return label.strip(), ""


def read(text: TextFile) -> ParsedFile:
    """Parse the ``#`` header and the ``##`` column line; the data follow to the end."""
    header: dict[str, str] = {}
    columns_line = None
    for lineno, offset, line in text.iter_lines():
        if line.startswith("##"):
            columns_line = (lineno, offset, line[2:])
            break
        if line.startswith("#"):
            key, _, value = line[1:].partition(":")
            header.setdefault(key.strip().upper(), value.strip())
        elif line.strip():
            raise text.error("header line without '#'", line=lineno, found=line[:60],
                             expected="'#KEY:value' lines, then a '##name/unit;...' column line")
    if columns_line is None:
        raise text.error("no '##' column line", expected="'##Temp./°C;Time/min;Mass/%'")
    lineno, offset, line = columns_line
    sep_key = header.get("SEPARATOR", "SEMICOLON").upper().replace("\t", "").strip()
    delim = _SEPARATORS.get(sep_key, ";")
    if sep_key not in _SEPARATORS:
        delim = "\t" if "\t" in line else ";"
    decimal = "," if header.get("DECIMAL", "POINT").upper() == "COMMA" else "."
    labels = line.split(delim) if delim else line.split()
    names, units = zip(*(split_name_unit(lab) for lab in labels), strict=True)
    start = text.data.find(b"\n", offset) + 1
    block = Block(text, start, len(text.data), lineno + 1, list(names), delim,
                  header_line=lineno, decimal=decimal)
    mtype = header.get("MTYPE", "").upper()
    pf = ParsedFile(
        text=text, path=str(text.path), sha256=text.digest, size=text.size, format=NAME,
        encoding=text.encoding, steps=[], instrument=header.get("INSTRUMENT"),
        software="NETZSCH Proteus", software_version=header.get("FORMAT"),
        sample=header.get("SAMPLE") or header.get("IDENTITY"), run_date=header.get("DATE/TIME"),
        kind_hint="tga_isothermal" if mtype in ("TG", "TGA", "STA") else None,
        extra={k: v for k, v in header.items() if k.startswith(("SEG", "RANGE", "EXPORTTYPE"))},
    )
    mass = header.get("SAMPLE MASS /MG")
    if mass:
        try:
            pf.initial_mass = float(mass.replace(",", ".")) * 1e-6
        except ValueError:
            pf.warnings.append(f"sample mass {mass!r} not understood")
    step = RawStep(name=header.get("IDENTITY") or "run", block=block, units=list(units),
                   units_line=lineno)
    pf.steps.append(step)
    seg = [i for i, n in enumerate(names) if n.strip().lower() == "segment"]
    if seg:
        s = block.read(seg).columns[seg[0]]
        pf.segment_hints = [int(k) + 1 for k in np.flatnonzero(np.diff(s) != 0)]
    return pf
