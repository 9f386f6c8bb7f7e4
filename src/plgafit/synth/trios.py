"""TA TRIOS exports of synthetic data: "Export to LIMS" text, and the plain text and CSV exports.

FORMATS.md §1.1 and §1.2; the layouts are described in :mod:`plgafit.synth.writers`.
"""

from __future__ import annotations

from plgafit.synth._lines import (
    OPERATOR,
    celsius,
    col,
    file_stem,
    rows,
    seed_label,
    with_units,
    write_text,
)
from plgafit.synth.generate import SynthData

__all__ = ["KINDS", "write_csv", "write_lims", "write_text_export"]

#: The measurement kinds a TRIOS export of an RSA-G2 holds.
KINDS = ("stress_relaxation", "dma_temperature_sweep", "dma_frequency_sweep")

_TRIOS_VERSION = "5.1.1.46572"
_INSTRUMENT_TYPE = "RSAG2"
_INSTRUMENT_SERIAL = "4080-0123"
_INSTRUMENT_NAME = "RSA-G2 (synthetic)"
_GEOMETRY = "Film tension"


def _lims_number(x: float) -> str:
    return format(x, ".15G")


def _text_number(x: float) -> str:
    s = format(x, ".6g")
    if "e" in s:
        mantissa, exponent = s.split("e")
        s = f"{mantissa}e{int(exponent)}"
    return s


_TRIOS_COLUMNS = {
    "dma_frequency_sweep": (
        col("run_time", "Run time", "s", "time"),
        col("temperature", "Temperature", "°C", "temperature"),
        col("angular_frequency", "Angular frequency", "rad/s", "frequency", "frequency"),
        col("frequency", "Frequency", "Hz", "frequency"),
        col("strain", "Oscillation strain", "%", "fraction"),
        col("storage", "Storage modulus", "MPa", "pressure"),
        col("loss", "Loss modulus", "MPa", "pressure"),
        col("tan_delta", "Tan(delta)", "", None),
        col("time", "Step time", "s", "time"),
    ),
    "dma_temperature_sweep": (
        col("temperature", "Temperature", "°C", "temperature"),
        col("frequency", "Frequency", "Hz", "frequency"),
        col("storage", "Storage modulus", "MPa", "pressure"),
        col("loss", "Loss modulus", "MPa", "pressure"),
        col("tan_delta", "Tan(delta)", "", None),
        col("time", "Step time", "s", "time"),
    ),
    "stress_relaxation": (
        col("time", "Step time", "s", "time"),
        col("temperature", "Temperature", "°C", "temperature"),
        col("strain", "Strain", "%", "fraction"),
        col("stress", "Stress", "MPa", "pressure"),
        col("modulus", "Modulus", "MPa", "pressure"),
    ),
}

def _us_date(data: SynthData, with_time: bool) -> str:
    d = data.protocol.run_date
    date = f"{d.month}/{d.day}/{d.year}"
    if not with_time:
        return date
    hour = d.hour % 12 or 12
    return f"{date} {hour}:{d.minute:02d}:{d.second:02d} {'AM' if d.hour < 12 else 'PM'}"


def _procedure(data: SynthData) -> tuple[str, list[str]]:
    """Procedure name and one free-text line per programmed step, TRIOS style."""
    p = data.protocol
    amp = f"{p.dma_amplitude * 100:g}%"
    if data.kind == "stress_relaxation":
        name = f"Stress relaxation {celsius(p.relaxation_temperatures[0], 'g')}-"
        name += f"{celsius(p.relaxation_temperatures[-1], 'g')} °C"
        lines = []
        for T in p.relaxation_temperatures:
            lines.append(
                f"Conditioning-Sample : Temperature {celsius(T)} °C Soak Time 60.0 s "
                "Wait For Temperature: On"
            )
            lines.append(
                f"Transient-Stress Relaxation : Strain {p.relaxation_strain * 100:g} % "
                f"Strain rise time {p.relaxation_rise_time * 1e3:g} ms "
                f"Duration {p.relaxation_duration(T, data.truth):.1f} s "
                f"Sampling interval {p.relaxation_dt:g} s"
            )
    elif data.kind == "dma_temperature_sweep":
        name = f"Temperature ramp {p.dma_frequency:g} Hz"
        lines = [
            f"Oscillation-Temperature Ramp : Start temperature {celsius(p.dma_T_start)} °C "
            f"End temperature {celsius(p.dma_T_end)} °C Ramp rate {p.dma_rate * 60:g} °C/min "
            f"Frequency {p.dma_frequency:g} Hz Strain % {amp} Soak time 30.0 s"
        ]
    else:
        name = f"Frequency sweeps {celsius(p.sweep_temperatures[0], 'g')}-"
        name += f"{celsius(p.sweep_temperatures[-1], 'g')} °C"
        lines = [
            f"Oscillation-Frequency Sweep : Temperature {celsius(T)} °C "
            f"Soak time {p.sweep_soak:.1f} s "
            f"Frequency {p.sweep_f_min:g} to {p.sweep_f_max:g}Hz "
            f"Points per decade {p.sweep_points_per_decade} Strain % {amp} Logarithmic sweep"
            for T in p.sweep_temperatures
        ]
    lines.append("End Of Test-Instrument : Environmental Control: On")
    return name, lines


