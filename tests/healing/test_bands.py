"""Uncertainty bands on healing times (issue 11 §3): t = ξ μ(T)/γ with the card's correlated
uncertainties, by first-order propagation and by Monte Carlo.

References: central differences for the gradient, the ``uncertainties`` package (automatic
differentiation with correlated inputs) for the linear σ, and the two propagations against each
other where first order is exact enough (small relative uncertainties, normal inputs).
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import UsageError
from plgafit.healing.uncertainty.bands import healing_time_bands
from plgafit.healing.uncertainty.inputs import MaterialUncertainty

T_LAB = ZERO_CELSIUS + np.arange(40.0, 71.0, 5.0)


@pytest.fixture(scope="module")
def card(example):
    return example.card()


def _normal_small(card, scale=1.0):
    """The card with every dof removed (normal inputs) and every stderr times ``scale``."""
    c = copy.deepcopy(card)
    quantities = [c["surface"]["gamma"], *(c["viscoelastic"][k] for k in ("E_r", "E_s"))]
    for q in quantities:
        q.pop("dof", None)
        q["stderr"] *= scale
    for g in (c["viscoelastic"]["tau_m"], c["viscoelastic"]["tau_s"]):
        for k in ("Q", "at_T_ref"):
            g[k].pop("dof", None)
        g["Q"]["stderr"] *= scale
        g["ln_at_T_ref_stderr"] *= scale
    return c


def test_the_analytic_gradient_matches_central_differences(card):
    mu = MaterialUncertainty.from_card(card)
    g = mu.gradient(T_LAB)
    for j in range(mu.mean.size):
        h = 1e-6 * max(abs(mu.mean[j]), 1.0)
        up, down = mu.mean.copy(), mu.mean.copy()
        up[j] += h
        down[j] -= h
        fd = (mu.ln_t_shift(up, T_LAB) - mu.ln_t_shift(down, T_LAB)) / (2 * h)
        # central differences of a smooth function: truncation O(h²) and rounding eps/h, so
        # agreement to 1e-6 relative of the largest entry of the column
        np.testing.assert_allclose(g[:, j], fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


def test_linear_sigma_is_what_uncertainties_propagates(card):
    from uncertainties import correlated_values, umath

    from plgafit.models.arrhenius import ln_tau
    from plgafit.models.viscoelastic import ln_shear_viscosity

    mu = MaterialUncertainty.from_card(card)
    _, sd, _ = mu.linear(T_LAB)
    gamma, E_r, a_m, Q_m, E_s, a_s, Q_s = correlated_values(mu.mean, mu.cov)
    for T, s in zip(T_LAB, sd, strict=True):
        x = (ln_shear_viscosity(E_s, E_r, ln_tau(float(T), Q_s, a_s, mu.T_ref_s),
                                ln_tau(float(T), Q_m, a_m, mu.T_ref_m),
                                exp=umath.exp, log=umath.log) - umath.log(gamma))
        assert s == pytest.approx(x.std_dev, rel=1e-9)  # the same first-order sum, to rounding


def test_unscaled_standard_errors_are_the_cards_over_its_coverage_factor(card):
    from plgafit.card import coverage_factor

    mu = MaterialUncertainty.from_card(card)
    g = card["surface"]["gamma"]
    # the card stores stderr × t(dof)/z (CARD.md); the band works with the standard error
    assert math.sqrt(mu.cov[0, 0]) == pytest.approx(g["stderr"] / coverage_factor(g["dof"]),
                                                    rel=1e-12)


@pytest.mark.parametrize("band", [68.0, 95.0])
def test_monte_carlo_and_linear_bands_agree_for_small_normal_uncertainties(card, band):
    # Issue 11 §3: within 5 % on the band width. With normal inputs and relative uncertainties
    # of a few percent, ln t is linear in them to O(σ²) ≈ 1e-3; 200,000 draws put the
    # quantiles' own sampling error near 0.5 %, so 5 % can only fail on a real disagreement.
    c = _normal_small(card, scale=0.5)
    mc = healing_time_bands(c, [1.0], T_LAB, method="mc", n=200_000, seed=3, bands=[band])
    lin = healing_time_bands(c, [1.0], T_LAB, method="linear", bands=[band])
    key = f"{band:g}"
    w_mc = np.log(np.array(mc["high_s"][key]) / np.array(mc["low_s"][key]))
    w_lin = np.log(np.array(lin["high_s"][key]) / np.array(lin["low_s"][key]))
    np.testing.assert_allclose(w_mc, w_lin, rtol=0.05)
    # and both are centred on the card's values (the median of a symmetric band in ln t)
    np.testing.assert_allclose(mc["median_s"], lin["median_s"], rtol=2e-3)


def test_the_band_is_the_same_law_at_any_reference_temperature_and_wider_without_correlation(
        card):
    # PHYSICS.md §1: the centred pair (ln τ_ref, Q) is nearly uncorrelated; moved to another
    # reference the correlation approaches ±1. Kept, the band does not change (the law is
    # the same); dropped, as a calculation that takes ln τ_ref and Q as independent does, it
    # inflates the band wherever the new reference is far from the data.
    mu = MaterialUncertainty.from_card(card)
    moved = mu.recentred(273.15, 273.15)
    _, sd, _ = mu.linear(T_LAB)
    _, sd_moved, _ = moved.linear(T_LAB)
    np.testing.assert_allclose(sd_moved, sd, rtol=1e-8)  # exact algebra, rounding only
    r = moved.cov[2, 3] / math.sqrt(moved.cov[2, 2] * moved.cov[3, 3])
    assert r > 0.98  # measured 0.991 at 0 °C for τ_m
    # This card's Q_m is known to 7 ppm (noise-free synthetic relaxation), so γ and E_r set its
    # band; with the paper's Q_m = 206 ± 6 kJ/mol (Table 2) the Arrhenius pair matters.
    paper = copy.deepcopy(card)
    paper["viscoelastic"]["tau_m"]["Q"]["stderr"] = 6e3
    mu = MaterialUncertainty.from_card(paper)
    _, sd, _ = mu.linear(T_LAB)
    _, sd_moved, _ = mu.recentred(273.15, 273.15).linear(T_LAB)
    _, sd_indep, _ = mu.recentred(273.15, 273.15, correlated=False).linear(T_LAB)
    np.testing.assert_allclose(sd_moved, sd, rtol=1e-8)
    # measured: 5.8-17x wider at 40-70 °C; the bar 3 is what dropping the correlation must
    # cost at least (var grows by var(Q) (1/T_ref' - 1/T_ref)^2/R^2, about 0.09 in ln^2)
    assert np.all(sd_indep > 3.0 * sd)


def test_ten_thousand_draws_at_seven_temperatures_keep_almost_every_draw(card):
    # issue 11 §3 asks 10,000 draws per temperature well under a second: that speed is measured
    # by benchmarks/healing_bands.py and held by its regression guard, not by a clock here
    out = healing_time_bands(card, [1.0, 2.0], T_LAB, n=10_000)
    # draws with γ or a modulus ≤ 0 are left out: γ's dof is 1 (two films), so its draws are
    # Cauchy and P(γ ≤ 0) = 1/2 − atan(1/0.0081)/π = 0.26 %; 1 % is the bar
    assert out["n"] >= 9_900


def test_times_scale_with_the_reduced_time_and_the_band_brackets_the_median(card):
    out = healing_time_bands(card, [1.0, 3.0], T_LAB, n=20_000)
    med = np.array(out["median_s"])
    np.testing.assert_allclose(med[:, 1], 3.0 * med[:, 0], rtol=1e-12)  # t = ξ μ/γ
    for b in ("68", "95"):
        assert np.all(np.array(out["low_s"][b]) < med) and np.all(np.array(out["high_s"][b]) > med)
    assert np.all(np.array(out["high_s"]["95"]) > np.array(out["high_s"]["68"]))


def test_a_card_without_the_stderr_of_gamma_or_a_bad_request_is_refused(card):
    from plgafit.errors import HealingError

    c = copy.deepcopy(card)
    c["surface"]["gamma"]["stderr"] = None
    # γ is all of the healing time's 1/γ: no band can leave its uncertainty out
    with pytest.raises(HealingError, match="/surface/gamma has no stderr and makes up 100 %"):
        healing_time_bands(c, [1.0], T_LAB)
    for kw in ({"method": "bootstrap"}, {"bands": [100.0]}, {"n": 5}):
        with pytest.raises(UsageError):
            healing_time_bands(card, [1.0], T_LAB, **kw)


def test_heal_band_on_the_command_line(card, tmp_path, capsys):
    import json

    from plgafit.card import write_card
    from plgafit.cli import main

    path = tmp_path / "card.json"
    write_card(card, path)
    pore = ["--volume", "91.6um3", "--aspect", "0.357", "--H0", "25um", "--level", "linear"]
    argv = ["heal", "--card", str(path), *pore, "--temperature", "40:60:10"]
    assert main([*argv, "--band", "95", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [e["temperature_C"] for e in out] == [40.0, 50.0, 60.0]
    for entry in out:
        b, t = entry["band"], entry["healing"][0]["t_s"]
        assert b["bands_percent"] == [95.0] and b["method"] == "mc"
        # the point prediction lies inside its own band, near the median (heavy-tailed γ
        # draws at dof 1 make the median differ from the point by well under 1 %)
        assert b["low_s"]["95"][0] < t < b["high_s"]["95"][0]
        assert b["median_s"][0] == pytest.approx(t, rel=0.01)
    assert main([*argv, "--band", "68", "--band-method", "linear"]) == 0
    assert "68 %" in capsys.readouterr().out
    history = tmp_path / "h.csv"
    history.write_text("time [s],temperature [°C]\n0,50\n600,60\n", encoding="utf-8")
    assert main(["heal", "--card", str(path), *pore, "--history", str(history), "--band", "95",
                 "--json"]) == 0
    entry = json.loads(capsys.readouterr().out)[0]
    t = entry["healing"][0]["t_s"]
    assert entry["band"]["low_s"]["95"][0] < t < entry["band"]["high_s"]["95"][0]
    assert main(["heal", "--gamma-over-eta", "1e-9", *pore, "--temperature", "50",
                 "--band", "95"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--band" in err


def test_an_exactly_known_quantity_gives_a_band_from_the_others(card):
    # exact data give a stderr of 0 (BAD_INPUTS.md N8): that block is singular (Cholesky
    # refused it, a traceback); it now draws nothing, and the band comes from the other blocks
    c = copy.deepcopy(card)
    c["surface"]["gamma"]["stderr"] = 0.0
    mc = healing_time_bands(c, [1.0], T_LAB, n=200_000, seed=5, bands=[68.0])
    mu = MaterialUncertainty.from_card(c)
    assert mu.cov[0, 0] == 0.0
    w = np.log(np.array(mc["high_s"]["68"]) / np.array(mc["low_s"]["68"]))[:, 0]
    assert np.all(np.isfinite(w)) and np.all(w > 0)


# ---- along a temperature history ------------------------------------------------------------


def test_a_hold_as_a_history_gives_the_isothermal_bands(card):
    from plgafit.healing import TemperatureHistory
    from plgafit.healing.uncertainty.bands import history_time_bands

    T = ZERO_CELSIUS + 50.0
    iso = healing_time_bands(card, [1.0, 2.0], [T], n=5_000, seed=4)
    along = history_time_bands(card, [1.0, 2.0], TemperatureHistory.isothermal(T), n=5_000,
                               seed=4)
    # the same draws, each solved in closed form in both: equal to rounding
    np.testing.assert_allclose(along["median_s"], iso["median_s"][0], rtol=1e-12)
    np.testing.assert_allclose(along["high_s"]["95"], iso["high_s"]["95"][0], rtol=1e-12)


def _step_history():
    from plgafit.healing import TemperatureHistory

    # 2 h at 45 °C, a 20 min ramp to 55 °C, then held: the target is reached in the hold
    return TemperatureHistory((0.0, 7200.0, 8400.0), (ZERO_CELSIUS + 45.0, ZERO_CELSIUS + 45.0,
                                                      ZERO_CELSIUS + 55.0))


def test_the_first_order_band_along_a_history_is_the_finite_difference_of_the_time(card):
    # Independent reference: perturb each card value, solve the time with the deterministic
    # TemperatureHistory.time_at, and form ∂ ln t/∂p by central differences; σ = √(gᵀΣg)
    from plgafit.healing import FlowLaw
    from plgafit.healing.uncertainty.bands import _linear_along, _pieces

    history = _step_history()
    mu = MaterialUncertainty.from_card(card)
    law = FlowLaw.from_card(card)
    xi = float(law.rate(ZERO_CELSIUS + 45.0)) * 3.0 * 3600.0  # reached an hour into the hold
    t0 = float(history.time_at(law, xi)[0])

    def time_with(vec):
        c = copy.deepcopy(card)
        c["surface"]["gamma"]["value"] = vec[0]
        v = c["viscoelastic"]
        v["E_r"]["value"], v["E_s"]["value"] = vec[1], vec[4]
        v["tau_m"]["at_T_ref"]["value"], v["tau_m"]["Q"]["value"] = math.exp(vec[2]), vec[3]
        v["tau_s"]["at_T_ref"]["value"], v["tau_s"]["Q"]["value"] = math.exp(vec[5]), vec[6]
        return float(history.time_at(FlowLaw.from_card(c), xi)[0])

    g = np.empty(mu.mean.size)
    for j in range(g.size):
        h = 1e-5 * max(abs(mu.mean[j]), 1.0)
        up, down = mu.mean.copy(), mu.mean.copy()
        up[j] += h
        down[j] -= h
        g[j] = (math.log(time_with(up)) - math.log(time_with(down))) / (2 * h)
    sd_fd = math.sqrt(g @ mu.cov @ g)
    edges, nodes, weights = _pieces(history)
    sd, _ = _linear_along(mu, np.array([t0]), edges, nodes, weights, history,
                          float(history.temperatures[-1]))
    # the pieces' 8-point quadrature is exact to rounding; central differences with h = 1e-5
    # relative carry O(h²) and rounding/h ≈ 1e-11, so 1e-5 is ample
    assert sd[0] == pytest.approx(sd_fd, rel=1e-5)


@pytest.mark.slow  # a statistical study: Monte Carlo bands against first order
def test_monte_carlo_and_linear_agree_along_a_history_for_small_normal_inputs(card):
    from plgafit.healing import FlowLaw
    from plgafit.healing.uncertainty.bands import history_time_bands

    c = _normal_small(card, scale=0.5)
    history = _step_history()
    law = FlowLaw.from_card(c)
    xi = [float(law.rate(ZERO_CELSIUS + 45.0)) * h * 3600.0 for h in (1.0, 3.0)]  # in the
    # first hold, and in the last one after the ramp
    mc = history_time_bands(c, xi, history, n=200_000, seed=8, bands=[95.0])
    lin = history_time_bands(c, xi, history, method="linear", bands=[95.0])
    w_mc = np.log(np.array(mc["high_s"]["95"]) / np.array(mc["low_s"]["95"]))
    w_lin = np.log(np.array(lin["high_s"]["95"]) / np.array(lin["low_s"]["95"]))
    # as for the isothermal bands: 5 % on the width, with 200,000 draws' 0.5 % sampling error
    np.testing.assert_allclose(w_mc, w_lin, rtol=0.05)
    # the nominal time is the deterministic solution of the same history
    np.testing.assert_allclose(lin["median_s"], history.time_at(law, xi), rtol=1e-6)
