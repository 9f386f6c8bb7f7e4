"""plgafit against pyvisco (NREL), its closest open peer, on the same synthetic PLGA data.

One run generates the data, runs both tools side by side and writes a Markdown report.

Data
    ``plgafit.synth`` with the paper's Table 1 truth (:class:`plgafit.synth.MaterialTruth`) and
    the default noise (:class:`plgafit.synth.NoiseModel`, seed ``plgafit.synth.DEFAULT_SEED``):
    stress relaxation at 40-65 °C, sampled every 0.01 s for 600 s at every temperature
    (``relaxation_tau_multiple=inf``, so that ``relaxation_max_duration=600`` sets each test's
    length), DMA frequency sweeps 0.001-99 Hz at 25-65 °C and three 1 Hz DMA temperature ramps
    25-65 °C, written by ``plgafit.synth.write`` as TRIOS exports. pyvisco gets the relaxation
    and sweep numbers those files hold, in MPa and °C in its two-row-header CSV layout; it has
    no use for an isochronal temperature ramp, so the ramps are plgafit's alone (its card takes
    E_s = E(0) − E_r from them).

plgafit
    (a) in-process: the Python API chain (``plgafit.io.load``, ``fit_relaxation``,
    ``fit_temperature_sweeps``, ``loss_peaks``, ``fit_arrhenius``) and ``plgafit.characterize``;
    (b) whole processes: ``python -m plgafit fit-relaxation FILE --json``, ``fit-dma FILES
    --json`` and ``card DIR -o card.json``. The numbers compared with the truth are the card's,
    with its stated (coverage-scaled) stderr.

pyvisco
    Installed into its own virtual environment outside the repository (``--venv``, default
    ``~/.cache/plgafit-bench/pyvisco-venv``, created with ``python3 -m venv`` and ``pip install
    pyvisco`` on first use, reused after) and run there as a subprocess on each domain with the
    workflow of its tutorials (``tutorials/freq_raw.py``, ``tutorials/time_master.py``):
    ``load.user_raw``, ``master.get_aT`` and ``get_curve`` at a reference temperature (the
    middle set), ``shift.fit_WLF`` and ``fit_poly``, ``master.smooth`` (window 5 for the sweeps,
    1 for relaxation, as the tutorials), ``prony.discretize`` (defaults: one term per decade)
    and ``prony.fit``; results are written with ``out.to_csv`` and read back here. The optional
    ``opt.nprony`` term reduction is not run: it changes neither E_0 nor the shift factors.

What each pyvisco number is (also printed in the report): its Prony series at RefT,
E(t) = E_inf + Σ E_i exp(−t/τ_i), is read at the flattest point t_p of ln E against ln t
between its fastest and slowest term: E_r = E(t_p), E_s = E_0 − E_r, τ_s and τ_m at RefT the
modulus-weighted mean relaxation times Σ E_i τ_i / Σ E_i of the terms faster and slower than
t_p; τ(T) = τ(RefT) a_T(T) with pyvisco's shift factor of the set at T (its WLF function
where it has no set); one activation energy per run from ln a_T against 1/T by least squares,
compared with both Q_s and Q_m, since one shift function moves every relaxation time alike.

Targets: plgafit recovers every parameter within its stated uncertainty (|error| ≤ 2 stderr);
plgafit is ≥ 30x faster than pyvisco as a whole process (``plgafit card`` against pyvisco's
two domains). The exit status is 0 whenever the run completes; the report says met or missed.

Run::

    PYTHONPATH=src python benchmarks/peer_pyvisco.py            # full, about 6 min here;
                                                                # writes results/peer_pyvisco.md
    PYTHONPATH=src python benchmarks/peer_pyvisco.py --quick    # CI smoke run, < 60 s

``--quick`` samples the relaxation every 0.1 s instead of 0.01 s (a tenth of the rows) and
repeats each timing twice instead of three times; it writes ``benchmarks/_work/`` (not kept
in git) unless ``--output`` says otherwise. The first run of either installs pyvisco (about a
minute, not counted in the 60 s).
"""

from __future__ import annotations

import argparse
import datetime
import json
import logging
import math
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import plgafit
from plgafit.constants import ZERO_CELSIUS, R
from plgafit.synth import DEFAULT_SEED, MaterialTruth, NoiseModel, Protocol, generate, write

log = logging.getLogger("peer_pyvisco")

BENCH = Path(__file__).resolve().parent
RESULTS = BENCH / "results" / "peer_pyvisco.md"
QUICK_RESULTS = BENCH / "_work" / "peer_pyvisco_quick.md"
DEFAULT_VENV = Path.home() / ".cache" / "plgafit-bench" / "pyvisco-venv"
#: The source tree of the plgafit this script imported: the CLI subprocesses run the same one.
PLGAFIT_SRC = Path(plgafit.__file__).resolve().parents[1]

TRUTH = MaterialTruth()

