"""Stress suite of the entry points added after the loaders' (issue 18 acceptance): report,
design, fit-healing, table build, the populations API, card --batch and card --annealed.

Each is run with FIFOs and device files where a file is read, huge and malformed files, the
extremes of every flag, and kills during its writes. The property (BAD_INPUTS.md policy):
every run either answers (exit 0, every number it prints finite) or stops with one line
``plgafit: error: ...`` and exit 1 or 2; never a traceback, an internal error (exit 3), a hang,
or a changed input; and a killed write is finished or undone by the next run. Runs that read
a FIFO or a device are children, so that a regression hangs only a child: their timeout is a
hang guard, never a speed bound. The table of outcomes per family is printed (``-s``) for the
issue note.
"""

from __future__ import annotations

import collections
import json
import math
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from plgafit.cli import main
from tests.conftest import EXAMPLE

pytestmark = pytest.mark.slow

_CHILD = "import sys\nfrom plgafit.cli import main\nsys.exit(main(sys.argv[1:]))\n"
#: Hang guard of a child run, s (a refusal needs one fstat; a design of 200 draws ~2 s).
_GUARD = 120
OUTCOMES: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)


def _finite(text: str) -> bool:
    try:
        doc = json.loads(text)
    except ValueError:
        return True                      # a text answer: the lines are checked by the caller
    stack = [doc]
    while stack:
        node = stack.pop()
        if isinstance(node, float) and not math.isfinite(node):
            return False
        if isinstance(node, dict):
            stack.extend(node.values())
        elif isinstance(node, list):
            stack.extend(node)
    return True


def _judge(family: str, label: str, code: int, out: str, err: str) -> None:
    lines = [ln for ln in err.strip().splitlines() if ln]
    errors = [ln for ln in lines if ln.startswith("plgafit: error:")]
    if code == 0:
        assert _finite(out), (family, label, out[:300])
        outcome = "answer"
    else:
        assert code in (1, 2), (family, label, code, err[-500:])
        assert len(errors) == 1 and "Traceback" not in err, (family, label, err[-500:])
        outcome = "one-line error"
    OUTCOMES[family][outcome] += 1


