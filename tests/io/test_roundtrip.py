"""Round trip: every kind in every format the generator writes loads back to its SI arrays.

The reference is the generator's own SI arrays (the values before they were printed), and the
tolerance is the relative precision to which the writer printed them (``FileRecord.rtol``: half a
unit in the last printed digit, plus a few ulps for the unit conversions on both sides). Hypothesis
then varies units, delimiters, decimal marks, line endings and encodings.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from plgafit.constants import ZERO_CELSIUS
from plgafit.io import load
from plgafit.synth import FORMATS, NoiseModel, Protocol, generate, write

# A short protocol keeps every file small; the physics and the writers are the same.
SMALL = Protocol(
    relaxation_temperatures=(55.0 + ZERO_CELSIUS, 65.0 + ZERO_CELSIUS),
    relaxation_max_duration=60.0,
    log_thin_after=0.5,
    log_points_per_decade=40,
    sweep_temperatures=(25.0 + ZERO_CELSIUS, 45.0 + ZERO_CELSIUS),
    tga_hold=1800.0,
    tga_dt=30.0,
    dma_samples=1,
)

# tmp_path is shared by the examples of one test; every example writes its own file names.
FIXTURE = HealthCheck.function_scoped_fixture

CASES = [(fmt, kind) for fmt, kinds in FORMATS.items() for kind in kinds]


def _steps(m):
    return m.steps


def assert_round_trip(record, m, rtol):
    """Every generated array that the measurement holds agrees to the printed precision."""
    steps = _steps(m)
    assert len(steps) == len(record.steps)
    for got, want in zip(steps, record.steps, strict=True):
        assert got.n_points == len(next(iter(want.arrays.values())))
        compared = 0
        for key, values in want.arrays.items():
            if not hasattr(got, key) or values.dtype.kind not in "fi":
                continue
            np.testing.assert_allclose(getattr(got, key), values, rtol=rtol, atol=0.0,
                                       err_msg=f"{record.format} {record.kind} {key}")
            compared += 1
        assert compared >= 2
        if np.isfinite(want.nominal_temperature) and m.kind in (
                "stress_relaxation", "dma_frequency_sweep"):
            # Nominal temperatures are printed in the step titles to 0.1 °C.
            assert got.nominal_temperature == pytest.approx(want.nominal_temperature, abs=0.05)


@pytest.mark.parametrize(("fmt", "kind"), CASES, ids=[f"{f}-{k}" for f, k in CASES])
def test_every_kind_and_format_round_trips(tmp_path, fmt, kind):
    data = generate(kind, protocol=SMALL, seed=7)
    record = write(data, tmp_path / f"{kind}.{fmt}.txt", fmt)
    m = load(record.path)
    assert m.kind == kind
    assert m.meta.source.format == record.format == fmt
    assert_round_trip(record, m, record.rtol)


def test_noise_free_data_round_trip_too(tmp_path):
    # Noise-free values are smooth functions, printed with the same rules: a different path
    # through the number formatting (exact zeros, repeated values).
    data = generate("dma_frequency_sweep", protocol=SMALL, noise=NoiseModel.none(), seed=1)
    record = write(data, tmp_path / "f.txt", "trios_lims")
    assert_round_trip(record, load(record.path), record.rtol)


PRESSURE = st.sampled_from(["Pa", "kPa", "MPa", "GPa"])
TIME = st.sampled_from(["s", "min", "h"])
TEMPERATURE = st.sampled_from(["°C", "K"])
MASS = st.sampled_from(["mg", "g", "µg"])
UNITS = {
    "stress_relaxation": st.fixed_dictionaries(
        {}, optional={"time": TIME, "stress": PRESSURE, "modulus": PRESSURE,
                      "temperature": TEMPERATURE, "strain": st.sampled_from(["%", "1"])}),
    "dma_frequency_sweep": st.fixed_dictionaries(
        {}, optional={"storage": PRESSURE, "loss": PRESSURE, "temperature": TEMPERATURE,
                      "frequency": st.sampled_from(["Hz", "mHz", "kHz"])}),
    "dma_temperature_sweep": st.fixed_dictionaries(
        {}, optional={"storage": PRESSURE, "loss": PRESSURE, "temperature": TEMPERATURE}),
    "tga_isothermal": st.fixed_dictionaries(
        {}, optional={"time": TIME, "mass": MASS, "temperature": TEMPERATURE}),
}
KINDS_WITH_UNITS = {
    "trios_lims": ("stress_relaxation", "dma_frequency_sweep", "dma_temperature_sweep"),
    "trios_text": ("stress_relaxation", "dma_frequency_sweep", "dma_temperature_sweep"),
    "plgafit_tidy": ("stress_relaxation", "dma_frequency_sweep", "dma_temperature_sweep",
                 "tga_isothermal"),
}


@st.composite
def text_layouts(draw):
    fmt = draw(st.sampled_from(sorted(KINDS_WITH_UNITS)))
    kind = draw(st.sampled_from(KINDS_WITH_UNITS[fmt]))
    options = {"units": draw(UNITS[kind]), "newline": draw(st.sampled_from(["\n", "\r\n"]))}
    if fmt == "trios_text":
        options["delimiter"] = draw(st.sampled_from(["\t", ","]))
    if fmt == "plgafit_tidy":
        decimal = draw(st.sampled_from([".", ","]))
        delims = [";", "\t"] if decimal == "," else [",", ";", "\t"]
        options["decimal"] = decimal
        options["delimiter"] = draw(st.sampled_from(delims))
    return fmt, kind, options, draw(st.integers(0, 2**16))


@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[FIXTURE])
@given(layout=text_layouts())
def test_units_delimiters_decimal_marks_and_newlines_round_trip(tmp_path, layout):
    fmt, kind, options, seed = layout
    data = generate(kind, protocol=SMALL, seed=seed)
    path = tmp_path / f"h-{fmt}-{kind}-{seed}.txt"
    record = write(data, path, fmt, **options)
    m = load(path)
    assert m.kind == kind
    assert m.meta.source.format == record.format
    assert_round_trip(record, m, record.rtol)


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[FIXTURE])
@given(encoding=st.sampled_from(["utf-8", "utf-8-sig", "utf-16-le-bom", "utf-16-be-bom",
                                 "cp1252"]),
       kind=st.sampled_from(["stress_relaxation", "dma_frequency_sweep", "tga_isothermal"]),
       seed=st.integers(0, 2**16))
def test_re_encoded_files_load_identically(tmp_path, encoding, kind, seed):
    data = generate(kind, protocol=SMALL, seed=seed)
    record = write(data, tmp_path / f"ref-{seed}.csv", "plgafit_tidy")
    text = record.path.read_text(encoding="utf-8")
    if encoding.endswith("-bom"):
        codec = encoding[: -len("-bom")]
        raw = ("\ufeff" + text).encode(codec)
    else:
        raw = text.encode(encoding)
    other = tmp_path / f"enc-{seed}.csv"
    other.write_bytes(raw)
    ref, m = load(record.path), load(other)
    for a, b in zip(ref.steps, m.steps, strict=True):
        for name in a._arrays:
            # Same digits, other bytes: the values must be bit-identical.
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize("encoding", ["utf-16", "cp1252", "cp437", "cp850"])
def test_ua_encodings_round_trip(tmp_path, encoding):
    data = generate("tga_isothermal", protocol=SMALL, seed=3)
    record = write(data, tmp_path / f"ua-{encoding}.txt", "ta_universal", encoding=encoding)
    m = load(record.path)
    assert m.meta.source.format == "ta_universal"
    assert_round_trip(record, m, record.rtol)
    # The hold the generator programmed is the one identified.
    assert m.temperatures[0] == pytest.approx(data.steps[0].nominal_temperature, abs=0.01)
