"""Regenerate the synthetic example dataset ``data/plga-dry/`` and its README.

Usage::

    python scripts/make_example_data.py [--outdir DIR] [--seed N]

The files are synthetic: the paper's dry PLGA (Table 1) measured by simulated instruments with
the declared noise model of :class:`plgafit.synth.NoiseModel`. The same seed gives byte-identical
files, so the committed dataset can be checked by regenerating it.
"""

from __future__ import annotations

import argparse
import logging
import math
from pathlib import Path

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.synth import (
    DEFAULT_SEED,
    DIGITS,
    FileRecord,
    MaterialTruth,
    NoiseModel,
    Protocol,
    generate,
    generate_dataset,
)

log = logging.getLogger("make_example_data")

REPO = Path(__file__).resolve().parents[1]
DEFAULT_OUTDIR = REPO / "data" / "plga-dry"

#: The shipped protocol: the paper's, with the relaxation tails thinned to ~200 points per
#: decade after 10 s so that the folder stays well under 2 MB.
SHIPPED_PROTOCOL = Protocol(log_thin_after=10.0)

_FORMAT_NAMES = {
    "trios_text": "TA TRIOS plain text export (`[step]` blocks), TAB",
    "trios_lims": 'TA TRIOS "Export to LIMS" text (`[Step]` blocks, `Data point` rows)',
    "ta_universal": "TA Universal Analysis TGA export, UTF-16 LE with BOM, CRLF",
    "plgafit_tidy": "plgafit tidy CSV (`# plgafit tidy csv v1`)",
    "table": "goniometer table, `;` and decimal comma, UTF-8 with BOM, CRLF",
}


def _c(T: float) -> str:
    return f"{T - ZERO_CELSIUS:g}"


def _truth_table(truth: MaterialTruth) -> list[str]:
    rows = [
        ("E_s", f"{truth.E_s / 1e9:g} GPa", "paper Table 1: (1.6 ± 0.3) × 10³ MPa"),
        ("E_r = E_m", f"{truth.E_r / 1e6:g} MPa", "paper Table 1: 1.5 ± 0.5 MPa"),
        ("Q_s", f"{truth.Q_s / 1e3:g} kJ/mol", "paper Table 1: 250 ± 29 kJ/mol"),
        ("τ_s0", f"{truth.tau_s0:g} s", "paper §3.4.2: (6.6 ± 0.8) × 10⁻⁴⁴ s (η_s0 = E_s τ_s0)"),
        ("Q_m", f"{truth.Q_m / 1e3:g} kJ/mol", "paper Table 1: 206 ± 6 kJ/mol"),
        ("τ_m0", f"{truth.tau_m0:g} s", "paper §3.4.1: (6.4 ± 0.2) × 10⁻³² s"),
        ("water contact angle", f"{truth.contact_angle:g}°", "paper §3.4.3: 71.8 ± 1.4°"),
        (
            "drop-to-drop SD of the angle",
            f"{truth.contact_angle_sd:g}°",
            "paper §3.4.3 (the ± 1.4°, taken as the drop-to-drop SD)",
        ),
        ("γ_w (water)", f"{truth.gamma_w * 1e3:.2f} mN/m", "paper §3.4.3"),
        ("γ by Eq. 10", f"{truth.gamma * 1e3:.1f} mN/m", "derived (PHYSICS.md §2: 31.3)"),
        ("residual solvent C1", f"{truth.solvent_C1:g}", "paper §4: about 1.7 %"),
        ("solvent activation energy", f"{truth.solvent_Q / 1e3:g} kJ/mol", "paper §4: 55 ± 1.3"),
        (
            f"solvent rate A at {_c(truth.solvent_T_ref)} °C",
            f"{truth.solvent_A_ref:g} 1/s",
            "choice of this project (the paper gives only the activation energy)",
        ),
    ]
    lines = ["| quantity | value | source |", "|---|---|---|"]
    lines += [f"| {q} | {v} | {s} |" for q, v, s in rows]
    return lines


def _derived_table(truth: MaterialTruth, protocol: Protocol) -> list[str]:
    temps = sorted(set(protocol.relaxation_temperatures) | set(protocol.sweep_temperatures))
    lines = [
        "| T (°C) | τ_s (s) | τ_m (s) | E'' peak f = 1/(2π τ_s) (Hz) |",
        "|---|---|---|---|",
    ]
    for T in temps:
        tau_s, tau_m = float(truth.tau_s(T)), float(truth.tau_m(T))
        f_peak = 1.0 / (2.0 * math.pi * tau_s)
        lines.append(f"| {_c(T)} | {tau_s:.3g} | {tau_m:.4g} | {f_peak:.3g} |")
    return lines


