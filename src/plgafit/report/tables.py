"""The report's tables (issue 11 §5): every card quantity, the key properties, the
per-temperature tables of the fits, t85(T) with its bands, and their CSV and Excel files.
"""

from __future__ import annotations

import logging
import math
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import ExtrapolationWarning

logger = logging.getLogger(__name__)

if TYPE_CHECKING:
    from plgafit.report import Report

#: Temperatures (°C) of the report's healing table: the paper's Fig. 10 span.
HEALING_TEMPERATURES_C = (40.0, 45.0, 50.0, 55.0, 60.0, 65.0, 70.0)
#: Monte Carlo draws of the report's bands (the coupled mode integrates each draw).
DRAWS = {"none": 10_000, "full": 10_000, "coupled": 4_000}
#: Significant digits of a number without a stated uncertainty in the report's tables, and of
#: a stderr (the value beside it is rounded to the stderr's last digit).
PLAIN_DIGITS, STDERR_DIGITS = 6, 2


# ---- display units -----------------------------------------------------------------------------

def _display(value: float, stderr: float | None, unit: str) -> tuple[float, float | None, str]:
    """A card quantity (SI) in the unit that reads best: °C, kJ/mol, mN/m, MPa or GPa, %."""
    k, off, shown = 1.0, 0.0, unit
    if unit == "K":
        off, shown = -ZERO_CELSIUS, "°C"
    elif unit == "J/mol":
        k, shown = 1e-3, "kJ/mol"
    elif unit == "N/m":
        k, shown = 1e3, "mN/m"
    elif unit == "Pa":
        k, shown = (1e-9, "GPa") if abs(value) >= 1e8 else (1e-6, "MPa")
    elif unit == "1":
        k, shown = 100.0, "%"
    return value * k + off, None if stderr is None else stderr * k, shown


def _walk(node, path: str, found):
    """(JSON pointer, dict) of every dict under ``node`` for which ``found(dict)`` holds,
    not looking inside those, nor inside the card's fits, inputs and generator."""
    if isinstance(node, dict):
        if found(node):
            yield path, node
            return
        for key, child in node.items():
            if key not in ("fits", "inputs", "generator"):
                yield from _walk(child, f"{path}/{key}", found)
    elif isinstance(node, list):
        for i, child in enumerate(node):
            yield from _walk(child, f"{path}/{i}", found)


def _quantities(node, path: str):
    """(JSON pointer, quantity) of every ``{"value", "unit", ...}`` under ``node``."""
    return _walk(node, path, lambda n: "value" in n and "unit" in n)


def _groups(node, path: str):
    """(JSON pointer, group) of every Arrhenius group under ``node``."""
    return _walk(node, path, lambda n: {"Q", "T_ref", "at_T_ref"} <= n.keys())


def quantity_table(card: dict):
    """Every quantity of the card, with its stderr and dof, in display units.

    The stderr is the card's: the standard error scaled by t(dof)/z so that ± 2 stderr is a
    95.4 % interval (CARD.md). Each Arrhenius group is also given as its correlation.
    """
    import pandas as pd

    rows = []
    for section in ("thermal", "viscoelastic", "surface", "solvent", "prony", "annealed"):
        for pointer, q in _quantities(card.get(section), f"/{section}"):
            if q["value"] is None:
                continue
            v, se, unit = _display(q["value"], q.get("stderr"), q["unit"])
            rows.append({"quantity (JSON pointer)": pointer, "value": v,
                         "stderr": se, "unit": unit, "dof": q.get("dof")})
        for pointer, g in _groups(card.get(section), f"/{section}"):
            rows.append({"quantity (JSON pointer)": f"{pointer}/correlation",
                         "value": g["correlation"], "stderr": None,
                         "unit": "corr(ln at_T_ref, Q)", "dof": None})
    return pd.DataFrame(rows, columns=["quantity (JSON pointer)", "value", "stderr", "unit",
                                       "dof"])


