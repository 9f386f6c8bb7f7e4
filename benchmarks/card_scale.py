"""The main job at scale: ``plgafit card`` on a paper-sized dataset, and where its time goes.

The dataset is the paper's whole campaign from :mod:`plgafit.synth` without thinning: six
stress-relaxation tests sampled every 0.01 s (the RSA3's rate), three DMA temperature ramps,
frequency sweeps at seven temperatures, three isothermal TGA holds and the contact angles,
about 740,000 rows in all (five kinds, 31 MB). Measured side by side in one run:

* the whole process, ``plgafit card DIR -o card.json`` as a subprocess (best of N);
* inside one process: the imports (numpy, pandas, scipy, lmfit, plgafit), the loads
  (:func:`plgafit.pipeline.load_all`) and the fits to card sections
  (:func:`plgafit.pipeline.build_sections`).

Target (issue 10): the whole process in at most 3 s on this machine.

Run: ``python benchmarks/card_scale.py [--quick] [--repeat N]``; ``--quick`` keeps the
relaxation tails after 10 s at the shipped example's density (about 50,000 rows).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_PHASES = """
import time, warnings, sys
t0 = time.perf_counter()
import numpy, pandas, scipy.optimize, lmfit
from plgafit.pipeline import build_sections, load_all
t1 = time.perf_counter()
warnings.simplefilter("ignore")
groups = load_all([sys.argv[1]])
t2 = time.perf_counter()
build_sections(groups)
t3 = time.perf_counter()
rows = sum(len(s.lines) for ms in groups.values() for m in ms for s in m.steps)
print(t1 - t0, t2 - t1, t3 - t2, rows)
"""


def _best(cmd: list[str], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t0)
    return best


def run(quick: bool, repeat: int) -> str:
    """The Markdown table of this benchmark."""
    plgafit = str(Path(sys.executable).with_name("plgafit"))
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "campaign"
        synth = [plgafit, "synth", str(data)] + (["--thin-after", "10"] if quick else [])
        subprocess.run(synth, check=True, stdout=subprocess.DEVNULL)
        size = sum(p.stat().st_size for p in data.iterdir())
        whole = _best([plgafit, "card", str(data), "-o", str(Path(tmp) / "card.json")], repeat)
        phases = [float(x) for x in subprocess.run(
            [sys.executable, "-c", _PHASES, str(data)], check=True, capture_output=True,
            text=True).stdout.split()]
    imports, loads, fits, rows = phases
    verdict = "not judged (quick run)" if quick else "met" if whole <= 3.0 else "missed"
    return "\n".join([
        f"Dataset: {int(rows):,} rows in 9 files, {size / 2**20:.1f} MiB "
        f"({'relaxation tails thinned after 10 s' if quick else 'every 0.01 s sample'}).",
        "",
        "| what | wall time, s |",
        "|---|---|",
        f"| `plgafit card DIR -o card.json`, whole process (best of {repeat}) | {whole:.2f} |",
        f"| imports (numpy, pandas, scipy.optimize, lmfit, plgafit) | {imports:.2f} |",
        f"| load every file (`load_all`) | {loads:.2f} |",
        f"| fit and build the card sections (`build_sections`) | {fits:.2f} |",
        "",
        f"Target: the whole process in ≤ 3 s for the full dataset: {verdict}.",
    ])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(run(args.quick, args.repeat))


if __name__ == "__main__":
    main()
