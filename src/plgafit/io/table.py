"""Delimited tables: the plgafit tidy CSV and any goniometer or hand-made table.

The **plgafit tidy CSV** (format ``plgafit_tidy``) is what users write by hand::

    # plgafit tidy csv v1
    # kind: stress_relaxation
    # sample: PLGA film 3
    step,time [s],stress [MPa],strain [%],modulus [MPa],temperature [°C]
    Stress relaxation (40.0 °C),0.00,0.0,0.0,,40.02

* Optional ``# key: value`` comment lines first (``kind``, ``sample``, ``instrument``,
  ``nominal strain``, ``initial mass``); any other comment is kept as metadata.
* One header row. Every column carries its unit, as ``name [unit]`` or ``name (unit)``;
  dimensionless columns may omit it (``tan delta``). A second header row of bare units is also
  accepted (BAD_INPUTS.md F9).
* An optional ``step`` (or ``set``) column splits the table into steps; a step label may carry
  its nominal temperature in parentheses, ``Frequency sweep (25.0 °C)``.
* Delimiter ``,``, ``;``, TAB or blanks, detected from the header; decimal point, or decimal comma
  with ``;`` or TAB (detected, and checked for consistency on every row).

Without the ``# plgafit tidy csv`` line the same reader serves as the generic column-mapping reader
(format ``table``), used for contact-angle exports: it recognises the usual aliases (``Theta(L)``,
``CA right``, ``Mean``, ``Sample``, ``Spot``, ``Liquid``), and ``column_map=`` names anything else.
"""

from __future__ import annotations

import re

from plgafit.io._blocks import Block
from plgafit.io._text import TextFile, offset_after_lines
from plgafit.io.columns import find_column
from plgafit.io.parsed import ParsedFile, RawStep
from plgafit.types import KINDS
from plgafit.units import normalize

NAMES = ("plgafit_tidy", "table")
_META_KEY = re.compile(r"[A-Za-z][\w .]*")
_UNITISH = re.compile(r"^[\s\[(]*[-%°µA-Za-z/².^0-9]*[\])\s]*$")


def sniff(text: TextFile) -> bool:
    """The tidy CSV marker; the generic table is the fallback, so it has no sniffer."""
    return text.data[:4096].lstrip().startswith(b"# plgafit tidy csv")


def split_name_unit(label: str) -> tuple[str, str]:
    """``'time [s]'`` → ``('time', 's')``; ``'Temperature (°C)'`` → ``('Temperature', '°C')``.

    A parenthesis that holds no unit, as in ``Theta(L)`` or ``tan(delta)``, stays in the name.
    """
    s = label.strip()
    # The unit is the last bracket group, at the very end, with no bracket inside. Found by
    # searching back for the last opening bracket: linear in the label, however long.
    i = max(s.rfind("[", 0, len(s) - 1), s.rfind("(", 0, len(s) - 1))
    if s.endswith(("]", ")")) and i >= 0:
        name, unit = s[:i].strip(), s[i + 1 : -1]
        if "]" not in unit and ")" not in unit:
            unit = unit.strip()
            if s.endswith("]") or _looks_like_unit(unit):
                return name, unit
    return s, ""


def _looks_like_unit(text: str) -> bool:
    s = normalize(text)
    if s.upper() in {"L", "R", "M", "DELTA"} or s.lower() in {"delta", "left", "right", "mean"}:
        return False
    from plgafit.units import _TABLE

    return any(s in table for table in _TABLE.values()) or s == "°C"


def _delimiter(header: str) -> str | None:
    counts = {d: header.count(d) for d in ("\t", ";", ",")}
    best = max(counts, key=counts.get)
    return best if counts[best] else None


