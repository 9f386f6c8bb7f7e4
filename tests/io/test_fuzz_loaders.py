"""Stress suite of the text loaders (issue 10 §1): mutated real and generated files.

Every text format is a *family* of seed files: the real exports of ``data/realdata`` and
``tests/data/realdata-other`` (the large ones cut to a few steps or every n-th row, so that a load
takes milliseconds) and files that :mod:`plgafit.synth` writes for every kind the format holds, in
several layouts. A seed is mutated by one to three operators (:data:`OPERATORS`): bit flips,
truncations, inserted and deleted byte runs, shuffled and duplicated lines, swapped columns,
re-encodings, swapped decimal marks, replaced unit strings, huge and non-finite numbers, very long
lines, NULs, CR-only line ends and, for JSON, nodes replaced by values of another type.

The property, for every input (:func:`run_one`): :func:`plgafit.io.load` returns a measurement or
raises a :class:`~plgafit.errors.PlgafitError` whose message names the file. Nothing else is
allowed: no other exception, no load still running after :data:`LOAD_SECONDS` (an alarm stops
it there), no warning that is not a
:class:`~plgafit.errors.PlgafitWarning` (a numpy RuntimeWarning means a NaN or an overflow
escaped), no infinite value in a loaded measurement, and no change to the input file or its folder.

The default tier runs a few hundred Hypothesis-drawn inputs; the slow tier runs a seeded campaign
of :data:`CAMPAIGN_SIZE` inputs per family, the same on every run. The counts of that campaign
(inputs, loaded, refused, failures) come from running this module as a script::

    PYTHONPATH=src python tests/io/test_fuzz_loaders.py --report
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import json
import random
import re
import signal
import sys
import tempfile
import threading
import time
import traceback
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import plgafit.io
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import PlgafitError, PlgafitWarning
from plgafit.synth import NoiseModel, Protocol, generate, write
from plgafit.types import Measurement

ROOT = Path(__file__).resolve().parents[2]
REALDATA = ROOT / "data" / "realdata"
OTHER = ROOT / "tests" / "data" / "realdata-other"

#: Wall-time bound of one load. The inputs are at most a few MB (the longest inserted line is
#: 1.2 MB) and a sound load of the largest seed takes about 30 ms here, so 10 s is over 300 times
#: that: room for a loaded 2-core CI machine, while anything quadratic in a MB line (1e12 steps)
#: or a loop that never ends overruns it by far.
LOAD_SECONDS = 10.0
#: Inputs per family in the slow campaign: thousands, each family well under two minutes here
#: (the slowest family, the generic table, takes about 35 s).
CAMPAIGN_SIZE = 4000

# A short protocol keeps every generated file to a few kB (loads of a few ms), and it still has
# every layout feature: several steps, a thinned relaxation tail, a TGA hold of 15 min (the
# loader needs at least 1 min) sampled every 30 s.
_PROTOCOL = Protocol(
    relaxation_temperatures=(55.0 + ZERO_CELSIUS, 65.0 + ZERO_CELSIUS),
    relaxation_max_duration=20.0,
    log_thin_after=0.2,
    log_points_per_decade=15,
    sweep_temperatures=(25.0 + ZERO_CELSIUS, 45.0 + ZERO_CELSIUS),
    tga_hold=900.0,
    tga_dt=30.0,
    dma_samples=1,
    dma_T_step=2.0,
)


# ------------------------------------------------------------------------------------------------
# Encodings. A seed is text in one encoding; the text-level operators decode it, change the text
# and encode it again, so that a UTF-16 file stays UTF-16 unless an operator re-encodes it.

_BOM_CODECS = {"utf-16-le-bom": ("utf-16-le", "\ufeff"), "utf-16-be-bom": ("utf-16-be", "\ufeff")}
#: What a re-encoding may produce.
ENCODINGS = ("utf-8", "utf-8-sig", "utf-16-le", "utf-16-be", "utf-16-le-bom", "utf-16-be-bom",
             "cp1252")


def decode(raw: bytes, encoding: str) -> str:
    """``raw`` as text; bytes that do not decode become U+FFFD (the mutation went on anyway)."""
    codec, _ = _BOM_CODECS.get(encoding, (encoding, ""))
    text = raw.decode(codec, errors="replace")
    return text.removeprefix("\ufeff")


def encode(text: str, encoding: str) -> bytes:
    """``text`` in ``encoding``; characters it cannot hold become '?' (cp1252) or U+FFFD."""
    codec, bom = _BOM_CODECS.get(encoding, (encoding, ""))
    return (bom + text).encode(codec, errors="replace")


# ------------------------------------------------------------------------------------------------
# Seeds


@dataclass(frozen=True)
class Seed:
    """One starting file of a family: its bytes, the encoding they are in, a file ending."""

    name: str
    data: bytes
    encoding: str
    suffix: str = ".txt"


def _first_steps(raw: bytes, n: int, marker: bytes) -> bytes:
    """The file up to its ``n``-th step block (``marker`` lines), whole header included."""
    starts = [m.start() for m in re.finditer(rb"^" + re.escape(marker) + rb"\r?$", raw, re.M)]
    return raw if len(starts) <= n else raw[: starts[n]]


def _every_nth_row(text: str, start_marker: str, n: int) -> str:
    """The header to ``start_marker``, then every ``n``-th data row, and every UA marker row."""
    lines = text.splitlines(keepends=True)
    k = next(i for i, line in enumerate(lines) if line.strip() == start_marker) + 1
    rows = [line for j, line in enumerate(lines[k:]) if j % n == 0 or line.startswith("-")]
    return "".join(lines[:k] + rows)


def _netzsch_every_nth_row(text: str, n: int) -> str:
    lines = text.splitlines(keepends=True)
    k = next(i for i, line in enumerate(lines) if line.startswith("##")) + 1
    return "".join(lines[:k] + lines[k::n])


def _json_frequency_sweep(doc: dict) -> dict:
    """The real TRIOS JSON with its step renamed and its two rows given two frequencies."""
    ds = doc["Results"]["Processed"]
    ds["ResultsSteps"][0]["Name"] = "Frequency sweep (25.0 °C)"
    for k, row in enumerate(ds["Rows"]):
        row["Frequency_Hz"] = [1.0, 10.0][k]
    return doc


def _json_from_synth(data) -> dict:
    """A TRIOS JSON export (FORMATS.md §1.4 layout) of a synthetic run, one step per step."""
    quantities = {
        "frequency": ("Frequency", "Hz", 1.0, 0.0),
        "storage": ("Storage modulus", "MPa", 1e-6, 0.0),
        "loss": ("Loss modulus", "MPa", 1e-6, 0.0),
        "temperature": ("Temperature", "°C", 1.0, -ZERO_CELSIUS),
        "time": ("Step time", "s", 1.0, 0.0),
        "stress": ("Stress", "MPa", 1e-6, 0.0),
        "strain": ("Strain", "%", 100.0, 0.0),
    }
    headers, rows, steps = {}, [], []
    for k, step in enumerate(data.steps):
        step_id = f"step-{k}"
        steps.append({"Id": step_id, "Name": step.name})
        present = [q for q in quantities if q in step.arrays]
        n = len(step.arrays[present[0]])
        for i in range(n):
            row = {"Results Step Id": step_id}
            for q in present:
                name, unit, scale, offset = quantities[q]
                row[f"{name}_{unit}"] = float(step.arrays[q][i]) * scale + offset
            rows.append(row)
        for q in present:
            name, unit, _, _ = quantities[q]
            headers[f"{name}_{unit}"] = {"DisplayName": name, "ValueType": "Number",
                                         "Unit": {"Name": unit}}
    return {
        "Schema": {"Url": "https://software.tainstruments.com/schemas/TRIOSJSONExportSchema"},
        "Sample": {"Name": data.sample},
        "Procedure": {"Configuration": {"InstrumentConfigurations": [
            {"Type": "RSAG2", "Geometry": {"Name": "Film tension"}}]}},
        "Results": {"Original": {"Classification": {"Id": "Unmodified"}, "ResultsSteps": steps,
                                 "ColumnHeaders": headers, "Rows": rows}},
        "StartTime": "2024-03-01T10:00:00.0000000Z",
    }


def _generated(fmt: str, kind: str, seed: int, **options) -> bytes:
    data = generate(kind, protocol=_PROTOCOL, seed=seed)
    with tempfile.TemporaryDirectory() as tmp:
        record = write(data, Path(tmp) / "seed.txt", fmt, **options)
        return record.path.read_bytes()


@functools.cache
def family_seeds() -> dict[str, tuple[Seed, ...]]:
    """The seed files of every text family, keyed by the family's (format) name."""
    lims_pa = _first_steps((REALDATA / "test_frequency_sweep_tts_ARES.txt").read_bytes(), 3,
                           b"[Step]")
    lims_mpa = _first_steps((REALDATA / "frequency_sweep_tts.txt").read_bytes(), 3, b"[Step]")
    ua_real = _every_nth_row(decode((REALDATA / "TAInstruments_example_file.txt").read_bytes(),
                                    "utf-16-le-bom"), "StartOfData", 25)
    netzsch_real = _netzsch_every_nth_row(
        (REALDATA / "netzsch_example3.txt").read_bytes().decode("cp1252"), 10)
    dataset = json.loads((OTHER / "dataset.json").read_text(encoding="utf-8"))
    relaxation = generate("stress_relaxation", protocol=_PROTOCOL, seed=11)
    sweep = generate("dma_frequency_sweep", protocol=_PROTOCOL, seed=12)
    trios_kinds = ("stress_relaxation", "dma_temperature_sweep", "dma_frequency_sweep")
    tidy_kinds = (*trios_kinds, "contact_angle", "tga_isothermal")
    return {
        "trios_lims": (
            Seed("ARES Pa, 3 steps", lims_pa, "utf-8"),
            Seed("ARES MPa, 3 steps", lims_mpa, "utf-8"),
            *(Seed(f"synth {k}", _generated("trios_lims", k, 1), "utf-8") for k in trios_kinds),
            Seed("synth frequency sweep CRLF MPa", _generated(
                "trios_lims", "dma_frequency_sweep", 2, newline="\r\n",
                units={"storage": "MPa", "loss": "kPa", "temperature": "K"}), "utf-8"),
        ),
        "trios_text": (
            Seed("multi_technique", (REALDATA / "multi_technique.txt").read_bytes(), "utf-8"),
            Seed("creep_experiment", _first_steps(
                (OTHER / "creep_experiment.txt").read_bytes(), 1, b"[step]"), "utf-8"),
            *(Seed(f"synth {k}", _generated("trios_text", k, 3), "utf-8") for k in trios_kinds),
            *(Seed(f"synth csv {k}", _generated("trios_csv", k, 4), "utf-8", ".csv")
              for k in trios_kinds),
        ),
        "trios_json": (
            Seed("dataset.json", (OTHER / "dataset.json").read_bytes(), "utf-8", ".json"),
            Seed("dataset.json as a sweep", json.dumps(_json_frequency_sweep(dataset)).encode(),
                 "utf-8", ".json"),
            Seed("synth relaxation", json.dumps(_json_from_synth(relaxation), indent=1).encode(),
                 "utf-8", ".json"),
            Seed("synth sweep", json.dumps(_json_from_synth(sweep)).encode(), "utf-8", ".json"),
        ),
        "ta_universal": (
            Seed("Q500, every 25th row", encode(ua_real, "utf-16-le-bom"), "utf-16-le-bom"),
            Seed("synth UTF-16", _generated("ta_universal", "tga_isothermal", 5),
                 "utf-16-le-bom"),
            Seed("synth cp1252", _generated("ta_universal", "tga_isothermal", 6,
                                            encoding="cp1252"), "cp1252"),
            Seed("synth cp437", _generated("ta_universal", "tga_isothermal", 7,
                                           encoding="cp437"), "cp437"),
        ),
        "netzsch": (
            Seed("example3, every 10th row", netzsch_real.encode("cp1252"), "cp1252"),
            Seed("example_file", (OTHER / "netzsch_example_file.txt").read_bytes(), "cp1252"),
        ),
        "plgafit_tidy": (
            *(Seed(f"synth {k}", _generated("plgafit_tidy", k, 8), "utf-8", ".csv")
              for k in tidy_kinds),
            Seed("synth relaxation ; decimal comma", _generated(
                "plgafit_tidy", "stress_relaxation", 9, delimiter=";", decimal=",",
                newline="\r\n"), "utf-8", ".csv"),
            Seed("synth TGA tab", _generated("plgafit_tidy", "tga_isothermal", 10,
                                             delimiter="\t", units={"mass": "mg"}),
                 "utf-8", ".csv"),
        ),
        "table": (
            Seed("freq_user_raw", (REALDATA / "freq_user_raw.csv").read_bytes(), "utf-8-sig",
                 ".csv"),
            Seed("synth contact angles", _generated("table", "contact_angle", 11),
                 "utf-8-sig", ".csv"),
            Seed("contact angles noise-free", _noise_free_table(), "utf-8-sig", ".csv"),
        ),
    }