def summary_table(card: dict):
    """The quantities a lab reads first, in words: those of the text report
    (:mod:`plgafit.pipeline.text_report`), each Arrhenius law as its Q and its value at T_ref, and
    the shear viscosity μ that heals pores."""
    import pandas as pd

    from plgafit.pipeline.text_report import _DISPLAY, _GROUPS, _get

    rows = []
    for path, label, _, _ in _DISPLAY:
        q = _get(card, path)
        if q is not None:
            v, se, unit = _display(q["value"], q.get("stderr"), q["unit"])
            rows.append({"property": label, "value": v, "stderr": se, "unit": unit,
                         "dof": q.get("dof")})
    for path, label, _ in [*_GROUPS, ("viscoelastic.mu", "mu (shear, heals pores)", "Pa s")]:
        g = _get(card, path)
        if g is None:
            continue
        T_ref = g["T_ref"]["value"] - ZERO_CELSIUS
        at = g["at_T_ref"]
        rows.append({"property": f"{label} at {T_ref:.2f} °C", "value": at["value"],
                     "stderr": at.get("stderr"), "unit": at["unit"], "dof": at.get("dof")})
        if "Q" in g:
            v, se, unit = _display(g["Q"]["value"], g["Q"].get("stderr"), g["Q"]["unit"])
            rows.append({"property": f"{label}: activation energy Q", "value": v,
                         "stderr": se, "unit": unit, "dof": g["Q"].get("dof")})
    return pd.DataFrame(rows, columns=["property", "value", "stderr", "unit", "dof"])


# ---- per-temperature tables, from the card ------------------------------------------------------

def fit_tables(card: dict, prefix: str = "") -> dict:
    """The per-temperature (and per-film, per-hold) tables of the card's fits, in display units
    with the unit in each header."""
    import pandas as pd

    fits, out = card.get("fits", {}), {}
    relax = fits.get("stress_relaxation", {}).get("details", {}).get("steps")
    if relax:
        out["stress relaxation"] = pd.DataFrame([{
            "T [°C]": s["T"] - ZERO_CELSIUS, "tau_m [s]": s["tau_m"],
            "stderr of ln tau_m [1]": s["ln_tau_m_stderr"], "E_m [MPa]": s["E_m"] / 1e6,
            "stderr of E_m [MPa]": s["E_m_stderr"] / 1e6, "window from [s]": s["window_s"][0],
            "window to [s]": s["window_s"][1], "points [1]": s["n_points"],
            "reduced chi-square [1]": s["redchi"], "curvature z [1]": s["curvature_z"],
            "flags": ", ".join(s["flags"]) or "-", "file": s.get("path", "")}
            for s in relax])
    peaks = fits.get("loss_peaks", {}).get("peaks")
    if peaks:
        out["loss peaks"] = pd.DataFrame([{
            "T [°C]": p["T"] - ZERO_CELSIUS, "peak in the window": bool(p.get("in_range")),
            "tau_s [s]": p.get("tau_s"), "stderr of ln tau_s [1]": p.get("ln_tau_s_stderr"),
            "peak frequency [Hz]": p.get("f_peak"),
            "E_s [GPa]": None if p.get("E_s") is None else p["E_s"] / 1e9,
            "points [1]": p.get("n_points")} for p in peaks])
    sweep = fits.get("dma_temperature_sweep", {}).get("details", {}).get("specimens")
    if sweep:
        out["DMA temperature sweeps"] = pd.DataFrame([{
            "file": s.get("path", ""), "frequency [Hz]": s.get("frequency_Hz"),
            "E(0) [GPa]": s["E0"] / 1e9,
            "Tg, E' onset [°C]": s["Tg_storage_onset"] - ZERO_CELSIUS,
            "Tg, E'' peak [°C]": s["Tg_loss_modulus_peak"] - ZERO_CELSIUS,
            "Tg, tan delta peak [°C]": s["Tg_tan_delta_peak"] - ZERO_CELSIUS} for s in sweep])
    films = fits.get("contact_angle", {}).get("details", {}).get("per_sample")
    if films:
        out["contact angles"] = pd.DataFrame([{
            "film": name, "drops [1]": s["n"], "mean angle [deg]": s["mean_deg"],
            "SD of the drops [deg]": s["sd_deg"]} for name, s in films.items()])
    holds = fits.get("tga", {}).get("files")
    if holds:
        out["TGA holds"] = pd.DataFrame([_hold_row(h) for h in holds])
    return {f"{prefix}{k}": v for k, v in out.items()}


def _hold_row(fit: dict) -> dict:
    d, v, se = fit["details"], fit["values"], fit["stderr"]
    start = d.get("hold_start", {})
    return {"hold": d.get("name", ""),
            "T [°C]": start.get("hold_temperature_K", math.nan) - ZERO_CELSIUS,
            "C1 [%]": 100 * v["C1"], "stderr of C1 [%]": 100 * se["C1"],
            "A [1/s]": v["A"], "stderr of A [1/s]": se["A"],
            "time constant 1/A [min]": v["time_constant"] / 60.0,
            "hold start [s]": start.get("time_s"), "hold start from": start.get("method", "")}


# ---- healing predictions ------------------------------------------------------------------------

