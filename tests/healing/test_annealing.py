"""The solvent state X(t) along a temperature history (issue 11 §1.1; paper Eq. 14).

References: Eq. 14 itself for a hold, the closed form of a stepped history, and
scipy.integrate.quad of A(T(t)) for a ramp.
"""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
import pytest

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import CardError, ExtrapolationWarning, UsageError
from plgafit.healing import TemperatureHistory
from plgafit.healing.material.annealing import SolventKinetics
from tests.conftest import EXAMPLE
from tests.healing.conftest import xi85

R = 8.314462618


@pytest.fixture(scope="module")
def kinetics(example):
    card = example.card()
    return SolventKinetics.from_card(card), card


def _A(card, T):
    """A(T) written out from the card's group (Eq. 2 for a rate), independently of the code."""
    g = card["solvent"]["rate"]
    return g["at_T_ref"]["value"] * math.exp(-g["Q"]["value"] / R
                                             * (1.0 / T - 1.0 / g["T_ref"]["value"]))


def test_a_hold_is_eq_14(kinetics):
    kin, card = kinetics
    T = ZERO_CELSIUS + 55.0
    t = np.array([0.0, 60.0, 600.0, 3600.0, 8 * 3600.0])
    X = kin.lost(TemperatureHistory.isothermal(T), t)
    # one segment, integrated exactly (a hold): rounding only
    np.testing.assert_allclose(X, 1.0 - np.exp(-_A(card, T) * t), rtol=1e-12, atol=1e-15)
    left = kin.solvent_left(TemperatureHistory.isothermal(T), t)
    # C1 e^(-A t), not C1 (1 - X): the latter cancels when X nears 1 (8 h at 55 °C)
    np.testing.assert_allclose(left, card["solvent"]["C1"]["value"] * np.exp(-_A(card, T) * t),
                               rtol=1e-12)


def test_steps_add_their_exposures(kinetics):
    kin, card = kinetics
    T1, T2 = ZERO_CELSIUS + 50.0, ZERO_CELSIUS + 65.0
    history = TemperatureHistory.steps([(1800.0, T1), (3600.0, T2)])
    t = np.array([900.0, 1800.0, 2700.0, 5400.0])
    exposure = np.where(t <= 1800.0, _A(card, T1) * t,
                        _A(card, T1) * 1800.0 + _A(card, T2) * (t - 1800.0))
    np.testing.assert_allclose(kin.lost(history, t), -np.expm1(-exposure), rtol=1e-12)


def test_a_ramp_matches_quadrature(kinetics):
    from scipy.integrate import quad

    kin, card = kinetics
    # 50 -> 65 °C at 1 K/min, then held: inside the fitted 50-65 °C of the TGA holds
    T0, T1, rate = ZERO_CELSIUS + 50.0, ZERO_CELSIUS + 65.0, 1.0 / 60.0
    history = TemperatureHistory.ramp(T0, rate, T1)
    for t in (300.0, 900.0, 3000.0):
        exact, _ = quad(lambda s: _A(card, float(history.temperature(s))), 0.0, t,
                        epsabs=0.0, epsrel=1e-13, limit=200)
        # 16-point Gauss-Legendre per kelvin of ramp: rounding-level for a smooth rate
        assert kin.lost(history, t)[0] == pytest.approx(-math.expm1(-exact), rel=1e-10)


def test_the_state_of_an_anneal_at_65_C(kinetics):
    kin, card = kinetics
    A65 = _A(card, ZERO_CELSIUS + 65.0)
    for hours in (0.5, 1.0, 2.0):
        assert kin.state_of_anneal(hours, ZERO_CELSIUS + 65.0) == pytest.approx(
            -math.expm1(-A65 * 3600 * hours), rel=1e-12)
    # the paper's films: after 2 h at 65 °C over 99 % of the escapable solvent is gone
    # (PHYSICS.md §4: the properties of Table 2 stop changing between 1 and 2 h)
    assert kin.state_of_anneal(2.0, ZERO_CELSIUS + 65.0) > 0.99


