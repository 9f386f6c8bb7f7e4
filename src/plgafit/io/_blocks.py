"""Numeric blocks of text: fast parsing with pandas' C reader, exact error locations when it fails.

A block is a run of delimited data lines inside a :class:`~plgafit.io._text.TextFile`. The fast
path hands the bytes to :func:`pandas.read_csv` with a fixed float64 dtype for every column that is
used, no NA guessing and no index inference, so that one bad token anywhere (row 3 or row 3 million)
fails the whole parse instead of silently changing a column's dtype. The slow path then walks the
block line by line to name the first bad line and column (BAD_INPUTS.md F4-F8, V1-V2).
"""

from __future__ import annotations

import bisect
import heapq
import io
import logging
import math
import re
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from plgafit.errors import LoaderError
from plgafit.io._cells import (
    BLANKS,
    FLOAT_COMMA,
    FLOAT_POINT,
    INF,
    MISSING,
    MISSING_TOKENS,
    THOUSANDS_DOT,
    ParsedBlock,
    sniff_decimal,
)
from plgafit.io._text import (
    TextFile,
    count_lines,
    in_background,
    newlines,
    offset_after_lines,
    release,
    windows,
)

logger = logging.getLogger(__name__)

__all__ = ["Block"]

#: Columns beyond which a block is parsed column-selectively (:meth:`Block._wide`): the widest
#: export seen, the TRIOS JSON of FORMATS.md §1.4, has 66 columns, a LIMS export about 30.
WIDE_TABLE = 256
#: A line holding only blanks, found from the newline before it: the lines pandas skips with
#: skip_blank_lines.
_BLANK_LINE = re.compile(rb"\n[ \t\r\f\v]*(?=\n|\Z)")
#: The exponent of a number below 1e-307, after its "e-" or "E-": it may underflow a double.
#: Each pattern starts with a literal, which the regular-expression engine finds by fast search
#: (0.5 s for 66 MB of exponent-dense text here, against 33 s for a pattern of whole numbers).
_TINY_EXPONENTS = tuple(re.compile(e + rb"(?:30[89]|3[1-9]\d|[4-9]\d\d|[1-9]\d{3,}|0+[1-9]\d\d)")
                        for e in (rb"e-", rb"E-"))
_NUMBER_BYTES = frozenset(b"0123456789+-")
_SMALLEST_NORMAL = float(np.finfo(float).tiny)
_NON_BLANK = re.compile(rb"[^ \t\r\n\f\v]+")


#: A block that starts further into the file than this is not read by pandas from the file
#: itself (see Block._read): a header is a few kilobytes, a step a million lines in is not one.
_PREAMBLE_BYTES = 1 << 20


class _ViewReader(io.RawIOBase):
    """A zero-copy readable stream over a slice of a bytes object."""

    def __init__(self, data: bytes, start: int, stop: int) -> None:
        self._data, self._start = data, start
        self._view = memoryview(data)[start:stop]
        self._pos = 0

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        n = min(len(buffer), len(self._view) - self._pos)
        buffer[:n] = self._view[self._pos : self._pos + n]
        release(self._data, self._start, self._start + self._pos + n)  # what pandas has read
        self._pos += n
        return n


def _exact_floats(pandas_version: str) -> dict:
    """The read_csv option that converts each number to its nearest double.

    Before pandas 3.1 the C reader's default converter ("high") is off by up to 1e-12 in about
    a fifth of 15-digit numbers (measured on pandas 2.1-3.0), and an overflow such as 1e309 is
    not read as inf; its "round_trip" converter (Python's own) is exact, at about twice the time.
    From 3.1 the default is exact and the option is deprecated.
    """
    major, minor = (int(part) for part in re.findall(r"\d+", pandas_version)[:2])
    return {} if (major, minor) >= (3, 1) else {"float_precision": "round_trip"}


class _BlankLines(Exception):
    """The strict parse failed on blank lines only."""


