"""Excel workbooks: TRIOS .xls exports, NETZSCH-Gabo Eplexor DMA tables, and generic sheets.

* **TRIOS** (FORMATS.md §1.3): a ``Details`` sheet of key/value rows and one sheet per procedure
  step. Row 1 is the step title (more reliable than the sheet name, which Excel truncates and
  strips of ``/``), row 2 the names, row 3 the units, data from row 4. The same name can appear
  twice (``Weight`` in mg and in %), told apart by the unit.
* **Eplexor** (FORMATS.md §4.2): sheet ``Exported Data`` with names in row 1 and units in row 2;
  temperature sets are stacked with no marker, and a new set starts where the frequency drops.
* Anything else: the first sheet is read like a delimited table (header row with units in the
  names, optional unit row), which is how goniometer exports are usually saved.

Row numbers in messages are Excel row numbers; the sheet is named in the path.
"""

from __future__ import annotations

import hashlib
import itertools
from pathlib import Path

import numpy as np

from plgafit.errors import LoaderError
from plgafit.io._cells import ArrayBlock
from plgafit.io._workbook import Workbook, read_workbook
from plgafit.io.columns import find_column
from plgafit.io.detect import geometry_from
from plgafit.io.parsed import ParsedFile, RawStep
from plgafit.io.table import _check_duplicates, _is_unit_row, split_name_unit
from plgafit.types import KINDS


def _rows(book: Workbook, sheet: str) -> list[list]:
    return book.rows(sheet)


def read(path: Path, raw: bytes, format: str | None = None) -> ParsedFile:
    """Open a workbook (within the budgets of :mod:`plgafit.io._workbook`) and dispatch on its
    sheets."""
    book = read_workbook(path, raw)
    sheets = book.sheet_names
    pf = ParsedFile(text=None, path=str(path), sha256=hashlib.sha256(raw).hexdigest(),
                    size=len(raw), format="table", encoding="excel", steps=[])
    if format == "eplexor" or (format is None and "Exported Data" in sheets):
        _eplexor(pf, book, sheets)
    elif format == "trios_excel" or (format is None and "Details" in sheets):
        _trios(pf, book, sheets)
    else:
        _generic(pf, book, sheets[0])
    return pf


def _column_block(where: str, names, rows_data, first_row: int, header_row: int) -> ArrayBlock:
    width = len(names)
    cells = [[r[i] if i < len(r) else None for r in rows_data] for i in range(width)]
    rows = np.arange(first_row, first_row + len(rows_data), dtype=np.int64)
    return ArrayBlock(where, list(names), cells, rows, header_line=header_row, first_line=first_row)


def _trim(rows: list[list]) -> list[list]:
    """Drop trailing rows that are entirely empty."""
    while rows and all(v in ("", None) for v in rows[-1]):
        rows.pop()
    return rows


def _trios(pf: ParsedFile, book, sheets: list[str]) -> None:
    pf.format = "trios_excel"
    details = {}
    for row in _rows(book, "Details"):
        if len(row) >= 2 and isinstance(row[0], str) and row[0].strip():
            details.setdefault(row[0].strip(), row[1])
    pf.instrument = str(details.get("Instrument type") or details.get("Instrument name") or "")
    pf.software = "TRIOS"
    pf.software_version = str(details.get("Trios version", "")) or None
    pf.sample = str(details.get("Sample name", "")) or None
    pf.run_date = str(details.get("Run date") or details.get("rundate") or "") or None
    pf.geometry = geometry_from(pf.instrument, str(details.get("Geometry name", "")))
    mass = details.get("Sample Mass")
    if isinstance(mass, str) and mass.strip().endswith("mg"):
        try:
            pf.initial_mass = float(mass.split()[0].replace(",", "")) * 1e-6
        except ValueError:
            pf.warnings.append(f"sample mass {mass!r} not understood")
    kinds = " ".join(sheets).lower()
    if "weight" in str(details.get("Signal #3", "")).lower() or "isothermal" in kinds:
        pf.kind_hint = "tga_isothermal"
    for sheet in sheets:
        if sheet == "Details":
            continue
        rows = _trim(_rows(book, sheet))
        if len(rows) < 3:
            continue
        title = str(rows[0][0]).strip() or sheet
        names = [str(v).strip() for v in rows[1]]
        while names and not names[-1]:
            names.pop()
        time_cols = [i for i, n in enumerate(names) if n == "Time"]
        if len(time_cols) > 1:
            pf.warnings.append(f"sheet '{sheet}' holds {len(time_cols)} samples side by side; "
                               "only the first is read")
            names = names[: time_cols[1]]
        units = [str(v).strip() for v in rows[2][: len(names)]]
        where = f"{pf.path}[{sheet}]"
        block = _column_block(where, names, rows[3:], 4, 2)
        pf.steps.append(RawStep(name=title, block=block, units=units, units_line=3))