def healing_table(card: dict, temperatures_C=HEALING_TEMPERATURES_C, *, seed: int = 0):
    """t85(T) of the paper's Fig. 9 pore (:data:`plgafit.pipeline.REFERENCE_PORE`), with the
    card's value, the Monte Carlo median and the 68 % and 95 % bands, in hours; for each
    annealing mode when the card holds annealed states (``none``, ``full``, ``coupled``), each
    one :func:`plgafit.pipeline.prediction.predict`.
    """
    import pandas as pd

    from plgafit.healing import FlowLaw, PoreGeometry
    from plgafit.healing.material.annealing import annealing_mode
    from plgafit.healing.uncertainty.crossing import crossing_words, extremes_crossing
    from plgafit.pipeline import REFERENCE_PORE
    from plgafit.pipeline.prediction import NON_MONOTONE_NOTE, predict

    pore = PoreGeometry.from_volume(REFERENCE_PORE["V0"], REFERENCE_PORE["aspect"],
                                    REFERENCE_PORE["H0"])
    T = ZERO_CELSIUS + np.asarray(temperatures_C, dtype=float)
    _, material = annealing_mode(card)
    modes = ["none"] if material is None else ["none", "full", "coupled"]
    rows, band_notes = [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)  # stated in the table's notes
        for mode in modes:
            run = predict(pore, card=card, temperatures=T.tolist(), fractions=(0.85,),
                          mode=mode, bands=(68, 95), draws=DRAWS[mode], seed=seed,
                          extrapolate=True, curve=False)
            for t, entry in zip(T, run.entries, strict=True):
                band = entry["band"]
                band_notes += entry.get("annealing", {}).get("notes", []) + band["notes"]
                rows.append({
                    "annealing": mode, "T [°C]": t - ZERO_CELSIUS,
                    "t85, card values [h]": entry["healing"][0]["t_s"] / 3600.0,
                    "t85, median [h]": band["median_s"][0] / 3600.0,
                    "68 % band from [h]": band["low_s"]["68"][0] / 3600.0,
                    "68 % band to [h]": band["high_s"]["68"][0] / 3600.0,
                    "95 % band from [h]": band["low_s"]["95"][0] / 3600.0,
                    "95 % band to [h]": band["high_s"]["95"][0] / 3600.0})
    res = run.results[0]
    notes = []
    lo, hi = FlowLaw.from_card(card).T_range or (T.min(), T.max())
    outside = [f"{t - ZERO_CELSIUS:g}" for t in T if t < lo - 0.5 or t > hi + 0.5]
    if outside:
        notes.append(f"At {', '.join(outside)} °C the card's laws are extrapolated (fitted "
                     f"{lo - ZERO_CELSIUS:.1f}-{hi - ZERO_CELSIUS:.1f} °C).")
    # the states' monotonicity once, at the hottest temperature, where it is worst
    worst = [n for n in band_notes if n.startswith(NON_MONOTONE_NOTE)][-1:]
    notes += [f"{n[0].upper()}{n[1:]}." for n in dict.fromkeys(
        n for n in band_notes if not n.startswith(NON_MONOTONE_NOTE) or n in worst)]
    crossing = None
    if material is not None:
        crossing = extremes_crossing(card, np.arange(T.min(), T.max() + 0.25, 0.5), seed=seed)
        notes.append(crossing_words(crossing))
    how = {"level": res.level, "reason": res.reason, "xi_85_m": float(res.xi[0]),
           "notes": notes, "draws": {m: DRAWS[m] for m in modes}, "crossing": crossing,
           "pore": f"V0 = {REFERENCE_PORE['V0'] * 1e18:g} um^3, a0/b0 = "
                   f"{REFERENCE_PORE['aspect']:.3g}, H0 = {REFERENCE_PORE['H0'] * 1e6:g} um"}
    return pd.DataFrame(rows), how


def _stderr_of(columns, name: str) -> tuple[str | None, bool]:
    """The column holding the stderr of column ``name``, and whether it is of ln (relative)."""
    if name == "value" and "stderr" in columns:
        return "stderr", False
    if f"stderr of {name}" in columns:
        return f"stderr of {name}", False
    base = name.split(" [")[0]
    if f"stderr of ln {base} [1]" in columns:
        return f"stderr of ln {base} [1]", True
    return None, False


def _decimals(value: float, digits: int) -> int:
    """Decimals that keep ``digits`` significant digits of ``value`` (negative: tens, ...)."""
    return digits - 1 - math.floor(math.log10(abs(value)))


