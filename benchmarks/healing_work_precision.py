"""Work against precision of the healing levels, and the convergence study of ``nonlinear``.

For three pores (the paper's Fig. 5a pore, a0/b0 = 5/14 and H0/b0 = 25/7; a pore as wide as it
is deep, a0/b0 = 1 and H0/b0 = 3; and a shallow one, a0/b0 = 20 and H0/b0 = 40), all inside
the paper's free-slip wall at S0 = 10 a0, it times every level and resolution and measures
the error of the 15/50/85 % healing times against the most refined ``nonlinear`` run:

- ``nonlinear`` at a ladder of (n, rtol), the node density and the time-step tolerance;
- ``linear``, the small-slope theory with the same wall and depth datum (the initial free
  surface; one full curve);
- ``table``, the shipped master curves (where they cover the pore), timed per lookup on a
  vectorised batch of 10^5.

It also measures the convergence orders in space (n at a tight rtol) and in time (rtol at
fixed n) on the Fig. 5a pore, and the paper's cases: τ85 of the Fig. 5a and Fig. 9 pores with
their converged errors, t85 against temperature for the wet film (γ/μ0 = 7.9e21 m/s, μ the
shear viscosity, Q = 193 kJ/mol) and the dry film from the card of data/plga-dry (μ of Eq. 13).

Writes benchmarks/results/healing_work_precision.{txt,json,png}. About 15 min on 2 cores.
Usage: python benchmarks/healing_work_precision.py [--reuse | --retable | --quick] [--markdown]
(--reuse: re-plot the json; --retable: re-measure only the table level, after a new table)
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import time
from pathlib import Path

import numpy as np

from plgafit.atomic import write_bytes_atomic, write_text_atomic
from plgafit.healing.levels import bounded, film
from plgafit.healing.levels import master_curves as table
from plgafit.healing.levels import small_slope as linear

log = logging.getLogger("healing_work_precision")
HERE = Path(__file__).resolve().parent
OUT = HERE / "results" / "healing_work_precision"
GEOMETRIES = {"fig5a": (5.0 / 14.0, 25.0 / 7.0), "unit": (1.0, 3.0), "shallow": (20.0, 40.0)}
FRACTIONS = (0.15, 0.5, 0.85)
LADDER = [(8, 3e-3), (12, 2e-3), (12, 1e-3), (16, 1e-3), (16, 3e-4), (24, 1e-4),
          (24, 3e-5)]
REFERENCE = (32, 1e-5)
SPACE = [(8, 1e-5), (10, 1e-5), (12, 1e-5), (16, 1e-5)]  # against REFERENCE: order in n
TIME = [(24, 1e-3), (24, 3e-4), (24, 1e-4), (24, 1e-5)]  # against (24, 3e-6): order in rtol


def _run(aspect: float, thickness: float, n: int, rtol: float) -> dict:
    t0 = time.perf_counter()
    res = film.simulate(aspect, 1.0, thickness, fractions=FRACTIONS,
                        resolution=film.Resolution(n=n, rtol=rtol))
    wall = time.perf_counter() - t0
    v13 = (2.0 / 3.0 * math.pi * aspect**2) ** (1.0 / 3.0)
    return {"n": n, "rtol": rtol, "seconds": wall, "tau": (res.events / v13).tolist(),
            "steps": res.steps, "stages": res.stages, "nodes": res.max_nodes,
            "volume_drift": res.volume_drift}


def _linear(aspect: float, thickness: float) -> dict:
    H = thickness * 1.0 / aspect                     # H0/a0
    v13 = (2.0 / 3.0 * math.pi * aspect**2) ** (1.0 / 3.0)
    times = bounded.healing_times_bounded(list(FRACTIONS), H, 10.0, datum="initial")
    tau_curve = np.linspace(1e-3, times[-1], 200)
    reps = 20
    bounded.depth_ratio_bounded(tau_curve, H, 10.0, datum="initial")
    linear.depth_ratio(tau_curve, H)                  # build the cached engines first
    t0 = time.perf_counter()
    for _ in range(reps):
        bounded.depth_ratio_bounded(tau_curve, H, 10.0, datum="initial")
    wall = (time.perf_counter() - t0) / reps
    t0 = time.perf_counter()
    for _ in range(reps):
        linear.depth_ratio(tau_curve, H)
    free = (time.perf_counter() - t0) / reps
    return {"seconds_per_curve": wall, "seconds_per_curve_unbounded": free,
            "tau": (times * aspect / v13).tolist()}


def _table(aspect: float, thickness: float) -> dict | None:
    mc = table.load()
    if not bool(mc.covers(aspect, thickness, 0.85)):
        return None
    return {"tau": mc.tau_at(aspect, thickness, np.array(FRACTIONS)).tolist()}


def _table_speed() -> float:
    mc = table.load()
    rng = np.random.default_rng(1)
    m = 100_000
    a = np.exp(rng.uniform(np.log(0.5), np.log(10.0), m))
    h = np.exp(rng.uniform(np.log(1.5), np.log(20.0), m))
    f = rng.uniform(0.1, 0.95, m)
    mc.tau_at(a[:10], h[:10], f[:10])
    t0 = time.perf_counter()
    mc.tau_at(a, h, f)
    return m / (time.perf_counter() - t0)


def _paper_cases(ref: dict) -> dict:
    """t85 against T: wet film (Fig. 5a) and dry film from the example card (Fig. 9)."""
    from plgafit import pipeline
    from plgafit.healing import FlowLaw, PoreGeometry, TemperatureHistory, heal

    temps = np.arange(37.0, 65.0 + 1e-9, 4.0)
    wet = FlowLaw.from_rate_prefactor(7.9e21, 193e3)
    # Fig. 5a gives ratios only: a0 = 5 µm, b0 = 14 µm, H0 = 50 µm is the stated choice
    g5 = PoreGeometry(5e-6, 14e-6, 50e-6)
    g9 = PoreGeometry.from_volume(91.6e-18, 2.5 / 7.0, 7.0e-6 * 25.0 / 7.0)
    card, _ = pipeline.characterize([HERE.parent / "data" / "plga-dry"])
    dry = FlowLaw.from_card(card)
    out = {"fig5a_geometry_m": [g5.a0, g5.b0, g5.H0], "fig9_geometry_m": [g9.a0, g9.b0, g9.H0],
           "temperatures_C": temps.tolist(), "wet_t85_s": [], "dry_t85_s": []}
    for T in temps:
        h = TemperatureHistory.isothermal(T + 273.15)
        out["wet_t85_s"].append(heal(g5, wet, h, level="nonlinear", rtol=1e-3).t_s[0])
        out["dry_t85_s"].append(heal(g9, dry, h, level="nonlinear", rtol=1e-3).t_s[0])
    out["tau85_reference"] = ref["fig5a"]["tau"][-1]
    return out


def _order(errors, steps) -> list[float]:
    e, s = np.abs(np.asarray(errors)), np.asarray(steps, dtype=float)
    return (np.log(e[:-1] / e[1:]) / np.log(s[1:] / s[:-1])).tolist()


#: The quick run (CI smoke): the Fig. 5a pore, two rungs, against a coarser reference.
QUICK_LADDER = [(8, 3e-3), (12, 1e-3)]
QUICK_REFERENCE = (16, 3e-4)


def measure(quick: bool = False) -> dict:
    data: dict = {"geometries": {}, "fractions": FRACTIONS, "quick": quick,
                  "reference": QUICK_REFERENCE if quick else REFERENCE}
    geometries = {"fig5a": GEOMETRIES["fig5a"]} if quick else GEOMETRIES
    for name, (aspect, thickness) in geometries.items():
        log.info("%s: reference n=%d rtol=%g", name, *data["reference"])
        ref = _run(aspect, thickness, *data["reference"])
        runs = []
        for n, rtol in QUICK_LADDER if quick else LADDER:
            runs.append(_run(aspect, thickness, n, rtol))
            log.info("%s n=%d rtol=%g: %.1f s", name, n, rtol, runs[-1]["seconds"])
        data["geometries"][name] = {"aspect": aspect, "thickness": thickness,
                                    "reference": ref, "nonlinear": runs,
                                    "linear": _linear(aspect, thickness),
                                    "table": _table(aspect, thickness)}
    data["table_lookups_per_s"] = _table_speed()
    if quick:
        return data
    a, h = GEOMETRIES["fig5a"]
    ref = data["geometries"]["fig5a"]["reference"]["tau"][-1]
    space = [_run(a, h, n, rt) for n, rt in SPACE]
    fine_t = _run(a, h, 24, 3e-6)
    tim = [_run(a, h, n, rt) for n, rt in TIME]
    data["space"] = {"n": [r["n"] for r in space],
                     "error": [r["tau"][-1] / ref - 1 for r in space]}
    data["space"]["order"] = _order(data["space"]["error"], data["space"]["n"])
    data["time"] = {"rtol": [r["rtol"] for r in tim],
                    "error": [r["tau"][-1] / fine_t["tau"][-1] - 1 for r in tim],
                    "steps": [r["steps"] for r in tim]}
    data["time"]["order_in_steps"] = _order(data["time"]["error"], data["time"]["steps"])
    data["paper"] = _paper_cases({k: v["reference"] for k, v in data["geometries"].items()})
    return data


def report(data: dict) -> str:
    lines = ["Healing work-precision (benchmarks/healing_work_precision.py)",
             f"errors: relative, of tau at fractions {data['fractions']} against the "
             f"nonlinear run at n={data['reference'][0]}, rtol={data['reference'][1]:g}; "
             "wall S0 = 10 a0" + (" (quick run)" if data.get("quick") else ""), ""]
    for name, g in data["geometries"].items():
        ref = np.array(g["reference"]["tau"])
        lines.append(f"{name}: a0/b0 = {g['aspect']:.4g}, H0/b0 = {g['thickness']:.4g}; "
                     f"reference tau15/50/85 = {', '.join(f'{t:.6g}' for t in ref)} "
                     f"({g['reference']['seconds']:.0f} s, drift "
                     f"{g['reference']['volume_drift']:.1e})")
        lines.append(f"  {'level':10s} {'n':>3s} {'rtol':>7s} {'time [s]':>9s} "
                     f"{'err15':>9s} {'err50':>9s} {'err85':>9s} {'steps':>6s} {'nodes':>6s} "
                     f"{'dV/V0':>8s}")
        for r in g["nonlinear"]:
            e = np.array(r["tau"]) / ref - 1
            lines.append(f"  {'nonlinear':10s} {r['n']:3d} {r['rtol']:7.0e} {r['seconds']:9.2f} "
                         + " ".join(f"{x:9.1e}" for x in e)
                         + f" {r['steps']:6d} {r['nodes']:6d} {r['volume_drift']:8.1e}")
        lin = g["linear"]
        e = np.array(lin["tau"]) / ref - 1
        lines.append(f"  {'linear':10s} {'':3s} {'':7s} {lin['seconds_per_curve']:9.4f} "
                     + " ".join(f"{x:9.1e}" for x in e) + "   (one 200-point curve with the "
                     f"wall; {1e3 * lin['seconds_per_curve_unbounded']:.2f} ms unbounded)")
        if g["table"] is not None:
            e = np.array(g["table"]["tau"]) / ref - 1
            lines.append(f"  {'table':10s} {'':3s} {'':7s} "
                         f"{1.0 / data['table_lookups_per_s']:9.1e} "
                         + " ".join(f"{x:9.1e}" for x in e) + "   (per lookup)")
        else:
            lines.append("  table      outside the grid")
        lines.append("")
    lines.append(f"Table lookups: {data['table_lookups_per_s']:.3g} per second (vectorised, "
                 "10^5 random pores and fractions)")
    if data.get("quick"):
        return "\n".join(lines) + "\n"
    s, t = data["space"], data["time"]
    lines.append("Convergence on the Fig. 5a pore (tau85):")
    lines.append("  space, rtol = 1e-5, n = " + ", ".join(map(str, s["n"]))
                 + ": errors " + ", ".join(f"{x:.2e}" for x in s["error"])
                 + "; observed order " + ", ".join(f"{x:.2f}" for x in s["order"]))
    lines.append("  time, n = 24, rtol = " + ", ".join(f"{x:g}" for x in t["rtol"])
                 + ": errors " + ", ".join(f"{x:.2e}" for x in t["error"])
                 + f" (steps {t['steps']}); order in the step count "
                 + ", ".join(f"{x:.2f}" for x in t["order_in_steps"]))
    p = data["paper"]
    lines.append("")
    lines.append("Paper cases (nonlinear, rtol 1e-3):")
    lines.append(f"  Fig. 5a pore {p['fig5a_geometry_m']} m, wet film gamma/mu0 = 7.9e21 m/s "
                 "(shear), Q = 193 kJ/mol; Fig. 9 pore "
                 f"{[round(x, 9) for x in p['fig9_geometry_m']]} m, dry film from the card")
    lines.append(f"  {'T [C]':>6s} {'wet t85 [s]':>12s} {'dry t85 [s]':>12s}")
    for T, w, d in zip(p["temperatures_C"], p["wet_t85_s"], p["dry_t85_s"], strict=True):
        lines.append(f"  {T:6.1f} {w:12.4g} {d:12.4g}")
    return "\n".join(lines) + "\n"


def plot(data: dict) -> bytes:
    import io

    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.subplots()
    for (name, g), c in zip(data["geometries"].items(), ("C0", "C1", "C2"), strict=True):
        ref = g["reference"]["tau"][-1]
        err = [max(abs(r["tau"][-1] / ref - 1), 1e-7) for r in g["nonlinear"]]
        sec = [r["seconds"] for r in g["nonlinear"]]
        ax.loglog(sec, err, "o-", color=c, label=f"nonlinear, {name}")
        lin = g["linear"]
        ax.loglog([lin["seconds_per_curve"]], [abs(lin["tau"][-1] / ref - 1)], "s", color=c,
                  mfc="none", label=f"linear, {name}")
        if g["table"] is not None:
            ax.loglog([1.0 / data["table_lookups_per_s"]],
                      [max(abs(g["table"]["tau"][-1] / ref - 1), 1e-7)], "^", color=c,
                      label=f"table, {name}")
    ax.axhline(1e-2, color="0.6", lw=0.8, ls="--")
    ax.axhline(1e-3, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("wall time [s] (table: per lookup)")
    ax.set_ylabel("relative error of t85")
    ax.legend(fontsize="x-small", ncol=2)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    return buf.getvalue()


def main() -> None:
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--retable", action="store_true")
    ap.add_argument("--quick", action="store_true",
                    help="the Fig. 5a pore only, two rungs; writes no results file")
    ap.add_argument("--markdown", action="store_true",
                    help="print the report for benchmarks/RESULTS.md")
    args = ap.parse_args()
    path = OUT.with_suffix(".json")
    if args.quick:
        data = measure(quick=True)
    else:
        data = json.loads(path.read_text()) if args.reuse or args.retable else measure()
        if args.retable:
            for g in data["geometries"].values():
                g["table"] = _table(g["aspect"], g["thickness"])
            data["table_lookups_per_s"] = _table_speed()
        data.setdefault("reference", REFERENCE)
        write_text_atomic(path, json.dumps(data, indent=1) + "\n")
        write_text_atomic(OUT.with_suffix(".txt"), report(data))
        write_bytes_atomic(OUT.with_suffix(".png"), plot(data))
    if args.markdown:
        print("```text\n" + report(data).rstrip() + "\n```")
    else:
        log.info("%s", report(data))


if __name__ == "__main__":
    main()
