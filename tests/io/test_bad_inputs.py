"""Bad inputs for :func:`plgafit.io.load`, one test (or parametrized group) per row of
docs/BAD_INPUTS.md F1-F12 and V1-V8 that applies to a loader.

Every input is written by the test into ``tmp_path`` (see ``conftest.InputDir``). An error test
checks the exception class, the file name and the exact 1-based line (counting comment and header
lines) in the message, the column where one applies, and that the directory and the input bytes
are unchanged. A success test checks SI values computed by hand.

Rows not covered here: F1 "a single data row" and "need >= k points" (the loader cannot know the
number of fit parameters: that check belongs to the fitter), F10 (a > 500 MB file is too slow for
this suite: benchmarks/loader_benchmark.py measures large files), V3 and V9-V11 (fitter rows).
"""

from __future__ import annotations

import functools
import io

import numpy as np
import openpyxl
import pytest

from plgafit.errors import LoaderError, LoaderWarning
from plgafit.types import DroppedRow

# Relative tolerance of every "exact" SI comparison. The loader parses each decimal literal to a
# double (pandas' default "high" converter is not guaranteed correctly rounded, only its
# "round_trip" mode is: allow it 1 ulp) and applies the unit once (a multiplication by the scale
# or an addition of the offset: 1/2 ulp); the hand-written expected literal is itself the nearest
# double (1/2 ulp). That bounds the error by 2 ulp, and one ulp is at most eps times the value.
EXACT = 2 * np.finfo(float).eps


def assert_si(actual, expected) -> None:
    """SI values equal to the hand-computed ones up to the rounding of parse and unit (EXACT)."""
    actual = np.asarray(actual)
    assert actual.dtype == np.float64  # never an object/str column reaching a fitter (F4, F6)
    np.testing.assert_allclose(actual, expected, rtol=EXACT, atol=0)


# ------------------------------------------------------------------------------------------------
# Input builders. Tidy files open with two comment lines, so the header is on line 3 and the
# first data row on line 4.

TIDY = "# plgafit tidy csv v1\n# kind: {kind}\n"
SR_KIND = TIDY.format(kind="stress_relaxation")
SR_HEADER = ("time [s]", "stress [MPa]", "strain [%]", "temperature [°C]")
SR_ROWS = (
    ("0.5", "1.25", "1.0", "40.0"),
    ("1.0", "1.0", "1.0", "40.0"),
    ("2.0", "0.75", "1.0", "40.0"),
    ("4.0", "0.5", "1.0", "40.0"),
)
# SR_ROWS in SI, by hand: s; MPa x 1e6 = Pa; % x 1e-2; °C + 273.15 = K.
SR_TIME = [0.5, 1.0, 2.0, 4.0]
SR_STRESS = [1.25e6, 1.0e6, 0.75e6, 0.5e6]
SR_STRAIN = [0.01] * 4
SR_TEMPERATURE = [313.15] * 4
SR_LINES = [4, 5, 6, 7]

DMA_KIND = TIDY.format(kind="dma_frequency_sweep")
DMA_HEADER = ("frequency [Hz]", "storage modulus [MPa]", "loss modulus [MPa]", "temperature [°C]")
DMA_ROWS = (
    ("0.1", "1200", "100", "25.0"),
    ("1", "1500", "120", "25.0"),
    ("10", "1800", "150", "25.0"),
)

CA_KIND = TIDY.format(kind="contact_angle")
CA_HEADER = ("sample", "spot", "liquid", "angle left [°]", "angle right [°]")
CA_ROWS = (
    ("A", "1", "water", "70.5", "71.5"),
    ("A", "2", "water", "72.0", "73.0"),
    ("B", "1", "diiodomethane", "40.0", "41.0"),
)

TGA_KIND = TIDY.format(kind="tga_isothermal")


def table(kind_lines: str, header, rows, sep: str = ",") -> str:
    """A delimited table: the comment lines, one header row, one line per row, LF endings."""
    return kind_lines + sep.join(header) + "\n" + "".join(sep.join(r) + "\n" for r in rows)


def sr_text(rows=SR_ROWS, sep: str = ",", header=SR_HEADER) -> str:
    return table(SR_KIND, header, rows, sep)


def replace_cell(rows, i: int, j: int, value: str):
    """``rows`` with cell ``[i][j]`` replaced (row 0 is the first data row)."""
    out = [list(r) for r in rows]
    out[i][j] = value
    return [tuple(r) for r in out]


def tga_text(mass_unit: str = " [mg]", mass=None, extra_rows=()) -> str:
    """An isothermal TGA run: 25 -> 55 °C at 10 K/min (3 min), then a 21 min hold at 55 °C.

    Sampled every 6 s (0.1 min), 241 rows; row i is on line 4 + i. The loader calls a stretch a
    hold when the temperature changes by less than 0.5 K/min for at least 1 min (tga_segments):
    21 min at constant 55.0 °C is clearly one, the 10 K/min ramp clearly is not. The default mass
    decays from 10 mg by 0.5 mg with a 5 min time constant. ``mass(i, t_min)`` overrides it.
    """
    rows = []
    for i in range(241):
        t = i * 0.1
        temperature = min(25.0 + 10.0 * t, 55.0)
        m = mass(i, t) if mass is not None else 10.0 - 0.5 * (1.0 - np.exp(-t / 5.0))
        rows.append((f"{t:.1f}", f"{temperature:.1f}", f"{m:.6f}"))
    rows += list(extra_rows)
    return table(TGA_KIND, ("time [min]", "temperature [°C]", f"mass{mass_unit}"), rows)


def xlsx_bytes(rows, sheet: str = "Drops") -> bytes:
    """An .xlsx workbook whose cells are written as given: str cells stay text ("General")."""
    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = sheet
    for r in rows:
        ws.append(list(r))
    buf = io.BytesIO()
    wb.save(buf)
    return buf.getvalue()


# ================================================================================================
# F1 empty file, header only


@pytest.mark.parametrize(
    "content",
    [b"", b"  \r\n\t\n", b"\xef\xbb\xbf", b"\xff\xfe", SR_KIND.encode()],
    ids=["empty", "blank-lines", "utf8-bom-only", "utf16-bom-only", "comments-only"],
)
def test_F1_empty_file(inputs, content):
    path = inputs.write("empty.csv", content)
    exc = inputs.error(path, line=None, kind="stress_relaxation")
    assert "no data rows" in str(exc)


@pytest.mark.parametrize(
    ("text", "line"),
    [
        # The header is line 3; the error points at line 4, where the first data row belongs.
        (sr_text(rows=()), 4),
        (sr_text(rows=()) + "\n   \n", 4),
        # Names on line 3, bare units on line 4 (F9): the first data row belongs on line 5.
        (SR_KIND + "time,stress,strain,temperature\ns,MPa,%,°C\n", 5),
    ],
    ids=["header-only", "header-and-blank-lines", "header-and-unit-row"],
)
def test_F1_header_only(inputs, text, line):
    path = inputs.write("header_only.csv", text)
    exc = inputs.error(path, line=line)
    assert "no data rows" in str(exc)


# ================================================================================================
# F2 BOMs, UTF-16, 8-bit code pages


@pytest.mark.parametrize(
    ("bom", "codec", "newline", "encoding"),
    [
        (b"\xef\xbb\xbf", "utf-8", "\n", "utf-8-sig"),
        (b"\xff\xfe", "utf-16-le", "\r\n", "utf-16-le"),
        (b"\xfe\xff", "utf-16-be", "\r\n", "utf-16-be"),
    ],
    ids=["utf8-bom", "utf16le-bom", "utf16be-bom"],
)
def test_F2_bom_column_names_clean(inputs, bom, codec, newline, encoding):
    # No comment lines: the BOM sits right before the first column name, where it would end up
    # glued to it ('\ufefftime') if the decoder kept it. Instrument exports use CRLF with UTF-16.
    text = table("", SR_HEADER, SR_ROWS).replace("\n", newline)
    path = inputs.write("bom.csv", bom + text.encode(codec))
    m = inputs.load(path, kind="stress_relaxation")
    assert m.meta.source.encoding == encoding
    names = {c.quantity: (c.name, c.unit) for c in m.meta.columns}
    assert names == {
        "time": ("time", "s"), "stress": ("stress", "MPa"), "strain": ("strain", "%"),
        "temperature": ("temperature", "°C"),
    }
    assert not any("\ufeff" in c.name for c in m.meta.columns)
    (step,) = m.steps
    assert_si(step.time, SR_TIME)
    assert_si(step.stress, SR_STRESS)
    assert_si(step.temperature, SR_TEMPERATURE)
    assert step.lines.tolist() == [2, 3, 4, 5]