@dataclass
class Block:
    """Where a table's data rows are and how they are delimited.

    Parameters
    ----------
    text
        The file.
    start, stop
        Byte offsets of the first data line and of the end of the block.
    first_line
        1-based line number of the first data line.
    names
        Column names as in the header (used in error messages).
    delimiter
        Field separator, or None for runs of blanks.
    header_line
        Line that holds the names (for error messages about the field count).
    skip_first_field
        Drop a leading label cell such as TRIOS LIMS ``Data point``.
    decimal
        The decimal mark if the format declares it; sniffed from the data when None.
    drop_lines
        Lines that are not samples (marker rows), with the reason they are dropped.
    trailing_field
        Every row ends with a delimiter (an empty last field), as some exports write.
    """

    text: TextFile
    start: int
    stop: int
    first_line: int
    names: list[str]
    delimiter: str | None
    header_line: int | None = None
    skip_first_field: bool = False
    decimal: str | None = None
    drop_lines: dict[int, str] = field(default_factory=dict)
    trailing_field: bool = False
    _sniffed: tuple[str, str | None] | None = field(default=None, repr=False)

    def number_format(self) -> tuple[str, str | None]:
        """``(decimal, thousands)`` for this block: as declared, or sniffed from its first rows."""
        if self._sniffed is None:
            if self.decimal is not None:
                self._sniffed = (self.decimal, None)
            else:
                sample = self.text.data[self.start : min(self.stop, self.start + 64 * 1024)]
                self._sniffed = sniff_decimal(sample, self.delimiter)
        return self._sniffed

    @property
    def ncols(self) -> int:
        """Fields per row: the named columns, a leading label cell, a trailing empty field."""
        return len(self.names) + int(self.skip_first_field) + int(self.trailing_field)

    def read(self, indices: list[int], nan_policy: str = "raise") -> ParsedBlock:
        """Parse the columns ``indices`` (0-based, counted after any skipped label cell).

        Parameters
        ----------
        nan_policy
            ``"raise"``: a missing value is an error that lists its lines. ``"omit"``: rows with a
            missing value in a used column are dropped and reported.
        """

        if nan_policy not in ("raise", "omit"):
            raise ValueError(f"nan_policy must be 'raise' or 'omit', not {nan_policy!r}")
        data = self.text.data
        # A block without blank lines maps row k to line first_line + k with no counting. Try
        # that first (a blank line then fails the strict parse), unless the block visibly ends
        # or starts with one.
        clean = nan_policy == "raise" and not re.search(
            rb"\n\r?\n\Z", data[max(self.start, self.stop - 4) : self.stop]
        ) and data[self.start : self.start + 1] not in (b"\n", b"\r")
        try:
            return self._read(indices, nan_policy, skip_blank=not clean)
        except _BlankLines:
            return self._read(indices, nan_policy, skip_blank=True)

    def _read(self, indices: list[int], nan_policy: str, skip_blank: bool) -> ParsedBlock:
        import pandas as pd

        decimal, thousands = self.number_format()
        if self.stop <= self.start or re.compile(rb"\S").search(
            self.text.data, self.start, self.stop
        ) is None:
            raise self.text.error(
                "no data rows", line=self.first_line, expected="at least one data row"
            )
        self._refuse_wide_first_row()
        offset = 1 if self.skip_first_field else 0
        usecols = sorted({i + offset for i in indices})
        t0 = time.perf_counter()
        source, kwargs = self._csv_arguments(usecols, decimal, thousands, skip_blank, nan_policy)
        n_lines = in_background(count_lines, self.text.data, self.start, self.stop) \
            if skip_blank else None
        try:
            with warnings.catch_warnings():
                # pandas only warns when the first row is wider than the names, and drops data.
                warnings.simplefilter("error", pd.errors.ParserWarning)
                frame = pd.read_csv(source, **kwargs)
        except (ValueError, pd.errors.ParserError, pd.errors.ParserWarning, IndexError):
            self._diagnose(indices, decimal, thousands, nan_policy)  # raises at a bad line
            if not skip_blank:
                raise _BlankLines from None  # nothing wrong but blank lines: skip them
            raise self._unparsable() from None
        if self._wide() or self._short_rows(frame, usecols):
            self._diagnose([], decimal, thousands, nan_policy)  # raises at a row of wrong width
        if thousands is not None:
            self._check_thousands(indices)
        cols = {i: frame[i + offset].to_numpy() for i in indices}
        n = len(frame)
        del frame
        for col in cols.values():
            # The frame is gone and nothing else sees its memory: the columns are ours, and
            # the unit conversion may work in place instead of doubling the memory.
            col.setflags(write=True)
        lines = self._line_numbers(n, n if n_lines is None else n_lines.result())
        cols, lines, dropped = self._drop_marked(cols, lines)
        cols, lines = self._drop_missing(cols, lines, dropped, indices, decimal, thousands,
                                         nan_policy)
        logger.info(
            "%s: parsed %d rows x %d columns in %.3f s",
            self.text.path.name, n, len(indices), time.perf_counter() - t0,
        )
        dropped.sort()
        # A number below the range of a double reads as 0 or as a subnormal: only the rows up
        # to the last that holds one need the text scan for its cause (a time column starting
        # at 0 s is scanned for one line, a sound file of no zeros not at all).
        small = [np.flatnonzero(np.abs(c) < _SMALLEST_NORMAL) for c in cols.values()]
        last = max((int(k[-1]) for k in small if k.size), default=-1)
        tiny = () if last < 0 else self._tiny_numbers(indices, offset, decimal, offset_after_lines(
            self.text.data, self.start, int(lines[last]) + 1 - self.first_line))
        return ParsedBlock(cols, lines, tuple(dropped), decimal, thousands, tiny)

    def _csv_arguments(self, usecols: list[int], decimal: str, thousands: str | None,
                       skip_blank: bool, nan_policy: str) -> tuple:
        """The source and the :func:`pandas.read_csv` options of the strict parse of a block.

        The source is the file itself where pandas may read it from there, else a stream over
        the block; ``usecols`` are the fields read as float64.
        """
        import pandas as pd

        kwargs = dict(
            header=None,
            # Naming every field makes the C reader reject any row with too many fields.
            names=list(range(self.ncols)),

            dtype=dict.fromkeys(usecols, np.float64),
            engine="c",
            index_col=False,
            decimal=decimal,
            thousands=thousands,
            skip_blank_lines=skip_blank,
            encoding="utf-8",
            keep_default_na=False,
            na_values=list(MISSING_TOKENS) if nan_policy == "omit" else [],
            **_exact_floats(pd.__version__),
        )
        if self._wide():
            kwargs["usecols"] = usecols
        if self.delimiter is None:
            kwargs["sep"] = r"\s+"
        else:
            kwargs["sep"] = self.delimiter
        if (self.text.verbatim and self.stop == len(self.text.data)
                and self.start <= _PREAMBLE_BYTES
                and self.text.data.find(b'"', 0, self.start) < 0):
            # The block runs to the end of an unaltered UTF-8 file: let pandas read the file
            # itself, about three times faster than through a Python stream. Only past a header:
            # pandas reads the lines it skips one by one (and, to split the file between its
            # threads, holds them all in memory), so the last of several steps, a million lines
            # in, is read through the stream. Not past a quote mark: pandas' skiprows honours
            # quoting, and a quote opened in the header would skip data rows as header lines.
            source = self.text.path
            kwargs["skiprows"] = self.first_line - 1
            kwargs["encoding"] = self.text.encoding
        else:
            source = _ViewReader(self.text.data, self.start, self.stop)
        return source, kwargs

    def _drop_marked(self, cols: dict[int, np.ndarray], lines: np.ndarray) -> tuple:
        """Drop the rows of the marker lines (``drop_lines``).

        Returns the columns and the lines left, and the ``(line, reason)`` of each row dropped.
        """
        dropped: list[tuple[int, str]] = []
        if self.drop_lines:
            marked = np.isin(lines, np.fromiter(self.drop_lines, dtype=np.int64))
            dropped += [(int(ln), self.drop_lines[int(ln)]) for ln in lines[marked]]
            cols = {i: c[~marked] for i, c in cols.items()}
            lines = lines[~marked]
            if not len(lines):
                raise self.text.error(
                    f"no data rows: every row is dropped ({dropped[0][1]})",
                    line=self.first_line, expected="at least one data row")
        return cols, lines, dropped

    def _drop_missing(self, cols: dict[int, np.ndarray], lines: np.ndarray,
                      dropped: list[tuple[int, str]], indices: list[int], decimal: str,
                      thousands: str | None, nan_policy: str) -> tuple:
        """Raise at an infinite value, and at a missing one unless ``nan_policy="omit"``.

        Rows with a missing value are dropped and added to ``dropped``; returns the columns and
        the lines left.
        """
        offset = 1 if self.skip_first_field else 0
        keep = None
        for i in indices:
            col = cols[i]
            finite = np.isfinite(col)
            if finite.all():
                continue
            bad_inf = np.isinf(col)
            if bad_inf.any():
                k = int(np.argmax(bad_inf))
                raise self.text.error(
                    "infinite value", line=int(lines[k]), column=self.names[i],
                    column_index=i + 1 + offset, found=str(col[k]), expected="a finite number",
                )
            if nan_policy == "raise":
                self._diagnose(indices, decimal, thousands, nan_policy)
                raise self._unparsable()
            missing = ~finite
            keep = ~missing if keep is None else keep & ~missing
            for k in np.flatnonzero(missing):
                dropped.append((int(lines[k]), f"missing value in column '{self.names[i]}'"))
        if keep is not None:
            cols = {i: c[keep] for i, c in cols.items()}
            lines = lines[keep]
            if not len(lines):
                raise self.text.error(
                    "no data rows left after dropping rows with missing values",
                    line=self.first_line,
                )
        return cols, lines

    def _tiny_numbers(self, indices: list[int], offset: int, decimal: str,
                      stop: int) -> tuple[str, ...]:
        """Numbers below the range of a double (BAD_INPUTS.md V2), found in the text itself.

        One regular-expression pass over the block up to ``stop``, which finds nothing in a
        sound file. A number that reads as 0 (1e-400) is an error at its line and column: the
        parser would silently write 0. A subnormal one (1e-320, precision lost) is returned as a
        warning.

        The pass is linear in the block however many such numbers a line holds: each line's
        field starts are found once, and line numbers are counted on from the previous match.
        """
        data = self.text.data
        number_bytes = _NUMBER_BYTES | {ord(decimal)}
        found = []
        count = 0
        # a window at a time, each given back once scanned: the scan runs while the columns
        # are in memory, and must not add the block's own pages to them
        patterns = [p for p, literal in zip(_TINY_EXPONENTS, (b"e-", b"E-"), strict=True)
                    if any(data.find(literal, a, b) >= 0
                           for a, b in windows(data, self.start, stop))]
        streams = [(m for a, b in windows(data, self.start, stop)
                    for m in pattern.finditer(data, a, b)) for pattern in patterns]
        line_end = -1
        counted_to, line = 0, 1
        for m in heapq.merge(*streams, key=lambda m: m.start()):
            first = m.start()
            while first > self.start and data[first - 1] in number_bytes:
                first -= 1
            token = data[first:m.end()].decode("ascii")
            try:
                x = float(token.replace(",", "."))
            except ValueError:
                continue  # not a number (the parser judged the cell already)
            if x != 0.0 and abs(x) >= _SMALLEST_NORMAL:
                continue
            if first >= line_end:  # a new line: where its fields start
                line_start = data.rfind(b"\n", 0, first) + 1
                line_end = data.find(b"\n", first, stop)
                line_end = stop if line_end < 0 else line_end
                field_starts = self._field_starts(data, line_start, line_end)
            field = bisect.bisect_right(field_starts, first) - 1
            i = field - offset
            if i not in indices:
                continue  # a column that is not read
            count += 1
            if x != 0.0 and len(found) == 3:
                continue  # counted; the message shows the first three
            line += newlines(data, counted_to, first)
            counted_to = first
            if x == 0.0:
                raise self.text.error("number below the smallest double: it would read as 0",
                                      line=line, column=self.names[i], column_index=field + 1,
                                      found=token, expected="a number above 2.2e-308 in size")
            found.append(f"line {line}, column '{self.names[i]}': {token}")
        if not count:
            return ()
        more = f" and {count - 3} more" if count > 3 else ""
        return (f"{count} number(s) below the smallest normal double (2.2e-308), which "
                f"keep few significant digits: {'; '.join(found)}{more}",)

    def _field_starts(self, data: bytes, start: int, stop: int) -> list[int]:
        """Byte offsets where the fields of the line ``data[start:stop]`` start."""
        if self.delimiter is None:
            return [m.start() for m in _NON_BLANK.finditer(data, start, stop)] or [start]
        sep = self.delimiter.encode()
        starts = [start]
        pos = data.find(sep, start, stop)
        while pos >= 0:
            starts.append(pos + len(sep))
            pos = data.find(sep, pos + len(sep), stop)
        return starts

    def read_labels(self, indices: list[int]) -> dict[int, list[str]]:
        """Read text columns (sample names, positions) as stripped strings, one per data row.

        A row with too many or too few fields is an error at its line, as in :meth:`read`.
        """
        import pandas as pd

        self._refuse_wide_first_row()
        offset = 1 if self.skip_first_field else 0
        usecols = sorted({i + offset for i in indices} | {self._last_field()})
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", pd.errors.ParserWarning)
                frame = pd.read_csv(
                    _ViewReader(self.text.data, self.start, self.stop), header=None,
                    names=list(range(self.ncols)), usecols=usecols, dtype=str,
                    keep_default_na=False, sep=self.delimiter or r"\s+", engine="c",
                    index_col=False, skip_blank_lines=True, encoding="utf-8",
                )
        except (ValueError, pd.errors.ParserError, pd.errors.ParserWarning, IndexError):
            frame = None
        if frame is None or self._short_rows(frame, []):
            self._diagnose([], ".", None, "raise")  # raises at a row of wrong width
            if frame is None:
                raise self._unparsable()
        return {i: [v.strip() for v in frame[i + offset]] for i in indices}

    def label_runs(self, index: int) -> tuple[list[tuple[str, int]], int]:
        """Runs of equal labels in the text column ``index`` (a step column), in file order.

        Returns ``([(label, first row), ...], rows)``: each run's stripped label and the row
        where it starts, and the number of data rows. The column is read as a category, so a
        run of a million rows costs a code per row, not a string per row. A short row that
        lacks the label is an error at its line; other widths are judged by the numeric read of
        each run, which names their lines.
        """
        import pandas as pd

        self._refuse_wide_first_row()
        col = index + (1 if self.skip_first_field else 0)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", pd.errors.ParserWarning)
                labels = pd.read_csv(
                    _ViewReader(self.text.data, self.start, self.stop), header=None,
                    names=list(range(self.ncols)), usecols=[col], dtype="category",
                    keep_default_na=False, sep=self.delimiter or r"\s+", engine="c",
                    index_col=False, skip_blank_lines=True, encoding="utf-8",
                )[col]
        except (ValueError, pd.errors.ParserError, pd.errors.ParserWarning, IndexError):
            self._diagnose([], ".", None, "raise")  # raises at a row of wrong width
            raise self._unparsable() from None
        names = [str(c).strip() for c in labels.cat.categories]
        if "" in names:
            # an empty label, or a short row that pandas padded: the walk tells them apart
            self._diagnose([], ".", None, "raise")
        # labels equal once stripped are one label: codes of the stripped names
        ids = pd.factorize(pd.Index(names))[0][labels.cat.codes.to_numpy()]
        starts = np.r_[0, np.flatnonzero(ids[1:] != ids[:-1]) + 1] if ids.size else []
        return [(names[labels.cat.codes.iat[k]], int(k)) for k in starts], int(ids.size)

    def _last_field(self) -> int:
        """Index of the last field a row holds (before a trailing empty one)."""
        return self.ncols - 1 - int(self.trailing_field)

    def _short_rows(self, frame, numeric: list[int]) -> bool:
        """Whether a row may have fewer fields than the names.

        pandas pads a short row with empty fields, which look like empty cells. A numeric
        column read as float64 shows them as NaN (diagnosed as missing values); otherwise an
        empty last field marks the rows a walk must count, and a sound file has none.
        """
        last = self._last_field()
        if last in numeric or last not in frame:
            return False
        column = frame[last]
        return column.dtype.kind not in "biuf" and bool((column == "").any())

    def _wide(self) -> bool:
        """More columns than any export has (:data:`WIDE_TABLE`): read only the used ones.

        pandas builds a Series for every named column, about 0.1 ms each, so a damaged header
        of 80,000 names took 16 s for a 330 kB file. A wide block is parsed with ``usecols``,
        and the width of each row, which pandas then no longer checks, is checked by the walk.
        """
        return self.ncols > WIDE_TABLE

    def _refuse_wide_first_row(self) -> None:
        """Raise at the first row when it has more fields than the header names.

        pandas' C reader turns every field of a first row wider than ``names`` into a column
        before it warns: 14 s for one line of 285,000 fields. Counting the fields of that one
        line first costs a split of it.
        """
        if not self.names:
            return
        data, pos = self.text.data, self.start
        while pos < self.stop:
            end = data.find(b"\n", pos, self.stop)
            end = self.stop if end < 0 else end
            row = data[pos:end].decode("utf-8", "replace")
            if row.strip():
                if len(self._split(row.rstrip("\r"))) > self.ncols:
                    self._diagnose([], ".", None, "raise")  # raises at this row
                return
            pos = end + 1

    def _line_numbers(self, n: int, n_lines: int | None = None) -> np.ndarray:
        """1-based file line of each of the ``n`` parsed rows (blank lines are skipped)."""
        if n_lines is None:
            n_lines = count_lines(self.text.data, self.start, self.stop)
        if n_lines == n:  # no blank lines in the block: rows are consecutive lines
            lines = np.arange(self.first_line, self.first_line + n, dtype=np.int64)
            lines.setflags(write=False)
            return lines
        # Blank lines are few (one between steps): find them by one search and number the
        # rest as a range with those holes, instead of walking every line in Python.
        data = self.text.data
        end = data.find(b"\n", self.start, self.stop)
        first = data[self.start:self.stop if end < 0 else end]
        blank = [0] if not first.strip(BLANKS.encode()) else []
        pos, count = self.start, 0
        for m in _BLANK_LINE.finditer(data, self.start, self.stop):
            count += newlines(data, pos, m.start())
            pos = m.start()
            blank.append(count + 1)            # the line after this newline is blank
        keep = np.ones(n_lines, dtype=bool)
        keep[[b for b in blank if b < n_lines]] = False
        return (np.flatnonzero(keep)[:n] + self.first_line).astype(np.int64)

    def _split(self, text: str) -> list[str]:
        return text.split() if self.delimiter is None else text.split(self.delimiter)

    def _check_thousands(self, indices: list[int]) -> None:
        """With thousands='.', a plain '1.5' reads as 15: every dotted token must be grouped."""
        offset = 1 if self.skip_first_field else 0
        if self.text.data.find(b".", self.start, self.stop) < 0:
            return
        for lineno, _, txt in self.text.iter_lines(self.start, self.stop):
            if "." not in txt:
                continue
            fields = self._split(txt)
            for i in indices:
                tok = fields[i + offset].strip(BLANKS) if i + offset < len(fields) else ""
                if "." in tok and not THOUSANDS_DOT.match(tok):
                    raise self.text.error(
                        "mixed decimal marks: a decimal point in a file whose numbers use a "
                        "decimal comma and '.' as thousands separator",
                        line=lineno, column=self.names[i], column_index=i + 1 + offset,
                        found=tok, expected="one decimal mark throughout the file",
                    )

    def _diagnose(self, indices, decimal: str, thousands: str | None, nan_policy: str) -> None:
        """Walk the block and raise a LoaderError at the first bad line and column.

        Returns without raising when every non-blank line is valid.
        """
        offset = 1 if self.skip_first_field else 0
        pattern = FLOAT_POINT if decimal == "." else FLOAT_COMMA
        missing_lines: list[int] = []
        first_missing = None
        expected_fields = None
        header = None
        if self.header_line is not None:
            header = next(
                (t for ln, _, t in self.text.iter_lines(0, self.start) if ln == self.header_line),
                None,
            )
        for lineno, _, txt in self.text.iter_lines(self.start, self.stop):
            if not txt.strip():
                continue
            if header is not None and txt.strip() == header.strip():
                raise self.text.error(
                    f"the header of line {self.header_line} repeats: several runs concatenated "
                    "in one file", line=lineno, found=txt[:80],
                    expected="one header per file (split the runs into separate files)",
                )
            fields = self._split(txt)
            if expected_fields is None:
                expected_fields = self.ncols if self.names else len(fields)
            if len(fields) != expected_fields:
                where = f" (the header on line {self.header_line})" if self.header_line else ""
                raise self.text.error(
                    f"wrong number of fields: {len(fields)}, but {expected_fields} columns{where}"
                    + (f"; delimiter {self.delimiter!r}" if self.delimiter else ""),
                    line=lineno, found=txt[:80], expected=f"{expected_fields} fields per row",
                )
            for i in indices:
                tok = fields[i + offset].strip(BLANKS)
                if tok in MISSING:
                    if nan_policy == "omit":
                        continue
                    missing_lines.append(lineno)
                    if first_missing is None:
                        first_missing = (lineno, i, tok)
                    break
                if INF.match(tok):
                    raise self.text.error(
                        "infinite value", line=lineno, column=self.names[i],
                        column_index=i + 1 + offset, found=tok, expected="a finite number",
                    )
                if thousands and THOUSANDS_DOT.match(tok):
                    continue
                if not pattern.match(tok):
                    other = FLOAT_COMMA if decimal == "." else FLOAT_POINT
                    if other.match(tok):
                        msg = (
                            f"mixed decimal marks: '{tok}' uses "
                            f"{'a comma' if decimal == '.' else 'a point'} but the file's numbers "
                            f"use {'a point' if decimal == '.' else 'a comma'}"
                        )
                    else:
                        msg = "not a number"
                    raise self.text.error(
                        msg, line=lineno, column=self.names[i], column_index=i + 1 + offset,
                        found=tok, expected="a number" + (
                            f" with decimal mark {decimal!r}" if decimal != "." else ""
                        ),
                    )
                if ("e" in tok or "E" in tok or len(tok) > 308) \
                        and math.isinf(float(tok.replace(decimal, ".", 1))):
                    # a number past the largest double (1e309): pandas before 3.1 reads its
                    # column as text instead of inf, so it is named here (only a number with
                    # an exponent or of 309 digits can be one)
                    raise self.text.error(
                        "infinite value", line=lineno, column=self.names[i],
                        column_index=i + 1 + offset, found=tok, expected="a finite number",
                    )
        if first_missing is not None:
            lineno, i, tok = first_missing
            more = ""
            if len(missing_lines) > 1:
                shown = ", ".join(str(x) for x in missing_lines[1:6])
                more = f" (also on line {shown}{', ...' if len(missing_lines) > 6 else ''}; " \
                       f"{len(missing_lines)} rows in all)"
            raise self.text.error(
                f"missing value{more}; pass nan_policy='omit' to drop such rows",
                line=lineno, column=self.names[i], column_index=i + 1 + offset,
                found=tok, expected="a number",
            )

    def _unparsable(self) -> LoaderError:
        return self.text.error("the numeric block could not be parsed", line=self.first_line,
                               expected="delimited numbers")


