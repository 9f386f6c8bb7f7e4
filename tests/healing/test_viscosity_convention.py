"""One viscosity from the card to every consumer (PHYSICS.md §1, §5; issue 8 §1).

The integrator's viscous levels use the shear viscosity μ = ∫ G dt = (E_s τ_1 + E_r τ_m)/3 of
the card's own groups. An FE code fed the exported Prony series with ν → 1/2 computes the same
μ, plus the elastic response that a viscous level leaves out. The viscoelastic
(correspondence) path of the small-slope theory (plgafit.healing.levels.correspondence) is that
FE code here: it takes the exported series, read back from the ABAQUS file, and nothing else.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import PlgafitWarning
from plgafit.export import read, write
from plgafit.healing import FlowLaw, PoreGeometry, TemperatureHistory, heal
from plgafit.healing.levels.correspondence import viscoelastic_healing_times
from plgafit.pipeline import prony_at

# The Fig. 9 pore (V0 = 91.6 µm³, a0/b0 = 2.5/7) on a 25 µm film (PHYSICS.md §5: H0 is ours)
FIG9 = PoreGeometry.from_volume(91.6e-18, 2.5 / 7.0, 25e-6)


@pytest.fixture(scope="module")
def card(example):
    return example.card()


def _exported(card, T):
    """The Prony series at T as an FE code reads it: written to ABAQUS, parsed back."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)  # τ_s beyond its fitted range
        return read(write(prony_at(card, T), "abaqus"), "abaqus")


@pytest.mark.parametrize("T_C", [40.0, 45.0, 50.0, 55.0, 60.0, 65.0])
def test_heal_agrees_with_the_viscoelastic_path_fed_the_exported_prony_series(card, T_C):
    T = T_C + ZERO_CELSIUS
    law = FlowLaw.from_card(card)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        t_heal = heal(FIG9, law, TemperatureHistory.isothermal(T), level="linear").t_s[0]
    series = _exported(card, T)
    gamma = card["surface"]["gamma"]["value"]
    t_fe = viscoelastic_healing_times(0.85, series, gamma, FIG9.a0, FIG9.H0)[0]
    # The bound: within 1.5 %. Before the convention was decided heal() used
    # η_m = E_m τ_m and was 2.9x slower than this path.
    assert t_heal == pytest.approx(t_fe, rel=0.015)
    # The same series made 1000x stiffer at the same ∫ G dt (E_i × 1e3, τ_i / 1e3) has no
    # elastic part left (c/G ~ γ/(2 a0 G_r) falls from 1.2 % to 1e-5): it must agree with the
    # viscous level to the quadratures' precision, so the whole difference above is the
    # elastic response of the film (the rubbery plateau holding the short waves).
    stiff = dataclasses.replace(series, E=tuple(e * 1e3 for e in series.E),
                                tau=tuple(t / 1e3 for t in series.tau))
    t_viscous = viscoelastic_healing_times(0.85, stiff, gamma, FIG9.a0, FIG9.H0)[0]
    # measured 1e-5 (the k_max cut of the viscoelastic quadrature); 1e-4 leaves it margin
    assert t_heal == pytest.approx(t_viscous, rel=1e-4)
    elastic = t_fe / t_viscous - 1.0
    # the elastic delay is positive and of the order c/G_r (viscoelastic_depth_ratio, Notes);
    # measured +0.96 to +0.99 % from 40 to 65 °C
    assert 0.0 < elastic < 0.015


def test_mu_is_the_integral_of_the_exported_shear_relaxation_modulus(card):
    law = FlowLaw.from_card(card)
    for T_C in (40.0, 50.0, 65.0):
        T = T_C + ZERO_CELSIUS
        s = _exported(card, T)
        # ∫ G dt = Σ E_i τ_i / 3 for the exported series (G = E/3, ν = 1/2, E_inf = 0): what
        # an FE code's shear viscosity is; 17 printed digits leave rounding only
        assert s.E_inf == 0.0
        integral = sum(E * tau for E, tau in zip(s.E, s.tau, strict=True)) / 3
        assert float(np.exp(law.ln_viscosity(T))) == pytest.approx(integral, rel=1e-12)


def _export_with(card, tmp_path, E_inf):
    from plgafit.card import write_card
    from plgafit.cli import main

    path = tmp_path / "c.json"
    write_card(card, path)
    out = tmp_path / "p.inp"
    with warnings.catch_warnings():
        warnings.simplefilter("always", PlgafitWarning)  # shown by the CLI on stderr
        assert main(["export-prony", str(path), "--format", "abaqus", "--temperature", "50",
                     "--E-inf", str(E_inf), "-o", str(out)]) == 0
    return out.read_text(encoding="ascii")