def test_F2_bom_before_tidy_marker(inputs):
    # The tidy format is sniffed from its first line; a BOM in front must not hide it.
    path = inputs.write("bom_tidy.csv", b"\xef\xbb\xbf" + sr_text().encode())
    m = inputs.load(path)
    assert m.meta.source.format == "plgafit_tidy"
    assert m.kind == "stress_relaxation"
    assert_si(m.steps[0].stress, SR_STRESS)


@pytest.mark.parametrize("codec", ["cp1252", "latin-1"])
def test_F2_8bit_degree_and_micro_signs(inputs, codec):
    # "°" (0xB0) and "µ" (0xB5) are the same byte in cp1252 and Latin-1; the loader names the
    # 8-bit code page it used (cp1252) and must recognise both unit symbols.
    text = tga_text(mass_unit=" [µg]", mass=lambda i, t: 1000.0 if i < 120 else 990.0)
    path = inputs.write("tga_8bit.csv", text, encoding=codec)
    m = inputs.load(path)
    assert m.meta.source.encoding == "cp1252"
    units = {c.quantity: (c.name, c.unit) for c in m.meta.columns}
    assert units["temperature"] == ("temperature", "°C")
    assert units["mass"] == ("mass", "µg")
    # 1000 µg = 1e-6 kg; 990 µg = 9.9e-7 kg; 25.0 °C = 298.15 K, 55.0 °C = 328.15 K.
    assert_si(m.run.mass[[0, 119, 120, 240]], [1e-6, 1e-6, 9.9e-7, 9.9e-7])
    assert_si(m.run.temperature[[0, 240]], [298.15, 328.15])
    assert_si(m.temperatures, [328.15])


# ================================================================================================
# F3 undecodable bytes, binary files


def test_F3_png_given_as_csv(inputs):
    # PNG signature (8 bytes, LFs at offsets 5 and 7) and the start of the IHDR chunk, whose
    # length field begins with NUL bytes at offset 8, on line 3.
    png = b"\x89PNG\r\n\x1a\n" + b"\x00\x00\x00\rIHDR\x00\x00\x01\x00" + bytes(range(256))
    path = inputs.write("image.csv", png)
    exc = inputs.error(path, line=3)
    assert "byte offset 8" in str(exc)


def test_F3_control_byte_in_text(inputs):
    # A BEL byte (0x07) inside row 3 (line 6): not a text export.
    head = sr_text(rows=SR_ROWS[:2]).encode()
    data = head + b"2.0,0.7\x075,1.0,40.0\n"
    path = inputs.write("bell.csv", data)
    exc = inputs.error(path, line=6)
    assert f"byte offset {len(head) + 7}" in str(exc)  # 7 = len("2.0,0.7")


@pytest.mark.parametrize("bom", [b"", b"\xef\xbb\xbf"], ids=["no-bom", "utf8-bom"])
def test_F3_invalid_utf8_after_valid_utf8(inputs, bom):
    # The header holds "°C" as valid UTF-8 (C2 B0); row 5 (line 8) holds a lone 0xFF: a damaged
    # UTF-8 file, not a cp1252 one. The offset counts from the first byte of the file (the BOM).
    head = bom + sr_text().encode()
    data = head + b"8.0,\xff,1.0,40.0\n"
    path = inputs.write("damaged.csv", data)
    exc = inputs.error(path, line=8)
    assert f"byte offset {len(head) + 4}" in str(exc)  # 4 = len("8.0,")
    assert "UTF-8" in str(exc)


# ================================================================================================
# F4 decimal comma


DELIMS = pytest.mark.parametrize("sep", [";", "\t"], ids=["semicolon", "tab"])


@DELIMS
def test_F4_decimal_comma(inputs, sep):
    rows = [("0,5", "1,25", "1,0", "40,0"), ("1,0", "0,75", "1,0", "40,5"),
            ("2,0", "0,5", "0,5", "41,0")]
    path = inputs.write("comma.csv", sr_text(rows, sep))
    m = inputs.load(path)
    assert m.meta.source.decimal == ","
    (step,) = m.steps
    assert_si(step.time, [0.5, 1.0, 2.0])
    assert_si(step.stress, [1.25e6, 0.75e6, 0.5e6])
    assert_si(step.strain, [0.01, 0.01, 0.005])
    assert_si(step.temperature, [313.15, 313.65, 314.15])


@DELIMS
def test_F4_decimal_comma_scientific(inputs, sep):
    # pandas #31920: "3,5E-1" with decimal="," must not become a string.
    rows = [("5,0E-1", "3,5E-1", "1,0", "40,0"), ("1,0E+0", "2,5e-1", "1,0", "40,0"),
            ("2,0E0", "1,25E+0", "1,0", "40,0")]
    path = inputs.write("comma_sci.csv", sr_text(rows, sep))
    m = inputs.load(path)
    (step,) = m.steps
    assert_si(step.time, [0.5, 1.0, 2.0])
    assert_si(step.stress, [3.5e5, 2.5e5, 1.25e6])  # MPa x 1e6


@DELIMS
def test_F4_thousands_separator(inputs, sep):
    header = ("time [s]", "stress [kPa]", "strain [%]", "temperature [°C]")
    rows = [("0,5", "1.234,5", "1,0", "40,0"), ("1,0", "1.000,0", "1,0", "40,0"),
            ("2,0", "999,5", "1,0", "40,0"), ("4,0", "1.000.250,5", "1,0", "40,0")]
    path = inputs.write("thousands.csv", sr_text(rows, sep, header))
    m = inputs.load(path)
    assert m.meta.source.decimal == ","
    # "1.234,5" kPa = 1234.5 kPa = 1.2345e6 Pa; "1.000.250,5" kPa = 1.0002505e9 Pa.
    assert_si(m.steps[0].stress, [1.2345e6, 1.0e6, 9.995e5, 1.0002505e9])


def test_F4_thousands_separator_recorded_in_source(inputs):
    header = ("time [s]", "stress [kPa]", "strain [%]", "temperature [°C]")
    rows = [("0,5", "1.234,5", "1,0", "40,0"), ("1,0", "1.000,0", "1,0", "40,0")]
    path = inputs.write("thousands.csv", sr_text(rows, ";", header))
    m = inputs.load(path)
    assert (m.meta.source.decimal, m.meta.source.thousands) == (",", ".")


# ================================================================================================
# F5 mixed decimal marks


COMMA_ROWS = [("0,5", "1,25", "1,0", "40,0"), ("1,0", "1,0", "1,0", "40,0"),
              ("2,0", "0,75", "1,0", "40,0"), ("4,0", "0,5", "1,0", "40,0")]
POINT_ROWS = [tuple(c.replace(",", ".") for c in r) for r in COMMA_ROWS]


def test_F5_point_among_commas(inputs):
    rows = replace_cell(COMMA_ROWS, 2, 1, "0.75")  # row 3 = line 6, column 'stress'
    path = inputs.write("point_in_commas.csv", sr_text(rows, ";"))
    exc = inputs.error(path, line=6, column="stress")
    assert "mixed decimal marks" in str(exc)
    assert exc.found == "0.75"


def test_F5_comma_among_points(inputs):
    rows = replace_cell(POINT_ROWS, 2, 1, "0,75")  # row 3 = line 6, column 'stress'
    path = inputs.write("comma_in_points.csv", sr_text(rows, ";"))
    exc = inputs.error(path, line=6, column="stress")
    assert "mixed decimal marks" in str(exc)
    assert exc.found == "0,75"


def test_F5_comma_among_points_after_sniff_window(inputs):
    # The decimal mark is guessed from the first 64 KiB of data (Block.number_format); the comma
    # is placed after that window, so only the strict whole-file parse can find it.
    n = 6000
    rows = [(f"{k + 1}.0", "0.5", "1.0", "40.0") for k in range(n)] + [(f"{n + 1}.0", "0,5",
                                                                          "1.0", "40.0")]
    text = sr_text(rows, ";")
    data_start = text.index("\n", text.index("time [s]")) + 1
    assert text.index("0,5") - data_start > 64 * 1024  # really outside the sniffed window
    path = inputs.write("late_comma.csv", text)
    exc = inputs.error(path, line=4 + n, column="stress")
    assert "mixed decimal marks" in str(exc)