def _digits(fmt: str) -> str:
    if fmt == "ta_universal":
        return f"{DIGITS[fmt]} (6 in E notation below 1e-3)"
    return str(DIGITS[fmt])


def _ramp_note(truth: MaterialTruth, protocol: Protocol) -> list[str]:
    ramp = generate("dma_temperature_sweep", truth=truth, protocol=protocol,
                    noise=NoiseModel.none()).steps[0]
    T_c = ramp.arrays["temperature"] - ZERO_CELSIUS
    i_loss = int(np.argmax(ramp.arrays["loss"]))
    i_tan = int(np.argmax(ramp.arrays["tan_delta"]))
    return [
        f"Noise-free, the {protocol.dma_frequency:g} Hz ramp has its E'' peak at "
        f"{T_c[i_loss]:.1f} °C and a single tan δ peak of {ramp.arrays['tan_delta'][i_tan]:.3g} "
        f"at {T_c[i_tan]:.1f} °C: the model has one glass-transition mechanism, so the double",
        "tan δ peak the paper reports (first peak near 38 °C) is not reproduced.",
    ]


def _files_table(records: list[FileRecord], outdir: Path) -> list[str]:
    lines = [
        "| file | kind | format | steps | rows | digits printed | rtol |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in records:
        rows = sum(s.n_points for s in r.steps)
        lines.append(
            f"| `{r.path.relative_to(outdir).as_posix()}` | {r.kind} | {_FORMAT_NAMES[r.format]} "
            f"| {len(r.steps)} | {rows} | {_digits(r.format)} | {r.rtol:.3g} |"
        )
    return lines


def readme_text(
    records: list[FileRecord],
    outdir: Path,
    truth: MaterialTruth,
    protocol: Protocol,
    noise: NoiseModel,
    seed: int,
) -> str:
    """The README of the dataset folder, built from the objects that made the data."""
    p, n = protocol, noise
    relax_T = ", ".join(_c(T) for T in p.relaxation_temperatures)
    sweep_T = ", ".join(_c(T) for T in p.sweep_temperatures)
    tga_T = ", ".join(_c(T) for T in p.tga_temperatures)
    lines = [
        "# plga-dry: a synthetic characterization dataset of dry PLGA 50:50",
        "",
        "**These data are synthetic.** No instrument measured them. They were generated by",
        "`plgafit.synth` from the material model of Huang, Mazzara, Schwendeman and Thouless,",
        '"Self-healing of pores in PLGA films" (`shared/paper/`; PHYSICS.md §1-2), with the',
        "protocol of the paper's §2.3 and the seeded instrument noise declared below. They exist",
        "to test plgafit's loaders and fitters against a known truth; they are not evidence about",
        "PLGA.",
        "",
        f"Regenerate byte-identically with `python scripts/make_example_data.py --seed {seed}`.",
        "`truth.json` holds everything below in machine-readable form, plus the parameters each",
        "step really used (specimen moduli after scatter, true temperature, relaxation times).",
        "",
        "## Files",
        "",
        *_files_table(records, outdir),
        "",
        "`rtol` is the relative precision to which the numbers were printed",
        "(`plgafit.synth.printed_precision(path)` returns it for any file).",
        "",
        "## Truth: the material",
        "",
        "E(t) = (E_r + E_s e^(−t/τ_s)) e^(−t/τ_m) (paper Eq. 13), evaluated as its exact Prony",
        "series E_s e^(−t/τ_1) + E_r e^(−t/τ_m) with τ_1 = (1/τ_s + 1/τ_m)⁻¹; τ = τ_0 e^(Q/RT).",
        "",
        *_truth_table(truth),
        "",
        "Derived relaxation times at the test temperatures (same formulas):",
        "",
        *_derived_table(truth, protocol),
        "",
        *_ramp_note(truth, protocol),
        "",
        "## Protocol",
        "",
        f"- Stress relaxation at {relax_T} °C, each on a fresh specimen: strain "
        f"{p.relaxation_strain * 100:g} % applied linearly in {p.relaxation_rise_time * 1e3:g} ms, "
        f"sampled every {p.relaxation_dt:g} s for min({p.relaxation_tau_multiple:g} τ_m(T), "
        f"{p.relaxation_max_duration:g} s). t = 0 is the start of the strain rise; the first "
        "sample is one interval later. "
        + (
            f"Every sample is kept up to {p.log_thin_after:g} s, then about "
            f"{p.log_points_per_decade} per decade (the nearest samples of the 0.01 s grid)."
            if p.log_thin_after is not None
            else "Every sample is kept."
        ),
        f"- DMA temperature ramps: {p.dma_samples} specimens, {p.dma_frequency:g} Hz, "
        f"{p.dma_amplitude * 100:g} % amplitude, {_c(p.dma_T_start)}-{_c(p.dma_T_end)} °C at "
        f"{p.dma_rate * 60:g} °C/min, one point per {p.dma_T_step:g} K.",
        f"- DMA frequency sweeps on one specimen at {sweep_T} °C: {p.sweep_f_min:g}-"
        f"{p.sweep_f_max:g} Hz ascending, {p.sweep_points_per_decade} points per decade stepped "
        "from the low end as TRIOS does (the last interval, 63.1 → 99 Hz, is shorter), "
        f"{p.dma_amplitude * 100:g} % amplitude.",
        f"- Contact angles: {p.contact_samples} films × {p.contact_spots} drops of "
        f"{p.contact_liquid}, left and right angle per drop.",
        f"- Isothermal TGA: about {p.tga_mass * 1e6:g} mg, from {_c(p.tga_T_start)} °C at "
        f"{p.tga_rate * 60:g} °C/min to {tga_T} °C, held {p.tga_hold / 3600:g} h, one point per "
        f"{p.tga_dt:g} s (the first at {p.tga_first_sample:g} s). The solvent follows "
        "dw/dt = A(T)(C1 − w) from the start of the run, so the hold follows Eq. 14 with C1 "
        "reduced by the small loss during the ramp.",
        "",
        "The paper used a TA RSA3 (Orchestrator software), whose export format is not known",
        "(FORMATS.md §2); the mechanical files are written as an RSA-G2 under TRIOS would write",
        "them. No real goniometer export was found (FORMATS.md §6); that layout is invented.",
        "",
        "## Noise model (all draws seeded)",
        "",
        f"- Stress: Gaussian, SD = sqrt(({n.stress_abs:g} Pa)² + ({n.stress_rel * 100:g} % · σ)²).",
        f"- Strain columns: Gaussian, SD {n.strain_abs:g} (absolute). The modulus column is "
        "measured stress / measured strain.",
        f"- E' and E'': independent Gaussian, SD = sqrt(({n.dma_modulus_abs:g} Pa)² + "
        f"({n.dma_modulus_rel * 100:g} % · E)²); tan δ = E''/E' of the noisy values.",
        f"- TGA balance: Gaussian, SD {n.mass_abs * 1e9:g} µg; specimen mass scatters by "
        f"{n.sample_mass_rel * 100:g} % about the nominal.",
        f"- Contact angle: film offset SD {n.sample_angle_sd:g}°, drop-to-drop SD "
        f"{truth.contact_angle_sd:g}°, left/right reading SD {n.angle_reading_sd:g}° each; the "
        "mean is (left + right)/2.",
        f"- Specimen scatter: E_s and E_r of each specimen multiplied by independent log-normal "
        f"factors exp(N(0, {n.sample_modulus_sd:g}²)).",
        f"- Temperature: per-run offset of the specimen from the set point, SD "
        f"{n.temperature_offset_sd:g} K (the physics uses the offset temperature); point noise "
        f"of the measured column, SD {n.temperature_noise_sd:g} K.",
        "- Strain rise: " + ("modelled exactly (`ramp_relaxation_stress`)." if n.finite_rise
                             else "ideal step."),
        "",
        f"## Seed\n\nMaster seed {seed}; file k draws from `numpy.random.default_rng([seed, k])`.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Write the dataset and its README; return the process exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--outdir", type=Path, default=DEFAULT_OUTDIR, help="output folder")
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED, help="master seed")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(message)s")
    truth, noise = MaterialTruth(), NoiseModel()
    outdir = args.outdir.resolve()
    records = generate_dataset(outdir, truth, SHIPPED_PROTOCOL, noise, args.seed)
    text = readme_text(records, outdir, truth, SHIPPED_PROTOCOL, noise, args.seed)
    (outdir / "README.md").write_bytes(text.encode("utf-8"))
    expected = {r.path.name for r in records} | {"truth.json", "README.md"}
    for stale in sorted(p.name for p in outdir.iterdir() if p.name not in expected):
        log.warning("%s is not part of the dataset any more; remove it by hand", outdir / stale)
    total = sum((outdir / name).stat().st_size for name in expected)
    log.info("dataset in %s: %d files, %.0f kB", outdir, len(expected), total / 1e3)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