#: pyvisco's side of the run: its tutorial workflow on one CSV, timed from inside the process.
DRIVER = '''\
"""pyvisco from raw measurement sets to a Prony series and shift factors (peer_pyvisco.py)."""
import json
import sys
import time

t_start = time.perf_counter()
import pyvisco as visco

t_imported = time.perf_counter()
with open(sys.argv[1]) as fh:
    job = json.load(fh)
out = job["outdir"]
data = visco.load.file(job["csv"])
df_raw, _, units = visco.load.user_raw(data, job["domain"], "E")
df_aT, _ = visco.master.get_aT(df_raw, job["RefT"])
df_master = visco.master.get_curve(df_raw, df_aT, job["RefT"])
df_WLF = visco.shift.fit_WLF(df_master.RefT, df_aT)
visco.shift.fit_poly(df_aT)  # the tutorials' polynomial shift functions: timed, not compared
df_master = visco.master.smooth(df_master, job["window"])
df_dis = visco.prony.discretize(df_master)
prony, _ = visco.prony.fit(df_dis, df_master)
visco.out.to_csv(prony["df_terms"], units, index_label="i", filepath=f"{out}/prony.csv")
visco.out.to_csv(df_aT, units, filepath=f"{out}/shift_factors.csv")
visco.out.to_csv(df_WLF, units, filepath=f"{out}/wlf.csv")
t_done = time.perf_counter()
summary = {"E_0": float(prony["E_0"]), "E_unit": units["E_0"], "residual": float(prony["err"]),
           "import_s": t_imported - t_start, "compute_s": t_done - t_imported}
with open(f"{out}/summary.json", "w") as fh:
    json.dump(summary, fh)
'''

_VERSIONS = ("import json, importlib.metadata as m; print(json.dumps({n: m.version(n) for n in "
             "('pyvisco', 'numpy', 'scipy', 'pandas')}))")

_PA = {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9}


@dataclass(frozen=True)
class DataFiles:
    """The plgafit files of one run and the pyvisco CSVs made from them."""

    folder: Path
    relaxation: Path
    ramps: tuple[Path, ...]
    sweeps: Path
    pyvisco_time: Path
    pyvisco_freq: Path
    rows: dict[str, int]


def protocol(quick: bool) -> Protocol:
    """The issue's protocol: 0.01 s (quick: 0.1 s) for 600 s at 40-65 °C, DMA at 25-65 °C."""
    return Protocol(relaxation_dt=0.1 if quick else 0.01, relaxation_tau_multiple=math.inf,
                    relaxation_max_duration=600.0, dma_T_end=65.0 + ZERO_CELSIUS)


def _pyvisco_csv(path: Path, header: str, units: str, blocks: list[np.ndarray]) -> None:
    """pyvisco's user CSV: names row, units row, data with an integer ``Set`` column last."""
    with path.open("w", encoding="utf-8", newline="\n") as fh:
        fh.write(f"{header}\n{units}\n")
        for k, block in enumerate(blocks):
            for row in block.tolist():
                fh.write(",".join(repr(x) for x in row) + f",{k}\n")


def _check_same(loaded: np.ndarray, generated: np.ndarray, rtol: float, what: str) -> None:
    if not np.allclose(loaded, generated, rtol=rtol, atol=0.0):
        raise RuntimeError(f"{what}: the file does not hold the generated numbers")


def make_data(folder: Path, quick: bool) -> DataFiles:
    """Write the plgafit files with ``plgafit.synth.write`` and the same numbers for pyvisco.

    pyvisco's CSVs hold what ``plgafit.io.load`` reads from the plgafit files, checked against
    the generator's arrays to the printed precision, in MPa and °C.
    """
    from plgafit.io import load

    data_dir, pv_dir = folder / "data", folder / "pyvisco_in"
    data_dir.mkdir()
    pv_dir.mkdir()
    p, noise = protocol(quick), NoiseModel()

    def run(kind: str, stream: int):
        return generate(kind, truth=TRUTH, protocol=p, noise=noise, seed=(DEFAULT_SEED, stream))

    rel = write(run("stress_relaxation", 0), data_dir / "stress_relaxation.txt", "trios_text")
    ramps = [write(run("dma_temperature_sweep", 10 + i), data_dir / f"dma_ramp_{i + 1}.txt",
                   "trios_lims") for i in range(3)]
    sweeps = write(run("dma_frequency_sweep", 20), data_dir / "dma_frequency_sweeps.txt",
                   "trios_lims")
    with warnings.catch_warnings():
        # the noise tail holds a few moduli below 0.01 Pa, which the loader reports
        warnings.simplefilter("ignore")
        m_rel, m_sw = load(rel.path), load(sweeps.path)
    blocks = []
    for got, made in zip(m_rel.relaxations, rel.steps, strict=True):
        _check_same(got.modulus, made.arrays["modulus"], rel.rtol, got.name)
        blocks.append(np.column_stack([got.time, got.modulus / 1e6,
                                       got.temperature - ZERO_CELSIUS]))
    _pyvisco_csv(pv_dir / "time.csv", "t,E_relax,T,Set", "s,MPa,C,-", blocks)
    blocks = []
    for got, made in zip(m_sw.sweeps, sweeps.steps, strict=True):
        _check_same(got.storage, made.arrays["storage"], sweeps.rtol, got.name)
        _check_same(got.loss, made.arrays["loss"], sweeps.rtol, got.name)
        blocks.append(np.column_stack([got.frequency, got.storage / 1e6, got.loss / 1e6,
                                       got.temperature - ZERO_CELSIUS]))
    _pyvisco_csv(pv_dir / "freq.csv", "f,E_stor,E_loss,T,Set", "Hz,MPa,MPa,C,-", blocks)
    rows = {"relaxation": m_rel.n_points, "sweeps": m_sw.n_points,
            "ramps": sum(sum(s.n_points for s in r.steps) for r in ramps)}
    return DataFiles(data_dir, rel.path, tuple(r.path for r in ramps), sweeps.path,
                     pv_dir / "time.csv", pv_dir / "freq.csv", rows)