def test_outside_the_fitted_holds_warns_and_bad_values_are_refused(kinetics):
    kin, _ = kinetics
    with pytest.warns(ExtrapolationWarning, match="outside its fitted range"):
        kin.lost(TemperatureHistory.isothermal(ZERO_CELSIUS + 37.0), 3600.0)
    with pytest.raises(UsageError):
        SolventKinetics(C1=1.5, rate_law=kin.rate_law)
    with pytest.raises(UsageError):
        kin.state_of_anneal(-1.0, ZERO_CELSIUS + 65.0)
    # the card's error class, every missing pointer at once (issue 19)
    with pytest.raises(CardError, match="lacks /solvent/C1, /solvent/rate:"):
        SolventKinetics.from_card({"solvent": {}})


# ---- annealed states and the coupled prediction (issue 11 §1.3-1.4) -------------------------

ANNEALED = EXAMPLE.parent / "plga-annealed"


def test_the_property_model_is_each_state_at_its_X_and_linear_between(material):
    T = ZERO_CELSIUS + np.array([40.0, 52.0, 65.0])
    for X, law in zip(material.X, material.laws, strict=True):
        expected = math.log(law.gamma) - law.ln_viscosity(T)
        np.testing.assert_allclose(material.ln_rate(T, X), expected, rtol=1e-13)
    a, b = material.laws[0], material.laws[1]
    mid = 0.5 * (material.X[0] + material.X[1])
    ln_mu = 0.5 * (a.ln_viscosity(T) + b.ln_viscosity(T))
    np.testing.assert_allclose(material.ln_rate(T, mid),
                               math.log(0.5 * (a.gamma + b.gamma)) - ln_mu, rtol=1e-13)
    # beyond the last state the film is held there
    np.testing.assert_allclose(material.ln_rate(T, 1.0), material.ln_rate(T, material.X[-1]))