def _eplexor(pf: ParsedFile, book, sheets: list[str]) -> None:
    pf.format = "eplexor"
    pf.software = "NETZSCH-Gabo Eplexor"
    pf.kind_hint = "dma_frequency_sweep"
    pf.geometry = "tension"
    if "Data header" in sheets:
        for row in _rows(book, "Data header"):
            cells = [str(v).strip() for v in row if str(v).strip()]
            if len(cells) >= 2 and cells[0].endswith(":"):
                pf.extra[cells[0].rstrip(":")] = cells[1]
            elif cells and cells[0].startswith("Material / Remark:"):
                pf.sample = cells[0].split(":", 1)[1].strip()
    rows = _trim(_rows(book, "Exported Data"))
    if len(rows) < 3:
        raise LoaderError(f"{pf.path}[Exported Data]", "no data rows", line=3)
    names = [str(v).strip() for v in rows[0]]
    units = [str(v).strip() for v in rows[1]]
    where = f"{pf.path}[Exported Data]"
    block = _column_block(where, names, rows[2:], 3, 1)
    fi = find_column(names, "frequency")
    if fi is None:
        raise LoaderError(where, "no frequency column 'f'", line=1, expected="an Eplexor export")
    f = block.read([fi]).columns[fi]
    starts = [0, *[int(k) + 1 for k in np.flatnonzero(np.diff(f) < 0)], len(f)]
    for n, (a, b) in enumerate(itertools.pairwise(starts)):
        sub = ArrayBlock(where, names, [c[a:b] for c in block.cells], block.rows[a:b],
                         header_line=1, first_line=int(block.rows[a]))
        pf.steps.append(RawStep(name=f"set {n + 1}", block=sub, units=units, units_line=2))


def _generic(pf: ParsedFile, book, sheet: str) -> None:
    rows = _trim(_rows(book, sheet))
    where = f"{pf.path}[{sheet}]"
    start = 0
    meta: dict[str, str] = {}
    while start < len(rows) and (not any(str(v).strip() for v in rows[start])
                                 or str(rows[start][0]).startswith("#")):
        cell = str(rows[start][0]).lstrip("#").strip()
        if ":" in cell:
            key, _, value = cell.partition(":")
            meta[key.strip().lower()] = value.strip()
        start += 1
    if start >= len(rows):
        raise LoaderError(where, "no data rows: the sheet is empty", expected="a header row")
    labels = [str(v).strip() for v in rows[start]]
    while labels and not labels[-1]:
        labels.pop()
    names, units = map(list, zip(*(split_name_unit(c) for c in labels), strict=True))
    data_from = start + 1
    if data_from < len(rows) and _is_unit_row("\t".join(str(v) for v in rows[data_from]), "\t",
                                              len(names)):
        units = [str(v).strip() or units[i] for i, v in enumerate(rows[data_from][: len(names)])]
        data_from += 1
    _check_duplicates(_Where(where), names, units, start + 1)
    block = _column_block(where, names, rows[data_from:], data_from + 1, start + 1)
    kind = meta.get("kind")
    pf.kind_hint = kind if kind in KINDS else None
    pf.sample = meta.get("sample")
    pf.steps.append(RawStep(name=sheet, block=block, units=units, units_line=data_from))


class _Where:
    """Duck-typed stand-in for a TextFile in the shared duplicate-name check."""

    def __init__(self, where: str) -> None:
        self.where = where

    def error(self, message: str, **kw) -> LoaderError:
        return LoaderError(self.where, message, **kw)