# --------------------------------------------------------------------------------------------
# pyvisco in its own environment


def ensure_pyvisco(venv: Path, base_python: str) -> Path:
    """The interpreter of a virtual environment holding pyvisco; created on first use."""
    py = venv / "bin" / "python"
    if py.exists() and subprocess.run([py, "-c", "import pyvisco"],
                                      capture_output=True).returncode == 0:
        log.info("pyvisco: reusing %s", venv)
        return py
    log.info("pyvisco: creating %s and installing pyvisco (once)", venv)
    venv.parent.mkdir(parents=True, exist_ok=True)
    for cmd in ([base_python, "-m", "venv", str(venv)],
                [str(py), "-m", "pip", "install", "--quiet", "pyvisco"]):
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(f"{shlex.join(cmd)} failed:\n{done.stderr[-2000:]}")
    return py


@dataclass(frozen=True)
class PyviscoRun:
    """One pyvisco workflow: where it ran, at which RefT, and the files it left."""

    domain: str
    RefT: float
    outdir: Path
    job: Path


def pyvisco_job(folder: Path, domain: str, csv: Path, temperatures_C: list[float]) -> PyviscoRun:
    """A job file for :data:`DRIVER`; RefT is the middle set, as pyvisco needs a set's T."""
    RefT = float(round(sorted(temperatures_C)[(len(temperatures_C) - 1) // 2]))
    outdir = folder / f"pyvisco_{domain}"
    outdir.mkdir()
    job = folder / f"pyvisco_{domain}.json"
    job.write_text(json.dumps({"csv": str(csv), "domain": domain, "RefT": RefT,
                               "window": 5 if domain == "freq" else 1, "outdir": str(outdir)}))
    return PyviscoRun(domain, RefT, outdir, job)


def run_process(cmd: list[str], env: dict[str, str], stdout: Path) -> float:
    """Run ``cmd`` to completion, its stdout to a file; return its wall time, s."""
    with stdout.open("wb") as fh:
        t0 = time.perf_counter()
        done = subprocess.run(cmd, env=env, stdout=fh, stderr=subprocess.PIPE)
        dt = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"{shlex.join(cmd)} exited {done.returncode}:\n"
                           f"{done.stderr.decode(errors='replace')[-2000:]}")
    return dt


def pyvisco_task(cmd: list[str], env: dict[str, str], run: PyviscoRun,
                 summaries: list[dict]) -> Callable[[], float]:
    """A timing task running :data:`DRIVER` once; each run's own summary is kept."""
    def task() -> float:
        dt = run_process(cmd, env, run.outdir.with_suffix(".stdout"))
        summaries.append(json.loads((run.outdir / "summary.json").read_text()))
        return dt

    return task


def _units_csv(path: Path):
    """A CSV written by pyvisco's ``out.to_csv``: names and units rows."""
    import pandas as pd

    df = pd.read_csv(path, header=[0, 1])
    units = dict(df.columns.tolist())
    df.columns = df.columns.droplevel(1)
    return df, units


def read_pyvisco(run: PyviscoRun) -> dict:
    """pyvisco's outputs in SI: E_0, Prony terms, shift factors by T (K), WLF constants."""
    summary = json.loads((run.outdir / "summary.json").read_text())
    terms, u = _units_csv(run.outdir / "prony.csv")
    scale = _PA[u["E_i"]]
    aT, _ = _units_csv(run.outdir / "shift_factors.csv")
    wlf, _ = _units_csv(run.outdir / "wlf.csv")
    return {
        "E_0": summary["E_0"] * _PA[summary["E_unit"]],
        "tau": terms["tau_i"].to_numpy(float), "E": terms["E_i"].to_numpy(float) * scale,
        "T": aT["T"].to_numpy(float) + ZERO_CELSIUS, "log_aT": aT["log_aT"].to_numpy(float),
        "C1": float(wlf["C1"].iloc[0]), "C2": float(wlf["C2"].iloc[0]), "RefT": run.RefT,
        "residual": summary["residual"],
    }


# --------------------------------------------------------------------------------------------
# What pyvisco's outputs say of Eq. 13


def prony_reading(E_0: float, tau: np.ndarray, E: np.ndarray) -> dict:
    """E_r, E_s and the two relaxation times at RefT read from a Prony series.

    E(t) = E_inf + Σ E_i exp(−t/τ_i), E_inf = E_0 − Σ E_i. The plateau t_p is the minimum of
    −d ln E/d ln t = Σ E_i (t/τ_i) exp(−t/τ_i) / E(t) strictly between the fastest and the
    slowest term with E_i > 0 (50 points per decade); the terms faster and slower than t_p
    are the SLS arm and the flow mechanism. Fewer than two non-zero terms give None for
    each, with the reason.
    """
    keep = E > 0
    tau, E = tau[keep], E[keep]
    order = np.argsort(tau)
    tau, E = tau[order], E[order]
    E_inf = max(E_0 - float(E.sum()), 0.0)
    out = {"E_0": E_0, "E_inf": E_inf, "n_terms": int(E.size), "t_p": None, "E_r": None,
           "E_s": None, "tau_s": None, "tau_m": None}
    if E.size < 2:
        out["reason"] = f"{E.size} non-zero Prony term(s): no plateau between two mechanisms"
        return out
    n = max(3, round(50 * math.log10(tau[-1] / tau[0])))
    t = np.geomspace(tau[0], tau[-1], n)[1:-1]
    x = np.exp(-t[:, None] / tau[None, :]) * E
    P = E_inf + x.sum(axis=1)
    slope = (x * (t[:, None] / tau[None, :])).sum(axis=1) / P
    i = int(np.argmin(slope))
    t_p = float(t[i])
    fast = tau < t_p
    slow = ~fast
    out.update(t_p=t_p, E_r=float(P[i]), E_s=E_0 - float(P[i]),
               tau_s=float(np.sum(E[fast] * tau[fast]) / np.sum(E[fast])),
               tau_m=float(np.sum(E[slow] * tau[slow]) / np.sum(E[slow])))
    return out


def pyvisco_log_aT(out: dict, T: float) -> tuple[float, str]:
    """log10 a_T at T (K): the set's shift factor, else pyvisco's WLF function (flagged)."""
    near = np.flatnonzero(np.abs(out["T"] - T) < 0.5)
    if near.size:
        return float(out["log_aT"][near[0]]), ""
    d = T - (out["RefT"] + ZERO_CELSIUS)
    return -out["C1"] * d / (out["C2"] + d), " (WLF)"


def pyvisco_Q(out: dict) -> float:
    """Activation energy, J/mol, of ln a_T = (Q/R)(1/T − 1/T_ref) by least squares."""
    slope, _ = np.polyfit(1.0 / out["T"], math.log(10.0) * out["log_aT"], 1)
    return float(R * slope)


def wlf_Q(out: dict) -> float:
    """The activation energy pyvisco's WLF fit implies at RefT: R ln10 C1 T_ref² / C2."""
    T_ref = out["RefT"] + ZERO_CELSIUS
    return R * math.log(10.0) * out["C1"] * T_ref**2 / out["C2"]


# --------------------------------------------------------------------------------------------
# plgafit


def plgafit_api(files: DataFiles) -> dict[str, float]:
    """The Python API chain the card is built from: load, fit each kind, Arrhenius of τ_s."""
    from plgafit.fitting.arrhenius import fit_arrhenius
    from plgafit.fitting.dma import fit_temperature_sweeps, loss_peaks
    from plgafit.fitting.relaxation import fit_relaxation
    from plgafit.io import load

    rel = fit_relaxation(load(files.relaxation))
    dma = fit_temperature_sweeps([load(f) for f in files.ramps])
    peaks = [p for p in loss_peaks(load(files.sweeps)) if p["in_range"]]
    tau_s = fit_arrhenius([p["T_measured"] for p in peaks], [p["tau_s"] for p in peaks],
                          name="tau_s")
    return {"Q_m": rel.values["Q"], "Q_s": tau_s.values["Q"], "E_r": rel.values["E_m"],
            "E_s": dma.values["E0"] - rel.values["E_m"]}


def plgafit_card(files: DataFiles) -> dict:
    """``plgafit.characterize`` on the data folder: the card."""
    return plgafit.characterize([files.folder])[0]


def headline(viscoelastic: dict) -> dict[str, float]:
    """E_s, E_r, Q_s and Q_m of a card's ``viscoelastic`` section."""
    v = viscoelastic
    return {"E_s": v["E_s"]["value"], "E_r": v["E_r"]["value"],
            "Q_s": v["tau_s"]["Q"]["value"], "Q_m": v["tau_m"]["Q"]["value"]}


def card_tau(group: dict, T: float) -> tuple[float, float]:
    """τ(T) of a card's Arrhenius group and the stated stderr of ln τ(T)."""
    from plgafit.pipeline.sections import card_arrhenius

    x = (1.0 / T - 1.0 / group["T_ref"]["value"]) / R
    s_ln, s_Q = group["ln_at_T_ref_stderr"], group["Q"]["stderr"]
    rho = group["correlation"] or 0.0
    var = s_ln**2 + (x * s_Q) ** 2 + 2.0 * x * rho * s_ln * s_Q
    return card_arrhenius(group, T), math.sqrt(max(var, 0.0))


# --------------------------------------------------------------------------------------------
# Timing


def in_process(fn: Callable[[DataFiles], object], files: DataFiles) -> Callable[[], None]:
    """A timing task calling ``fn(files)`` here; :func:`timed_rounds` times it."""
    def task() -> None:
        fn(files)

    return task


def timed_rounds(tasks: dict[str, Callable[[], float | None]],
                 repeat: int) -> dict[str, list[float]]:
    """Wall times of each task over ``repeat`` rounds, the tasks interleaved in each round.

    A task returns its own wall time (a subprocess) or None (timed here, in-process).
    """
    samples: dict[str, list[float]] = {name: [] for name in tasks}
    for r in range(repeat):
        for name, fn in tasks.items():
            log.info("round %d/%d: %s", r + 1, repeat, name)
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                dt = fn()
            samples[name].append(time.perf_counter() - t0 if dt is None else dt)
    return samples


# --------------------------------------------------------------------------------------------
# Report


def _g(x: float | None, digits: int = 4) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def _pct(est: float | None, true: float) -> str:
    return "n/a" if est is None else f"{100.0 * (est / true - 1.0):+.3g} %"


def _within(err: float, se: float | None) -> tuple[str, bool]:
    """Whether |err| ≤ 2 se, as a table cell and a flag."""
    if se is None or not se > 0:
        return "no stderr", False
    ok = abs(err) <= 2.0 * se
    return f"{'yes' if ok else '**no**'} ({abs(err) / se:.2g} stderr)", ok


def _loads(loads: tuple[float, ...]) -> str:
    return "/".join(f"{x:.2f}" for x in loads)


def machine(pv_versions: dict[str, str], load_start: tuple[float, ...]) -> list[str]:
    """The machine and library lines of the report."""
    import lmfit
    import pandas as pd
    import scipy

    uname = subprocess.run(["uname", "-a"], capture_output=True, text=True).stdout.strip()
    return [
        f"- date: {datetime.datetime.now(datetime.UTC).replace(microsecond=0).isoformat()}",
        f"- machine: `{uname}`; {os.cpu_count()} CPUs; load average (1, 5, 15 min) "
        f"{_loads(load_start)} at the start, {_loads(os.getloadavg())} at the end (other work "
        "on the machine when it exceeds what the benchmark itself puts there, about 1)",
        f"- plgafit {plgafit.__version__} (from `{PLGAFIT_SRC}`): Python "
        f"{platform.python_version()}, numpy {np.__version__}, pandas {pd.__version__}, scipy "
        f"{scipy.__version__}, lmfit {lmfit.__version__}",
        f"- pyvisco {pv_versions['pyvisco']} in its own venv: numpy {pv_versions['numpy']}, "
        f"pandas {pv_versions['pandas']}, scipy {pv_versions['scipy']}",
    ]


def report(ctx: dict) -> str:
    """The Markdown section, from what :func:`main` measured (``ctx``)."""
    card, pv, files = ctx["card"], ctx["pyvisco"], ctx["files"]
    times = {name: min(x) for name, x in ctx["samples"].items()}
    v = card["viscoelastic"]
    reading = {d: prony_reading(o["E_0"], o["tau"], o["E"]) for d, o in pv.items()}
    Q_pv = {d: pyvisco_Q(o) for d, o in pv.items()}
    names = {"time": "pyvisco, relaxation", "freq": "pyvisco, sweeps"}
    coverage: list[tuple[str, bool]] = []
    L = ["## plgafit against pyvisco (peer benchmark)", "",
         f"Command: `{ctx['command']}`", "", *ctx["machine"], "",
         "### Data (the same numbers for both tools)", "",
         f"- `plgafit.synth`, Table 1 truth, default noise, seed {DEFAULT_SEED}: stress "
         f"relaxation at 40-65 °C every {ctx['protocol'].relaxation_dt:g} s for 600 s "
         f"({files.rows['relaxation']} rows, TRIOS text); frequency sweeps 0.001-99 Hz at "
         f"25-65 °C ({files.rows['sweeps']} rows, TRIOS LIMS); three 1 Hz temperature ramps "
         f"25-65 °C ({files.rows['ramps']} rows, plgafit only: pyvisco has no use for them).",
         "- pyvisco: the same relaxation and sweep numbers (read back from the plgafit files, "
         "checked against the generator to the printed precision) in its `user_raw` CSV "
         "layout, MPa and °C, one `Set` per temperature; RefT "
         f"{pv['time']['RefT']:g} °C (relaxation) and {pv['freq']['RefT']:g} °C (sweeps), the "
         "middle sets.", ""]
    # ---- times
    ratio_all = (times["pyvisco time"] + times["pyvisco freq"]) / times["cli card"]
    cmd = ctx["commands"]
    L += [f"### Wall time, best of {ctx['repeat']} (same run, interleaved)", "",
          "| work | plgafit | plgafit [s] | pyvisco | pyvisco [s] | pyvisco / plgafit |",
          "|---|---|---|---|---|---|"]

    def row(work, pg_label, pg, pv_label, pv_t):
        L.append(f"| {work} | {pg_label} | {pg:.3f} | {pv_label} | {pv_t:.3f} | "
                 f"{pv_t / pg:.1f}x |")

    row("relaxation, whole process", f"`{cmd['cli fit-relaxation']}`",
        times["cli fit-relaxation"], "driver, time domain (import + workflow)",
        times["pyvisco time"])
    row("DMA, whole process", f"`{cmd['cli fit-dma']}` (ramps + sweeps)", times["cli fit-dma"],
        "driver, frequency domain (import + workflow)", times["pyvisco freq"])
    row("everything, whole process", f"`{cmd['cli card']}`", times["cli card"],
        "both drivers", times["pyvisco time"] + times["pyvisco freq"])
    pv_compute = ctx["pv_compute"]
    row("compute only (files in, results out, no imports)",
        "API chain: `load` + `fit_relaxation` + `fit_temperature_sweeps` + `loss_peaks` + "
        "`fit_arrhenius`", times["api"], "both workflows after `import pyvisco`",
        pv_compute["time"] + pv_compute["freq"])
    every = "; ".join(f"{name}: " + ", ".join(f"{x:.2f}" for x in xs)
                      for name, xs in ctx["samples"].items())
    L += ["", f"`plgafit.characterize([folder])` in-process: {times['characterize']:.3f} s. "
          f"pyvisco's own import: {ctx['pv_import']:.2f} s per process; its compute: "
          f"{pv_compute['time']:.2f} s (relaxation), {pv_compute['freq']:.2f} s (sweeps). "
          "`$DATA` is the folder of plgafit files, `$OUT` a scratch folder; each plgafit "
          f"command is run as `{sys.executable} -m plgafit ...` with `PYTHONPATH={PLGAFIT_SRC}`.",
          "", f"Every round [s]: {every}.", ""]
    # ---- parameters
    L += ["### Parameters against the truth", "",
          "plgafit: the card (`plgafit card`, identical to `characterize`) with its stated stderr "
          "(coverage-scaled: ± 2 stderr is a 95.4 % interval). pyvisco states no uncertainties.",
          "",
          "| parameter | truth | plgafit ± stderr | plgafit error | truth within 2 stderr | "
          f"{names['freq']} | error | {names['time']} | error |",
          "|---|---|---|---|---|---|---|---|---|"]
    params = [("E_s", "GPa", 1e9, TRUTH.E_s, v["E_s"], "E_s"),
              ("E_r", "MPa", 1e6, TRUTH.E_r, v["E_r"], "E_r"),
              ("Q_s", "kJ/mol", 1e3, TRUTH.Q_s, v["tau_s"]["Q"], "Q"),
              ("Q_m", "kJ/mol", 1e3, TRUTH.Q_m, v["tau_m"]["Q"], "Q")]
    for name, unit, k, true, q, key in params:
        est, se = q["value"], q["stderr"]
        mark, ok = _within(est - true, se)
        coverage.append((name, ok))
        cells = []
        for d in ("freq", "time"):
            x = Q_pv[d] if key == "Q" else reading[d][key]
            cells += [f"{_g(None if x is None else x / k)} {unit}", _pct(x, true)]
        L.append(f"| {name} | {true / k:g} {unit} | {est / k:.4g} ± {_g(se / k, 2)} {unit} | "
                 f"{_pct(est, true)} | {mark} | " + " | ".join(cells) + " |")
    L += [f"n/a for {names[d]}: {reading[d]['reason']}." for d in reading
          if "reason" in reading[d]]
    L.append("")
    # ---- relaxation times
    for key, temps, law in (("tau_m", ctx["protocol"].relaxation_temperatures, TRUTH.tau_m),
                            ("tau_s", ctx["protocol"].sweep_temperatures, TRUTH.tau_s)):
        lo, hi = v[key]["T_range"]
        L += [f"### {key}(T) at the test temperatures", "",
              f"plgafit: the card's law (fitted {lo - ZERO_CELSIUS:.1f}-{hi - ZERO_CELSIUS:.1f} "
              "°C; outside it, extrapolated) with the stated stderr of ln τ; pyvisco: τ(RefT) "
              "of its Prony series times its a_T.", "",
              f"| T [°C] | truth [s] | plgafit [s] | error | truth within 2 stderr | "
              f"{names['freq']} [s] | error | {names['time']} [s] | error |",
              "|---|---|---|---|---|---|---|---|---|"]
        for T in temps:
            true = float(law(T))
            est, s_ln = card_tau(v[key], T)
            mark, ok = _within(math.log(est / true), s_ln)
            coverage.append((f"{key}({T - ZERO_CELSIUS:g} °C)", ok))
            note = "" if lo - 0.5 <= T <= hi + 0.5 else " (extrapolated)"
            cells = []
            for d in ("freq", "time"):
                ref = reading[d][key]
                if ref is None:
                    cells += ["n/a", "n/a"]
                    continue
                log_aT, how = pyvisco_log_aT(pv[d], T)
                x = ref * 10.0**log_aT
                cells += [f"{_g(x)}{how}", _pct(x, true)]
            L.append(f"| {T - ZERO_CELSIUS:g} | {true:.4g} | {est:.4g}{note} | {_pct(est, true)} "
                     f"| {mark} | " + " | ".join(cells) + " |")
        L += ["", f"plgafit's flags on the law: {', '.join(v[key].get('flags', [])) or 'none'}."]
        if key == "tau_s":
            left = card["fits"].get("skipped", {}).get("tau_s temperatures", [])
            L.append(f"Loss peaks plgafit left out of the law: {'; '.join(left) or 'none'}.")
        L.append("")
    # ---- pyvisco outputs
    L += ["### What pyvisco returned", "",
          "| run | RefT [°C] | log10 a_T by set T [°C] | WLF C1, C2 [°C] | Q of WLF at RefT | "
          "E_0 | non-zero terms (of all) | plateau t_p | E_inf | fit residual |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for d in ("freq", "time"):
        o, r = pv[d], reading[d]
        shifts = ", ".join(f"{T - ZERO_CELSIUS:g}: {a:+.3f}" for T, a in zip(o["T"], o["log_aT"],
                                                                             strict=True))
        L.append(f"| {names[d]} | {o['RefT']:g} | {shifts} | {o['C1']:.4g}, {o['C2']:.4g} | "
                 f"{wlf_Q(o) / 1e3:.4g} kJ/mol | {o['E_0'] / 1e6:.5g} MPa | "
                 f"{r['n_terms']} ({o['tau'].size}) | {_g(r['t_p'], 3)} s | "
                 f"{r['E_inf'] / 1e6:.3g} MPa | {o['residual']:.3g} |")
    L += ["", "### How each pyvisco number was derived", "",
          "- Its Prony series at RefT, E(t) = E_inf + Σ E_i exp(−t/τ_i) with E_i = E_0 α_i and "
          "E_inf = E_0 (1 − Σ α_i) (`prony.csv`, E_0 from the run), is read at its plateau: "
          "t_p is the minimum of −d ln E/d ln t strictly between its fastest and slowest "
          "non-zero term.",
          "- E_r = E(t_p), the partially relaxed plateau; E_s = E_0 − E_r, with E_0 pyvisco's "
          "instantaneous modulus (in the frequency domain E′ at the highest master frequency, in "
          "the time domain E at the shortest master time, the first sample of the set it "
          "shifted furthest to short times).",
          "- τ_s(RefT), τ_m(RefT): Σ E_i τ_i / Σ E_i over the terms faster (slower) than t_p, "
          "the mean relaxation time of each group (exact for one exponential); τ(T) = "
          "τ(RefT)·a_T(T) with pyvisco's shift factor of the set at T, or its WLF function "
          "where it has no set (marked WLF).",
          "- Q: least squares of ln a_T = (Q/R)(1/T − 1/T_ref) over its sets (T in K). pyvisco "
          "moves every relaxation time with one a_T (thermorheological simplicity), so each "
          "run gives one Q, shown against both Q_s and Q_m; it cannot give the two apart.",
          "- n/a: where a run's Prony series has fewer than two non-zero terms (no plateau "
          "between two mechanisms; the reason is printed under the table). pyvisco states no "
          "uncertainty, so no coverage can be judged for it.",
          ""]
    # ---- targets
    missed = [n for n, ok in coverage if not ok]
    cov = ("met" if not missed else "missed") + f": {len(coverage) - len(missed)} of " \
        f"{len(coverage)} within 2 stderr" + (f"; outside: {', '.join(missed)}" if missed else "")
    speed = "met" if ratio_all >= 30 else "missed"
    L += ["### Targets", "",
          f"- plgafit recovers every parameter within its stated uncertainty: **{cov}**.",
          f"- plgafit ≥ 30x faster than pyvisco as a whole process (`plgafit card` against both "
          f"pyvisco processes): **{speed}**, {ratio_all:.1f}x. Per domain: relaxation "
          f"{times['pyvisco time'] / times['cli fit-relaxation']:.1f}x, DMA "
          f"{times['pyvisco freq'] / times['cli fit-dma']:.1f}x; compute only "
          f"{(pv_compute['time'] + pv_compute['freq']) / times['api']:.1f}x. Of `plgafit card`'s "
          f"{times['cli card']:.2f} s, {times['cli card'] - times['characterize']:.2f} s is the "
          "interpreter, its imports and the card's output (the process less the in-process "
          "`characterize`); pyvisco's sweeps take "
          f"{times['pyvisco freq']:.2f} s, of which its compute is {pv_compute['freq']:.2f} s. "
          "The ratio is set by pyvisco's time-domain Prony fit (L-BFGS-B with a numerical "
          "gradient over every relaxation sample) against plgafit's fixed start-up cost.", ""]
    if ctx["quick"]:
        L += ["This is a `--quick` run (0.1 s relaxation sampling): a smoke test of the "
              "script, not the benchmark's result.", ""]
    L += ["E_s, E_r, Q_s and Q_m of the in-process card equal those of " + ", ".join(
        f"the {what}: {'yes' if ok else '**no**'}" for what, ok in ctx["same"].items()) + ".", ""]
    return "\n".join(L)


# --------------------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    """Generate, time, compare, print and write the report; the exit code is 0 on completion."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="0.1 s relaxation sampling and 2 repeats: a CI smoke run (< 60 s)")
    ap.add_argument("--repeat", type=int, default=None,
                    help="timing rounds (default 3, --quick 2)")
    ap.add_argument("--venv", type=Path, default=DEFAULT_VENV,
                    help=f"pyvisco's virtual environment (default {DEFAULT_VENV})")
    ap.add_argument("--base-python", default=shutil.which("python3") or sys.executable,
                    help="interpreter that creates the venv (default python3 on PATH)")
    ap.add_argument("--output", type=Path, default=None,
                    help=f"report file (default {RESULTS.relative_to(BENCH.parent)}, with --quick "
                    f"{QUICK_RESULTS.relative_to(BENCH.parent)})")
    args = ap.parse_args(argv)
    load_start = os.getloadavg()
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    log.setLevel(logging.INFO)
    repeat = args.repeat or (2 if args.quick else 3)
    output = args.output or (QUICK_RESULTS if args.quick else RESULTS)
    pv_python = ensure_pyvisco(args.venv, args.base_python)
    pv_versions = json.loads(subprocess.run([pv_python, "-c", _VERSIONS], capture_output=True,
                                            text=True, check=True).stdout)
    pv_env = dict(os.environ, MPLBACKEND="Agg")
    pv_env.pop("PYTHONPATH", None)
    with tempfile.TemporaryDirectory(prefix="peer_pyvisco_") as tmp:
        folder = Path(tmp)
        # plgafit's processes keep their bytecode in the scratch folder (an installed plgafit
        # has it too; pyvisco's venv has it from pip), never in the source tree
        env = dict(os.environ, PYTHONPATH=str(PLGAFIT_SRC),
                   PYTHONPYCACHEPREFIX=str(folder / "pycache"))
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        log.info("writing the data into %s", folder)
        files = make_data(folder, args.quick)
        driver = folder / "pyvisco_driver.py"
        driver.write_text(DRIVER)
        p = protocol(args.quick)
        runs = {
            "time": pyvisco_job(folder, "time", files.pyvisco_time,
                                [T - ZERO_CELSIUS for T in p.relaxation_temperatures]),
            "freq": pyvisco_job(folder, "freq", files.pyvisco_freq,
                                [T - ZERO_CELSIUS for T in p.sweep_temperatures]),
        }
        cli_dir = folder / "cli"
        cli_dir.mkdir()
        plg = [sys.executable, "-m", "plgafit"]
        cli = {
            "cli fit-relaxation": [*plg, "fit-relaxation", str(files.relaxation), "--json"],
            "cli fit-dma": [*plg, "fit-dma", *map(str, files.ramps), str(files.sweeps), "--json"],
            "cli card": [*plg, "card", str(files.folder), "-o", str(cli_dir / "card.json")],
        }
        shown = {k: shlex.join(["plgafit", *c[3:]]).replace(str(files.folder), "$DATA")
                 .replace(str(cli_dir), "$OUT") for k, c in cli.items()}
        tasks: dict[str, Callable[[], float | None]] = {
            "api": in_process(plgafit_api, files),
            "characterize": in_process(plgafit_card, files),
        }
        for name, cmd in cli.items():
            out = cli_dir / f"{name.split()[-1]}.stdout"
            tasks[name] = lambda cmd=cmd, out=out: run_process(cmd, env, out)
        summaries: dict[str, list[dict]] = {d: [] for d in runs}
        for d, r in runs.items():
            tasks[f"pyvisco {d}"] = pyvisco_task(
                [str(pv_python), str(driver), str(r.job)], pv_env, r, summaries[d])
        samples = timed_rounds(tasks, repeat)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            card = plgafit_card(files)
            api = plgafit_api(files)
        for w in sorted({str(w.message) for w in caught}):
            log.info("plgafit: %s", w)
        cli_card = json.loads((cli_dir / "card.json").read_text())["viscoelastic"]
        pv = {d: read_pyvisco(r) for d, r in runs.items()}
    ours = headline(card["viscoelastic"])
    same = {"CLI card": headline(cli_card) == ours,
            "API chain": all(math.isclose(api[k], x, rel_tol=1e-12) for k, x in ours.items())}
    command = shlex.join(["python", "benchmarks/peer_pyvisco.py", *(argv or sys.argv[1:])])
    text = report({
        "card": card, "pyvisco": pv, "samples": samples, "files": files, "repeat": repeat,
        "protocol": p, "quick": args.quick, "same": same, "commands": shown,
        "command": f"PYTHONPATH=src {command}", "machine": machine(pv_versions, load_start),
        "pv_import": min(s["import_s"] for ss in summaries.values() for s in ss),
        "pv_compute": {d: min(s["compute_s"] for s in ss) for d, ss in summaries.items()},
    })
    print(text)
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text(text + "\n", encoding="utf-8")
    log.info("wrote %s", output)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