def test_F5_bare_point_among_thousands_grouped(inputs):
    header = ("time [s]", "stress [kPa]", "strain [%]", "temperature [°C]")
    rows = [("0,5", "1.234,5", "1,0", "40,0"), ("1,0", "1.5", "1,0", "40,0"),
            ("2,0", "999,5", "1,0", "40,0")]
    path = inputs.write("bare_point.csv", sr_text(rows, ";", header))
    exc = inputs.error(path, line=5, column="stress")
    assert exc.found == "1.5"


# ================================================================================================
# F6 a bad token far into the file


F6_ROWS = 70010
F6_BAD_ROW = 70000  # past pandas' first 65 536-row chunk (pandas #43074, #68706)
F6_LINE = 3 + F6_BAD_ROW  # two comment lines and the header before data row 1
MISSING_TYPE_TOKENS = ["n/a", "---", "OVER", "-1.#IND"]


@functools.cache
def _f6_rows() -> tuple[str, ...]:
    # Integer times (exact in binary) and a constant 0.5 MPa stress.
    return tuple(f"{k + 1},0.5,1.0,40.0\n" for k in range(F6_ROWS))


def f6_text(token: str) -> str:
    rows = list(_f6_rows())
    rows[F6_BAD_ROW - 1] = f"{F6_BAD_ROW},{token},1.0,40.0\n"
    return SR_KIND + ",".join(SR_HEADER) + "\n" + "".join(rows)


@pytest.mark.parametrize("token", [*MISSING_TYPE_TOKENS, "1.2.3"])
def test_F6_non_numeric_token_far_into_file(inputs, token):
    path = inputs.write("long.csv", f6_text(token))
    exc = inputs.error(path, line=F6_LINE, column="stress")
    assert exc.found == token
    assert repr(token) in str(exc)


@pytest.mark.parametrize("token", MISSING_TYPE_TOKENS)
def test_F6_nan_policy_omit_drops_missing_tokens(inputs, token):
    path = inputs.write("long.csv", f6_text(token))
    m = inputs.load(path, nan_policy="omit")
    (step,) = m.steps
    assert m.meta.dropped == (DroppedRow(F6_LINE, "missing value in column 'stress'"),)
    assert "dropped 1 row(s): missing values (nan_policy='omit')" in m.meta.warnings
    keep = np.arange(1, F6_ROWS + 1) != F6_BAD_ROW
    assert_si(step.time, np.arange(1.0, F6_ROWS + 1)[keep])
    assert_si(step.stress, np.full(F6_ROWS - 1, 0.5e6))
    assert F6_LINE not in step.lines
    assert step.lines[F6_BAD_ROW - 1] == F6_LINE + 1  # rows after the gap keep their own lines


def test_F6_malformed_number_is_error_even_with_omit(inputs):
    # "1.2.3" is not a way of saying "no value": omit must not swallow it.
    path = inputs.write("long.csv", f6_text("1.2.3"))
    exc = inputs.error(path, line=F6_LINE, column="stress", nan_policy="omit")
    assert "not a number" in str(exc)


# ================================================================================================
# F7 delimiters and field counts


@pytest.mark.parametrize(
    "bad_row",
    ["2.0\t0.75\t1.0", "2.0 0.75\t1.0\t40.0", "2.0;0.75\t1.0\t40.0", "2.0\t0.75\t1.0\t40.0\t9.9"],
    ids=["missing-field", "space-instead-of-tab", "mixed-delimiters", "extra-field"],
)
def test_F7_wrong_field_count(inputs, bad_row):
    text = sr_text(SR_ROWS[:2], "\t") + bad_row + "\n" + "\t".join(SR_ROWS[3]) + "\n"
    path = inputs.write("ragged.tsv", text)
    exc = inputs.error(path, line=6)  # row 3; no single column is to blame
    assert "wrong number of fields" in str(exc)


@pytest.mark.parametrize(
    ("header", "rows", "line"),
    [
        (SR_HEADER, replace_cell(SR_ROWS, 0, 3, "40.0\t9.9"), 4),
        ((*SR_HEADER, "force [N]"), replace_cell([(*r, "1.0") for r in SR_ROWS], 2, 4,
                                                 "1.0\t9.9"), 6),
    ],
    ids=["first-row", "unused-column"],
)
def test_F7_extra_field(inputs, header, rows, line):
    path = inputs.write("extra.tsv", sr_text(rows, "\t", header))
    exc = inputs.error(path, line=line)
    assert "wrong number of fields" in str(exc)


def test_F7_trailing_delimiter_on_every_line(inputs):
    # Spreadsheet "save as CSV" often ends every line, header included, with a delimiter.
    text = SR_KIND + "".join(",".join(r) + ",\n" for r in (SR_HEADER, *SR_ROWS))
    path = inputs.write("trailing.csv", text)
    m = inputs.load(path)
    (step,) = m.steps
    assert_si(step.time, SR_TIME)
    assert_si(step.stress, SR_STRESS)
    assert step.lines.tolist() == SR_LINES


def test_F7_blank_delimited_tidy_file(inputs):
    text = SR_KIND + "  ".join(SR_HEADER) + "\n" + "".join(" ".join(r) + "\n" for r in SR_ROWS)
    path = inputs.write("blanks.txt", text)
    m = inputs.load(path)
    assert m.meta.source.delimiter is None
    assert_si(m.steps[0].stress, SR_STRESS)


# ================================================================================================
# F8 line endings, NUL bytes


@pytest.mark.parametrize(
    ("newline", "final"),
    [("\n", False), ("\r\n", True), ("\r\n", False), ("\r", True), ("\r", False)],
    ids=["lf-no-final", "crlf", "crlf-no-final", "cr", "cr-no-final"],
)
def test_F8_line_endings_parse_like_lf(inputs, newline, final):
    ref = inputs.load(inputs.write("lf.tsv", sr_text(sep="\t"))).steps[0]
    text = sr_text(sep="\t").replace("\n", newline)
    if not final:
        text = text[: -len(newline)]
    step = inputs.load(inputs.write("other.tsv", text)).steps[0]
    for name in ("time", "stress", "strain", "modulus", "temperature"):
        np.testing.assert_array_equal(getattr(step, name), getattr(ref, name))  # bit-identical
    assert step.lines.tolist() == ref.lines.tolist() == SR_LINES


@pytest.mark.parametrize("newline", ["\r\n", "\r"], ids=["crlf", "cr"])
def test_F8_line_endings_keep_line_numbers(inputs, newline):
    text = sr_text(replace_cell(SR_ROWS, 2, 1, "n/a")).replace("\n", newline)
    path = inputs.write("endings.csv", text)
    inputs.error(path, line=6, column="stress")


def test_F8_nul_byte_utf8(inputs):
    head = sr_text(SR_ROWS[:2], "\t").encode()
    data = head + b"2.0\t0.7\x005\t1.0\t40.0\n"  # row 3 = line 6
    path = inputs.write("nul.tsv", data)
    exc = inputs.error(path, line=6)
    assert f"NUL byte at byte offset {len(head) + 7}" in str(exc)  # 7 = len("2.0\t0.7")


def test_F8_nul_character_utf16(inputs):
    text = sr_text(SR_ROWS[:2], "\t") + "2.0\t0.7\x005\t1.0\t40.0\n"  # row 3 = line 6
    path = inputs.write("nul16.tsv", b"\xff\xfe" + text.encode("utf-16-le"))
    exc = inputs.error(path, line=6)
    assert "NUL" in str(exc)


# ================================================================================================
# F9 header problems


@pytest.mark.parametrize("second", ["stress [MPa]", "Stress [MPa]"], ids=["same", "case-differs"])
def test_F9_duplicate_column_name(inputs, second):
    header = ("time [s]", "stress [MPa]", second, "strain [%]", "temperature [°C]")
    rows = [("0.5", "1.25", "1.25", "1.0", "40.0"), ("1.0", "1.0", "1.0", "1.0", "40.0")]
    path = inputs.write("dup.csv", table(SR_KIND, header, rows))
    exc = inputs.error(path, line=3, column=second.split(" ")[0])
    assert exc.column_index == 3
    assert "duplicate column name" in str(exc)


def test_F9_units_in_second_header_row(inputs):
    text = SR_KIND + "time,stress,strain,temperature\ns,MPa,%,°C\n" + "".join(
        ",".join(r) + "\n" for r in SR_ROWS)
    path = inputs.write("unit_row.csv", text)
    m = inputs.load(path)
    units = {c.quantity: c.unit for c in m.meta.columns}
    assert units == {"time": "s", "stress": "MPa", "strain": "%", "temperature": "°C"}
    (step,) = m.steps
    assert_si(step.stress, SR_STRESS)
    assert_si(step.strain, SR_STRAIN)
    assert_si(step.temperature, SR_TEMPERATURE)
    assert step.lines.tolist() == [5, 6, 7, 8]  # names on line 3, units on line 4


