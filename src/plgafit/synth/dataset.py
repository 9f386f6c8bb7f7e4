"""The paper's whole characterization campaign as a folder of synthetic instrument files."""

from __future__ import annotations

import json
import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plgafit.atomic import write_text_atomic
from plgafit.constants import ZERO_CELSIUS
from plgafit.synth.generate import generate
from plgafit.synth.params import MaterialTruth, NoiseModel, Protocol
from plgafit.synth.writers import FileRecord, write

__all__ = ["DEFAULT_SEED", "TRUTH_SCHEMA", "generate_dataset"]

log = logging.getLogger(__name__)

#: Seed of the shipped example dataset.
DEFAULT_SEED = 20230626

#: Schema tag of ``truth.json``.
TRUTH_SCHEMA = "plgafit.synth-truth"


@dataclass(frozen=True)
class _Planned:
    stream: int
    kind: str
    fmt: str
    filename: str
    sample: str
    hold_temperature: float | None = None


def _plan(protocol: Protocol) -> list[_Planned]:
    """What the dataset contains; ``stream`` numbers the independent random stream of a file."""
    plan = [
        _Planned(0, "stress_relaxation", "trios_text", "stress_relaxation.txt", "PLGA-dry-SR"),
    ]
    plan += [
        _Planned(
            10 + i,
            "dma_temperature_sweep",
            "trios_lims",
            f"dma_temperature_ramp_sample{i + 1}.txt",
            f"PLGA-dry-DMA-{i + 1}",
        )
        for i in range(protocol.dma_samples)
    ]
    plan.append(
        _Planned(20, "dma_frequency_sweep", "trios_lims", "dma_frequency_sweeps.txt", "PLGA-dry-FS")
    )
    plan.append(_Planned(30, "contact_angle", "table", "contact_angles.csv", "PLGA-dry"))
    for i, T in enumerate(protocol.tga_temperatures):
        label = f"{T - ZERO_CELSIUS:g}C"
        tidy = i == len(protocol.tga_temperatures) - 1
        plan.append(
            _Planned(
                40 + i,
                "tga_isothermal",
                "plgafit_tidy" if tidy else "ta_universal",
                f"tga_isothermal_{label}.csv" if tidy else f"tga_isothermal_{label}.txt",
                f"PLGA-dry-TGA-{label}",
                hold_temperature=T,
            )
        )
    return plan


def _derived(truth: MaterialTruth, protocol: Protocol) -> dict[str, object]:
    temps = sorted(set(protocol.relaxation_temperatures) | set(protocol.sweep_temperatures))
    return {
        "temperatures_K": temps,
        "tau_s_s": [float(truth.tau_s(T)) for T in temps],
        "tau_m_s": [float(truth.tau_m(T)) for T in temps],
        "loss_peak_frequency_Hz": [float(1.0 / (2.0 * np.pi * truth.tau_s(T))) for T in temps],
        "gamma_N_per_m": truth.gamma,
        "solvent_rate_per_s": {
            f"{T - ZERO_CELSIUS:g} C": float(truth.solvent_rate(T))
            for T in protocol.tga_temperatures
        },
    }


def generate_dataset(
    outdir: str | os.PathLike,
    truth: MaterialTruth | None = None,
    protocol: Protocol | None = None,
    noise: NoiseModel | None = None,
    seed: int = DEFAULT_SEED,
    kinds: tuple[str, ...] | None = None,
) -> list[FileRecord]:
    """Write the paper's dry-PLGA characterization dataset into ``outdir``.

    Files: stress relaxation at every temperature (TRIOS text export, one file), one DMA
    temperature ramp per specimen (TRIOS "Export to LIMS"), the frequency sweeps at every
    temperature (TRIOS LIMS, one file), the contact angles (goniometer CSV), isothermal TGA runs
    (TA Universal Analysis UTF-16 for all but the last hold temperature, plgafit tidy CSV for the
    last), and ``truth.json`` with the generating parameters, the seed and each file's steps.

    Parameters
    ----------
    outdir : path-like
        Output folder; created if missing. Existing files of the same names are replaced.
    truth, protocol, noise : optional
        Defaults: the paper's dry PLGA, the paper's protocol, the default noise model.
    seed : int
        Master seed. File k uses the independent stream ``default_rng([seed, k])``, so changing
        one part of the protocol does not change the noise of the other files.
    kinds : tuple of str, optional
        Write only the files of these measurement kinds (default: all).

    Returns
    -------
    list of FileRecord
        The manifest: one record per data file (path, kind, format, steps with SI arrays and
        nominal temperatures, printed relative precision).
    """
    truth = MaterialTruth() if truth is None else truth
    protocol = Protocol() if protocol is None else protocol
    noise = NoiseModel() if noise is None else noise
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    records = []
    for item in _plan(protocol):
        if kinds is not None and item.kind not in kinds:
            continue
        data = generate(
            item.kind,
            truth=truth,
            protocol=protocol,
            noise=noise,
            seed=(seed, item.stream),
            sample=item.sample,
            hold_temperature=item.hold_temperature,
        )
        record = write(data, outdir / item.filename, item.fmt)
        rows = sum(s.n_points for s in record.steps)
        log.info("wrote %s (%s, %s, %d rows)", record.path, item.kind, item.fmt, rows)
        records.append(record)
    summary = {
        "schema": TRUTH_SCHEMA,
        "schema_version": 1,
        "generator": "plgafit.synth.generate_dataset",
        "synthetic": True,
        "seed": seed,
        "material": truth.to_dict(),
        "derived": _derived(truth, protocol),
        "protocol": protocol.to_dict(),
        "noise": noise.to_dict(),
        "files": [r.to_dict(relative_to=outdir) for r in records],
    }
    text = json.dumps(summary, indent=2, ensure_ascii=False) + "\n"
    write_text_atomic(outdir / "truth.json", text, own=False)  # known by its JSON format
    return records