def _noise_free_table() -> bytes:
    data = generate("contact_angle", protocol=_PROTOCOL, noise=NoiseModel.none(), seed=0)
    with tempfile.TemporaryDirectory() as tmp:
        return write(data, Path(tmp) / "seed.csv", "table", newline="\n").path.read_bytes()


FAMILIES = ("trios_lims", "trios_text", "trios_json", "ta_universal", "netzsch", "plgafit_tidy",
            "table")


# ------------------------------------------------------------------------------------------------
# Mutation operators: (bytes, encoding, rnd) -> (bytes, encoding). Byte-level operators ignore the
# encoding; text-level ones keep it.

Operator = Callable[[bytes, str, random.Random], tuple[bytes, str]]

# Possessive quantifiers: a run of a million digits is matched in one pass, not backtracked.
_NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d++(?:\.\d*+)?|\.\d++)(?:[eE][-+]?\d++)?+(?![\w.])")
#: Replacement numbers: beyond the largest double, below the smallest, non-finite, subnormal,
#: signed zero, hexadecimal, grouped, four hundred digits.
EXTREMES = ("1e308", "1e309", "-1e400", "nan", "inf", "-inf", "1e-320", "1e-400", "NaN",
            "Infinity", "-Infinity", "-0", "1.7976931348623157e308", "4.9e-324", "1e99999",
            "0x10", "1_000", "9" * 400, "-1e-308", "1e+308", "2.2250738585072014e-308")
