"""Scaling of load and fit with the size of a stress-relaxation file, in time and memory.

1. Size: one relaxation test of the paper's model (Eq. 13, Table 1, at 50 °C: τ_m = 127 s)
   over five τ_m, sampled so that the file has 10^3 to 10^7 rows (5 columns, the plgafit tidy
   format, 10 significant digits), with 0.2 % noise.
2. Format: the same size in every text format a relaxation test comes in, written by
   ``plgafit.synth`` (its default noise and digits): the tidy format with one step and with
   two steps told apart by a text ``step`` column, TRIOS text (TAB and comma) and TRIOS LIMS
   (15 digits, a ``Data point`` label on every row). 10^6 and 10^7 rows (``--quick``: 10^5).

For each file, in a fresh process: the wall time of ``plgafit.io.load`` and of
``fit_relaxation_step`` on every step, and the peak resident-memory growth (file pages mapped
included) against the numeric size of the data (rows × 5 quantities × 8 bytes). The fitted
τ_m is compared with the truth, in units of its stated stderr (the worst step).

Targets (issue 10): memory ≤ 5x the numeric size for a large file (from 10^6 rows; below
that the interpreter's own allocations dominate) in every format, and time linear in the rows.

Run: ``python benchmarks/scaling.py [--quick]`` (``--quick``: up to 10^5 rows).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from loader_benchmark import PEAK_MEMORY
from plgafit.models.viscoelastic import plga_relaxation_modulus
from plgafit.synth import Protocol, generate
from plgafit.synth import write as synth_write

T = 323.15
TAU_S = 6.6e-44 * math.exp(250e3 / (8.314462618 * T))   # paper Table 1
TAU_M0 = 6.4e-32
TAU_M = TAU_M0 * math.exp(206e3 / (8.314462618 * T))
HEADER = ("# plgafit tidy csv v1\n# kind: stress_relaxation\n# sample: scaling\n"
          "time [s],stress [MPa],strain [%],modulus [MPa],temperature [°C]\n")

CHILD = PEAK_MEMORY + r"""
import json, sys, time, warnings
import numpy, pandas, scipy.optimize, lmfit
import plgafit.io
from plgafit.fitting.relaxation import fit_relaxation_step
warnings.simplefilter("ignore")
reset_peak(); base = rss_kib()
t0 = time.perf_counter()
m = plgafit.io.load(sys.argv[1])
t1 = time.perf_counter()
load_kib = rss_kib() - base
fits = [fit_relaxation_step(step) for step in m.steps]
t2 = time.perf_counter()
print(json.dumps({"load_s": t1 - t0, "fit_s": t2 - t1, "load_kib": load_kib,
                  "total_kib": rss_kib() - base, "rows": m.n_points,
                  "tau_m": [f["tau_m"] for f in fits],
                  "ln_se": [f["ln_tau_m_stderr"] for f in fits]}))