def _in_process(family: str, label: str, argv: list[str], capsys, inputs=()) -> None:
    before = {p: Path(p).read_bytes() for p in inputs if Path(p).is_file()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        code = main(argv)
    out, err = capsys.readouterr()
    for p, data in before.items():
        assert Path(p).read_bytes() == data, (family, label, "input changed")
    _judge(family, label, code, out, err)


def _child(family: str, label: str, argv: list[str]) -> None:
    proc = subprocess.run([sys.executable, "-c", _CHILD, *argv], capture_output=True,
                          text=True, timeout=_GUARD, check=False)
    _judge(family, label, proc.returncode, proc.stdout, proc.stderr)


@pytest.fixture(scope="module")
def lab(tmp_path_factory, example):
    """A card, its data, a population, observed times and a history, in one folder."""
    from plgafit.card import write_card

    root = tmp_path_factory.mktemp("stress")
    shutil.copytree(EXAMPLE, root / "data")
    (root / "data" / "truth.json").unlink()
    card = write_card(example.card(), root / "card.json")
    (root / "pores.csv").write_text("a0 [um],b0 [um],count\n2.5,7,3\n3,7,2\n2,6,4\n",
                                    encoding="utf-8")
    (root / "times.csv").write_text("temperature [°C],time [s]\n45,40000\n50,16000\n"
                                    "55,7000\n60,3000\n", encoding="utf-8")
    fifo = root / "fifo"
    os.mkfifo(fifo)
    big = root / "big.csv"
    with open(big, "wb") as fh:
        fh.truncate(70 << 20)             # sparse, over every small table's 64 MiB cap
    (root / "bad.csv").write_bytes(b"\x00\xff\xfe garbage \x00\n1,2,3\n")
    (root / "deep.json").write_text("[" * 100_000, encoding="utf-8")
    return {"root": root, "card": str(card), "data": str(root / "data"),
            "pores": str(root / "pores.csv"), "times": str(root / "times.csv"),
            "fifo": str(fifo), "big": str(big), "bad": str(root / "bad.csv"),
            "deep": str(root / "deep.json")}


HOSTILE_FILES = ("fifo", "/dev/zero", "/dev/urandom", "/dev/null", "big", "bad", "deep",
                 "missing", "folder")


def _hostile(lab, which: str) -> str:
    return {"missing": str(lab["root"] / "nowhere.csv"), "folder": lab["data"]}.get(
        which, lab.get(which, which))


PORE = ["--a0", "2.5um", "--b0", "7um", "--H0", "25um"]
LOGN = ["--lognormal", "2.5um,1.3", "--aspect", "0.36", "--H0", "25um", "--draws", "200",
        "--pores", "200", "--temperature", "50:60:5"]


def _entry_files(lab, tmp):
    """(family, argv) with a hostile file where each entry point reads one."""
    out = tmp / "out"
    for which in HOSTILE_FILES:
        f = _hostile(lab, which)
        yield "report", ["report", f, "-o", str(out / "r.html")]
        yield "design", ["design", "--card", f, *LOGN]
        yield "design", ["design", "--card", lab["card"], "--population", f, "--H0", "25um",
                         "--draws", "200", "--temperature", "50"]
        yield "fit-healing", ["fit-healing", f, *PORE, "--json"]
        yield "table build", ["table", "build", "--grid", f, "--out", str(out / "t.json")]
        yield "card --annealed", ["card", lab["data"], "--annealed", f"1h@65C={f}", "-o",
                                  str(out / "c.json")]
        yield "card --batch", ["card", "--batch", f, "-o", str(out / "batch")]


def test_hostile_files_at_every_entry_point(lab, tmp_path):
    (tmp_path / "out").mkdir()
    for family, argv in _entry_files(lab, tmp_path):
        _child(family, " ".join(argv[:4]), argv)


#: Extremes of every flag of the new commands: NaN, ±inf, 0, negatives, 1e±300, huge counts,
#: wrong types and units.
EXTREME = ["nan", "inf", "-inf", "0", "-1", "1e-300", "1e300", "1e20", "abc", ""]


def _flag_cases(lab):
    card = lab["card"]
    for v in EXTREME:
        for flag in ("--seal", "--confidence", "--healed", "--rtol", "--draws", "--pores",
                     "--aspect", "--aspect-gsd", "--seed"):
            args = list(LOGN)
            if flag in args:
                i = args.index(flag)
                del args[i:i + 2]
            yield "design", ["design", "--card", card, *args, flag, v]
        for flag, unit in (("--within", "h"), ("--temperature", ""), ("--H0", "um"),
                           ("--lognormal", "um,1.3")):
            args = list(LOGN)
            if flag in args:
                i = args.index(flag)
                del args[i:i + 2]
            yield "design", ["design", "--card", card, *args, flag, f"{v}{unit}"]
        for flag in ("--Q", "--healed"):
            yield "fit-healing", ["fit-healing", lab["times"], *PORE, flag, v, "--json"]
        for flag in ("--a0", "--b0", "--H0"):
            pore = dict(zip(PORE[::2], PORE[1::2], strict=True))
            pore[flag] = f"{v}um"
            yield "fit-healing", ["fit-healing", lab["times"],
                                  *(x for kv in pore.items() for x in kv), "--json"]
        yield "report", ["report", card, "-o", "/dev/null/r.html", "--seed", v]
        yield "card --annealed", ["card", lab["data"], "--annealed", f"{v}h@65C={lab['data']}",
                                  "-o", "c.json"]
        yield "card --annealed", ["card", lab["data"], "--annealed", f"1h@{v}C={lab['data']}",
                                  "-o", "c.json"]


def test_extreme_flags_of_the_new_commands(lab, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for family, argv in _flag_cases(lab):
        _in_process(family, " ".join(argv[-2:]), argv, capsys,
                    inputs=[lab["card"], lab["times"]])


def _grids():
    yield '{"aspect": [1, 2], "thickness": [2, 3], "resolution": {"n": 1e300}}'
    yield '{"aspect": [1, 2], "thickness": [2, 3], "resolution": {"rtol": -1}}'
    yield '{"aspect": [1, 2], "thickness": [2, 3], "fractions": [0, 1]}'
    yield '{"aspect": [1, 2], "thickness": [2, 3], "fractions": "0.5"}'
    yield '{"aspect": [NaN, 2], "thickness": [2, 3]}'
    yield '{"aspect": [1, 2], "thickness": [2, 3], "about": 5}'
    yield '{"aspect": [1, 2], "thickness": [2, 3], "resolution": []}'
    yield '{"aspect": [1e-300, 2], "thickness": [2, 3]}'
    yield '{"aspect": [1, 2], "thickness": [1, 1.0000001]}'
    yield '{"aspect": [1, 2], "thickness": [2, 3], "resolution": {"n": true}}'
    yield json.dumps({"aspect": list(np.linspace(0.3, 20, 400)), "thickness": [2, 3, 4]})
    yield "\ufeff{}"
    yield '{"aspect": [1, 2], "thickness": [2, 3]' * 2


def _checkpoints():
    ok = {"aspect": 1.0, "thickness": 4.0, "tau": [1.0, 2.0], "stopped": "", "wall_s": 0.0,
          "grid": [[0.5, 0.85], 12, 0.002]}
    for change in ({"tau": [1e300, 2e300]}, {"tau": [-5, 1]}, {"tau": ["a", 1]},
                   {"tau": None}, {"aspect": 7.0}, {"stopped": 5}, {"aspect": "1"}):
        yield json.dumps({**ok, **change}) + "\n" + json.dumps(ok) + "\n"
    yield "[1, 2]\n" + json.dumps(ok) + "\n"
    yield "{" * 10_000 + "\n" + json.dumps(ok) + "\n"


def test_table_build_grids_and_checkpoints(tmp_path, capsys, monkeypatch):
    from plgafit.healing.levels import table_build as tablebuild

    # a grid or a checkpoint that passes would start nonlinear runs: replaced by a closed form
    monkeypatch.setattr(tablebuild, "run_case", lambda task: {
        "aspect": task[0], "thickness": task[1], "stopped": "", "wall_s": 0.0,
        "tau": [(1 + f) * task[0] ** 0.5 * task[1] ** 0.2 for f in task[2]]})
    for i, text in enumerate(_grids()):
        grid = tmp_path / f"g{i}.json"
        grid.write_text(text, encoding="utf-8")
        _in_process("table build", text[:40], ["table", "build", "--grid", str(grid), "--out",
                                               str(tmp_path / f"t{i}.json")], capsys)
    grid = tmp_path / "grid.json"
    grid.write_text('{"aspect": [1, 2], "thickness": [4, 8], "fractions": [0.5, 0.85], '
                    '"resolution": {"n": 12, "rtol": 0.002}}', encoding="utf-8")
    for i, text in enumerate(_checkpoints()):
        out = tmp_path / f"c{i}.json"
        (tmp_path / f"c{i}.json.partial.jsonl").write_text(text, encoding="utf-8")
        _in_process("table build", f"checkpoint {i}", ["table", "build", "--grid", str(grid),
                                                       "--out", str(out)], capsys)


#: Values a user may pass to the populations API for each argument.
API_VALUES = [np.nan, np.inf, -1.0, 0.0, 1e-300, 1e300, "no", None, [[1e-6, 2e-6]],
              [1e-6, 2e-6, 3e-6], 2.5e-6]


def test_populations_api_extremes():
    from plgafit.errors import PlgafitError
    from plgafit.healing import FlowLaw, TemperatureHistory
    from plgafit.healing.process.population import PorePopulation, heal_population

    base = dict(a0=[2.5e-6, 3e-6], b0=[7e-6, 7e-6], H0=25e-6, weight=[1.0, 2.0], void=False,
                particle=False)
    law, hold = FlowLaw(gamma_over_eta=1e-12), TemperatureHistory.isothermal(323.15)
    for name in base:
        for value in API_VALUES:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("error", RuntimeWarning)   # no silent NaN either
                    pop = PorePopulation(**{**base, name: value})
                    res = heal_population(pop, law, hold)
                    shares = [res.sealed(t) for t in (0.0, 1e3, 1e6, 1e12)]
            except PlgafitError:
                OUTCOMES["populations API"]["one-line error"] += 1
                continue
            assert all(0.0 <= s <= 1.0 for s in shares), (name, value, shares)
            assert shares == sorted(shares), (name, value, shares)
            # at t = inf every covered pore is sealed: the covered share, never above 1
            assert res.sealed(np.inf) == pytest.approx(1.0 - res.undetermined["number"])
            for t in (np.nan, -1.0):
                with pytest.raises(PlgafitError):
                    res.sealed(t)
            OUTCOMES["populations API"]["answer"] += 1


_KILL = """
import os, sys
k, argv = int(sys.argv[1]), sys.argv[2:]
real, seen = os.replace, []
def replace(src, dst):
    seen.append(dst)
    if len(seen) == k:
        os._exit(9)                   # a kill at the k-th rename: no cleanup of any kind
    real(src, dst)
os.replace = replace
from plgafit.cli import main
sys.exit(main(argv))
"""


@pytest.mark.parametrize("command", ["card", "report", "design"])
def test_kills_during_writes_are_finished_or_undone_by_the_next_run(lab, tmp_path, command):
    out = tmp_path / "out"
    out.mkdir()
    argv = {"card": ["card", lab["data"], "-o", str(out / "card.json")],
            "report": ["report", lab["card"], "-o", str(out / "report.html"), "--tables",
                       str(out / "tables")],
            "design": ["design", "--card", lab["card"], *LOGN, "-o", str(out)]}[command]
    for k in range(1, 6):
        proc = subprocess.run([sys.executable, "-c", _KILL, str(k), *argv],
                              capture_output=True, text=True, timeout=_GUARD, check=False)
        if proc.returncode != 9:          # fewer renames than k: the run completed
            assert proc.returncode == 0, proc.stderr
            OUTCOMES[f"kills ({command})"]["completed"] += 1
            break
        # the next run finishes or undoes the killed write, then writes its own
        rerun = subprocess.run([sys.executable, "-c", _CHILD, *argv], capture_output=True,
                               text=True, timeout=_GUARD, check=False)
        assert rerun.returncode == 0, rerun.stderr
        left = [p.name for p in out.rglob("*") if p.name.endswith(".tmp")
                or "journal" in p.name]
        assert left == [], left
        for p in out.rglob("*.json"):
            json.loads(p.read_text(encoding="utf-8"))    # every JSON output whole
        OUTCOMES[f"kills ({command})"]["killed, then finished or undone"] += 1


def test_zz_print_the_outcomes():
    # run last in the module (pytest keeps file order): the table for the issue note
    lines = [f"{family:<22} {sum(c.values()):>5} tried: " + ", ".join(
        f"{k} {v}" for k, v in sorted(c.items())) for family, c in sorted(OUTCOMES.items())]
    sys.stdout.write("\nstress outcomes\n" + "\n".join(lines) + "\n")
