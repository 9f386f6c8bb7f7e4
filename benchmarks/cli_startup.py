"""Start-up cost of ``plgafit --help`` and ``import plgafit`` against a bare interpreter.

Instructions counted by ``valgrind --tool=callgrind`` (deterministic; timings on this shared
machine vary by ±30 %), with the bytecode cache written and without it (this machine sets
PYTHONDONTWRITEBYTECODE=1, so every run compiles plgafit's modules afresh), and the median
CPU time of 20 runs beside them. Issue 8 asks for ``plgafit --help`` under 3x a bare
interpreter; it was 19-23x when the parser imported plgafit.io and numpy.

    python benchmarks/cli_startup.py   ->  benchmarks/results/cli_startup.txt
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "plgafit"


def cpu(cmd: list[str], env: dict, n: int = 20) -> float:
    """Median CPU seconds of ``cmd`` over ``n`` runs."""
    times = []
    for _ in range(n):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                       check=False)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        times.append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
    return sorted(times)[n // 2]


def instructions(cmd: list[str], env: dict) -> int | None:
    """Instructions executed by ``cmd`` (callgrind), or None without valgrind."""
    if shutil.which("valgrind") is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run(["valgrind", "--tool=callgrind",
                               f"--callgrind-out-file={tmp}/cg.out", *cmd],
                              capture_output=True, text=True, env=env, check=False)
    m = re.search(r"Collected : (\d+)", proc.stderr)
    return int(m.group(1)) if m else None


def _clear_cache() -> None:
    for d in SRC.rglob("__pycache__"):
        shutil.rmtree(d)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", action="store_true", help="print a Markdown table")
    ap.add_argument("--quick", action="store_true",
                    help="CPU time of 5 runs only, no instruction counts, no cold cache")
    args = ap.parse_args()
    py = sys.executable
    commands = [("python -c pass", [py, "-c", "pass"]),
                ("python -c 'import plgafit'", [py, "-c", "import plgafit"]),
                ("plgafit --help", [str(Path(py).with_name("plgafit")), "--help"])]
    rows = []
    for cached in (True,) if args.quick else (True, False):
        env = dict(os.environ)
        if cached:
            env.pop("PYTHONDONTWRITEBYTECODE", None)
            subprocess.run(commands[-1][1], stdout=subprocess.DEVNULL, env=env, check=False)
        else:
            env["PYTHONDONTWRITEBYTECODE"] = "1"
            _clear_cache()
        base = None
        for name, cmd in commands:
            n = None if args.quick else instructions(cmd, env)
            base = base or n
            ratio = n / base if n and base else None
            rows.append((name, "cached" if cached else "none", n, ratio,
                         1e3 * cpu(cmd, env, 5 if args.quick else 20)))
    if not args.quick:
        _clear_cache()
    if args.markdown:
        lines = ["| command | bytecode | instructions, M | ratio | CPU, ms |",
                 "|---|---|---|---|---|"]
        lines += [f"| `{name}` | {cache} | {'-' if n is None else f'{n / 1e6:.1f}'} | "
                  f"{'-' if r is None else f'{r:.2f}'} | {ms:.1f} |"
                  for name, cache, n, r, ms in rows]
        base_ms = rows[0][4]
        lines += ["", f"Target: `plgafit --help` under 3x a bare interpreter: "
                  f"{rows[2][4] / base_ms:.2f}x in CPU time (cached bytecode)."]
        print("\n".join(lines))
        return
    lines = [__doc__.strip().splitlines()[0], "",
             f"{'command':<28} {'bytecode':<9} {'Minstr':>8} {'ratio':>6} {'CPU ms':>7}"]
    lines += [f"{name:<28} {cache:<9} {(n or 0) / 1e6:8.1f} "
              f"{'     -' if r is None else f'{r:6.2f}'} {ms:7.1f}"
              for name, cache, n, r, ms in rows]
    text = "\n".join(lines) + "\n"
    (Path(__file__).parent / "results" / "cli_startup.txt").write_text(text, encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main()