def rounded_table(df):
    """The table with each number rounded as a lab reads it, and each cell's decimals.

    A value with a stderr beside it is rounded to the stderr's last digit, the stderr to
    :data:`STDERR_DIGITS` significant digits (a "4 ± 0.000985 MPa" reads 4.00000 ± 0.00098);
    any other number to :data:`PLAIN_DIGITS` significant digits, which also removes the noise
    of unit conversions (44.999900000000025 °C reads 44.9999). Returns ``(rounded, decimals)``,
    ``decimals`` a frame of int or None (not a rounded float).
    """
    out, dec = df.copy().astype(object), df.copy().astype(object)
    dec[:] = None
    stderr_cols = {c for c in df.columns if str(c).startswith("stderr")}
    for c in df.columns:
        partner, relative = _stderr_of(df.columns, c)
        for i, v in enumerate(df[c]):
            if isinstance(v, bool) or not isinstance(v, float | np.floating) \
                    or not math.isfinite(v) or v == 0.0:
                continue
            digits = STDERR_DIGITS if c in stderr_cols else PLAIN_DIGITS
            d = _decimals(v, digits)
            se = None if partner is None else df[partner].iloc[i]
            if isinstance(se, float | np.floating) and math.isfinite(se) and se > 0:
                d = _decimals(abs(v) * se if relative else se, STDERR_DIGITS)
            out.iat[i, df.columns.get_loc(c)] = round(float(v), d)
            dec.iat[i, df.columns.get_loc(c)] = d
    return out, dec


def _number_text(v: float, d: int | None) -> str:
    """A rounded number as text with its decimals (scientific when very large or small)."""
    if d is None or v == 0.0:
        return f"{v:.6g}"
    if 1e-4 <= abs(v) < 1e7:
        return f"{v:.{max(d, 0)}f}"
    return f"{v:.{max(d + math.floor(math.log10(abs(v))), 0)}e}"


def excel_format(v: float, d: int | None) -> str:
    """The Excel number format that shows a rounded number with its decimals."""
    if d is None or v == 0.0:
        return "General"
    if 1e-4 <= abs(v) < 1e7:
        return "0" if d <= 0 else "0." + "0" * d
    sig = max(d + math.floor(math.log10(abs(v))), 0)
    return ("0." + "0" * sig if sig else "0") + "E+00"


def _sheet_name(name: str, taken: set) -> str:
    """An Excel sheet name (≤ 31 characters, none of []:*?/\\), unique in the workbook."""
    base = "".join("-" if c in "[]:*?/\\" else c for c in name)[:31]
    out, i = base, 2
    while out.lower() in taken:
        out = f"{base[:28]} {i}"
        i += 1
    taken.add(out.lower())
    return out


#: Leading characters by which a spreadsheet reads a cell as a formula (OWASP "CSV injection").
_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def _inert(value):
    """A text cell a spreadsheet shows as text: one starting like a formula gets a leading
    apostrophe (a file or sample name "=HYPERLINK(...)" stays a name, BAD_INPUTS.md O8)."""
    if isinstance(value, str) and value.startswith(_FORMULA_START):
        return "'" + value
    return value


def table_files(rep: Report, folder: str | Path) -> list[tuple[Path, bytes]]:
    """Each table as a CSV file (its first line the plgafit marker) and all of them in one
    Excel workbook ``tables.xlsx``, as (path, bytes) to write."""
    import io

    import pandas as pd

    from plgafit import __version__
    from plgafit.atomic import MARKER

    folder = Path(folder)
    out, taken = [], set()
    buf = io.BytesIO()
    with pd.ExcelWriter(buf, engine="openpyxl") as xl:
        for name, df in rep.tables.items():
            df, decimals = rounded_table(df.map(_inert))
            stem = "".join(c if c.isalnum() else "_" for c in name).strip("_").lower()
            while "__" in stem:
                stem = stem.replace("__", "_")
            text = f"# {name}: {MARKER} {__version__}\n" + df.to_csv(index=False)
            out.append((folder / f"{stem}.csv", text.encode("utf-8")))
            sheet = _sheet_name(name, taken)
            df.to_excel(xl, sheet_name=sheet, index=False)
            cells = xl.sheets[sheet]
            for i, (row, drow) in enumerate(zip(df.itertuples(index=False),
                                                decimals.itertuples(index=False),
                                                strict=True), start=2):
                for j, (v, d) in enumerate(zip(row, drow, strict=True), start=1):
                    if d is not None:       # Excel shows the rounded digits, not "General"
                        cells.cell(row=i, column=j).number_format = excel_format(v, d)
        xl.book.properties.creator = f"{MARKER} {__version__}"
    out.append((folder / "tables.xlsx", buf.getvalue()))
    return out
