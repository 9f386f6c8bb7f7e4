"""The small CSVs a user writes: a temperature history (``plgafit heal --history``), and the
columns of observed healing times and pore populations (:func:`read_columns`).

A history has two columns, ``time`` and ``temperature``, each with its unit in the header (``time
[min]``, ``temperature [°C]``), one row per breakpoint of the piecewise-linear T(t); ``#`` lines and
blank lines are skipped. The encoding is read as for every text export (:mod:`plgafit.io._text`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from plgafit.io._text import SMALL_CAP, read_text_file
from plgafit.io.table import split_name_unit
from plgafit.units import parse_unit

__all__ = ["read_columns", "read_history"]

_EXPECTED_HEADER = "time [s],temperature [°C]"


def read_history(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a temperature-history CSV.

    Parameters
    ----------
    path
        The CSV file.

    Returns
    -------
    times, temperatures : ndarray
        The breakpoints in s and K.

    Raises
    ------
    LoaderError
        For an unreadable file, a header that is not two columns with time and temperature
        units, or a row that is not two finite numbers; the error names the line.
    """
    cols = read_columns(path, {"time": "time", "temperature": "temperature"},
                        required=("time", "temperature"), expected=_EXPECTED_HEADER,
                        what="a history")
    return cols["time"], cols["temperature"]


_WORDS = {1: "one", 2: "two", 3: "three", 4: "four"}


def read_columns(path: str | Path, spec: dict[str, str | None], *, required: tuple[str, ...],
                 expected: str, what: str) -> dict[str, np.ndarray]:
    """A small CSV of named columns, each name with its unit in the header (``time [min]``).

    Parameters
    ----------
    path
        The CSV file (any encoding :mod:`plgafit.io._text` reads; ``#`` and blank lines are
        skipped).
    spec
        Column name (case-insensitive) → the quantity of its unit (``"time"``,
        ``"temperature"``), or None for a dimensionless column without a unit.
    required
        The names that must be present; the others of ``spec`` may be.
    expected
        The header to show in an error.
    what
        What the file is, for messages ("a history").

    Returns
    -------
    dict
        Name → SI values, one per data row, for each column present.

    Raises
    ------
    LoaderError
        For an unreadable file, an unknown, repeated or missing column, a unit that is not one
        of its quantity, or a row that is not one finite number per column; the error names the
        line.
    """
    text = read_text_file(path, eager=True, cap=SMALL_CAP)
    rows = [(n, line) for n, _, line in text.iter_lines()
            if line.strip() and not line.lstrip().startswith("#")]
    if len(rows) < 2:
        raise text.error("no data rows", expected="a header and at least one row")
    head_line, head = rows[0]
    header = [split_name_unit(c.strip()) for c in head.split(",")]
    names = [name.strip().lower() for name, _ in header]
    unknown = [n for n in names if n not in spec]
    repeated = [n for i, n in enumerate(names) if n in names[:i]]
    missing = [n for n in required if n not in names]
    if unknown or repeated or missing:
        optional = [n for n in spec if n not in required]
        cells = [c.strip() for c in head.split(",")]
        problem = (f"unknown column {cells[names.index(unknown[0])]!r}" if unknown else
                   f"the column {repeated[0]!r} appears more than once" if repeated else
                   f"no column {missing[0]!r}")
        rule = (f"{what} has {_WORDS.get(len(required), len(required))} columns: "
                f"{', '.join(required)}, each once"
                + (f" (and optionally {', '.join(optional)})" if optional else "")
                if required else
                f"{what} takes the columns {', '.join(optional)}, each at most once")
        raise text.error(f"{problem}: {rule}", line=head_line, found=head, expected=expected)
    units = []
    for (_, unit), key in zip(header, names, strict=True):
        if spec[key] is None:
            units.append(None)
            continue
        try:
            units.append(parse_unit(unit, spec[key]))
        except ValueError as exc:
            raise text.error(str(exc), line=head_line, found=head) from None
    values = np.empty((len(rows) - 1, len(names)))
    for i, (n, line) in enumerate(rows[1:]):
        cells = line.split(",")
        try:
            row = [float(c) for c in cells]
        except ValueError:
            row = []
        if len(row) != len(names) or not all(math.isfinite(v) for v in row):
            raise text.error(f"not {_WORDS.get(len(names), len(names))} finite numbers",
                             line=n, found=line,
                             expected=",".join(names))
        values[i] = row
    return {key: values[:, j] if u is None else u.to_si(values[:, j])
            for j, (key, u) in enumerate(zip(names, units, strict=True))}