"""

#: The formats of the second table: label -> (synth format, its options, relaxation steps).
FORMATS = {
    "plgafit tidy": ("plgafit_tidy", {}, 1),
    "plgafit tidy, two steps (text step column)": ("plgafit_tidy", {}, 2),
    "TRIOS text (TAB)": ("trios_text", {}, 1),
    "TRIOS text (comma)": ("trios_text", {"delimiter": ","}, 1),
    "TRIOS LIMS": ("trios_lims", {}, 1),
}


def write(path: Path, rows: int) -> None:
    """The relaxation file of ``rows`` rows, written in blocks of 10^6 to bound memory."""
    rng = np.random.default_rng(rows)
    dt = 5 * TAU_M / rows
    with path.open("w", encoding="utf-8", newline="\n") as fh:
        fh.write(HEADER)
        for start in range(0, rows, 1_000_000):
            t = (np.arange(start, min(rows, start + 1_000_000)) + 1) * dt
            E = plga_relaxation_modulus(t, 1.6e9, 1.5e6, TAU_S, TAU_M)
            E = E * (1 + 2e-3 * rng.standard_normal(t.size)) / 1e6
            block = np.column_stack([t, E * 0.03, np.full(t.size, 3.0), E,
                                     50.0 + 0.02 * rng.standard_normal(t.size)])
            np.savetxt(fh, block, fmt="%.10g", delimiter=",")


def measure(path: Path) -> dict:
    """Load and fit ``path`` in a fresh process: its JSON line, or ``{"failed": reason}``."""
    proc = subprocess.run([sys.executable, "-c", CHILD, str(path)], capture_output=True,
                          text=True, check=False)
    if proc.returncode != 0:
        return {"failed": (proc.stderr.strip().splitlines() or ["?"])[-1]}
    return json.loads(proc.stdout)


def row(label: str, rows: int, size: int, r: dict, true_tau: list[float]) -> str:
    """One table row; memory against rows × 5 × 8 bytes."""
    if "failed" in r:
        return f"| {label} | {rows:.0e} | {size / 1e6:.1f} | failed: {r['failed']} | | | | |"
    numeric = r["rows"] * 5 * 8
    z = max((math.log(t / tt) / se for t, se, tt in zip(r["tau_m"], r["ln_se"], true_tau,
                                                         strict=True)), key=abs)
    return (f"| {label} | {r['rows']:.2e} | {size / 1e6:.1f} | {r['load_s']:.3f} | "
            f"{r['fit_s']:.3f} | {r['load_kib'] * 1024 / numeric:.1f} | "
            f"{r['total_kib'] * 1024 / numeric:.1f} | {z:+.2f} |")


def by_size(sizes: list[int]) -> tuple[list[str], float]:
    """The first table, and its worst load + fit memory ratio from 10^6 rows on."""
    out = ["| file | rows | file, MB | load, s | fit, s | load peak / numeric | "
           "load + fit peak / numeric | τ_m error / stderr |", "|---|---|---|---|---|---|---|---|"]
    worst = 0.0
    for rows in sizes:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "relaxation.csv"
            write(path, rows)
            size = path.stat().st_size
            r = measure(path)
        out.append(row("plgafit tidy, 10 digits", rows, size, r, [TAU_M]))
        if "failed" not in r and rows >= 10**6:
            worst = max(worst, r["total_kib"] * 1024 / (r["rows"] * 40))
    return out, worst


def by_format(sizes: list[int]) -> tuple[list[str], float]:
    """The second table, and its worst load + fit memory ratio from 10^6 rows on."""
    out = ["| format | rows | file, MB | load, s | fit, s | load peak / numeric | "
           "load + fit peak / numeric | τ_m error / stderr |", "|---|---|---|---|---|---|---|---|"]
    worst = 0.0
    for rows in sizes:
        for label, (fmt, options, steps) in FORMATS.items():
            temps = (T, T + 5.0)[:steps]
            tau = [TAU_M0 * math.exp(206e3 / (8.314462618 * x)) for x in temps]
            # each step lasts 5 τ_m(T), sampled so that the file has `rows` rows in all
            protocol = dataclasses.replace(
                Protocol(), relaxation_temperatures=temps, relaxation_tau_multiple=5.0,
                relaxation_max_duration=1e9, relaxation_dt=5.0 * sum(tau) / rows)
            data = generate("stress_relaxation", protocol=protocol, seed=rows)
            with tempfile.TemporaryDirectory() as tmp:
                path = Path(tmp) / "relaxation.txt"
                synth_write(data, path, fmt, **options)
                size = path.stat().st_size
                r = measure(path)
            true_tau = [s.params["tau_m"] for s in data.steps]
            out.append(row(label, rows, size, r, true_tau))
            if "failed" not in r and rows >= 10**6:
                worst = max(worst, r["total_kib"] * 1024 / (r["rows"] * 40))
    return out, worst


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    sizes = [10**k for k in range(3, 6 if args.quick else 8)]
    first, worst_size = by_size(sizes)
    second, worst_format = by_format([10**5] if args.quick else [10**6, 10**7])
    worst = max(worst_size, worst_format)
    verdict = ("not judged (the quick run stops at 10^5 rows)" if args.quick else
               f"worst {worst:.1f}x, {'met' if worst <= 5 else 'missed'}")
    out = ["By size (one step, 0.2 % noise):", "", *first, "", "By format (plgafit.synth):", "",
           *second, "",
           "Memory is the peak resident-set growth over the imports, file pages mapped included, "
           "against rows × 5 quantities × 8 bytes. Target: load + fit ≤ 5x from 10^6 rows on "
           f"(below that the interpreter's own allocations dominate), in every format: {verdict}."]
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
