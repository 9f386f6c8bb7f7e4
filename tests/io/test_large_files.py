"""Large files take the memory-mapped fast path; these tests hold it to the same answers.

Each file is over the 4 MiB threshold (about 4.5 MB, 170,000 rows), built in the test. The
reference is the same content read by the small-file path (or hashlib), never earlier output.
"""

import functools
import hashlib
import os

import numpy as np
import pytest

from plgafit.errors import LoaderError
from plgafit.io import load
from plgafit.io._text import read_text_file

HEADER = ("# plgafit tidy csv v1\n# kind: stress_relaxation\n"
          "time [s],stress [MPa],strain [%],temperature [°C]\n")
ROWS = 170_000


def _rows(n=ROWS):
    """The data rows (a fresh list each call: tests change rows in it)."""
    return list(_row_text(n))


@functools.lru_cache(maxsize=2)
def _row_text(n):
    t = np.arange(1, n + 1) * 0.01
    return tuple(f"{ti:.2f},{1.5 * np.exp(-ti / 500):.9f},3.0,40.0\n" for ti in t)


@pytest.fixture(scope="module")
def big(tmp_path_factory):
    path = tmp_path_factory.mktemp("big") / "big.csv"
    path.write_text(HEADER + "".join(_rows()), encoding="utf-8", newline="")
    assert path.stat().st_size > 4 << 20  # over the memory-map threshold
    return path


def test_fast_path_matches_the_small_file_path(big, tmp_path):
    m = load(big)
    step = m.relaxations[0]
    assert step.n_points == ROWS and step.lines[0] == 4 and step.lines[-1] == ROWS + 3
    # Same digits through the eager reader (a head-sized copy of the same rows).
    small = tmp_path / "small.csv"
    small.write_text(HEADER + "".join(_rows(1000)), encoding="utf-8", newline="")
    ref = load(small).relaxations[0]
    np.testing.assert_array_equal(step.stress[:1000], ref.stress)
    np.testing.assert_array_equal(step.time[:1000], ref.time)


def test_lazy_digest_is_the_files_sha256_and_refuses_a_changed_file(big, tmp_path):
    m = load(big)
    assert m.meta.source.sha256 == hashlib.sha256(big.read_bytes()).hexdigest()
    copy = tmp_path / "copy.csv"
    copy.write_bytes(big.read_bytes())
    m2 = load(copy)
    with copy.open("ab") as fh:
        fh.write(b"9999.99,0.1,3.0,40.0\n")
    with pytest.raises(LoaderError, match="changed after it was read"):
        m2.meta.source.sha256  # noqa: B018 - the property is the test


def test_cp1252_byte_past_the_head_is_read_as_cp1252(tmp_path):
    # 4.5 MB of ASCII, then one cp1252 byte (0xB5, µ) in the last row: the fast path assumes
    # UTF-8, its background check finds the byte, and the file is read again as cp1252, so the
    # error quotes the token as the lab wrote it.
    ascii_header = HEADER.replace("[°C]", "[K]")
    path = tmp_path / "late.csv"
    path.write_bytes((ascii_header + "".join(_rows())).encode("ascii") + b"2000.01,1,3,40 \xb5\n")
    with pytest.raises(LoaderError, match="not a number") as info:
        load(path)
    assert info.value.found == "40 µ" and info.value.line == ROWS + 4
    assert read_text_file(path, path.read_bytes(), eager=True).encoding == "cp1252"


def test_invalid_utf8_past_the_head_of_a_utf8_file_is_named(tmp_path):
    # The same byte after a header that holds UTF-8 "°C": a damaged UTF-8 file (F3).
    path = tmp_path / "damaged.csv"
    path.write_bytes((HEADER + "".join(_rows())).encode("utf-8") + b"2000.01,1,3,40 \xb5\n")
    with pytest.raises(LoaderError, match="invalid UTF-8 at byte offset") as info:
        load(path)
    assert info.value.line == ROWS + 4


def test_nul_byte_past_the_head_is_an_error_with_its_line(tmp_path):
    rows = _rows()
    rows[160_000] = "1600.01,\x00,3.0,40.0\n"
    path = tmp_path / "nul.csv"
    path.write_text(HEADER + "".join(rows), encoding="utf-8", newline="")
    with pytest.raises(LoaderError, match="NUL") as info:
        load(path)
    assert info.value.line == 160_000 + 4  # 3 header lines, 1-based