_UNITS = ("°C", "K", "Pa", "kPa", "MPa", "GPa", "s", "min", "h", "Hz", "rad/s", "mg", "g", "%",
          "°", "mm", "1/s", "›C", "øC", "µN.m", "rad")
_UNIT = re.compile(r"(?<![\w°›ø/])(" + "|".join(map(re.escape, sorted(_UNITS, key=len,
                                                                    reverse=True)))
                   + r")(?![\w/])")
#: Unit replacements: wrong dimension, unknown, empty, wrong case of a prefix, a bare bracket.
BAD_UNITS = ("Hz", "s", "Pa", "K", "mg", "%", "°", "furlong", "°F", "mpa", "", " ", "[", "()",
             "1/K", "Pa/s", "µ", "deg", "rad")


def _lines(text: str) -> list[str]:
    return text.splitlines(keepends=True)


def bit_flip(raw, enc, rnd):
    """Flip one to eight random bits."""
    if not raw:
        return raw, enc
    b = bytearray(raw)
    for _ in range(rnd.randint(1, 8)):
        i = rnd.randrange(len(b))
        b[i] ^= 1 << rnd.randrange(8)
    return bytes(b), enc


def truncate(raw, enc, rnd):
    """Cut the file at a random byte (the head of the file, or all but its last bytes)."""
    if not raw:
        return raw, enc
    cut = rnd.randrange(len(raw)) if rnd.random() < 0.7 else len(raw) - rnd.randint(1, 16)
    return raw[: max(cut, 0)], enc