def test_F9_unit_row_shifts_error_lines(inputs):
    text = SR_KIND + "time,stress,strain,temperature\ns,MPa,%,°C\n" + "".join(
        ",".join(r) + "\n" for r in replace_cell(SR_ROWS, 1, 1, ""))
    path = inputs.write("unit_row_gap.csv", text)
    inputs.error(path, line=6, column="stress")  # row 2 is on line 6 after the unit row


@pytest.mark.parametrize(
    ("label", "cell", "name", "unit"),
    [("Temp (°C)", "40.0", "Temp", "°C"), ("T [K]", "313.15", "T", "K"),
     ("temperature [degC]", "40.0", "temperature", "degC")],
    ids=["Temp-(°C)", "T-[K]", "degC"],
)
def test_F9_unit_styles_in_column_names(inputs, label, cell, name, unit):
    header = ("time (min)", "stress (MPa)", "strain (%)", label)
    rows = [(r[0], r[1], r[2], cell) for r in SR_ROWS]
    path = inputs.write("styles.csv", table(SR_KIND, header, rows))
    m = inputs.load(path)
    cols = {c.quantity: (c.name, c.unit) for c in m.meta.columns}
    assert cols["temperature"] == (name, unit)
    assert cols["time"] == ("time", "min")
    (step,) = m.steps
    assert_si(step.temperature, SR_TEMPERATURE)
    assert_si(step.time, [30.0, 60.0, 120.0, 240.0])  # min x 60
    assert_si(step.stress, SR_STRESS)


# ================================================================================================
# F11 Excel "General" cells holding text


CA_XLSX_ROWS = [
    ("# kind: contact_angle",),  # Excel row 1
    CA_HEADER,  # Excel row 2
    ("A", "1", "water", "70.5", "71.5"),  # row 3: numbers stored as text
    ("A", "2", "water", "72,0", "73"),  # row 4: a decimal comma, an integer string
    ("B", "1", "water", 40.0, 41),  # row 5: real numbers
]


def test_F11_excel_numeric_strings_converted(inputs):
    path = inputs.write("drops.xlsx", xlsx_bytes(CA_XLSX_ROWS))
    m = inputs.load(path)
    assert m.kind == "contact_angle"
    d = m.drops
    assert_si(d.angle_left, [70.5, 72.0, 40.0])
    assert_si(d.angle_right, [71.5, 73.0, 41.0])
    assert_si(d.angle, [71.0, 72.5, 40.5])  # mean of left and right
    assert d.lines.tolist() == [3, 4, 5]  # Excel row numbers
    assert d.sample == ("A", "A", "B")


def test_F11_excel_text_cell_in_numeric_column(inputs):
    rows = [list(r) for r in CA_XLSX_ROWS]
    rows[3][4] = "seventy-three"  # Excel row 4, column 'angle right'
    path = inputs.write("drops_bad.xlsx", xlsx_bytes(rows))
    exc = inputs.error(path, line=4, column="angle right")
    assert "[Drops]:4:" in str(exc)  # the sheet is part of the location
    assert exc.found == "seventy-three"


def test_F11_excel_empty_cell_omit(inputs):
    rows = [list(r) for r in CA_XLSX_ROWS]
    rows[3][3] = None  # Excel row 4, column 'angle left'
    path = inputs.write("drops_gap.xlsx", xlsx_bytes(rows))
    inputs.error(path, line=4, column="angle left")
    m = inputs.load(path, nan_policy="omit")
    assert m.meta.dropped == (DroppedRow(4, "missing value"),)
    assert m.drops.lines.tolist() == [3, 5]
    assert m.drops.sample == ("A", "B")
    assert_si(m.drops.angle_left, [70.5, 40.0])


# ================================================================================================
# F12 several runs in one file


def _rows_lines(rows) -> str:
    return "".join(",".join(r) + "\n" for r in rows)


@pytest.mark.parametrize(
    ("text", "line"),
    [
        # runs of 2 rows each: header 3, rows 4-5, repeated header 6
        (sr_text(SR_ROWS[:2]) + ",".join(SR_HEADER) + "\n" + _rows_lines(SR_ROWS[:2]), 6),
        # a blank line between the runs: repeated header on line 7
        (sr_text(SR_ROWS[:2]) + "\n" + ",".join(SR_HEADER) + "\n" + _rows_lines(SR_ROWS[:2]), 7),
        # names and unit rows repeated: names 3, units 4, rows 5-6, repeated names on line 7
        (SR_KIND + "time,stress,strain,temperature\ns,MPa,%,°C\n" + _rows_lines(SR_ROWS[:2])
         + "time,stress,strain,temperature\ns,MPa,%,°C\n" + _rows_lines(SR_ROWS[:2]), 7),
        # two whole tidy files concatenated: the second one's first line is line 6
        (sr_text(SR_ROWS[:2]) + sr_text(SR_ROWS[:2]), 6),
    ],
    ids=["header", "blank-then-header", "header-and-units", "whole-file-twice"],
)
def test_F12_repeated_header_mid_file(inputs, text, line):
    path = inputs.write("runs.csv", text)
    inputs.error(path, line=line)


# ================================================================================================
# V1 empty cells


V1_ROWS = replace_cell(replace_cell(SR_ROWS, 1, 1, ""), 3, 1, "")  # lines 5 and 7, 'stress'


def test_V1_empty_cells_error_lists_lines(inputs):
    path = inputs.write("gaps.csv", sr_text(V1_ROWS))
    exc = inputs.error(path, line=5, column="stress")
    assert "also on line 7" in str(exc)
    assert "2 rows in all" in str(exc)
    assert "nan_policy='omit'" in str(exc)


def test_V1_nan_policy_omit_drops_and_reports(inputs):
    path = inputs.write("gaps.csv", sr_text(V1_ROWS))
    m = inputs.load(path, nan_policy="omit")
    assert m.meta.dropped == (DroppedRow(5, "missing value in column 'stress'"),
                              DroppedRow(7, "missing value in column 'stress'"))
    assert "dropped 2 row(s): missing values (nan_policy='omit')" in m.meta.warnings
    (step,) = m.steps
    assert step.lines.tolist() == [4, 6]
    assert_si(step.time, [0.5, 2.0])
    assert_si(step.stress, [1.25e6, 0.75e6])


def test_V1_omit_with_every_row_missing(inputs):
    rows = [replace_cell(SR_ROWS, i, 1, "")[i] for i in range(4)]
    path = inputs.write("all_gaps.csv", sr_text(rows))
    exc = inputs.error(path, line=4, nan_policy="omit")
    assert "no data rows left" in str(exc)


# ================================================================================================
# V2 infinities, values outside the physical range


@pytest.mark.parametrize("token", ["inf", "-Infinity", "1e309"], ids=["inf", "-Infinity", "1e309"])
def test_V2_infinite_value_is_error(inputs, token):
    # "1e309" is finite text that parses to inf (above the largest double, 1.8e308).
    path = inputs.write("inf.csv", sr_text(replace_cell(SR_ROWS, 1, 1, token)))
    exc = inputs.error(path, line=5, column="stress")
    assert "infinite value" in str(exc)


@pytest.mark.parametrize(
    ("row", "col", "value", "column"),
    [(2, 1, 1e308, "storage modulus"), (0, 2, 1e-320, "loss modulus")],
    ids=["1e308", "subnormal-1e-320"],
)
def test_V2_values_outside_physical_range_warn(inputs, row, col, value, column):
    # The loader's plausible range for a modulus is [1e-2, 1e12] Pa (_dma_moduli): 1e308 Pa is
    # far above any polymer (GPa range), a subnormal far below any measurable modulus.
    header = ("frequency [Hz]", "storage modulus [Pa]", "loss modulus [Pa]", "temperature [°C]")
    rows = [(f, s + "e6", lo + "e6", T) for f, s, lo, T in DMA_ROWS]
    rows = replace_cell(rows, row, col, repr(value))
    path = inputs.write("range.csv", table(DMA_KIND, header, rows))
    with pytest.warns(LoaderWarning) as record:  # 1e-320 is also named as subnormal (below)
        m = inputs.load(path)
    assert any("outside the physical range" in str(w.message) for w in record)
    assert any(f"column '{column}'" in w and "outside the physical range" in w
               for w in m.meta.warnings)
    step = m.steps[0]
    got = step.storage if col == 1 else step.loss
    assert got[row] == value  # kept exactly as written, only flagged


