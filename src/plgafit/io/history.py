"""A temperature history as a CSV: the process a film goes through, for ``plgafit heal --history``.

Two columns, ``time`` and ``temperature``, each with its unit in the header (``time [min]``,
``temperature [°C]``), one row per breakpoint of the piecewise-linear T(t); ``#`` lines and
blank lines are skipped. The encoding is read as for every text export (:mod:`plgafit.io._text`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from plgafit.io._text import read_text_file
from plgafit.io.table import split_name_unit
from plgafit.units import parse_unit

__all__ = ["read_history"]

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
    text = read_text_file(path, eager=True)
    rows = [(n, line) for n, _, line in text.iter_lines()
            if line.strip() and not line.lstrip().startswith("#")]
    if len(rows) < 2:
        raise text.error("no data rows", expected="a header and at least one row")
    head_line, head = rows[0]
    header = [split_name_unit(c.strip()) for c in head.split(",")]
    if len(header) != 2:
        raise text.error("a history has two columns", line=head_line, found=head,
                         expected=_EXPECTED_HEADER)
    try:
        time_unit = parse_unit(header[0][1], "time")
        temperature_unit = parse_unit(header[1][1], "temperature")
    except ValueError as exc:
        raise text.error(str(exc), line=head_line, found=head) from None
    values = np.empty((len(rows) - 1, 2))
    for i, (n, line) in enumerate(rows[1:]):
        cells = line.split(",")
        try:
            pair = [float(c) for c in cells]
        except ValueError:
            pair = []
        if len(pair) != 2 or not all(math.isfinite(v) for v in pair):
            raise text.error("not two finite numbers", line=n, found=line,
                             expected="time,temperature")
        values[i] = pair
    return time_unit.to_si(values[:, 0]), temperature_unit.to_si(values[:, 1])
