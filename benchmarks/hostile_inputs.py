"""Megabyte-long lines and headers (BAD_INPUTS.md F7, F14): load time against input size.

Each input is a four-row tidy stress-relaxation CSV with one hostile part of n bytes: a header
name of blanks, a cell of digits, a step title that is one long number, a column name, a comment
key, a note of tiny exponents, a first row of n fields and a header of n names. Before the fixes
of issue 10 these took from 12 s to hours (patterns that backtracked, a scan that restarted per
exponent, a Series per column name). Linear code takes about the same time per MB at every n,
so the table gives the time at two sizes and their ratio: about 2 for linear work, 4 for
quadratic. The regression guard watches the slowest load at the full size.

The loads' results (which error, at which line and column) are checked in
``tests/io/test_bad_inputs.py``; this script only times them.

Run: ``python benchmarks/hostile_inputs.py [--quick]``.
"""

from __future__ import annotations

import argparse
import tempfile
import warnings
from pathlib import Path

from _timing import best_of
from plgafit.errors import PlgafitError, PlgafitWarning
from plgafit.io import load

HEAD = "# plgafit tidy csv v1\n# kind: stress_relaxation\n"
NAMES = ("time [s]", "stress [MPa]", "strain [%]", "temperature [°C]")
ROWS = (("0.5", "1.25", "1.0", "40.0"), ("1.0", "1.0", "1.0", "40.0"),
        ("2.0", "0.75", "1.0", "40.0"), ("4.0", "0.5", "1.0", "40.0"))


def _csv(rows=ROWS, names=NAMES, head: str = HEAD) -> str:
    return head + ",".join(names) + "\n" + "".join(",".join(r) + "\n" for r in rows)


def _cell(text: str) -> str:
    """The file with the stress of its second row replaced by ``text``."""
    rows = [list(r) for r in ROWS]
    rows[1][1] = text
    return _csv(rows)


#: input -> builder of its text with a hostile part of about n bytes
INPUTS = {
    "header name of blanks": lambda n: (HEAD.replace("stress_relaxation", "contact_angle")
                                        + "angle " * (n // 6) + "\n70.5\n71.0\n"),
    "cell of digits, then a letter": lambda n: _cell("7" * n + "x"),
    "cell of digits, point, digits, e": lambda n: _cell("1" * (n // 2) + "." + "2" * (n // 2)
                                                        + "e"),
    "step title of one number": lambda n: HEAD + "step," + ",".join(NAMES) + "\n" + "".join(
        "Stress relaxation " + "7" * n + ")," + ",".join(r) + "\n" for r in ROWS),
    "column name of blanks": lambda n: _csv([(*r, "1") for r in ROWS],
                                            (*NAMES, "x" + " " * n + "y)")),
    "comment key of blanks": lambda n: _csv(head=HEAD + "# a" + " " * n + "b\n"),
    "note of tiny exponents": lambda n: _csv([(*r, ("1e-999 " * (n // 7)) if k == 1 else "x")
                                              for k, r in enumerate(ROWS)], (*NAMES, "note")),
    "first row of n/2 fields": lambda n: _cell("1.0" + ",1" * (n // 2)),
    "header of n/7 names": lambda n: _csv(names=(*NAMES, *(f"x{k}" for k in range(n // 7)))),
}


def _time_load(path: Path, repeat: int) -> float:
    def once():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlgafitWarning)
            try:
                load(path)
            except PlgafitError:
                pass  # most of these are refused: the time to the error is what is measured

    return best_of(once, repeat)[0]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    n = 500_000 if args.quick else 1_000_000
    repeat = 2 if args.quick else 3
    rows = [f"| input | load at n = {n // 2:,} B, s | at n = {n:,} B, s | ratio |",
            "|---|---|---|---|"]
    slowest = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        warm = Path(tmp) / "sound.csv"
        warm.write_text(_csv(), encoding="utf-8")
        _time_load(warm, 1)  # the first load compiles the patterns and imports the readers
        for name, build in INPUTS.items():
            times = []
            for size in (n // 2, n):
                path = Path(tmp) / "hostile.csv"
                path.write_text(build(size), encoding="utf-8")
                times.append(_time_load(path, repeat))
            slowest = max(slowest, times[1])
            rows.append(f"| {name} | {times[0]:.3f} | {times[1]:.3f} | "
                        f"{times[1] / times[0]:.1f} |")
    rows += ["", f"Slowest load at n = {n:,} B: {slowest:.3f} s (linear work doubles with n: "
             "a ratio near 2; the quadratic code before issue 10 took 12 s to hours)."]
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