def test_the_coupled_time_solves_the_integral_it_states(material):
    from scipy.integrate import quad
    from scipy.optimize import brentq

    T = ZERO_CELSIUS + 55.0
    A = float(material.kinetics.rate(T))
    xi = xi85(2.5e-6)

    # the kinks of the integrand: where X(t) = 1 − e^(−A t) (a hold, Eq. 14) passes a state
    kinks = [-math.log1p(-X) / A for X in material.X[1:]]

    def xi_of(t):  # adaptive quadrature, told where the kinks are
        f = lambda s: math.exp(float(material.ln_rate(T, -math.expm1(-A * s))))  # noqa: E731
        inside = [k for k in kinks if k < t]
        return quad(f, 0.0, t, epsabs=0.0, epsrel=1e-12, limit=400, points=inside or None)[0]

    t_ref = brentq(lambda t: xi_of(t) - xi, 1.0, 1e7, xtol=1e-9, rtol=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        t = material.time_at(TemperatureHistory.isothermal(T), xi)[0]
    # 8-point Gauss-Legendre on smooth pieces at most 5 % wide, against quad at 1e-12: the
    # two agree to far below 1e-9
    assert t == pytest.approx(t_ref, rel=1e-9)


def test_coupled_times_lie_between_the_extremes_and_move_with_temperature(material):
    # PHYSICS.md §4: solvent escape (55 kJ/mol) is less activated than flow, so at low T the
    # film anneals long before it heals (the coupled time is the annealed one), and the higher
    # T, the more of the healing happens before the solvent has gone.
    xi = xi85(2.5e-6)
    position = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        for Tc in (40.0, 45.0, 50.0, 55.0, 60.0, 65.0):
            T = ZERO_CELSIUS + Tc
            t_none = xi / float(material.law("none").rate(T))
            t_full = xi / float(material.law("full").rate(T))
            t = material.time_at(TemperatureHistory.isothermal(T), xi)[0]
            assert min(t_none, t_full) < t < max(t_none, t_full), Tc
            position.append(math.log(t / t_none) / math.log(t_full / t_none))
    assert all(b < a for a, b in itertools.pairwise(position))
    # at 40 °C the solvent is gone (X > 0.999) within 11 h of a 81 h heal: the coupled time
    # is the annealed one to the share of ξ gathered in those first hours, under 1 %
    assert position[0] > 0.98


def test_a_pore_that_heals_before_the_solvent_leaves_keeps_the_unannealed_time(material):
    # At 65 °C the solvent leaves in 1/A ≈ 18 min. A Fig. 9 pore heals in 9 min, so it anneals
    # on the way (coupled 46 min, between 9 and 69 min); a pore 1000 times smaller heals in
    # half a second, when X ≈ 5e-4, and keeps the unannealed time: ln t moves by
    # X/X_1 × ln(μ_1/μ_0) ≈ 6e-4 × 2.6, so 0.5 % is the bound.
    T = ZERO_CELSIUS + 65.0
    xi = xi85(2.5e-9)
    t_none = xi / float(material.law("none").rate(T))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        t = material.time_at(TemperatureHistory.isothermal(T), xi)[0]
    assert t == pytest.approx(t_none, rel=5e-3)


def test_heal_annealing_modes_on_the_command_line(annealed_card, tmp_path, capsys):
    import json

    from plgafit.card import write_card
    from plgafit.cli import main

    path = tmp_path / "card.json"
    write_card(annealed_card, path)
    argv = ["heal", "--card", str(path), "--volume", "91.6um3", "--aspect", "0.357", "--H0",
            "25um", "--temperature", "50", "--level", "table", "--json"]
    times = {}
    for mode in (None, "none", "full", "coupled"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExtrapolationWarning)
            assert main(argv + ([] if mode is None else ["--annealing", mode])) == 0
        entry = json.loads(capsys.readouterr().out)[0]
        assert entry["annealing"]["mode"] == (mode or "coupled")  # coupled by default
        times[mode] = entry["healing"][0]["t_s"]
    assert times[None] == times["coupled"]
    assert times["none"] < times["coupled"] < times["full"]
    plain = tmp_path / "plain.json"
    write_card({k: v for k, v in annealed_card.items() if k != "annealed"}, plain)
    assert main(["heal", "--card", str(plain), *argv[3:], "--annealing", "full"]) == 2
    assert "holds no annealed states" in capsys.readouterr().err


def test_bands_of_the_fully_annealed_state_come_from_its_own_uncertainties(annealed_card,
                                                                           tmp_path, capsys):
    import json

    from plgafit.card import write_card
    from plgafit.cli import main
    from plgafit.healing import FlowLaw
    from plgafit.healing.uncertainty.bands import healing_time_bands

    path = tmp_path / "card.json"
    write_card(annealed_card, path)
    argv = ["heal", "--card", str(path), "--volume", "91.6um3", "--aspect", "0.357", "--H0",
            "25um", "--temperature", "50", "--level", "table", "--json", "--band", "95"]
    assert main([*argv, "--annealing", "full"]) == 0
    entry = json.loads(capsys.readouterr().out)[0]
    last = max(annealed_card["annealed"], key=lambda s: s["hours"])  # 2 h: the highest X
    state = {"surface": last["surface"], "viscoelastic": last["viscoelastic"]}
    xi = entry["healing"][0]["t_s"] * float(FlowLaw.from_card(state).rate(ZERO_CELSIUS + 50.0))
    ref = healing_time_bands(state, [xi], [ZERO_CELSIUS + 50.0], n=10_000, seed=0, bands=[95])
    # the 2 h state's γ (25.3 ± 3.2 mN/m, dof 1) sets this band, not the card's
    assert entry["band"]["high_s"]["95"][0] == pytest.approx(ref["high_s"]["95"][0][0],
                                                             rel=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        assert main([*argv, "--annealing", "coupled"]) == 0
    entry = json.loads(capsys.readouterr().out)[0]
    band, t = entry["band"], entry["healing"][0]["t_s"]
    assert "solvent" in band["source"]
    assert band["low_s"]["95"][0] < t < band["high_s"]["95"][0]


@pytest.mark.slow  # nested adaptive quadrature: a reference computed from scratch
def test_the_coupled_time_along_a_ramp_solves_the_integral_it_states(material):
    from scipy.integrate import IntegrationWarning, quad
    from scipy.optimize import brentq

    h = TemperatureHistory.ramp(ZERO_CELSIUS + 20.0, 0.01, ZERO_CELSIUS + 70.0)
    end = h.times[-1]

    def A(t):
        return float(material.kinetics.rate(h.temperature(t)))

    def exposure(t):  # ∫A dt by adaptive quadrature, held after the ramp
        inside = quad(A, 0.0, min(t, end), epsabs=0.0, epsrel=1e-12, limit=400)[0]
        return inside + A(end) * max(t - end, 0.0)

    def rate(t):
        X = -math.expm1(-exposure(t))
        return math.exp(float(material.ln_rate(h.temperature(t), X)))

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        # quad says when rounding keeps it from its 1e-11: still a thousand times below 1e-8
        warnings.simplefilter("ignore", IntegrationWarning)
        for xi in (3e-8, xi85(2.5e-6)):
            t = material.time_at(h, xi)[0]
            ref = brentq(lambda s, xi=xi: quad(rate, 0.0, s, epsabs=0.0, epsrel=1e-11,
                                               limit=400)[0] - xi, 0.9 * t, 1.1 * t,
                         rtol=1e-13)
            # inside a piece (at most 0.25 K of the ramp) ∫A dt is taken with A exponential in
            # t: measured 1.5e-9 at worst; the pieces' starts are the history's exact ∫A dt
            assert t == pytest.approx(ref, rel=1e-8)


# ---- bands of the coupled prediction (issue 11 §3 with §1.4) ---------------------------------

def _card_of_draw(card: dict, model, row: np.ndarray) -> dict:
    """The card with every uncertain quantity set to one parameter row of
    :class:`~plgafit.healing.uncertainty.inputs.CoupledUncertainty` (the inverse of its layout)."""
    import copy

    c = copy.deepcopy(card)
    sections = [c, *c["annealed"]]
    for sec, mu, off in zip(sections, model.states, model.offsets[:-1], strict=True):
        x = dict(zip(mu.names, row[off:off + mu.mean.size], strict=True))
        sec["surface"]["gamma"]["value"] = x["gamma"]
        v = sec["viscoelastic"]
        v["E_r"]["value"] = x["E_r"]
        for tag, E in (("m", None), ("s", "E_s")):
            if f"Q_{tag}" not in x:
                continue
            g = v[f"tau_{tag}"]
            g["Q"]["value"] = x[f"Q_{tag}"]
            g["at_T_ref"]["value"] = math.exp(x[f"ln_tau_{tag}_ref"])
            if E:
                v[E]["value"] = x[E]
    r = c["solvent"]["rate"]
    r["Q"]["value"] = row[model.offsets[-1] + 1]
    r["at_T_ref"]["value"] = math.exp(row[model.offsets[-1]])
    return c


def test_coupled_times_of_any_draw_are_the_scalar_coupled_solution(annealed_card):
    """The bands' draws on pieces shared by all rows, against AnnealedMaterial.time_at (the same
    integrator for one material, on pieces cut exactly at its own kinks and checked against
    adaptive quadrature above and below) for the card's values and for drawn materials, whose
    states' order in X and solvent rate differ from the card's."""
    from plgafit.healing.material.annealing import AnnealedMaterial
    from plgafit.healing.uncertainty.inputs import CoupledUncertainty

    model = CoupledUncertainty.from_card(annealed_card)
    rows = np.vstack([model.mean, model.draws(6, np.random.default_rng(3))])
    xi = np.array([1e-8, 1e-7, xi85(2.5e-6)])
    histories = [TemperatureHistory.isothermal(ZERO_CELSIUS + T) for T in (40.0, 50.0, 65.0)]
    histories.append(TemperatureHistory.ramp(ZERO_CELSIUS + 20.0, 0.01, ZERO_CELSIUS + 70.0))
    worst = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        for h in histories:
            fast = model.times(rows, xi, h)
            for row, t in zip(rows, fast, strict=True):
                ref = AnnealedMaterial.from_card(_card_of_draw(annealed_card, model, row))
                worst = max(worst, float(np.max(np.abs(t / ref.time_at(h, xi) - 1.0))))
    # the kinks where X passes a state fall inside a piece of ratio 1.25 in time: a jump in
    # d ln r/dX integrated by 8 points leaves ~1e-4 of that piece (measured 2.9e-4 worst);
    # 1e-3 is a tenth of the narrowest 68 % band of the shipped card (±3 %)
    assert worst < 1e-3


@pytest.mark.slow  # a statistical study: Monte Carlo bands against first order
def test_coupled_monte_carlo_and_linear_bands_agree_for_small_normal_inputs(annealed_card):
    import copy

    from plgafit.healing.uncertainty.bands import coupled_time_bands

    c = copy.deepcopy(annealed_card)
    for sec in [c, *c["annealed"]]:
        for q in (sec["surface"]["gamma"], sec["viscoelastic"]["E_r"],
                  sec["viscoelastic"].get("E_s")):
            if q is not None:
                q.pop("dof", None)
                q["stderr"] *= 0.05
        for key in ("tau_m", "tau_s"):
            g = sec["viscoelastic"].get(key)
            if g is not None:
                g["Q"].pop("dof", None)
                g["at_T_ref"].pop("dof", None)
                g["Q"]["stderr"] *= 0.05
                g["ln_at_T_ref_stderr"] *= 0.05
    r = c["solvent"]["rate"]
    r["Q"].pop("dof", None)
    r["at_T_ref"].pop("dof", None)
    r["Q"]["stderr"] *= 0.05
    r["ln_at_T_ref_stderr"] *= 0.05
    xi = [xi85(2.5e-6)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        for T in (45.0, 60.0):
            h = TemperatureHistory.isothermal(ZERO_CELSIUS + T)
            # the parameters' propagation alone: the law between the states held at ln mu
            # (its own spread is uniform in p, which no first-order Gaussian band matches)
            mc = coupled_time_bands(c, xi, h, n=20_000, seed=2, bands=[95.0], between="ln_mu")
            lin = coupled_time_bands(c, xi, h, method="linear", bands=[95.0], between="ln_mu")
            w_mc = math.log(mc["high_s"]["95"][0] / mc["low_s"]["95"][0])
            w_lin = math.log(lin["high_s"]["95"][0] / lin["low_s"]["95"][0])
            # normal inputs at 5 % of the card's stderr: first order is exact to O(σ²) and the
            # sampling error of a 95 % width from 20,000 draws is ~1.5 %: 5 % (issue 11 §3)
            assert w_mc == pytest.approx(w_lin, rel=0.05)


def test_coupled_bands_of_the_shipped_card_bracket_the_coupled_time(material, annealed_card):
    from plgafit.healing.uncertainty.bands import coupled_time_bands

    xi = [xi85(2.5e-6)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        for T in (40.0, 65.0):
            h = TemperatureHistory.isothermal(ZERO_CELSIUS + T)
            t = material.time_at(h, xi)[0]
            b = coupled_time_bands(annealed_card, xi, h, n=10_000, seed=0)
            lo68, hi68 = b["low_s"]["68"][0], b["high_s"]["68"][0]
            lo95, hi95 = b["low_s"]["95"][0], b["high_s"]["95"][0]
            assert lo95 < lo68 < t < hi68 < hi95
            # the median of the draws sits near the card's own time: the inputs are symmetric
            # in log space, so only the curvature of ln t moves it (a few % of the 68 % band)
            assert abs(math.log(b["median_s"][0] / t)) < 0.25 * math.log(hi68 / lo68)