_INTERESTING = b"0123456789.,;\t\r\n -+eE#[]()\"'\x00\xff\xfe\xc3\xb0"


def insert_bytes(raw, enc, rnd):
    """Insert a run of 1-64 bytes: random ones, or digits, delimiters and line ends."""
    n = rnd.randint(1, 64)
    if rnd.random() < 0.5:
        run = bytes(rnd.randrange(256) for _ in range(n))
    else:
        run = bytes(rnd.choice(_INTERESTING) for _ in range(n))
    i = rnd.randint(0, len(raw))
    return raw[:i] + run + raw[i:], enc


def delete_bytes(raw, enc, rnd):
    """Delete a run of 1-256 bytes."""
    if not raw:
        return raw, enc
    i = rnd.randrange(len(raw))
    return raw[:i] + raw[i + rnd.randint(1, 256):], enc


def shuffle_lines(raw, enc, rnd):
    """Shuffle a window of lines, or swap two lines anywhere."""
    lines = _lines(decode(raw, enc))
    if len(lines) < 2:
        return raw, enc
    if rnd.random() < 0.5:
        i, j = rnd.randrange(len(lines)), rnd.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    else:
        a = rnd.randrange(len(lines))
        b = min(len(lines), a + rnd.randint(2, 12))
        window = lines[a:b]
        rnd.shuffle(window)
        lines[a:b] = window
    return encode("".join(lines), enc), enc


def duplicate_lines(raw, enc, rnd):
    """Repeat a run of 1-20 lines once or several times, in place or elsewhere."""
    lines = _lines(decode(raw, enc))
    if not lines:
        return raw, enc
    a = rnd.randrange(len(lines))
    run = lines[a : a + rnd.randint(1, 20)] * rnd.randint(1, 3)
    at = a if rnd.random() < 0.5 else rnd.randint(0, len(lines))
    lines[at:at] = run
    return encode("".join(lines), enc), enc


def _delimiter(text: str) -> str:
    counts = {d: text.count(d) for d in ("\t", ";", ",")}
    return max(counts, key=counts.get)


def swap_columns(raw, enc, rnd):
    """Swap two fields: on every line that has both (names, units and data together), or on
    the data rows only (the names now say the wrong thing)."""
    text = decode(raw, enc)
    d = _delimiter(text)
    lines = _lines(text)
    widths = [line.count(d) + 1 for line in lines]
    if max(widths, default=0) < 2:
        return raw, enc
    i, j = sorted(rnd.sample(range(max(widths)), 2))
    data_only = rnd.random() < 0.5
    out = []
    for line in lines:
        body = line.rstrip("\r\n")
        fields = body.split(d)
        if len(fields) > j and (not data_only or all(_NUMBER.fullmatch(fields[k].strip())
                                                      for k in (i, j))):
            fields[i], fields[j] = fields[j], fields[i]
        out.append(d.join(fields) + line[len(body):])
    return encode("".join(out), enc), enc


def reencode(raw, enc, rnd):
    """The same text in another encoding: UTF-16 LE/BE with or without BOM, cp1252, UTF-8
    with or without a BOM."""
    new = rnd.choice(ENCODINGS)
    return encode(decode(raw, enc), new), new