def _geometry_lines() -> list[str]:
    return ["Width\t10.000 mm", "Length\t20.000 mm", "Thickness\t16.0 µm"]


def write_lims(data, path, *, newline="\n", units=None):
    columns = with_units(_TRIOS_COLUMNS[data.kind], units)
    proc_name, proc_steps = _procedure(data)
    stem = file_stem(data)
    lines = [
        "[Version]",
        "TA Instruments LIMS export format version\t0",
        "[Header]",
        f"Document ID\t{stem}",
        f"File path\tC:\\TA\\Data\\{stem}.tri",
        f"Instrument serial number\t{_INSTRUMENT_SERIAL}",
        f"Instrument name\t{_INSTRUMENT_NAME}",
        f"Logged-in user at run start\t{OPERATOR}",
        f"Run date\t{_us_date(data, with_time=False)}",
        "[Sample]",
        f"Name\t{data.sample}",
        f"Operator\t{OPERATOR}",
        "Project\tplgafit synthetic data",
        f"Notes\tSynthetic data from plgafit.synth, seed {seed_label(data.seed)}",
        f"File name\t{stem}",
        "[Geometry]",
        "[Geometry: Standard]",
        f"Name\t{_GEOMETRY}",
        *_geometry_lines(),
        "[Procedure]",
        f"Procedure name\t{proc_name}",
        "[Procedure: Steps]",
        *(f"Step {i}\t{s}" for i, s in enumerate(proc_steps, start=1)),
        "[Parameters]",
        "[Parameters: File Parameters]",
        f"Name\t{stem}",
        f"Instrument type\t{_INSTRUMENT_TYPE}",
        f"Instrument serial number\t{_INSTRUMENT_SERIAL}",
        f"Instrument name\t{_INSTRUMENT_NAME}",
        f"Trios version\t{_TRIOS_VERSION}",
        f"File name\tC:\\TA\\Data\\{stem}.tri",
        f"Run date\t{_us_date(data, with_time=True)}",
    ]
    for step in data.steps:
        lines += [
            "[Step]",
            f"Step name\t{step.name}",
            f"Number of points\t{step.n_points}",
            "Variables\t" + "\t".join(c.name for c in columns),
            "Units\t" + "\t".join(c.unit for c in columns),
        ]
        lines += ["Data point\t" + row for row in rows(step, columns, _lims_number, "\t")]
    write_text(path, lines, newline, "utf-8")
    return dict(encoding="utf-8", delimiter="\t", decimal=".", newline=newline)


def write_text_export(data, path, *, delimiter="\t", newline="\n", units=None):
    if delimiter not in ("\t", ","):
        raise ValueError(f"TRIOS text export delimiter must be TAB or ','; got {delimiter!r}")
    columns = with_units(_TRIOS_COLUMNS[data.kind], units)
    proc_name, _ = _procedure(data)
    stem = file_stem(data)
    d = delimiter
    segments = [s.name for s in data.steps] + ["End of test"]
    lines = [
        f"Filename{d}{stem}",
        f"Instrument name{d}{_INSTRUMENT_SERIAL}",
        f"Operator{d}{OPERATOR}",
        f"rundate{d}{_us_date(data, with_time=False)}",
        f"Sample name{d}{data.sample}",
        f"Geometry name{d}{_GEOMETRY}",
        f"Procedure name{d}{proc_name}",
        *(f"{d}{s}" for s in segments),
        f"proceduresegments{d}{'#'.join(segments)}",
        "[File Parameters]",
        f"Name{d}{stem}",
        f"Instrument serial number{d}{_INSTRUMENT_SERIAL}",
        f"Instrument name{d}{_INSTRUMENT_NAME}",
        f"Company name{d}plgafit",
        f"Trios version{d}{_TRIOS_VERSION}",
        f"Instrument type{d}{_INSTRUMENT_TYPE}",
        f"Run date{d}{_us_date(data, with_time=True)}",
        f"File name{d}C:\\TA\\Data\\{stem}.tri",
        "[Geometry Parameters]",
        f"Geometry Type{d}{_GEOMETRY}",
        f"Name{d}{_GEOMETRY}",
        *(g.replace("\t", d) for g in _geometry_lines()),
    ]
    for i, step in enumerate(data.steps, start=1):
        lines += [
            "[step]",
            f"{step.name} - {i}",
            d.join(c.name for c in columns),
            d.join(c.unit for c in columns),
            *rows(step, columns, _text_number, d),
            "",
        ]
    write_text(path, lines, newline, "utf-8")
    return dict(format="trios_text" if delimiter == "\t" else "trios_csv", encoding="utf-8",
                delimiter=delimiter, decimal=".", newline=newline)


def write_csv(data, path, *, newline="\n", units=None):
    """The TRIOS text export with commas: ``trios_text`` with ``delimiter=","``."""
    return write_text_export(data, path, delimiter=",", newline=newline, units=units)
