"""Scaling of load and fit with the size of a stress-relaxation file, in time and memory.

One relaxation test of the paper's model (Eq. 13, Table 1, at 50 °C: τ_m = 127 s) over five
τ_m, sampled so that the file has 10^3 to 10^7 rows (5 columns, the plgafit tidy format,
10 significant digits), with 0.2 % noise. For each size, in a fresh process: the wall time of
``plgafit.io.load`` and of ``fit_relaxation_step``, and the peak resident-memory growth of each
against the numeric size of the data (rows × 5 × 8 bytes). The fitted τ_m is compared with
the truth, in units of its stated stderr.

Targets (issue 10): memory ≤ 5x the numeric size, and time linear in the rows.

Run: ``python benchmarks/scaling.py [--quick]`` (``--quick``: up to 10^5 rows).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from loader_benchmark import PEAK_MEMORY
from plgafit.models.viscoelastic import plga_relaxation_modulus

T = 323.15
TAU_S = 6.6e-44 * math.exp(250e3 / (8.314462618 * T))   # paper Table 1
TAU_M = 6.4e-32 * math.exp(206e3 / (8.314462618 * T))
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
tau = fit_relaxation_step(m.steps[0])
t2 = time.perf_counter()
print(json.dumps({"load_s": t1 - t0, "fit_s": t2 - t1, "load_kib": load_kib,
                  "total_kib": rss_kib() - base, "tau_m": tau["tau_m"],
                  "ln_se": tau["ln_tau_m_stderr"]}))
"""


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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    sizes = [10**k for k in range(3, 6 if args.quick else 8)]
    out = ["| rows | file, MB | load, s | fit, s | load peak / numeric | load + fit peak / numeric "
           "| τ_m error / stderr |", "|---|---|---|---|---|---|---|"]
    worst = 0.0
    for rows in sizes:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "relaxation.csv"
            write(path, rows)
            size = path.stat().st_size
            proc = subprocess.run([sys.executable, "-c", CHILD, str(path)], capture_output=True,
                                  text=True, check=False)
        if proc.returncode != 0:
            tail = (proc.stderr.strip().splitlines() or ["?"])[-1]
            out.append(f"| {rows:.0e} | {size / 1e6:.1f} | failed: {tail} | | | | |")
            continue
        r = json.loads(proc.stdout)
        numeric = rows * 5 * 8
        worst = max(worst, r["total_kib"] * 1024 / numeric) if rows >= 10**5 else worst
        z = math.log(r["tau_m"] / TAU_M) / r["ln_se"] if r["ln_se"] else float("nan")
        out.append(f"| {rows:.0e} | {size / 1e6:.1f} | {r['load_s']:.3f} | {r['fit_s']:.3f} | "
                   f"{r['load_kib'] * 1024 / numeric:.1f} | {r['total_kib'] * 1024 / numeric:.1f}"
                   f" | {z:+.2f} |")
    out += ["", f"Target: peak memory ≤ 5x the numeric size from 10^5 rows on (below that the "
            f"interpreter's own allocations dominate): worst {worst:.1f}x, "
            f"{'met' if worst <= 5 else 'missed'}."]
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
