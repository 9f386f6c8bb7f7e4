"""Start-up cost of ``plgafit --help`` and ``import plgafit`` against a bare interpreter.

Instructions counted by ``valgrind --tool=callgrind`` (deterministic; timings on this shared
machine vary by ±30 %), with the bytecode cache written and without it (this machine sets
PYTHONDONTWRITEBYTECODE=1, so every run compiles plgafit's modules afresh), and the median
CPU time of 20 runs beside them. Issue 8 asks for ``plgafit --help`` under 3x a bare
interpreter; it was 19-23x when the parser imported plgafit.io and numpy.

    python benchmarks/cli_startup.py   ->  benchmarks/results/cli_startup.txt
"""

from __future__ import annotations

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
    py = sys.executable
    commands = [("python -c pass", [py, "-c", "pass"]),
                ("python -c 'import plgafit'", [py, "-c", "import plgafit"]),
                ("plgafit --help", [str(Path(py).with_name("plgafit")), "--help"])]
    lines = [__doc__.strip().splitlines()[0], "",
             f"{'command':<28} {'bytecode':<9} {'Minstr':>8} {'ratio':>6} {'CPU ms':>7}"]
    for cached in (True, False):
        env = dict(os.environ)
        if cached:
            env.pop("PYTHONDONTWRITEBYTECODE", None)
            subprocess.run(commands[-1][1], stdout=subprocess.DEVNULL, env=env, check=False)
        else:
            env["PYTHONDONTWRITEBYTECODE"] = "1"
            _clear_cache()
        base = None
        for name, cmd in commands:
            n = instructions(cmd, env)
            base = base or n
            ratio = f"{n / base:6.2f}" if n and base else "     -"
            lines.append(f"{name:<28} {'cached' if cached else 'none':<9} "
                         f"{(n or 0) / 1e6:8.1f} {ratio} {1e3 * cpu(cmd, env):7.1f}")
    _clear_cache()
    text = "\n".join(lines) + "\n"
    (Path(__file__).parent / "results" / "cli_startup.txt").write_text(text, encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main()