def decimal_swap(raw, enc, rnd):
    """Decimal points to commas (everywhere, or on one line), or commas between digits to
    points."""
    text = decode(raw, enc)
    mode = rnd.randrange(3)
    if mode == 0:
        text = re.sub(r"(?<=\d)\.(?=\d)", ",", text)
    elif mode == 1:
        lines = _lines(text)
        if lines:
            k = rnd.randrange(len(lines))
            lines[k] = re.sub(r"(?<=\d)\.(?=\d)", ",", lines[k])
        text = "".join(lines)
    else:
        text = re.sub(r"(?<=\d),(?=\d)", ".", text)
    return encode(text, enc), enc


def unit_replace(raw, enc, rnd):
    """One unit string, or every copy of it, replaced by one of another dimension, an unknown
    one or nothing."""
    text = decode(raw, enc)
    found = list(_UNIT.finditer(text))
    if not found:
        return raw, enc
    m = rnd.choice(found)
    new = rnd.choice(BAD_UNITS)
    if rnd.random() < 0.5:
        text = text[: m.start()] + new + text[m.end():]
    else:
        text = re.sub(r"(?<![\w°›ø/])" + re.escape(m.group(1)) + r"(?![\w/])", new, text)
    return encode(text, enc), enc


def extreme_number(raw, enc, rnd):
    """Replace one to three numbers, or every number on one line, by an extreme one."""
    text = decode(raw, enc)
    found = list(_NUMBER.finditer(text))
    if not found:
        return raw, enc
    if rnd.random() < 0.7:
        chosen = rnd.sample(found, min(len(found), rnd.randint(1, 3)))
    else:
        line_start = text.rfind("\n", 0, rnd.choice(found).start()) + 1
        line_end = text.find("\n", line_start)
        line_end = len(text) if line_end < 0 else line_end
        chosen = [m for m in found if line_start <= m.start() < line_end]
    value = rnd.choice(EXTREMES)
    pieces, pos = [], 0
    for m in sorted(chosen, key=lambda m: m.start()):
        pieces += [text[pos : m.start()], value if rnd.random() < 0.8 else rnd.choice(EXTREMES)]
        pos = m.end()
    return encode("".join([*pieces, text[pos:]]), enc), enc


