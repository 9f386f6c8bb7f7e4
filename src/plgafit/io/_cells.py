"""A data cell's grammar and the blocks of cells a loader parses.

The tokens that mean "no value" (BAD_INPUTS.md F6), the strict patterns of a decimal number
with either mark, the :class:`ParsedBlock` every block reader returns, and the
:class:`ArrayBlock` of cells that are already Python values (Excel sheets, TRIOS JSON rows;
F11). Text blocks, parsed by pandas' C reader with exact error locations, are
:mod:`plgafit.io._blocks`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from plgafit.errors import LoaderError

__all__ = ["BLANKS", "FLOAT_COMMA", "FLOAT_POINT", "INF", "MISSING", "MISSING_TOKENS",
           "THOUSANDS_DOT", "ArrayBlock", "ParsedBlock", "sniff_decimal"]

#: Tokens that mean "no value" in instrument exports. They are errors unless nan_policy="omit".
MISSING_TOKENS = (
    "", "nan", "NaN", "NAN", "NA", "n/a", "N/A", "#N/A", "-", "--", "---", "null", "NULL",
    "None", "-1.#IND", "1.#IND", "-1.#QNAN", "1.#QNAN", "-nan", "OVER", "UNDER", "Overflow",
)
MISSING = frozenset(MISSING_TOKENS)
# ASCII only: a parser reads "0-9" and " \t", so a Unicode digit (٧) or a no-break space in a
# cell must fail these patterns too, and be named at its own line and column. Possessive
# quantifiers (++, *+, ?+): a cell of a million digits and a letter fails in one pass, where
# "\d+\.?\d*" would try every split of the digits (17 s for 20,000 of them).
FLOAT_POINT = re.compile(r"^\s*+[+-]?(?:\d++(?:\.\d*+)?|\.\d++)(?:[eE][+-]?\d++)?+\s*+$",
                          re.ASCII)
FLOAT_COMMA = re.compile(r"^\s*+[+-]?(?:\d++(?:,\d*+)?|,\d++)(?:[eE][+-]?\d++)?+\s*+$",
                          re.ASCII)

THOUSANDS_DOT = re.compile(r"^\s*[+-]?\d{1,3}(?:\.\d{3})+(?:,\d*)?(?:[eE][+-]?\d+)?\s*$",
                            re.ASCII)
INF = re.compile(r"^\s*[+-]?(?:inf|infinity)\s*$", re.IGNORECASE | re.ASCII)
_COMMA_NUMBER = re.compile(rb"(?:^|[;\t ])[+-]?\d+,\d+(?:[eE][+-]?\d+)?(?=$|[;\t ])", re.M)
_POINT_NUMBER = re.compile(rb"(?:^|[;\t ,])[+-]?\d*\.\d+(?:[eE][+-]?\d+)?(?=$|[;\t ,])", re.M)
#: What str.strip() may remove from a cell before it is judged: ASCII blanks only.
BLANKS = " \t\r\n\f\v"


def sniff_decimal(sample: bytes, delimiter: str | None) -> tuple[str, str | None]:
    """Guess the decimal mark (and a thousands separator) from a sample of data lines.

    A comma can be a decimal mark only when it is not the delimiter. The mark used by most
    numbers wins; ``'.'`` is taken as a thousands separator when some dotted numbers are grouped
    in threes (``1.234,5``). A sample that mixes marks is left for the strict parse, which names
    the first inconsistent line.
    """
    if delimiter == ",":
        return ".", None
    commas = len(_COMMA_NUMBER.findall(sample))
    if not commas:
        return ".", None
    points = len(_POINT_NUMBER.findall(sample))
    sep = rb"[;\t\n ]+" if delimiter is None else re.escape(delimiter.encode()) + rb"|\n"
    dotted = [t.decode("utf-8", "replace") for t in re.split(sep, sample) if b"." in t]
    grouped = sum(1 for t in dotted if THOUSANDS_DOT.match(t))
    if grouped:
        return ",", "."
    if points > commas:
        return ".", None
    return ",", None


@dataclass(frozen=True)
class ParsedBlock:
    """The numeric columns of a block, the 1-based line of each row, and the rows dropped."""

    columns: dict[int, np.ndarray]
    lines: np.ndarray
    dropped: tuple[tuple[int, str], ...] = ()
    decimal: str = "."
    thousands: str | None = None
    warnings: tuple[str, ...] = ()


_COMMA_FLOAT = re.compile(r"^[+-]?\d+,\d+(?:[eE][+-]?\d+)?$", re.ASCII)


@dataclass
class ArrayBlock:
    """A table whose cells are already Python values (Excel sheets, JSON rows).

    ``where`` names the place for messages (``file.xls[Sheet]``, ``file.json#/Results/...``);
    ``rows`` are the 1-based row numbers shown in messages (Excel rows, JSON row indices).
    Cells may be numbers, numeric strings (Excel "General" cells, BAD_INPUTS.md F11), missing
    (None or empty) or anything else, which is an error.
    """

    where: str
    names: list[str]
    cells: list[list]
    rows: np.ndarray
    header_line: int | None = None
    first_line: int = 1
    delimiter: str | None = None
    drop_lines: dict[int, str] = field(default_factory=dict)
    text: None = None

    def number_format(self) -> tuple[str, str | None]:
        return ".", None

    def _line_numbers(self, n: int, n_lines: int | None = None) -> np.ndarray:
        """1-based file line of each of the ``n`` parsed rows (blank lines are skipped)."""
        return self.rows[:n]

    def _error(self, message: str, **kw) -> LoaderError:
        return LoaderError(self.where, message, **kw)

    def read(self, indices: list[int], nan_policy: str = "raise") -> ParsedBlock:
        """Convert the columns ``indices`` to float64; same policies as :meth:`Block.read`."""
        if not len(self.rows):
            raise self._error("no data rows", line=self.first_line, expected="a data row")
        cols: dict[int, np.ndarray] = {}
        missing = np.zeros(len(self.rows), dtype=bool)
        for i in indices:
            out = np.empty(len(self.rows))
            for k, v in enumerate(self.cells[i]):
                out[k] = self._number(v, i, k, nan_policy)
            cols[i] = out
            missing |= np.isnan(out)
        lines = self.rows.copy()
        dropped = [(int(r), "missing value") for r in lines[missing]]
        marked = np.isin(lines, np.fromiter(self.drop_lines, dtype=np.int64)) if self.drop_lines \
            else np.zeros(len(lines), dtype=bool)
        dropped += [(int(r), self.drop_lines[int(r)]) for r in lines[marked]]
        keep = ~(missing | marked)
        if not keep.any():
            raise self._error("no data rows left after dropping rows with missing values",
                              line=self.first_line)
        return ParsedBlock({i: c[keep] for i, c in cols.items()}, lines[keep],
                           tuple(sorted(dropped)))

    def _number(self, v, i: int, k: int, nan_policy: str) -> float:
        if isinstance(v, bool):
            raise self._error("a boolean in a numeric column", line=int(self.rows[k]),
                              column=self.names[i], column_index=i + 1, found=v,
                              expected="a number")
        if isinstance(v, int | float):
            try:
                x = float(v)
            except OverflowError:  # an integer beyond the float range (JSON has no limit)
                x = float("inf")
            if np.isinf(x):
                raise self._error("infinite value", line=int(self.rows[k]), column=self.names[i],
                                  column_index=i + 1, found=v, expected="a finite number")
            if np.isnan(x):
                return self._missing(i, k, "NaN", nan_policy)
            return x
        s = "" if v is None else str(v).strip(BLANKS)
        if s in MISSING:
            return self._missing(i, k, s, nan_policy)
        if FLOAT_POINT.match(s) or _COMMA_FLOAT.match(s):
            x = float(s.replace(",", "."))
            if np.isinf(x):  # a numeric text beyond the float range, such as '1e309'
                raise self._error("number beyond the largest double", line=int(self.rows[k]),
                                  column=self.names[i], column_index=i + 1, found=s,
                                  expected="a finite number")
            return x
        raise self._error("not a number", line=int(self.rows[k]), column=self.names[i],
                          column_index=i + 1, found=s, expected="a number")

    def _missing(self, i: int, k: int, token: str, nan_policy: str) -> float:
        if nan_policy == "omit":
            return np.nan
        raise self._error("missing value; pass nan_policy='omit' to drop such rows",
                          line=int(self.rows[k]), column=self.names[i], column_index=i + 1,
                          found=token, expected="a number")

    def read_labels(self, indices: list[int]) -> dict[int, list[str]]:
        """Text columns as stripped strings."""
        return {i: ["" if v is None else str(v).strip() for v in self.cells[i]] for i in indices}