@pytest.mark.parametrize(
    ("unit", "stress"), [("MPa", "1e308"), ("Pa", "1e308")], ids=["MPa-to-Pa", "stress/strain"],
)
def test_V2_overflow_in_si_conversion_is_error(inputs, unit, stress):
    header = ("time [s]", f"stress [{unit}]", "strain [%]", "temperature [°C]")
    path = inputs.write("overflow.csv", sr_text(replace_cell(SR_ROWS, 1, 1, stress),
                                                header=header))
    inputs.error(path, line=5, column="stress")


# ================================================================================================
# V4 time order, frequency order


@pytest.mark.parametrize(
    ("bad_time", "what"),
    [("0.8", "decreases"), ("1.0", "repeats"), ("0", "a new run starting mid-file")],
    ids=["non-monotonic", "duplicate", "reset-to-0"],
)
def test_V4_time_not_strictly_increasing(inputs, bad_time, what):
    path = inputs.write("time.csv", sr_text(replace_cell(SR_ROWS, 2, 0, bad_time)))
    exc = inputs.error(path, line=6, column="time")  # row 3; rows 1-2 are in order
    assert what in str(exc)


def test_V4_tga_duplicate_time(inputs):
    # tga_text rows end at 24.0 min on line 244; the extra row repeats that time on line 245.
    path = inputs.write("tga_dup.csv", tga_text(extra_rows=[("24.0", "55.0", "9.5")]))
    inputs.error(path, line=245, column="time")


def test_V4_descending_frequency_sweep_sorted(inputs):
    path = inputs.write("sweep_down.csv", table(DMA_KIND, DMA_HEADER, DMA_ROWS[::-1]))
    m = inputs.load(path)
    (step,) = m.steps
    assert_si(step.frequency, [0.1, 1.0, 10.0])
    assert_si(step.storage, [1.2e9, 1.5e9, 1.8e9])  # MPa x 1e6, moved with their frequencies
    assert_si(step.loss, [1.0e8, 1.2e8, 1.5e8])
    assert step.lines.tolist() == [6, 5, 4]  # each value keeps its file line
    assert any("descending sweep, sorted by frequency" in w for w in m.meta.warnings)


def test_V4_duplicate_frequency_is_error(inputs):
    rows = replace_cell(DMA_ROWS, 2, 0, "1")  # row 3 (line 6) repeats the 1 Hz of line 5
    path = inputs.write("sweep_dup.csv", table(DMA_KIND, DMA_HEADER, rows))
    exc = inputs.error(path, line=6, column="frequency")
    assert "measured twice" in str(exc)


# ================================================================================================
# V5 temperature unit and absolute zero


K_HEADER = ("time [s]", "stress [MPa]", "strain [%]", "temperature [K]")


def test_V5_celsius_like_values_in_kelvin_column_warn(inputs):
    # 200 K is the loader's "looks like °C" threshold (BAD_INPUTS V5): PLGA is tested at
    # 20-90 °C = 293-363 K, so a K column whose every value is below 200 holds °C numbers.
    rows = [(t, s, e, T) for (t, s, e, _), T in zip(SR_ROWS, ["40.0", "40.1", "39.9", "40.0"],
                                                      strict=True)]
    path = inputs.write("celsius_as_k.csv", sr_text(rows, header=K_HEADER))
    with pytest.warns(LoaderWarning, match="below 200 K"):
        m = inputs.load(path)
    assert any("below 200 K" in w and "'temperature'" in w for w in m.meta.warnings)
    assert_si(m.steps[0].temperature, [40.0, 40.1, 39.9, 40.0])  # kept as written, in K


def test_V5_kelvin_column_no_warning(inputs):
    # 313.15 K is above the 200 K threshold: no warning (the suite turns any warning into an
    # error, so a spurious LoaderWarning would fail this test).
    rows = [(t, s, e, "313.15") for t, s, e, _ in SR_ROWS]
    m = inputs.load(inputs.write("kelvin.csv", sr_text(rows, header=K_HEADER)))
    assert_si(m.steps[0].temperature, SR_TEMPERATURE)
    assert not any("200 K" in w for w in m.meta.warnings)


@pytest.mark.parametrize(
    ("header", "row", "cell"),
    [(K_HEADER, 1, "-5"), (K_HEADER, 2, "0"), (SR_HEADER, 1, "-300")],
    ids=["negative-kelvin", "zero-kelvin", "below-minus-273.15-celsius"],
)
def test_V5_temperature_at_or_below_absolute_zero(inputs, header, row, cell):
    base = [(t, s, e, "313.15" if header is K_HEADER else T) for t, s, e, T in SR_ROWS]
    path = inputs.write("zero_k.csv", sr_text(replace_cell(base, row, 3, cell), header=header))
    exc = inputs.error(path, line=4 + row, column="temperature")
    assert "0 K" in str(exc)


@pytest.mark.parametrize("cell", ["1e308", "1.7976931348623157e308", "6000"])
def test_V5_temperature_hotter_than_any_instrument(inputs, cell):
    # 5000 K is above the hottest thermal analyser (about 2,700 K); 1e308 °C also overflowed the
    # TGA hold's nominal-temperature rounding before this check (found by the loader fuzz suite).
    base = [(t, s, e, "313.15") for t, s, e, _ in SR_ROWS]
    path = inputs.write("hot.csv", sr_text(replace_cell(base, 2, 3, cell), header=K_HEADER))
    exc = inputs.error(path, line=6, column="temperature")
    assert "5000 K" in str(exc)


# ================================================================================================
# V6 contact angles


@pytest.mark.parametrize(
    ("row", "col", "value", "column"),
    [(1, 4, "181.0", "angle right"), (1, 3, "-2.0", "angle left")],
    ids=["above-180", "negative"],
)
def test_V6_angle_outside_0_180(inputs, row, col, value, column):
    # [0, 180]° is the geometric range of a contact angle.
    path = inputs.write("angles.csv", table(CA_KIND, CA_HEADER,
                                            replace_cell(CA_ROWS, row, col, value)))
    exc = inputs.error(path, line=4 + row, column=column)
    assert "outside [0, 180]" in str(exc)


def test_V6_boundary_angles_accepted(inputs):
    # 0° (complete wetting) and 180° are inside the closed range.
    rows = replace_cell(replace_cell(CA_ROWS, 0, 3, "0"), 2, 4, "180")
    m = inputs.load(inputs.write("edges.csv", table(CA_KIND, CA_HEADER, rows)))
    assert_si(m.drops.angle_left, [0.0, 72.0, 40.0])
    assert_si(m.drops.angle_right, [71.5, 73.0, 180.0])


def test_V6_unitless_angles_at_most_pi_are_error(inputs):
    # Every value <= π (3.14159...) with no unit: these look like radians.
    header = ("sample", "spot", "liquid", "angle left", "angle right")
    rows = [("A", "1", "water", "1.2", "1.25"), ("A", "2", "water", "1.3", "1.31"),
            ("B", "1", "diiodomethane", "0.7", "0.71")]
    path = inputs.write("radians.csv", table(CA_KIND, header, rows))
    exc = inputs.error(path, line=3, column="angle left")  # the header names no unit
    assert "radians" in str(exc)


def test_V6_unitless_degrees_read_with_note(inputs):
    header = ("sample", "spot", "liquid", "angle left", "angle right")
    m = inputs.load(inputs.write("no_unit.csv", table(CA_KIND, header, CA_ROWS)))
    assert_si(m.drops.angle_left, [70.5, 72.0, 40.0])
    assert "column 'angle left' has no unit: read as degrees" in m.meta.warnings


def test_V6_explicit_radian_unit_converted(inputs):
    header = ("sample", "spot", "liquid", "angle left [rad]", "angle right [rad]")
    rows = [("A", "1", "water", "1.2", "1.25")]
    m = inputs.load(inputs.write("rad.csv", table(CA_KIND, header, rows)))
    # 1.2 rad x 180/π = 68.75493541569878°, 1.25 rad = 71.61972439135292°.
    assert_si(m.drops.angle_left, [68.75493541569878])
    assert_si(m.drops.angle_right, [71.61972439135292])


# ================================================================================================
# V7 TGA mass


def test_V7_mass_without_unit_is_error(inputs):
    path = inputs.write("tga_no_unit.csv", tga_text(mass_unit=""))
    exc = inputs.error(path, line=3)  # the header line, which lacks the unit
    assert "unit" in str(exc)


