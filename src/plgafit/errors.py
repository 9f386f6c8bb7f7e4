"""Error and warning classes.

Every user error is a :class:`PlgafitError`. Its message names where the problem is (file, line,
column or JSON pointer), what was found and what was expected, so that the CLI can print it as one
line and a notebook user can act on it without a traceback.
"""

from __future__ import annotations

__all__ = [
    "CardError",
    "ConvergenceWarning",
    "ExtrapolationWarning",
    "FitError",
    "HealingError",
    "LoaderError",
    "LoaderWarning",
    "OutputError",
    "PlgafitError",
    "PlgafitWarning",
    "UnknownKindError",
    "UsageError",
    "format_location",
]


def format_location(
    path: object | None,
    line: int | None = None,
    column: str | int | None = None,
    column_index: int | None = None,
) -> str:
    """Return ``path:line: column 'name' (#index)`` with the parts that are known.

    Lines and column indices are 1-based, as an editor shows them.
    """
    where = str(path) if path is not None else "<input>"
    if line is not None:
        where += f":{line}"
    if column is not None or column_index is not None:
        parts = []
        if column is not None and not isinstance(column, int):
            parts.append(f"'{column}'")
        if column_index is not None:
            parts.append(f"#{column_index}")
        elif isinstance(column, int):
            parts.append(f"#{column}")
        where += ": column " + " ".join(parts)
    return where


class PlgafitError(Exception):
    """Base class of the errors plgafit raises for bad input or a failed computation."""

    exit_code = 1


class UsageError(PlgafitError, ValueError):
    """The call itself is wrong: an unknown option, a conflicting choice, a missing argument."""

    exit_code = 2


#: Longest part (message, found, expected) a loader message prints, characters: a damaged
#: header of megabytes is named, not printed.
_PART_MAX = 300


def _shorten(text: str) -> str:
    if len(text) <= _PART_MAX:
        return text
    return f"{text[:_PART_MAX - 40]}... ({len(text)} characters)"


class LoaderError(PlgafitError, ValueError):
    """A file cannot be read as the measurement it claims to be.

    Parameters
    ----------
    path
        The file.
    message
        What is wrong, in words.
    line
        1-based line number (counting every header line); None when not on one line.
    column
        Column name as written in the file, if any.
    column_index
        1-based column index, if known.
    found
        The offending text or value.
    expected
        What would have been accepted.
    """

    def __init__(
        self,
        path: object | None,
        message: str,
        *,
        line: int | None = None,
        column: str | None = None,
        column_index: int | None = None,
        found: object | None = None,
        expected: str | None = None,
    ) -> None:
        self.path = None if path is None else str(path)
        self.line = line
        self.column = column
        self.column_index = column_index
        self.found = found
        self.expected = expected
        self.reason = message
        text = f"{format_location(path, line, column, column_index)}: {_shorten(message)}"
        if found is not None:
            text += f"; found {_shorten(repr(found))}"
        if expected is not None:
            text += f"; expected {_shorten(expected)}"
        super().__init__(text)


class UnknownKindError(LoaderError):
    """A file holds none of the five measurement kinds plgafit reads (notes, a creep test, a
    TGA ramp). A folder walk skips such a file with a warning; a file named alone is an error."""


class FitError(PlgafitError, ValueError):
    """A fit cannot be made: too few points, an unidentifiable model, invalid weights.

    The message says which data set (file and temperature where known) and why.
    """


class CardFitError(FitError):
    """A fit the card needs failed; ``inputs`` are the card's records of the files it read, for
    the failure report (BAD_INPUTS.md O3)."""

    def __init__(self, message: str, inputs: list[dict]) -> None:
        super().__init__(message)
        self.inputs = inputs


class HealingError(PlgafitError, RuntimeError):
    """A healing prediction cannot be completed as asked: the pore shape sharpens or necks past
    what the integrator resolves, a work or time budget runs out, or a fraction is never reached.

    The message says at which fraction or time and what to change (a blunter pore, a larger
    budget, another level).
    """


class CardError(PlgafitError, ValueError):
    """A material card is invalid: the message names the file and the JSON pointer."""


class OutputError(PlgafitError):
    """An output cannot be written where asked: over an input, into a folder that does not
    exist, onto a full or read-only disk. The message names the path as the user gave it."""


class PlgafitWarning(UserWarning):
    """Base class of plgafit's structured warnings; each also lands in a result's ``warnings``."""


class LoaderWarning(PlgafitWarning):
    """A file was read, but something in it deserves a look (a sentinel, a sorted sweep, ...)."""


class ConvergenceWarning(PlgafitWarning):
    """A fit or an integration finished, but its convergence is doubtful."""


class ExtrapolationWarning(PlgafitWarning):
    """A fitted law is evaluated outside the range of the data it was fitted to."""