def long_line(raw, enc, rnd):
    """Insert a line of 2 kB to 1.2 MB (numbers and delimiters, letters, one digit run, blanks,
    brackets), or make an existing line that long."""
    text = decode(raw, enc)
    size = rnd.choice((2_000, 70_000, 1_200_000))
    d = _delimiter(text)
    pattern = rnd.choice((f"1.5{d}", "abc", "7", f"{d}", "1e-999 ", " ", "(", "°"))
    # The run may end in a character that spoils it as a number, a unit or a name.
    filler = (pattern * (size // len(pattern) + 1))[:size] + rnd.choice(("", "", "x", ")", "e"))
    lines = _lines(text)
    k = rnd.randint(0, len(lines))
    if lines and rnd.random() < 0.5:
        k = min(k, len(lines) - 1)
        body = lines[k].rstrip("\r\n")
        lines[k] = body + filler + lines[k][len(body):]
    else:
        lines.insert(k, filler + "\n")
    return encode("".join(lines), enc), enc


def nul(raw, enc, rnd):
    """Insert one to three NUL bytes, or overwrite bytes with them."""
    b = bytearray(raw)
    for _ in range(rnd.randint(1, 3)):
        i = rnd.randint(0, len(b))
        if rnd.random() < 0.5 or i == len(b):
            b.insert(i, 0)
        else:
            b[i] = 0
    return bytes(b), enc


def cr_only(raw, enc, rnd):
    """Every line end a lone CR, or only part of the file's."""
    text = decode(raw, enc).replace("\r\n", "\n")
    if rnd.random() < 0.7:
        text = text.replace("\n", "\r")
    else:
        cut = rnd.randint(0, len(text))
        text = text[:cut] + text[cut:].replace("\n", "\r")
    return encode(text, enc), enc


#: Values a JSON node may be replaced by: every JSON type, NaN and Infinity literals, deep nesting,
#: a long string, numbers at and beyond the float range.
_JSON_VALUES = (None, True, 0, -1, 1e308, 1e-320, "", "x" * 5000, [], {}, [None], {"": None},
                [[[[[[[[[[[]]]]]]]]]]], float("nan"), float("inf"), "NaN", "1e309", [1.0, 2.0],
                {"Name": None, "Id": None}, 12345678901234567890)


def _json_nodes(doc, path=()) -> Iterator[tuple]:
    yield path
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _json_nodes(v, (*path, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc[:50]):
            yield from _json_nodes(v, (*path, i))


def json_node(raw, enc, rnd):
    """Replace a node of the JSON document by a value of another type, delete a key, or nest
    the document 2000 levels deep."""
    try:
        doc = json.loads(decode(raw, enc))
    except (ValueError, RecursionError):  # not JSON (any more), or nested by this operator
        return raw, enc
    if rnd.random() < 0.05:
        return encode("[" * 2000 + json.dumps(doc) + "]" * 2000, enc), enc
    nodes = list(_json_nodes(doc))
    path = rnd.choice(nodes)
    if not path:
        doc = rnd.choice(_JSON_VALUES)
    else:
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        if isinstance(parent, dict) and rnd.random() < 0.2:
            del parent[path[-1]]
        else:
            parent[path[-1]] = rnd.choice(_JSON_VALUES)
    return encode(json.dumps(doc), enc), enc


OPERATORS: dict[str, Operator] = {
    "bit_flip": bit_flip,
    "truncate": truncate,
    "insert_bytes": insert_bytes,
    "delete_bytes": delete_bytes,
    "shuffle_lines": shuffle_lines,
    "duplicate_lines": duplicate_lines,
    "swap_columns": swap_columns,
    "reencode": reencode,
    "decimal_swap": decimal_swap,
    "unit_replace": unit_replace,
    "extreme_number": extreme_number,
    "long_line": long_line,
    "nul": nul,
    "cr_only": cr_only,
    "json_node": json_node,
}


def operators_of(family: str) -> tuple[str, ...]:
    """The operators that apply to a family (the JSON one only to JSON)."""
    return tuple(n for n in OPERATORS if n != "json_node" or family == "trios_json")


def mutate(seed: Seed, names: list[str], rnd: random.Random) -> bytes:
    """Apply the operators ``names`` to ``seed`` in order, drawing their choices from ``rnd``."""
    raw, enc = seed.data, seed.encoding
    for name in names:
        raw, enc = OPERATORS[name](raw, enc, rnd)
    return raw


# ------------------------------------------------------------------------------------------------
# The property


class _Overrun(BaseException):
    """Raised by the alarm inside a load that runs past its bound (not an Exception, so that no
    ``except Exception`` of the loader can swallow it)."""


@contextlib.contextmanager
def _deadline(seconds: float):
    """Interrupt the block after ``seconds`` with :class:`_Overrun` (main thread only; the
    measured time is checked in any case)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_alarm(signum, frame):
        raise _Overrun

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@dataclass(frozen=True)
class Outcome:
    """What one load gave: ``loaded``, ``refused`` or ``failure`` (with what went wrong)."""

    status: str
    detail: str = ""


def _where(exc: BaseException) -> str:
    frames = traceback.extract_tb(exc.__traceback__)
    inside = [f for f in frames if "plgafit" in f.filename] or frames
    return " <- ".join(f"{Path(f.filename).name}:{f.lineno} {f.name}" for f in inside[-1:-4:-1])


def run_one(path: Path, data: bytes) -> Outcome:
    """Write ``data`` to ``path``, load it, and judge the result by the suite's property."""
    path.write_bytes(data)
    folder = sorted(path.parent.iterdir())
    problems = []
    status = "failure"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            with _deadline(LOAD_SECONDS):
                m = plgafit.io.load(path)
        except _Overrun:
            problems.append(f"load still running after {LOAD_SECONDS:g} s")
        except PlgafitError as exc:
            status = "refused"
            if str(path) not in str(exc):
                problems.append(f"message does not name the file: {exc}")
        except Exception as exc:
            problems.append(f"{type(exc).__name__}: {str(exc)[:300]} at {_where(exc)}")
        else:
            status = "loaded"
            problems += _measurement_problems(m)
    for w in caught:
        if not issubclass(w.category, PlgafitWarning):
            problems.append(f"{w.category.__name__} {w.message} at "
                            f"{Path(w.filename).name}:{w.lineno}")
    if path.read_bytes() != data:
        problems.append("the input file was modified")
    if sorted(path.parent.iterdir()) != folder:
        problems.append("the load added or removed files next to its input")
    if problems:
        return Outcome("failure", "; ".join(problems))
    return Outcome(status, "")


def _measurement_problems(m) -> list[str]:
    """A loaded measurement holds rows, and no SI value is infinite (that would be a number
    made up without saying so: BAD_INPUTS.md, the first rule)."""
    if not isinstance(m, Measurement):
        return [f"load returned {type(m).__name__}, not a Measurement"]
    out = []
    if m.n_points < 1:
        out.append("a measurement without rows")
    if np.isinf(np.asarray(m.temperatures, dtype=float)).any():
        out.append(f"an infinite nominal temperature: {m.temperatures}")
    for step in m.steps:
        for name in step._arrays:
            values = np.asarray(getattr(step, name), dtype=float)
            if np.isinf(values).any():
                out.append(f"step '{step.name}': {name} holds an infinite value")
    return out


# ------------------------------------------------------------------------------------------------
# The seeded campaign


@dataclass(frozen=True)
class Case:
    """One input of the campaign, reproducible from its family and index alone."""

    family: str
    index: int
    seed: Seed
    operators: tuple[str, ...]

    def data(self) -> bytes:
        """The mutated bytes (the operators draw from the case's own random stream)."""
        return mutate(self.seed, list(self.operators), _case_random(self.family, self.index, 1))

    def __str__(self) -> str:
        return f"{self.family} #{self.index}: {self.seed.name} <- {' + '.join(self.operators)}"


def _case_random(family: str, index: int, stream: int) -> random.Random:
    # A string seed is hashed with SHA-512 by random.Random: the same stream on every run.
    return random.Random(f"plgafit-fuzz/{family}/{index}/{stream}")


def campaign(family: str, size: int = CAMPAIGN_SIZE) -> Iterator[Case]:
    """The first ``size`` cases of a family: each seed unchanged, then seeded mutants."""
    seeds = family_seeds()[family]
    names = operators_of(family)
    for index in range(size):
        if index < len(seeds):
            yield Case(family, index, seeds[index], ())
            continue
        rnd = _case_random(family, index, 0)
        chain = tuple(rnd.choice(names) for _ in range(rnd.choice((1, 1, 1, 2, 2, 3))))
        yield Case(family, index, rnd.choice(seeds), chain)


@dataclass
class Tally:
    """Counts of one family's campaign."""

    family: str
    inputs: int = 0
    loaded: int = 0
    refused: int = 0
    slowest: float = 0.0
    seconds: float = 0.0

    def __post_init__(self) -> None:
        self.failures: list[tuple[Case, Outcome]] = []


def run_campaign(family: str, folder: Path, size: int = CAMPAIGN_SIZE) -> Tally:
    """Run the campaign of ``family`` with its inputs written into ``folder``."""
    tally = Tally(family)
    start = time.perf_counter()
    for case in campaign(family, size):
        one = time.perf_counter()  # reported in the campaign's table, never asserted
        outcome = run_one(folder / f"input{case.seed.suffix}", case.data())
        tally.slowest = max(tally.slowest, time.perf_counter() - one)
        (folder / f"input{case.seed.suffix}").unlink()
        tally.inputs += 1
        if outcome.status == "loaded":
            tally.loaded += 1
        elif outcome.status == "refused":
            tally.refused += 1
        else:
            tally.failures.append((case, outcome))
    tally.seconds = time.perf_counter() - start
    return tally


def _failure_report(failures) -> str:
    shown = "\n".join(f"{case}\n    {outcome.detail}" for case, outcome in failures[:10])
    return f"{len(failures)} failure(s):\n{shown}"


# ------------------------------------------------------------------------------------------------
# Tests

_FIXTURE = HealthCheck.function_scoped_fixture


@pytest.mark.parametrize("family", FAMILIES)
def test_every_seed_loads_or_is_refused_as_documented(tmp_path, family):
    # The unmutated seeds: the real files of other kinds are refused (FORMATS.md §1.2, §1.4,
    # §4.1), everything else loads.
    refused = {"creep_experiment", "dataset.json", "example_file"}
    for seed in family_seeds()[family]:
        outcome = run_one(tmp_path / f"seed{seed.suffix}", seed.data)
        assert outcome.status == ("refused" if seed.name in refused else "loaded"), (
            seed.name, outcome.detail)


@st.composite
def _mutants(draw, family: str):
    seeds = family_seeds()[family]
    seed = draw(st.sampled_from(seeds))
    chain = draw(st.lists(st.sampled_from(operators_of(family)), min_size=1, max_size=3))
    rnd = draw(st.randoms(use_true_random=False))
    return seed.name, chain, mutate(seed, chain, rnd), seed.suffix


@pytest.mark.parametrize("family", FAMILIES)
def test_mutants_load_or_are_refused_cleanly(tmp_path, family):
    # 60 inputs per family, 420 in all: the default tier's share, a few seconds on 2 cores.
    # Derandomized, so every run (and CI) draws the same inputs: a new failure is found by a
    # campaign and fixed with a test, never by a red CI on an unrelated commit.
    @settings(max_examples=60, deadline=None, database=None, derandomize=True,
              suppress_health_check=[_FIXTURE])
    @given(mutant=_mutants(family))
    def check(mutant):
        name, chain, data, suffix = mutant
        outcome = run_one(tmp_path / f"mutant{suffix}", data)
        assert outcome.status != "failure", f"{name} <- {' + '.join(chain)}: {outcome.detail}"

    check()


def _fake_loads(seed_measurement):
    """Stand-ins for :func:`plgafit.io.load`, one per outcome the property must tell apart."""
    from dataclasses import replace

    from plgafit.errors import LoaderError, LoaderWarning

    def infinite():
        step = seed_measurement.relaxations[0]
        time_ = np.array(step.time)
        time_[-1] = np.inf
        return replace(seed_measurement, relaxations=(replace(step, time=time_),))

    def sleep(path):
        time.sleep(30)  # far past the bound the test sets

    def warn_and(category, result):
        def fake(path):
            warnings.warn("a warning", category, stacklevel=1)
            return result(path)
        return fake

    def refuse(path):
        raise LoaderError(path, "refused")

    return {
        "loaded": ("loaded", lambda path: seed_measurement),
        "refused": ("refused", refuse),
        "plgafit warning": ("loaded", warn_and(LoaderWarning, lambda path: seed_measurement)),
        "traceback": ("KeyError: 'x'", lambda path: {}["x"]),
        "numpy warning": ("RuntimeWarning", warn_and(RuntimeWarning, refuse)),
        "modified input": ("modified", lambda path: path.write_bytes(b"x") and refuse(path)),
        "file left behind": ("added or removed", lambda path: (
            path.with_suffix(".cache").write_bytes(b"") or refuse(path))),
        "nameless message": ("does not name the file", lambda path: refuse(None)),
        "hang": ("still running", sleep),
        "not a measurement": ("not a Measurement", lambda path: None),
        "infinite value": ("infinite value", lambda path: infinite()),
    }


@pytest.mark.parametrize("fault", list(_fake_loads(None)))
def test_the_property_tells_every_outcome_apart(tmp_path, monkeypatch, fault):
    # The oracle itself: each stand-in load breaks the property in one way (or keeps it).
    seed = family_seeds()["plgafit_tidy"][0]
    assert seed.name == "synth stress_relaxation"
    measurement = plgafit.io.load(_write(tmp_path / "seed" / "seed.csv", seed.data))
    expected, fake = _fake_loads(measurement)[fault]
    monkeypatch.setattr(plgafit.io, "load", fake)
    monkeypatch.setattr(sys.modules[__name__], "LOAD_SECONDS", 0.2)  # the hang's bound
    # the alarm stops the hang's 30 s sleep at 0.2 s: without it the load would return and the
    # outcome would not name the overrun
    outcome = run_one(tmp_path / "input.csv", b"1,2\n")
    if expected in ("loaded", "refused"):
        assert (outcome.status, outcome.detail) == (expected, "")
    else:
        assert outcome.status == "failure" and expected in outcome.detail, outcome


def _write(path: Path, data: bytes) -> Path:
    path.parent.mkdir()
    path.write_bytes(data)
    return path


@pytest.mark.parametrize("name", OPERATORS)
def test_every_operator_changes_what_it_is_given(name):
    # An operator that returns its input unchanged tests nothing. A few draws are no-ops by
    # design (a re-encoding into the seed's own encoding, 1 in 7; a unit replaced by itself,
    # 1 in 19; two equal cells swapped): 15 of 20 draws must change the bytes.
    family = "trios_json" if name == "json_node" else "trios_text"
    seed = next(s for s in family_seeds()[family] if s.name.startswith("synth"))
    changed = sum(OPERATORS[name](seed.data, seed.encoding, random.Random(k))[0] != seed.data
                  for k in range(20))
    assert changed >= 15, (name, changed)


def test_the_campaign_is_the_same_on_every_run():
    first = [(str(c), c.data()) for c in campaign("table", 40)]
    assert first == [(str(c), c.data()) for c in campaign("table", 40)]
    assert len({data for _, data in first}) > 30  # and its inputs differ from each other


def test_the_report_counts_every_input(capsys):
    assert main(["--report", "--size", "12", "--family", "table"]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if line.startswith("| table |"))
    seeds, inputs, loaded, refused, failures = (int(x) for x in row.split("|")[2:7])
    assert (seeds, inputs, failures) == (3, 12, 0) and loaded + refused == inputs


@pytest.mark.slow
@pytest.mark.parametrize("family", FAMILIES)
def test_seeded_campaign_is_clean(tmp_path, family):
    tally = run_campaign(family, tmp_path)
    assert tally.inputs == CAMPAIGN_SIZE
    assert not tally.failures, _failure_report(tally.failures)


def report(size: int = CAMPAIGN_SIZE, families=FAMILIES) -> str:
    """The counts of the campaign of each family, as a Markdown table for an issue note."""
    rows = ["| family | seeds | inputs | loaded | refused | failures | slowest load | time |",
            "|---|---|---|---|---|---|---|---|"]
    details = []
    with tempfile.TemporaryDirectory() as tmp:
        for family in families:
            t = run_campaign(family, Path(tmp), size)
            rows.append(f"| {family} | {len(family_seeds()[family])} | {t.inputs} | {t.loaded} "
                        f"| {t.refused} | {len(t.failures)} | {t.slowest * 1e3:.0f} ms "
                        f"| {t.seconds:.1f} s |")
            if t.failures:
                details.append(_failure_report(t.failures))
    return "\n".join(rows + details) + "\n"


def main(argv: list[str] | None = None) -> int:
    """``--report``: run the slow campaign and write its counts to stdout."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--report", action="store_true", help="run the campaign, print counts")
    parser.add_argument("--size", type=int, default=CAMPAIGN_SIZE, help="inputs per family")
    parser.add_argument("--family", action="append", choices=FAMILIES,
                        help="only this family (repeatable)")
    args = parser.parse_args(argv)
    if not args.report:
        parser.print_help()
        return 2
    sys.stdout.write(report(args.size, tuple(args.family or FAMILIES)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