def _loss_over_100(unit: str):
    # Row 100 (line 104) reads below zero: more than 100 % of the initial mass lost.
    if unit == " [%]":
        return lambda i, t: -1.0 if i == 100 else 100.0 - 5.0 * (1.0 - np.exp(-t / 5.0))
    return lambda i, t: -0.2 if i == 100 else 10.0 - 0.5 * (1.0 - np.exp(-t / 5.0))


@pytest.mark.parametrize("unit", [" [mg]", " [%]"], ids=["mg", "percent"])
def test_V7_mass_loss_above_100_percent(inputs, unit):
    path = inputs.write("tga_over.csv", tga_text(mass_unit=unit, mass=_loss_over_100(unit)))
    exc = inputs.error(path, line=104)
    assert "above 100 %" in str(exc)


@pytest.mark.parametrize(
    ("unit", "mass", "line"),
    [("", None, 3), (" [mg]", _loss_over_100(" [mg]"), 104)],
    ids=["no-unit", "loss-above-100"],
)
def test_V7_mass_errors_name_the_column(inputs, unit, mass, line):
    path = inputs.write("tga_col.csv", tga_text(mass_unit=unit, mass=mass))
    inputs.error(path, line=line, column="mass")


def test_V7_mass_gain_during_hold_warns(inputs):
    # +0.5 mg on 10 mg (5 %) during the hold, far above the loader's 1e-4 (0.01 %) tolerance
    # on the median mass fraction: buoyancy or drift, not noise.
    text = tga_text(mass=lambda i, t: 10.0 + 0.5 * (1.0 - np.exp(-t / 5.0)))
    path = inputs.write("tga_gain.csv", text)
    with pytest.warns(LoaderWarning, match="mass increases during the isothermal hold"):
        m = inputs.load(path)
    assert any("mass increases during the isothermal hold" in w for w in m.meta.warnings)
    hold = m.segments[m.isothermal]
    assert hold.kind == "isothermal"
    assert_si([hold.temperature], [328.15])  # 55.0 °C
    assert_si(m.run.mass[[0]], [1e-5])  # 10 mg = 1e-5 kg


# ================================================================================================
# V8 DMA moduli


def test_V8_modulus_without_unit_is_error(inputs):
    header = ("frequency [Hz]", "storage modulus", "loss modulus [MPa]", "temperature [°C]")
    path = inputs.write("dma_no_unit.csv", table(DMA_KIND, header, DMA_ROWS))
    exc = inputs.error(path, line=3, column="storage modulus")
    assert exc.column_index == 2
    assert "missing unit" in str(exc)


def test_V8_mostly_negative_loss_modulus_is_error(inputs):
    # 2 of 3 rows negative: more than the loader's 50 % limit, a sign or column mix-up rather
    # than phase noise near δ = 0.
    rows = replace_cell(replace_cell(DMA_ROWS, 1, 2, "-120"), 2, 2, "-150")
    path = inputs.write("dma_neg.csv", table(DMA_KIND, DMA_HEADER, rows))
    exc = inputs.error(path, line=5, column="loss modulus")  # the first negative row
    assert "negative value" in str(exc)


def test_V8_isolated_negative_loss_modulus_warns(inputs):
    # 1 of 3 rows slightly negative (below the 50 % limit): kept as measured, and reported.
    rows = replace_cell(DMA_ROWS, 1, 2, "-0.5")
    path = inputs.write("dma_noise.csv", table(DMA_KIND, DMA_HEADER, rows))
    with pytest.warns(LoaderWarning, match="negative value"):
        m = inputs.load(path)
    assert any("negative value" in w and "line 5" in w for w in m.meta.warnings)
    assert_si(m.steps[0].loss, [1.0e8, -5.0e5, 1.5e8])  # MPa x 1e6


@pytest.mark.parametrize("token", ["1e-400", "-2.5E-0400", "7e-1000"])
def test_V2_a_number_that_underflows_to_zero_is_an_error_at_its_cell(inputs, token):
    # issue 10: pandas read 1e-400 as 0.0 and nothing said so
    path = inputs.write("tiny.csv", sr_text(replace_cell(SR_ROWS, 1, 1, token)))
    exc = inputs.error(path, line=5, column="stress")
    assert "below the smallest double" in str(exc) and token in str(exc)


def test_V2_a_subnormal_number_warns_with_its_line(inputs):
    # 1e-320 is a double, but a subnormal one with 4 significant digits of 17
    path = inputs.write("subnormal.csv", sr_text(replace_cell(SR_ROWS, 2, 1, "1.5e-320")))
    with pytest.warns(LoaderWarning) as record:  # the modulus is out of range too
        m = inputs.load(path)
    assert any("line 6, column 'stress': 1.5e-320" in str(w.message) for w in record)
    assert m.steps[0].stress[2] == pytest.approx(1.5e-320 * 1e6, rel=1e-3)  # kept as read


# ================================================================================================
# F14 wrong encodings, characters that look like digits, megabyte lines


def test_F14_a_lone_surrogate_in_utf16_is_named_with_its_line(inputs):
    # issue 10: a UnicodeDecodeError escaped; the CLI reported an internal error
    good = sr_text().encode("utf-16-le")
    at = good.index("0.75".encode("utf-16-le"))          # line 6
    path = inputs.write("surrogate.csv", b"\xff\xfe" + good[:at] + b"\x00\xd8" + good[at + 2:])
    exc = inputs.error(path, line=6)
    assert "illegal UTF-16 surrogate" in str(exc)


@pytest.mark.parametrize("cell", ["\u0667.5", "\u00a01.0", "1.0\u2007", "\uff11.0"],
                         ids=["arabic-indic-digit", "no-break-space", "figure-space",
                              "fullwidth-digit"])
def test_F14_a_character_that_only_looks_numeric_is_named_at_its_cell(inputs, cell):
    # issue 10: Python's \d and \s match these, pandas does not: the error named the first line
    # of the numeric block instead of the cell
    path = inputs.write("lookalike.csv", sr_text(replace_cell(SR_ROWS, 2, 1, cell)))
    exc = inputs.error(path, line=6, column="stress")
    assert "not a number" in str(exc)


def test_F14_a_header_of_megabytes_is_refused_with_a_short_message(inputs):
    # issue 10: a 4 MB line took 18 s; each alias lookup normalised the whole name again
    name = "angle " * 700_000
    path = inputs.write("long.csv", CA_KIND + name + "\n" + "70.5\n71.0\n")
    with pytest.raises(LoaderError) as caught:  # its time: benchmarks/hostile_inputs.py
        inputs.load(path)
    assert len(str(caught.value)) < 1000  # the name is shortened, not printed whole


def test_F9_units_in_a_second_row_tell_t_from_T(inputs):
    # the peer benchmark's finding: pyvisco's own layout (names, then a row of units) was
    # refused as "duplicate column name 'T'": t and T were compared without case before the
    # unit row was read. One-letter names keep their case (t time, T temperature)
    path = inputs.write("two_rows.csv", "t,stress,strain,T\ns,MPa,%,C\n0.01,1.5,3,40\n"
                        "0.02,1.4,3,40\n0.04,1.2,3,40\n")
    m = inputs.load(path, kind="stress_relaxation")
    step = m.steps[0]
    assert step.time.tolist() == [0.01, 0.02, 0.04]
    assert step.temperature[0] == pytest.approx(313.15, abs=1e-9)  # 40 °C by the unit row
    assert step.stress[0] == pytest.approx(1.5e6, rel=1e-12)       # MPa by the unit row
    dup = inputs.write("dup.csv", "Time,E,time\ns,MPa,s\n0.01,1.5,0.01\n")
    inputs.error(dup, line=1, column="time")  # the same name and unit twice is still refused


# ================================================================================================
# Found by the loader stress suite (tests/io/test_fuzz_loaders.py, issue 10 §1). Each test is the
# smallest input of a failure family the campaign met, and asserts what the load gives. How long
# these megabyte inputs take (linear, not the quadratic time before the fixes) is measured by
# benchmarks/hostile_inputs.py and held by its regression guard: a test here reads no clock.


def _load_or_error(inputs, path, **kwargs):
    """``inputs.load`` or the LoaderError it raises."""
    try:
        return inputs.load(path, **kwargs)
    except LoaderError as exc:
        return exc


