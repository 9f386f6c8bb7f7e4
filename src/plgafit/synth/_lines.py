"""Shared by the synthetic-file writers: columns, number cells, rows and atomic text output."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from plgafit.atomic import write_bytes_atomic
from plgafit.constants import ZERO_CELSIUS
from plgafit.synth.generate import SynthData, SynthStep
from plgafit.units import parse_unit

__all__ = ["OPERATOR", "Column", "celsius", "check_newline", "col", "column_text", "file_stem",
           "rows", "seed_label", "with_units", "write_text"]

#: The operator every synthetic file names.
OPERATOR = "plgafit.synth"


@dataclass(frozen=True)
class Column:
    key: str
    name: str
    unit: str
    dimension: str | None
    source: str | None = None


def col(key, name, unit, dimension, source=None) -> Column:
    return Column(key, name, unit, dimension, source)


def with_units(columns: Sequence[Column], units: Mapping[str, str] | None) -> tuple[Column, ...]:
    if not units:
        return tuple(columns)
    known = {c.key for c in columns}
    unknown = set(units) - known
    if unknown:
        raise ValueError(f"no column {sorted(unknown)} in this format; columns are {sorted(known)}")
    return tuple(replace(c, unit=units[c.key]) if c.key in units else c for c in columns)


def column_text(step: SynthStep, column: Column, number: Callable[[float], str]) -> list[str]:
    values = step.arrays[column.source or column.key]
    if column.dimension == "text":
        return [str(v) for v in values.tolist()]
    values = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(values)):
        raise ValueError(f"step {step.name!r}: column {column.key!r} has non-finite values")
    if column.dimension is not None:
        values = parse_unit(column.unit, column.dimension).from_si(values)
    if column.key == "time" and values.size > 1:
        number = _resolving(values, number)
    return [number(v) for v in values.tolist()]


def _resolving(values: np.ndarray, number: Callable[[float], str]) -> Callable[[float], str]:
    """The format's number, or one with enough digits that no two sampling times print alike.

    A format's fixed digits (6 in TRIOS text) cannot separate times 1 ms apart beyond 1000 s;
    the loaders then refuse the repeated times. Two digits beyond the ratio of the largest time
    to the smallest interval resolve every interval to 1 %.
    """
    steps = np.diff(values)
    steps = steps[steps > 0]
    if steps.size == 0:
        return number
    texts = [number(v) for v in values.tolist()]
    if len(set(texts)) == len(texts):
        return number
    digits = math.ceil(math.log10(float(np.max(np.abs(values))) / float(steps.min()))) + 2
    return lambda x: format(x, f".{digits}g")


def rows(
    step: SynthStep,
    columns: Sequence[Column],
    number: Callable[[float], str],
    delimiter: str,
    decimal: str = ".",
) -> list[str]:
    cells = []
    for c in columns:
        text = column_text(step, c, number)
        if decimal != "." and c.dimension != "text":
            text = [s.replace(".", decimal) for s in text]
        cells.append(text)
    return [delimiter.join(row) for row in zip(*cells, strict=True)]


def write_text(path: Path, lines: Sequence[str], newline: str, encoding: str) -> None:
    text = newline.join(lines) + newline
    if encoding == "utf-16":
        data = b"\xff\xfe" + text.encode("utf-16-le")
    else:
        data = text.encode(encoding)
    write_bytes_atomic(path, data, own=False)  # a measurement: an input of the next command


def check_newline(newline: str) -> None:
    if newline not in ("\n", "\r\n"):
        raise ValueError(f"newline must be '\\n' or '\\r\\n'; got {newline!r}")


def seed_label(seed: int | tuple[int, ...]) -> str:
    if isinstance(seed, tuple):
        return " ".join(str(s) for s in seed)
    return str(seed)


def celsius(T: float, fmt: str = ".1f") -> str:
    return format(T - ZERO_CELSIUS, fmt)


def file_stem(data: SynthData) -> str:
    return f"{data.sample} {data.kind.replace('_', ' ')}"
