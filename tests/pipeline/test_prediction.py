"""The healing workflows called as a notebook calls them (issue 19): plgafit.pipeline.prediction.

References: t = ξ μ(T)/γ with μ of Eq. 13 written out from the card's groups, the internal
void's closed form ξ_f = 2 a0 f (Eq. 7), and the CLI, which must add nothing to a workflow but
its parsing and printing.
"""

from __future__ import annotations

import io
import json
import math
import warnings
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest

from plgafit.card import write_card
from plgafit.cli import main
from plgafit.constants import ZERO_CELSIUS, R
from plgafit.errors import OutputError, PlgafitWarning, UsageError
from plgafit.healing import FlowLaw, PoreGeometry
from plgafit.pipeline.prediction import (
    DESIGN_FILES,
    PorePopulation,
    design,
    fit_healing_times,
    predict,
)

UM = 1e-6
FIG9 = PoreGeometry.from_volume(91.6e-18, 0.357, 25 * UM)


def _mu(card: dict, T: float) -> float:
    """Eq. 13 written out: μ = (E_s τ_1 + E_r τ_m)/3, τ_1 = τ_s τ_m/(τ_s + τ_m), each τ by the
    centred Arrhenius law of Eq. 2 from the card's group."""
    v = card["viscoelastic"]

    def tau(g):
        return g["at_T_ref"]["value"] * math.exp(g["Q"]["value"] / R
                                                 * (1 / T - 1 / g["T_ref"]["value"]))

    t_s, t_m = tau(v["tau_s"]), tau(v["tau_m"])
    return (v["E_s"]["value"] * t_s * t_m / (t_s + t_m) + v["E_r"]["value"] * t_m) / 3.0


def test_predict_gives_xi_mu_over_gamma_at_each_hold(example):
    card = example.card()
    T = [ZERO_CELSIUS + 45.0, ZERO_CELSIUS + 55.0]
    run = predict(FIG9, card=card, temperatures=T, fractions=(0.5, 0.85))
    gamma = card["surface"]["gamma"]["value"]
    for temp, entry, res in zip(T, run.entries, run.results, strict=True):
        for h, xi in zip(entry["healing"], res.xi, strict=True):
            # an isothermal hold: the reduced time over a constant rate; only rounding differs
            assert h["t_s"] == pytest.approx(xi * _mu(card, temp) / gamma, rel=1e-12)
        assert entry["temperature_C"] == pytest.approx(temp - ZERO_CELSIUS, abs=1e-9)


def test_the_cli_adds_nothing_to_predict_but_parsing_and_printing(example, tmp_path):
    card = example.card()
    path = write_card(card, tmp_path / "card.json")
    out = io.StringIO()
    with warnings.catch_warnings(), redirect_stdout(out), redirect_stderr(io.StringIO()):
        warnings.simplefilter("ignore", PlgafitWarning)
        assert main(["heal", "--card", str(path), "--volume", "91.6um3", "--aspect", "0.357",
                     "--H0", "25um", "--temperature", "45,55", "--healed", "0.5,0.85",
                     "--band", "95", "--draws", "2000", "--json"]) == 0
        direct = predict(FIG9, card=card, temperatures=[ZERO_CELSIUS + 45, ZERO_CELSIUS + 55],
                         fractions=(0.5, 0.85), bands=(95,), draws=2000).summary()
    # the same numbers, through JSON (the CLI's seed is the API's default, 0)
    assert json.loads(out.getvalue()) == json.loads(json.dumps(direct))


def test_full_annealing_is_the_last_states_card(annealed_example):
    card = annealed_example.card()
    last = max(card["annealed"], key=lambda s: s["hours"])   # all at 65 °C: the longest anneal
    state = {"surface": last["surface"], "viscoelastic": last["viscoelastic"]}
    T = [ZERO_CELSIUS + 50.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        full = predict(FIG9, card=card, temperatures=T, mode="full")
        alone = predict(FIG9, law=FlowLaw.from_card(state), temperatures=T)
    assert full.mode == "full"
    # the same law on the same reduced time: identical to rounding
    assert full.entries[0]["healing"][0]["t_s"] == pytest.approx(
        alone.entries[0]["healing"][0]["t_s"], rel=1e-12)


def test_fit_healing_times_recovers_a_law_from_the_voids_closed_form(tmp_path):
    # the sphere level is exact (Eq. 7: the void closes a fraction f at ξ = 2 a0 f), so times
    # made from a known γ/μ0 and Q must give them back to the rounding of the fit
    g0, Q, a0 = 3.0e20, 180e3, 2.0 * UM
    T = ZERO_CELSIUS + np.array([45.0, 50.0, 55.0, 60.0])
    t = 2 * a0 * 0.85 / g0 * np.exp(Q / (R * T))
    path = tmp_path / "observed.csv"
    path.write_text("temperature [°C],time [s]\n" + "".join(
        f"{c:.10g},{v:.17g}\n" for c, v in zip(T - ZERO_CELSIUS, t, strict=True)))
    fit = fit_healing_times(path, PoreGeometry(a0, a0, 25 * UM), level="sphere")
    assert fit.xi[0.85] == pytest.approx(2 * a0 * 0.85, rel=1e-14)
    # exact data, a centred least-squares fit in ln t: the rounding of ln over ~60 units
    assert fit.fit.values["gamma_over_mu0"] == pytest.approx(g0, rel=1e-8)
    assert fit.fit.values["Q"] == pytest.approx(Q, rel=1e-10)
    assert fit.summary()["level"] == "sphere"


def test_design_writes_its_files_together_and_refuses_an_input_before_any_work(example,
                                                                               tmp_path):
    card = example.card()
    pores = PorePopulation.lognormal(2.5 * UM, 1.3, aspect=0.357, H0=25 * UM, n=200)
    temps = [ZERO_CELSIUS + 50.0, ZERO_CELSIUS + 60.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        result = design(card, pores, temperatures=temps, output=tmp_path / "d", draws=200)
    written = json.loads((tmp_path / "d" / "design.json").read_text())
    assert written["by_temperature"] == json.loads(json.dumps(result.summary()))["by_temperature"]
    made = sorted(p.name for p in (tmp_path / "d").iterdir() if not p.name.startswith("."))
    assert made == sorted(DESIGN_FILES)
    # the hold shortens with temperature (μ falls with T for every Q > 0)
    hold = [r["time_s"] for r in result.summary()["by_temperature"]]
    assert hold[1] < hold[0]
    # an output that is not a regular file is refused before any draw, and nothing is written
    (tmp_path / "e" / "design.json").mkdir(parents=True)
    with pytest.raises(OutputError, match=r"design\.json"):
        design(card, pores, temperatures=temps, output=tmp_path / "e", draws=200)
    assert not (tmp_path / "e" / "window.csv").exists()


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"bands": (95,)}, "--band needs --card"),
    ({"mode": "coupled"}, "needs a --card with annealed states"),
    ({}, "give --temperature"),
])
def test_predict_refuses_what_it_cannot_compute(kwargs, words):
    law = FlowLaw(gamma_over_eta=1e-9)
    args = {"temperatures": [330.0]} if kwargs else {}
    with pytest.raises(UsageError, match=words):
        predict(FIG9, law=law, **args, **kwargs)