def test_F14_a_megabyte_of_tiny_numbers_in_an_unused_column_is_skipped(inputs):
    # The V2 scan re-split the whole line and recounted the lines from the start of the file
    # for each of 170,000 exponents below -307: quadratic, minutes for one line.
    note = "1e-999 " * 170_000  # one field: no comma in it
    rows = [(*r, note if k == 1 else "x") for k, r in enumerate(replace_cell(SR_ROWS, 2, 1,
                                                                              "1.5e-320"))]
    path = inputs.write("tiny_note.csv", sr_text(rows, header=(*SR_HEADER, "note")))
    with pytest.warns(LoaderWarning) as record:
        m = _load_or_error(inputs, path)
    # The note column is not read; the one subnormal in a read column is still named, on the
    # line after the long one (the line count goes on across it).
    subnormal = [str(w.message) for w in record if "smallest normal" in str(w.message)]
    assert len(subnormal) == 1 and "1 number(s)" in subnormal[0], subnormal
    assert "line 6, column 'stress': 1.5e-320" in subnormal[0]
    assert_si(m.steps[0].time, SR_TIME)


@pytest.mark.parametrize(
    "cell", ["7" * 1_000_000 + "x", "1" * 500_000 + "." + "2" * 500_000 + "e"],
    ids=["digits-then-letter", "digits-point-digits-e"])
def test_F14_a_cell_of_a_million_digits_is_named(inputs, cell):
    # "\d+\.?\d*" tried every split of the digits before failing: 17 s for 20,000 of them
    path = inputs.write("digits.csv", sr_text(replace_cell(SR_ROWS, 1, 1, cell)))
    exc = _load_or_error(inputs, path)
    assert isinstance(exc, LoaderError) and exc.line == 5 and exc.column == "stress", exc
    assert "not a number" in str(exc) and path.name in str(exc)


@pytest.mark.parametrize(
    ("where", "text"),
    [
        # a step title that is one long number (the nominal-temperature search)
        ("step title", SR_KIND + "step," + ",".join(SR_HEADER) + "\n" + "".join(
            "Stress relaxation " + "7" * 1_000_000 + ")," + ",".join(r) + "\n" for r in SR_ROWS)),
        # a column name of blanks before a bracket (the name/unit split)
        ("column name", sr_text([(*r, "1") for r in SR_ROWS],
                                header=(*SR_HEADER, "x" + " " * 1_000_000 + "y)"))),
        # a comment whose key runs into blanks (the '# key: value' match)
        ("comment", SR_KIND + "# a" + " " * 1_000_000 + "b\n" + sr_text()[len(SR_KIND):]),
    ],
    ids=["step-title", "column-name", "comment"],
)
def test_F14_titles_names_and_comments_of_megabytes_are_read(inputs, where, text):
    # each pattern backtracked over the run: O(n^2) in the length of the line
    path = inputs.write("long_text.csv", text)
    m = _load_or_error(inputs, path)
    assert_si(m.steps[0].stress, SR_STRESS)  # the rest of the file is read as usual


def test_F14_a_ua_signal_name_of_megabytes_is_split(inputs):
    # the UA name (unit) split backtracked over blanks: O(n^2)
    import tempfile
    from pathlib import Path

    from plgafit.synth import Protocol, generate, write

    protocol = Protocol(tga_hold=900.0, tga_dt=30.0)
    with tempfile.TemporaryDirectory() as seed_dir:  # not in the checked input folder
        record = write(generate("tga_isothermal", protocol=protocol, seed=1),
                       Path(seed_dir) / "ua.txt", "ta_universal", encoding="cp1252")
        text = record.path.read_bytes().decode("cp1252")
    # A fourth signal, unused, named by a megabyte of blanks with no '(' after them; every data
    # row gets its field. The format is named: the header no longer fits the sniffer's 64 KiB.
    head, data = text.split("StartOfData\r\n")
    head = head.replace("Sig3\tWeight (mg)\r\n",
                        "Sig3\tWeight (mg)\r\nSig4\tFlow" + " " * 1_000_000 + "x)\r\n")
    data = "".join(row + "\t0\r\n" for row in data.split("\r\n") if row)
    path = inputs.write("ua_long_name.txt", head + "StartOfData\r\n" + data, encoding="cp1252")
    m = _load_or_error(inputs, path, format="ta_universal")
    assert m.kind == "tga_isothermal"
    assert ("mass", "Weight", "mg") in {(c.quantity, c.name, c.unit) for c in m.meta.columns}


def test_F7_a_quote_mark_in_the_header_does_not_swallow_data_rows(inputs):
    # pandas' skiprows honours quoting: an unclosed '"' in a header line made the rows after it
    # one quoted "header line", and a TRIOS ramp loaded with no rows (found by the fuzz hunt).
    import tempfile
    from pathlib import Path

    from plgafit.synth import generate, write

    with tempfile.TemporaryDirectory() as seed_dir:  # not in the checked input folder
        record = write(generate("dma_temperature_sweep", seed=1),
                       Path(seed_dir) / "ramp.txt", "trios_text")
        text = record.path.read_text(encoding="utf-8")
    text = text.replace("[File Parameters]\n", '[File Parameters]\nCompany\t"Acme\n', 1)
    m = inputs.load(inputs.write("quote_in_header.txt", text))
    assert m.ramps[0].temperature.size == record.steps[0].arrays["temperature"].size
    np.testing.assert_allclose(m.ramps[0].temperature, record.steps[0].arrays["temperature"],
                               rtol=record.rtol)  # the file's own printed precision


def test_F7_a_first_row_of_a_million_fields_is_named(inputs):
    # pandas made a column of every field of a first row wider than the names before it warned
    path = inputs.write("wide_row.csv", sr_text(replace_cell(SR_ROWS, 0, 3, "40.0" + ",1" *
                                                              1_000_000)))
    exc = _load_or_error(inputs, path)
    assert isinstance(exc, LoaderError) and exc.line == 4, exc
    assert "wrong number of fields: 1000004, but 4 columns" in str(exc)


def test_F7_a_header_of_150_000_names_is_read_column_selectively(inputs):
    # pandas built a Series for each name, and the rows of 4 fields under them loaded without
    # a word, since the missing fields were not used (12 s; 1.4 s now, most of it in the
    # alias lookups of 150,000 names)
    header = (*SR_HEADER, *(f"x{k}" for k in range(150_000)))
    path = inputs.write("wide_header.csv", sr_text(header=header))
    exc = _load_or_error(inputs, path)
    assert isinstance(exc, LoaderError) and exc.line == 4, exc
    assert "wrong number of fields: 4, but 150004 columns" in str(exc)


def test_F7_a_wide_header_with_rows_as_wide_loads(inputs):
    # the column-selective parse reads the same values as the narrow one
    header = (*SR_HEADER, *(f"x{k}" for k in range(300)))
    rows = [(*r, *("0",) * 300) for r in SR_ROWS]
    m = inputs.load(inputs.write("wide_ok.csv", sr_text(rows, header=header)))
    assert_si(m.steps[0].stress, SR_STRESS)
    assert list(m.steps[0].lines) == SR_LINES


def test_F7_a_label_row_of_the_wrong_width_is_named(inputs):
    # the step labels were read by pandas with the width of the first row: "Usecols do not
    # match columns" (a ValueError) when that row was short
    header = (*DMA_HEADER, "step")
    rows = [(*r, "Frequency sweep (25.0 °C)") for r in DMA_ROWS]
    rows[0] = rows[0][:-1]  # line 4 lacks its label
    path = inputs.write("short_label_row.csv", table(DMA_KIND, header, rows))
    exc = inputs.error(path, line=4)
    assert "wrong number of fields: 4, but 5 columns" in str(exc)


def test_F9_a_row_that_only_looks_like_units_but_is_too_short_is_data(inputs):
    # "0.1.1200.100.25.0" matched the unit-row pattern; the units list then had one entry for
    # four names and the next lookup raised IndexError
    rows = ["0.1.1200.100.25.0", *(",".join(r) for r in DMA_ROWS[1:])]
    path = inputs.write("short_unit_row.csv", DMA_KIND + ",".join(DMA_HEADER) + "\n" +
                        "".join(r + "\n" for r in rows))
    exc = inputs.error(path, line=4)
    assert "wrong number of fields: 1, but 4 columns" in str(exc)


def test_F1_a_stepped_table_with_a_header_only(inputs):
    # the step split indexed the first label of an empty list
    path = inputs.write("stepped_header_only.csv", DMA_KIND + "step," + ",".join(DMA_HEADER)
                        + "\n")
    exc = inputs.error(path, line=4)  # where the first row belongs
    assert "no data rows" in str(exc)


