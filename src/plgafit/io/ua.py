"""TA Instruments Universal Analysis 2000 text export, Q-series TGA/DMA (FORMATS.md §3).

A ``key<TAB>value`` header (``Instrument``, ``Module``, ``Sample``, ``Size<TAB>20.8210<TAB>mg``),
column names only as ``SigN<TAB>Name (unit)`` lines, ``OrgMethod`` lines with the programmed
segments, then ``StartOfData`` and TAB-separated numbers. Rows whose first field is negative are
marker rows, not samples: they are dropped and reported, and their positions are kept as possible
segment boundaries. Newer files are UTF-16 LE with BOM, older ones 8-bit (``øC``).
"""

from __future__ import annotations

import re

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.io._blocks import Block
from plgafit.io._text import TextFile
from plgafit.io.detect import geometry_from
from plgafit.io.parsed import ParsedFile, RawStep
from plgafit.units import parse_unit

NAME = "ta_universal"
_SIG = re.compile(r"^Sig(\d+)$")
_SETPOINT = re.compile(r"(?:to|at)\s+(-?\d+(?:\.\d+)?)\s*\S?C\b")


def sniff(text: TextFile) -> bool:
    """A UA export: ``StartOfData`` after a header with ``Nsig`` and ``Sig1`` lines."""
    head = text.data[: 1 << 16]
    return b"StartOfData" in head and b"\nSig1\t" in head


def split_name_unit(label: str) -> tuple[str, str]:
    """``'Temperature (°C)'`` → ``('Temperature', '°C')``; no parentheses → ``(label, '')``.

    The unit is the closing parenthesis group, which may hold one nested pair
    (``Flow (mL/(min))``). The group is found by one backward scan, so a label of megabytes
    costs a pass over it.
    """
    s = label.strip()
    if not s.endswith(")"):
        return s, ""
    depth = 0
    for i in range(len(s) - 1, -1, -1):
        depth += {")": 1, "(": -1}.get(s[i], 0)
        if depth == 0:
            break
        if depth > 2:
            return s, ""
    inner = s[i + 1 : -1]
    if depth or inner.count("(") > 1:
        return s, ""
    return s[:i].strip(), inner.strip()


def read(text: TextFile) -> ParsedFile:
    """Parse the header, locate the numeric block and the marker rows."""
    header: dict[str, str] = {}
    sigs: dict[int, tuple[int, str]] = {}
    methods: list[str] = []
    data_start = None
    size = None
    for lineno, offset, line in text.iter_lines():
        if line.strip() == "StartOfData":
            data_start = (offset + len(line.encode()) + 1, lineno + 1)
            break
        key, _, value = line.partition("\t")
        m = _SIG.match(key)
        if m:
            sigs[int(m.group(1))] = (lineno, value.strip())
        elif key == "OrgMethod":
            methods.append(value.strip())
        elif key == "Size":
            size = value.split("\t")
        else:
            header.setdefault(key.strip(), value.strip())
    if data_start is None:
        raise text.error("no 'StartOfData' line", expected="a UA signal export")
    if not sigs:
        raise text.error("no 'SigN' lines naming the columns", expected="Sig1<TAB>Time (min)")
    order = sorted(sigs)
    names, units = [], []
    for i in order:
        name, unit = split_name_unit(sigs[i][1])
        names.append(name)
        units.append(unit)
    start, first_line = data_start
    text_data = text.data
    if text_data[start - 1 : start + 1] == b"\r\n":
        start += 1
    pf = ParsedFile(
        text=text, path=str(text.path), sha256=text.digest, size=text.size, format=NAME,
        encoding=text.encoding, steps=[], instrument=header.get("Instrument"),
        software="TA Universal Analysis", software_version=header.get("Version"),
        sample=header.get("Sample"), run_date=header.get("Date"),
        geometry=geometry_from(header.get("Instrument")) if header.get("Module") == "DMA" else None,
        kind_hint="tga_isothermal" if header.get("Module", "").upper().startswith("TGA") else None,
        extra={f"OrgMethod {i + 1}": m for i, m in enumerate(methods)},
    )
    pf.setpoints = [
        float(m.group(1)) + ZERO_CELSIUS
        for m in (_SETPOINT.search(method) for method in methods) if m
    ]
    if size and len(size) >= 2:
        try:
            pf.initial_mass = float(parse_unit(size[1], "mass").to_si(float(size[0])))
        except ValueError:
            pf.warnings.append(f"sample size {'/'.join(size)!r} not understood")
    block = Block(text, start, len(text_data), first_line, names, "\t",
                  header_line=sigs[order[0]][0], decimal=".")
    step = RawStep(name=header.get("Method") or "run", block=block, units=units,
                   units_line=sigs[order[0]][0])
    pf.steps.append(step)
    _drop_markers(pf, step)
    return pf


def _drop_markers(pf: ParsedFile, step: RawStep) -> None:
    """Mark the marker rows as dropped and keep their positions as segment boundaries."""
    parsed = step.block.read([0])
    marker = parsed.columns[0] < 0
    if not marker.any():
        return
    kept_before = np.cumsum(~marker) - (~marker)
    inner = [int(k) for k in kept_before[marker] if 0 < k < int((~marker).sum())]
    pf.segment_hints = sorted(set(inner))
    step.block.drop_lines = {
        int(ln): "UA marker row (negative time)" for ln in parsed.lines[marker]
    }