def test_export_with_a_small_E_inf_states_its_effect_on_healing(card, tmp_path, capsys):
    import re

    text = _export_with(card, tmp_path, 10.0)
    # E_inf = E0 (1 - Σ g_i) read back loses about eps E0/E_inf = 4e-8 relative
    assert read(text, "abaqus").E_inf == pytest.approx(10.0, rel=2e-7)
    line = next(s for s in text.splitlines() if "E_inf_healing_effect" in s)
    change = float(re.search(r"t85 ([-+][0-9.e+-]+) %", line).group(1)) / 100
    # a long-term modulus only delays healing (every mode gains restoring stiffness), and
    # 10 Pa is a thousandth of the capillary stress γ/a0 ≈ 12 kPa: the delay is positive and
    # below 0.1 % (measured +0.087 %)
    assert 0.0 < change < 1e-3
    assert "E_inf = 10 Pa: t85" in capsys.readouterr().err


def test_export_with_a_large_E_inf_warns_that_the_pore_never_heals(card, tmp_path, capsys):
    import math
    import re

    from scipy.integrate import quad

    _export_with(card, tmp_path, 1e4)
    err = capsys.readouterr().err
    stop = float(re.search(r"stops healing at ([0-9.]+) % of the depth", err).group(1)) / 100
    # deep-film closed form of the plateau (viscoelastic.py, viscoelastic_plateau): D(∞) =
    # ∫ e^{-u} (1 - βu arctan(1/(βu))) du, β = γ/(2 a0 G∞), G∞ = E_inf/3. H0 = 10 a0 is
    # nearly deep: the finite film moves the plateau by 0.3 %, so 1 % is the bound
    beta = card["surface"]["gamma"]["value"] / (2 * FIG9.a0 * 1e4 / 3)
    deep = quad(lambda u: math.exp(-u) * (1 - beta * u * math.atan(1 / (beta * u))), 0,
                math.inf)[0]
    assert 1 - stop == pytest.approx(deep, rel=1e-2)
    assert "t85 is never reached" in err


def test_heal_cli_from_a_card_uses_mu_and_says_so(card, tmp_path, capsys):
    """Issue 8 acceptance: t85 = τ85 V0^(1/3) μ(50 °C)/γ, μ and γ from the card, within the
    stated error of the level, and the JSON names the viscosity and the depth datum."""
    import json
    import math

    from plgafit.card import write_card
    from plgafit.cli import main
    from plgafit.constants import R
    from plgafit.healing.levels import master_curves as table

    path = tmp_path / "card.json"
    write_card(card, path)
    assert main(["heal", "--card", str(path), "--volume", "91.6um3", "--aspect", "0.357",
                 "--H0", "25um", "--temperature", "50", "--json"]) == 0
    entry = json.loads(capsys.readouterr().out)[0]
    assert entry["material"]["viscosity"] == "mu" and "E_s tau_1 + E_r tau_m" in \
        entry["material"]["definition"]
    assert "initial free surface" in entry["datum"]
    v, T = card["viscoelastic"], 50.0 + ZERO_CELSIUS

    def at(name):
        g = v[name]
        return g["at_T_ref"]["value"] * math.exp(g["Q"]["value"] / R
                                                 * (1 / T - 1 / g["T_ref"]["value"]))

    tau_s, tau_m = at("tau_s"), at("tau_m")
    mu = (v["E_s"]["value"] / (1 / tau_s + 1 / tau_m) + v["E_r"]["value"] * tau_m) / 3
    gamma = card["surface"]["gamma"]["value"]
    assert entry["material"]["viscosity_Pa_s"] == pytest.approx(mu, rel=1e-12)
    # the level's own τ85 (the table's agreement with fresh nonlinear runs is checked by
    # test_heal_levels and the master-curve tests): the CLI must turn it into a time by
    # V0^(1/3) μ/γ alone, so to round-off (1e-9 leaves room for the unit parsing of V0)
    g = PoreGeometry.from_volume(91.6e-18, 0.357, 25e-6)
    tau85 = float(table.healing_tau(g, [0.85])[0])
    assert entry["level"] == "table"
    h = entry["healing"][0]
    assert h["t_s"] == pytest.approx(tau85 * g.V0 ** (1 / 3) * mu / gamma, rel=1e-9)