def test_V8_tan_delta_where_the_storage_modulus_is_0_is_nan_and_said(inputs):
    # tan δ = E''/E' was inf where E' = 0, and nothing said so
    path = inputs.write("zero_storage.csv", table(DMA_KIND, DMA_HEADER,
                                                  replace_cell(DMA_ROWS, 1, 1, "0")))
    m = inputs.load(path)
    sweep = m.steps[0]
    # E''/E' by hand: 100/1200 and 150/1800 (both in MPa); none at line 5
    np.testing.assert_allclose(sweep.tan_delta[[0, 2]], [100 / 1200, 150 / 1800], rtol=EXACT)
    assert np.isnan(sweep.tan_delta[1]) and int(sweep.lines[1]) == 5
    assert any("undefined (NaN) on 1 row(s)" in w and "line 5" in w for w in m.meta.warnings)


# TRIOS JSON (FORMATS.md §1.4): the real export edited into a two-row frequency sweep, as in
# test_realdata; rows 0 and 1 of Results/Processed/Rows.


def _json_sweep() -> dict:
    import json

    from tests.conftest import OTHER

    doc = json.loads((OTHER / "dataset.json").read_text(encoding="utf-8"))
    ds = doc["Results"]["Processed"]
    ds["ResultsSteps"][0]["Name"] = "Frequency sweep (25.0 °C)"
    for k, row in enumerate(ds["Rows"]):
        row["Frequency_Hz"] = [1.0, 10.0][k]
    return doc


def _write_json(inputs, name: str, doc) -> object:
    import json

    return inputs.write(name, json.dumps(doc))


@pytest.mark.parametrize(
    ("edit", "pointer", "found"),
    [
        (lambda ds: ds["ColumnHeaders"].__setitem__("Storage modulus_MPa", 3),
         "/Results/Processed/ColumnHeaders/Storage modulus_MPa", "a number"),
        (lambda ds: ds["ColumnHeaders"]["Loss modulus_MPa"].__setitem__("Unit", ["MPa"]),
         "/Results/Processed/ColumnHeaders/Loss modulus_MPa/Unit", "an array"),
        (lambda ds: ds.__setitem__("Rows", {"0": ds["Rows"][0]}), "/Results/Processed/Rows",
         "an object"),
        (lambda ds: ds["Rows"].__setitem__(1, [1.0, 2.0]), "/Results/Processed/Rows/1",
         "an array"),
        (lambda ds: ds["ResultsSteps"].__setitem__(0, "Frequency sweep"),
         "/Results/Processed/ResultsSteps/0", "a string"),
        (lambda ds: ds["Rows"][0].__setitem__("Results Step Id", ["a", "b"]),
         "/Results/Processed/Rows/0/Results Step Id", "array"),
    ],
    ids=["header-a-number", "unit-an-array", "rows-an-object", "row-an-array",
         "step-a-string", "step-id-an-array"],
)
def test_trios_json_a_node_of_the_wrong_type_is_named_by_its_pointer(inputs, edit, pointer,
                                                                      found):
    # FORMATS.md §1.4. .get on a number, a list or a string raised AttributeError, a list as a
    # step id TypeError
    doc = _json_sweep()
    edit(doc["Results"]["Processed"])
    path = _write_json(inputs, "wrong_type.json", doc)
    with pytest.raises(LoaderError) as info:
        inputs.load(path)
    assert info.value.path == f"{path}#{pointer}", str(info.value)
    assert found in str(info.value)


@pytest.mark.parametrize(
    ("value", "literal", "message"),
    [
        ("1e309", None, "number beyond the largest double"),
        (None, "1" + "0" * 400, "infinite value"),
        (None, "9" * 70_000, "infinite value"),
    ],
    ids=["numeric-text-1e309", "integer-1e400", "integer-of-70000-digits"],
)
def test_V2_a_trios_json_number_beyond_the_float_range_is_an_error_at_its_row(inputs, value,
                                                                             literal, message):
    # a numeric text read as inf reached the measurement; an integer of 400 digits raised
    # OverflowError, one of 70,000 digits Python's ValueError (int_max_str_digits)
    import json

    doc = _json_sweep()
    doc["Results"]["Processed"]["Rows"][1]["Storage modulus_MPa"] = value or "LITERAL"
    text = json.dumps(doc).replace('"LITERAL"', literal or "")
    path = inputs.write("huge.json", text)
    with pytest.raises(LoaderError) as info:
        inputs.load(path)
    exc = info.value
    assert exc.path == f"{path}#/Results/Processed/Rows" and exc.line == 1, str(exc)
    assert exc.column == "Storage modulus" and message in str(exc)


def _ua_text() -> str:
    """A small UA export (cp1252, CRLF) of a 15 min TGA hold, from the generator."""
    import tempfile
    from pathlib import Path

    from plgafit.synth import Protocol, generate, write

    with tempfile.TemporaryDirectory() as seed_dir:  # not in the checked input folder
        record = write(generate("tga_isothermal", protocol=Protocol(tga_hold=900.0, tga_dt=30.0),
                                seed=1), Path(seed_dir) / "ua.txt", "ta_universal",
                       encoding="cp1252")
        return record.path.read_bytes().decode("cp1252")


def test_V7_a_ua_file_of_marker_rows_only_has_no_data_rows(inputs):
    # every row dropped as a marker left empty arrays, and m[0] raised IndexError
    head, data = _ua_text().split("StartOfData\r\n")
    rows = ["-1" + row[row.index("\t"):] for row in data.split("\r\n") if row]
    path = inputs.write("ua_markers.txt", head + "StartOfData\r\n" + "\r\n".join(rows) + "\r\n",
                        encoding="cp1252")
    exc = inputs.error(path, line=head.count("\r\n") + 2)  # the line after StartOfData
    assert "no data rows: every row is dropped (UA marker row (negative time))" in str(exc)


def test_V7_a_first_mass_reading_of_0_is_an_error_at_it(inputs):
    # m / m[0] divided by zero: inf fractions and a RuntimeWarning
    path = inputs.write("zero_mass.csv", tga_text(mass=lambda i, t: 0.0 if i == 0 else 10.0))
    exc = inputs.error(path, line=4, column="mass")
    assert "first mass reading is not positive" in str(exc)


def test_V7_a_mass_over_a_tiny_first_reading_overflows_at_its_row(inputs):
    # 1e303 mg / 1e-6 mg = 1e309: inf and a RuntimeWarning (tga_text prints 6 decimals)
    path = inputs.write("tiny_first_mass.csv",
                        tga_text(mass=lambda i, t: 1e-6 if i == 0 else 1e303))
    exc = inputs.error(path, line=5, column="mass")
    assert "mass / initial mass overflows" in str(exc)


def test_V7_a_mass_fraction_times_a_huge_initial_mass_overflows_at_its_row(inputs):
    # w * m0 with m0 = 1.7e308 kg: inf masses and a RuntimeWarning
    text = tga_text(mass_unit=" [1]", mass=lambda i, t: 1.2 if i == 2 else 1.0)
    text = text.replace(TGA_KIND, TGA_KIND + "# initial mass: 1.7e308 kg\n")
    path = inputs.write("huge_initial_mass.csv", text)
    exc = inputs.error(path, line=7, column="mass")  # row 2, after three comment lines
    assert "mass fraction x initial mass overflows" in str(exc)


@pytest.mark.parametrize("mass", ["0 mg", "-5 mg"])
def test_V7_an_initial_mass_that_is_not_positive_is_an_error(inputs, mass):
    # "# initial mass: 0 mg" divided every mass fraction by zero
    text = tga_text().replace(TGA_KIND, TGA_KIND + f"# initial mass: {mass}\n")
    path = inputs.write("zero_initial_mass.csv", text)
    exc = inputs.error(path, line=None)  # a header value: not on a data line
    assert "initial mass stated in the header" in str(exc) and "not positive" in str(exc)


def test_V5_a_step_title_temperature_beyond_the_float_range_is_no_nominal_temperature(inputs):
    # "(999...9 °C)" with 400 digits gave a nominal temperature of inf K, and nothing said so
    title = "Frequency sweep (" + "9" * 400 + " °C)"
    header = ("step", *DMA_HEADER)
    path = inputs.write("inf_title.csv", table(DMA_KIND, header, [(title, *r) for r in DMA_ROWS]))
    m = inputs.load(path)
    # the median of the temperature column instead (25.0 °C in every row), with a note
    assert m.steps[0].nominal_temperature == pytest.approx(298.15, abs=1e-9)
    assert any("no nominal temperature in the file" in w for w in m.meta.warnings)