def test_crlf_large_file_parses_with_the_same_lines(big, tmp_path):
    path = tmp_path / "crlf.csv"
    path.write_bytes(big.read_bytes().replace(b"\n", b"\r\n"))
    a, b = load(big).relaxations[0], load(path).relaxations[0]
    np.testing.assert_array_equal(a.stress, b.stress)
    assert a.lines.tolist() == b.lines.tolist()


def test_bad_token_deep_in_a_large_file_names_its_line(tmp_path):
    rows = _rows()
    rows[123_456] = "1234.57,OVER,3.0,40.0\n"
    path = tmp_path / "over.csv"
    path.write_text(HEADER + "".join(rows), encoding="utf-8", newline="")
    with pytest.raises(LoaderError, match="OVER") as info:
        load(path)
    assert info.value.line == 123_456 + 4 and info.value.column == "stress"


def test_trailing_blank_lines_of_a_large_file(big, tmp_path):
    path = tmp_path / "blank.csv"
    path.write_bytes(big.read_bytes() + b"\n\n")
    step = load(path).relaxations[0]
    assert step.n_points == ROWS and step.lines[-1] == ROWS + 3
    assert os.path.getsize(path) == os.path.getsize(big) + 2  # input untouched


# BAD_INPUTS.md F10: a large relaxation file loads and fits in memory bounded by its numeric size,
# whichever format it comes in (issue 10). Measured in a fresh process, as the peak resident
# memory (VmHWM, file pages mapped included) over the imports.
_PEAK_CHILD = r"""
import json, sys, warnings
import numpy, pandas, scipy.optimize
import plgafit.io
from plgafit.fitting.relaxation import fit_relaxation_step
def hwm():
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) for line in fh if line.startswith("VmHWM:"))
with open("/proc/self/clear_refs", "w") as fh:
    fh.write("5")
warnings.simplefilter("ignore")
base = hwm()
m = plgafit.io.load(sys.argv[1])
fits = [fit_relaxation_step(step) for step in m.steps]
print(json.dumps({"kib": hwm() - base, "rows": m.n_points,
                  "tau": [f["tau_m"] for f in fits], "se": [f["ln_tau_m_stderr"] for f in fits]}))
"""


@pytest.mark.slow
@pytest.mark.skipif(not os.path.exists("/proc/self/clear_refs"), reason="needs Linux /proc")
@pytest.mark.parametrize(("fmt", "options", "steps"), [
    ("plgafit_tidy", {}, 2), ("trios_text", {}, 1), ("trios_lims", {}, 1)],
    ids=["tidy-with-step-column", "trios-text", "trios-lims"])
def test_F10_a_million_row_relaxation_loads_and_fits_within_5x_its_numeric_size(
        tmp_path, fmt, options, steps):
    import dataclasses
    import json
    import math
    import subprocess
    import sys

    from plgafit.synth import Protocol, generate, write

    temps = (323.15, 328.15)[:steps]
    tau = [6.4e-32 * math.exp(206e3 / (8.314462618 * T)) for T in temps]  # paper Table 1
    protocol = dataclasses.replace(Protocol(), relaxation_temperatures=temps,
                                   relaxation_tau_multiple=5.0, relaxation_max_duration=1e9,
                                   relaxation_dt=5.0 * sum(tau) / 1e6)
    data = generate("stress_relaxation", protocol=protocol, seed=7)
    path = write(data, tmp_path / "relaxation.txt", fmt, **options).path
    out = subprocess.run([sys.executable, "-c", _PEAK_CHILD, str(path)], capture_output=True,
                         text=True, check=True)
    r = json.loads(out.stdout)
    assert r["rows"] >= 900_000
    # Issue 10's bound: 5x the numeric size (rows x 5 quantities x 8 bytes); measured 2.6-3.2x
    # at 1e6-2.6e6 rows (benchmarks/scaling.py), so a regression to a copy per column fails.
    assert r["kib"] * 1024 <= 5.0 * r["rows"] * 5 * 8
    # and the fit is still right: each τ_m within 4 stderr of the truth (a 1-in-15,000 miss)
    for got, se, step in zip(r["tau"], r["se"], data.steps, strict=True):
        assert abs(math.log(got / step.params["tau_m"])) <= 4 * se
