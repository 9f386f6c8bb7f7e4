"""Process design (issue 12 §2): the hold that seals a population with a stated confidence.

The design is checked by a direct forward run at its answer: fresh draws of the card's
uncertain material, each turned back into a card and a flow law, each population healed by
:func:`plgafit.healing.process.population.heal_population` along the hold, and the share sealed
counted.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import warnings

import numpy as np
import pytest

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import PlgafitWarning, UsageError
from plgafit.healing import FlowLaw, TemperatureHistory
from plgafit.healing.process.design import design_process
from plgafit.healing.process.population import PorePopulation, heal_population
from plgafit.healing.uncertainty.inputs import MaterialUncertainty

#: The paper's Fig. 9 pore (V0 = 91.6 µm³, a0/b0 = 2.5/7) with a 30 % spread in size.
POP = PorePopulation.lognormal(2.5e-6, 1.3, aspect=2.5 / 7, H0=25e-6, n=2000, seed=None)
TEMPS = ZERO_CELSIUS + np.arange(40.0, 66.0, 2.0)


@pytest.fixture(scope="module")
def card(example):
    return example.card()


def _card_of(card: dict, mu: MaterialUncertainty, row: np.ndarray) -> dict:
    """The card with γ, E_r, E_s and the τ_m, τ_s groups set to one drawn row."""
    c = copy.deepcopy(card)
    x = dict(zip(mu.names, row, strict=True))
    v = c["viscoelastic"]
    c["surface"]["gamma"]["value"] = x["gamma"]
    v["E_r"]["value"], v["E_s"]["value"] = x["E_r"], x["E_s"]
    for tag in ("m", "s"):
        v[f"tau_{tag}"]["at_T_ref"]["value"] = math.exp(x[f"ln_tau_{tag}_ref"])
        v[f"tau_{tag}"]["Q"]["value"] = x[f"Q_{tag}"]
    return c


def test_the_design_point_seals_the_share_asked_in_a_fresh_forward_run(card):
    design = design_process(card, POP, temperatures=TEMPS, within=24 * 3600.0, draws=2000)
    low = design.lowest
    assert low is not None and low["time_s"] <= 24 * 3600.0
    T, t = ZERO_CELSIUS + low["temperature_C"], low["time_s"]
    hold = TemperatureHistory.isothermal(T)
    mu = MaterialUncertainty.from_card(card)
    fresh = mu.draws(4000, np.random.default_rng(12345))    # not the design's draws
    fresh = fresh[np.all(fresh[:, [0, 1, 4]] > 0, axis=1)]
    unit = heal_population(POP, FlowLaw(gamma_over_eta=1.0), TemperatureHistory.isothermal(300))
    # every fresh material's share sealed by t: its pores' ξ against the ξ it reaches by t
    reach = t / np.exp(mu.ln_t_shift(fresh, [T])[:, 0])
    shares = np.array([unit.sealed(r * 1.0) for r in reach])  # at unit rate, time = ξ
    # ... and, for 25 of them, the whole forward route: a card, its flow law, every pore
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        for row, share in zip(fresh[:25], shares[:25], strict=True):
            law = FlowLaw.from_card(_card_of(card, mu, row))
            direct = heal_population(POP, law, hold).sealed(t)
            # the same pores and law by two routes: a share of pores, exact to one pore
            assert abs(direct - share) <= 1.0 / POP.n
    # the acceptance: at least 95 % sealed in at least 95 % of the draws
    assert np.mean(shares >= 0.95) >= 0.95
    # and not far beyond it: the design time is the 95 % quantile bounded from above by
    # 90 % from its 2000 draws, so a fresh run seals in 95-97 % of its draws
    assert np.mean(shares >= 0.95) <= 0.975
    # below the design temperature's neighbour the limit of 24 h is not met
    j = int(np.flatnonzero(np.isclose(TEMPS, T))[0])
    assert j == 0 or design.time_s[j - 1] > 24 * 3600.0


def test_resampling_measured_pores_lengthens_the_hold(card, tmp_path):
    """Twenty measured pores are a small sample: the bootstrap adds their sampling error,
    so the hold that seals 90 % with 95 % confidence is longer than for the same pores taken
    as the whole truth."""
    rng = np.random.default_rng(4)
    a0 = 2.5e-6 * np.exp(0.3 * rng.standard_normal(20))
    path = tmp_path / "pores.csv"
    path.write_text("a0 [um],b0 [um]\n" + "".join(f"{a * 1e6:.6g},{a * 1e6 * 7 / 2.5:.6g}\n"
                                                  for a in a0), encoding="utf-8")
    measured = PorePopulation.read(path, H0=25e-6)
    assert measured.measured
    exact = dataclasses.replace(measured, measured=False)
    kw = {"temperatures": TEMPS[:3], "seal": 0.9, "draws": 2000, "seed": 1}
    boot = design_process(card, measured, **kw)
    fixed = design_process(card, exact, **kw)
    assert boot.bootstrap and not fixed.bootstrap
    assert np.all(boot.time_s > fixed.time_s)
    # both grow as the temperature falls (the viscosity's activation energy)
    assert np.all(np.diff(boot.time_s) < 0) and np.all(np.diff(fixed.time_s) < 0)


def test_a_population_the_levels_cannot_cover_is_refused(card):
    narrow = PorePopulation.lognormal(2.5e-6, 1.2, aspect=0.25, H0=25e-6, n=100, seed=None)
    with pytest.raises(UsageError, match="outside every healing level"):
        design_process(card, narrow, temperatures=TEMPS)
    with pytest.raises(UsageError):
        design_process(card, POP, temperatures=TEMPS, seal=1.2)


def test_the_coupled_design_of_the_annealed_card_is_later_than_the_unannealed(annealed_example):
    annealed = annealed_example.card()
    temps = ZERO_CELSIUS + np.array([50.0, 60.0])
    none = design_process(annealed, POP, temperatures=temps, mode="none", draws=400)
    coupled = design_process(annealed, POP, temperatures=temps, mode="coupled", draws=400)
    full = design_process(annealed, POP, temperatures=temps, mode="full", draws=400)
    # annealing slows healing (Fig. 10): the coupled hold lies between the extremes
    assert np.all(none.time_s < coupled.time_s) and np.all(coupled.time_s < 1.1 * full.time_s)


def test_design_on_the_command_line_writes_its_window(card, tmp_path, capsys):
    from plgafit.card import write_card
    from plgafit.cli import main

    path = tmp_path / "card.json"
    write_card(card, path)
    out = tmp_path / "design"
    argv = ["design", "--card", str(path), "--lognormal", "2.5um,1.3", "--aspect", "0.357",
            "--H0", "25um", "--temperature", "40:60:4", "--within", "24h", "-o", str(out),
            "--draws", "500"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        assert main(argv) == 0
    text = capsys.readouterr().out
    assert "lowest temperature within 24 h:" in text
    doc = json.loads((out / "design.json").read_text(encoding="utf-8"))
    assert doc["format"] == "plgafit.process-design" and doc["lowest"]["time_s"] <= 86400
    rows = (out / "window.csv").read_text(encoding="utf-8").splitlines()
    assert rows[0].startswith("#") and len(rows) == 2 + 6 * 80   # 6 temperatures x 80 times
    assert (out / "window.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for bad in (["--within", "24"], ["--seal", "95"]):
        assert main([*argv, *bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1


def test_grouping_pores_into_classes_makes_the_design_late_by_at_most_the_class_width(
        card, monkeypatch):
    # issue 18 §3: 1e6 measured pores asked for a (draws, pores) array of 3.7 GiB; beyond
    # MAX_CLASSES the pores are grouped by ξ, each class at its slowest pore
    from plgafit.healing.process import design as dmod

    kw = {"temperatures": TEMPS[:4], "draws": 400, "seed": 3}
    exact = design_process(card, POP, **kw)
    monkeypatch.setattr(dmod, "MAX_CLASSES", 64)
    grouped = design_process(card, POP, **kw)
    assert any("grouped into" in n for n in grouped.notes)
    # the same material draws (no resample of a log-normal): each pore's ξ is replaced by one
    # at most e^w larger, w the class width in ln ξ, so every time is late by at most e^w − 1
    rt = dmod.reduced_times(POP, 0.85, 0.01)
    xi = rt.xi[rt.order]                                   # the covered pores, by ξ
    width = (np.log(xi[-1]) - np.log(xi[0])) / 64
    assert np.all(grouped.time_s >= exact.time_s * (1 - 1e-12))
    assert np.all(grouped.time_s <= exact.time_s * math.exp(width) * (1 + 1e-12))


@pytest.mark.slow
def test_a_million_measured_pores_design_within_2_gb(tmp_path, card):
    import resource
    import subprocess
    import sys

    from plgafit.card import write_card

    rng = np.random.default_rng(5)
    a0 = 2.5 * np.exp(0.3 * rng.standard_normal(1_000_000))
    pores = tmp_path / "pores.csv"
    pores.write_text("a0 [um],b0 [um]\n" + "".join(f"{a:.6g},{a * 7 / 2.5:.6g}\n" for a in a0),
                     encoding="utf-8")
    path = tmp_path / "card.json"
    write_card(card, path)

    def cap():  # 2 GiB of address space for the whole process (the bound)
        resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))

    run = subprocess.run([sys.executable, "-m", "plgafit", "design", "--card", str(path),
                          "--population", str(pores), "--H0", "25um", "--temperature",
                          "50:60:5", "--draws", "2000"], capture_output=True, text=True,
                         preexec_fn=cap, env={"OPENBLAS_NUM_THREADS": "1",
                                              "PATH": "/usr/bin:/bin"}, check=False)
    assert run.returncode == 0, run.stderr
    assert "grouped into" in run.stderr and "lowest temperature" in run.stdout