def read(text: TextFile) -> ParsedFile:
    """Read a tidy or generic table: comments, header (and unit row), data, optional steps."""
    meta: dict[str, str] = {}
    tidy = sniff(text)
    header = None
    for lineno, offset, line in text.iter_lines():
        if not line.strip():
            continue
        if line.lstrip().startswith("#"):
            key, colon, value = line.strip()[1:].partition(":")
            key = key.strip()
            if colon and _META_KEY.fullmatch(key):
                meta[key.lower()] = value.strip()
            continue
        header = (lineno, offset, line)
        break
    if header is None:
        raise text.error("no data rows: the file has no header row", expected="a header row")
    lineno, offset, line = header
    delim = _delimiter(line)
    # Blank-delimited tables: names may hold single spaces ("time [s]"), so columns are
    # separated by runs of two or more blanks in the header (and by any blanks in the data).
    cells = line.split(delim) if delim else re.split(r"\s{2,}|\t", line.strip())
    labels = [c.strip().strip('"') for c in cells]
    while labels and not labels[-1]:
        labels.pop()
    pairs = [split_name_unit(c) for c in labels]
    names = [p[0] for p in pairs]
    units: list[str | None] = [p[1] for p in pairs]
    start = text.data.find(b"\n", offset) + 1 or len(text.data)
    first = lineno + 1
    units_line = lineno
    # A second header row of bare units (F9).
    nxt = next(text.iter_lines(start), None)
    if nxt is not None and _is_unit_row(nxt[2], delim, len(names)):
        cells = [c.strip() for c in (nxt[2].split(delim) if delim else nxt[2].split())]
        units = [u or (units[i] if i < len(units) else "")
                 for i, u in enumerate(cells[: len(names)])]
        units_line = nxt[0]
        start = text.data.find(b"\n", nxt[1]) + 1 or len(text.data)
        first = nxt[0] + 1
    # after the unit row: two names are one column only if their units agree too
    _check_duplicates(text, names, units, lineno)
    kind = meta.get("kind")
    if kind is not None and kind not in KINDS:
        raise text.error(f"unknown kind {kind!r} in the '# kind:' line",
                         expected="one of " + ", ".join(KINDS))
    pf = ParsedFile(
        text=text, path=str(text.path), sha256=text.digest, size=text.size,
        format=NAMES[0] if tidy else NAMES[1], encoding=text.encoding, steps=[], kind_hint=kind,
        instrument=meta.get("instrument"), software=meta.get("software"),
        software_version=meta.get("software version"), sample=meta.get("sample"),
        geometry=meta.get("geometry"), run_date=meta.get("date"),
        extra={k: v for k, v in meta.items() if k not in ("kind",)},
    )
    for key, attr, scale in (("nominal strain", "nominal_strain", 1.0),
                             ("initial mass", "initial_mass", 1.0)):
        if key in meta:
            from plgafit.units import parse_unit

            value, _, unit = meta[key].partition(" ")
            dim = "fraction" if attr == "nominal_strain" else "mass"
            try:
                setattr(pf, attr, float(parse_unit(unit or "1", dim).to_si(float(value))) * scale)
            except ValueError as exc:
                raise text.error(f"'# {key}:' line: {exc}", found=meta[key]) from None
    block = Block(text, start, len(text.data), first, names, delim, header_line=lineno)
    first_row = next(text.iter_lines(start), None)
    if delim and first_row is not None:
        fields = first_row[2].split(delim)
        block.trailing_field = len(fields) == len(names) + 1 and not fields[-1].strip()
    step_col = find_column(names, "step")
    if step_col is None:
        pf.steps.append(RawStep(name=meta.get("step", text.path.stem), block=block, units=units,
                                units_line=units_line))
    else:
        _split_steps(pf, block, step_col, units, units_line)
    return pf


def _check_duplicates(text: TextFile, names, units, lineno) -> None:
    """Refuse two columns of one name and unit; case is ignored, except in one-letter names
    (t is time and T temperature, as the aliases read them)."""
    seen: dict[tuple[str, str], int] = {}
    folded = (n if len(n) == 1 else n.lower() for n in names)
    for i, key in enumerate(zip(folded, (u or "" for u in units), strict=True)):
        if key in seen:
            raise text.error(
                f"duplicate column name '{names[i]}' (also column #{seen[key] + 1})",
                line=lineno, column=names[i], column_index=i + 1,
                expected="unique column names (or the same name with different units)",
            )
        seen[key] = i


def _is_unit_row(line: str, delim: str | None, n: int) -> bool:
    """A row of bare units, one cell per name (a trailing empty cell allowed), none numeric."""
    cells = [c.strip() for c in (line.split(delim) if delim else line.split())]
    if len(cells) == n + 1 and not cells[-1]:
        cells.pop()
    if len(cells) != n or not any(cells):
        return False
    numeric = 0
    for c in cells:
        try:
            float(c.replace(",", "."))
            numeric += 1
        except ValueError:
            pass
    return numeric == 0 and all(_UNITISH.match(c) for c in cells)


def _split_steps(pf: ParsedFile, block: Block, col: int, units, units_line: int) -> None:
    """One RawStep per run of equal labels in the step column (rows stay in file order)."""
    runs, rows = block.label_runs(col)
    if not runs:  # a header without rows: the step's read names the line
        pf.steps.append(RawStep(name="", block=block, units=units, units_line=units_line))
        return
    lines = block._line_numbers(rows)
    bounds = [int(lines[row]) for _, row in runs]
    offsets = [block.start]  # offsets of the lines in bounds, found walking forward
    line = block.first_line
    for b in bounds:
        offsets.append(offset_after_lines(pf.text.data, offsets[-1], b - line))
        line = b
    offsets = [*offsets[1:], block.stop]
    seen: set[str] = set()
    for k, (name, row) in enumerate(runs):
        if name in seen:
            raise pf.text.error(f"step '{name}' appears again after other steps",
                                line=int(lines[row]), column=block.names[col],
                                expected="the rows of each step together")
        seen.add(name)
        sub = Block(pf.text, offsets[k], offsets[k + 1], bounds[k], block.names,
                    block.delimiter, header_line=block.header_line)
        pf.steps.append(RawStep(name=name, block=sub, units=units, units_line=units_line))
