"""Loader benchmark: plgafit.io.load against a bare pandas.read_csv of the same numeric block.

Writes a 1,000,000-row stress-relaxation file in the plgafit tidy format (5 numeric columns,
header comments and a unit-bearing header row), then, side by side in one run:

* time: best of N runs of ``plgafit.io.load`` (detection, encoding check, unit conversion, line
  numbers, every validity check) and of ``pandas.read_csv`` on the numeric block alone
  (``skiprows`` past the header, float64, C engine);
* memory: peak resident-set growth of each, measured in a fresh child process after imports,
  against the numeric size of the data (rows x columns x 8 bytes).

Targets (issue 2): time ratio <= 2, peak memory < 5x the numeric size.

Run: ``python benchmarks/loader_benchmark.py [--rows N] [--repeat K]``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HEADER = (
    "# plgafit tidy csv v1\n# kind: stress_relaxation\n# sample: benchmark\n"
    "time [s],stress [MPa],strain [%],modulus [MPa],temperature [°C]\n"
)
N_HEADER_LINES = 4
N_COLS = 5


def write_file(path: Path, rows: int) -> None:
    """A relaxation-like file: 0.01 s sampling, E(t) decaying, small noise, 10 digits."""
    rng = np.random.default_rng(1)
    t = np.arange(rows) * 0.01
    modulus = 1.5 * np.exp(-t / 4000.0) * (1 + 1e-3 * rng.standard_normal(rows))
    strain = np.full(rows, 3.0)
    stress = modulus * 0.03
    temp = 40.0 + 0.02 * rng.standard_normal(rows)
    block = np.column_stack([t, stress, strain, modulus, temp])
    with path.open("w", encoding="utf-8", newline="\n") as fh:
        fh.write(HEADER)
        np.savetxt(fh, block, fmt="%.10g", delimiter=",")


#: Peak resident memory of a child process: VmHWM (KiB), and its reset (clear_refs 5).
PEAK_MEMORY = r"""
def rss_kib():
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
def reset_peak():
    with open("/proc/self/clear_refs", "w") as fh:
        fh.write("5")
"""

CHILD = PEAK_MEMORY + r"""
import json, resource, sys, time
which, path = sys.argv[1], sys.argv[2]
import numpy, pandas
import plgafit.io
reset_peak()
base = rss_kib()
t0 = time.perf_counter()
if which == "plgafit":
    m = plgafit.io.load(path)
    n = m.n_points
else:
    df = pandas.read_csv(path, skiprows=N_HEADER, header=None, dtype=numpy.float64, engine="c")
    n = len(df)
dt = time.perf_counter() - t0
print(json.dumps({"peak_kib": rss_kib() - base, "seconds": dt, "rows": n}))
""".replace("N_HEADER", str(N_HEADER_LINES))


def child(which: str, path: Path) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, which, str(path)], check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout)


def best_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)

    import pandas as pd

    import plgafit.io

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "relaxation_1M.csv"
        write_file(path, args.rows)
        size = path.stat().st_size
        numeric = args.rows * N_COLS * 8

        def bare():
            return pd.read_csv(path, skiprows=N_HEADER_LINES, header=None, dtype=np.float64,
                               engine="c")

        def ours():
            return plgafit.io.load(path)

        # Alternate to share any drift in machine load between the two.
        t_pd, t_pg = [], []
        for _ in range(args.repeat):
            t_pd.append(best_time(bare, 1))
            t_pg.append(best_time(ours, 1))
        t_pd, t_pg = min(t_pd), min(t_pg)
        mem_pd = child("pandas", path)
        mem_pg = child("plgafit", path)

    ratio = t_pg / t_pd
    mem_ratio = mem_pg["peak_kib"] * 1024 / numeric
    print(f"file: {args.rows} rows x {N_COLS} columns, {size / 1e6:.1f} MB on disk, "
          f"numeric size {numeric / 1e6:.1f} MB")
    print(f"{'reader':<26}{'best time [s]':>14}{'peak RSS growth [MB]':>22}{'x numeric':>11}")
    print(f"{'pandas.read_csv (bare)':<26}{t_pd:>14.3f}{mem_pd['peak_kib'] / 1024:>22.1f}"
          f"{mem_pd['peak_kib'] * 1024 / numeric:>11.2f}")
    print(f"{'plgafit.io.load':<26}{t_pg:>14.3f}{mem_pg['peak_kib'] / 1024:>22.1f}"
          f"{mem_ratio:>11.2f}")
    print(f"time ratio plgafit / pandas = {ratio:.2f} (target <= 2: "
          f"{'met' if ratio <= 2.0 else 'missed'})")
    print(f"peak memory / numeric size  = {mem_ratio:.2f} (target < 5: "
          f"{'met' if mem_ratio < 5.0 else 'missed'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
