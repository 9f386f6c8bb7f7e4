"""The law between annealed states, the monotone property model, and what heal says of them
(issue 21 §2-3; PHYSICS.md §4).

The laws are checked against their closed forms written here with math, the monotone fit
against isotonic regressions solved by hand, and the coupled times against an adaptive
quadrature of γ/μ along the hold's X(t) = 1 − e^(−At) with μ between the states written
directly. The card is data/plga-annealed's (its Table 2 states are not monotone in X).
"""

from __future__ import annotations

import copy
import math
import warnings

import numpy as np
import pytest

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import ExtrapolationWarning
from plgafit.healing import TemperatureHistory
from plgafit.models.between_states import ln_mu_between, monotone_states
from tests.healing.conftest import fig9_pore, xi85

T65 = ZERO_CELSIUS + 65.0


@pytest.mark.parametrize("p", [1.0, -1.0, 0.0, 0.37, 1e-10])
def test_each_law_is_the_power_mean_of_the_two_states(p):
    lo, hi = 3.0, 7.5   # ln mu of the states
    w = np.array([0.0, 0.1, 0.5, 0.9, 1.0])
    if abs(p) < 1e-9:   # the limit: ln mu linear
        expected = lo + w * (hi - lo)
    else:
        expected = np.log((1 - w) * math.exp(p * lo) + w * math.exp(p * hi)) / p
    # the closed form against its log-sum-exp evaluation: rounding only (1e-13); the p = 1e-10
    # case is the limit within p (hi - lo)^2 / 8 = 2.5e-9 of the power mean
    np.testing.assert_allclose(ln_mu_between(lo, hi, w, p), expected, rtol=1e-13,
                               atol=3e-9 if 0 < abs(p) < 1e-9 else 0)


def test_the_laws_do_not_overflow_between_states_decades_apart():
    # ln mu 700 apart: e^(p delta) is beyond a double, the log-sum-exp is not
    out = ln_mu_between(0.0, 800.0, 0.5, np.array([1.0, -1.0, 0.0]))
    np.testing.assert_allclose(out, [800.0 + math.log(0.5), -math.log(0.5), 400.0], rtol=1e-14)
    assert np.all(np.isfinite(out))


@pytest.mark.parametrize("y,w,expected", [
    ([1.0, 3.0, 2.0, 4.0], [1, 1, 1, 1], [1.0, 2.5, 2.5, 4.0]),      # one pooled pair
    ([1.0, 3.0, 2.0], [1, 1, 3], [1.0, 2.25, 2.25]),                  # weighted: (3 + 6)/4
    ([5.0, 1.0, 2.0, 0.0], [1, 1, 1, 1], [2.0, 2.0, 2.0, 2.0]),       # all one block
    ([0.0, 1.0, 2.0], [1, 5, 1], [0.0, 1.0, 2.0]),                    # in order: unchanged
])
def test_the_monotone_fit_is_the_isotonic_regression(y, w, expected):
    # the weighted isotonic regressions solved by pooling the violators by hand
    y = np.asarray(y)[:, None]
    out = monotone_states(y, np.asarray(w, dtype=float)[:, None])
    np.testing.assert_allclose(out[:, 0], expected, rtol=1e-14)


def _coupled_by_quadrature(material, T, xi, p):
    """The coupled time of a hold at T with mu^p linear between states, by quad and brentq."""
    from scipy.integrate import quad
    from scipy.optimize import brentq

    A = float(material.kinetics.rate(T))
    X = np.asarray(material.X)
    mu = [math.exp(float(law.ln_viscosity(T))) for law in material.laws]
    gam = [law.gamma for law in material.laws]

    def rate(s):
        x = min(-math.expm1(-A * s), X[-1])
        k = min(int(np.searchsorted(X, x, side="right")) - 1, X.size - 2)
        w = (x - X[k]) / (X[k + 1] - X[k])
        m = ((1 - w) * mu[k] ** p + w * mu[k + 1] ** p) ** (1 / p) if p else \
            mu[k] ** (1 - w) * mu[k + 1] ** w
        return ((1 - w) * gam[k] + w * gam[k + 1]) / m

    kinks = [-math.log1p(-x) / A for x in X[1:]]

    def xi_of(t):
        inside = [k for k in kinks if k < t]
        return quad(rate, 0.0, t, epsabs=0.0, epsrel=1e-12, limit=400, points=inside or None)[0]

    return brentq(lambda t: xi_of(t) - xi, 1.0, 1e8, xtol=1e-9, rtol=1e-12)


@pytest.mark.parametrize("between,p", [("mu", 1.0), ("inverse_mu", -1.0)])
def test_the_coupled_time_of_each_law_solves_its_integral(material, between, p):
    xi = xi85()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        t = material.with_law(between).time_at(TemperatureHistory.isothermal(T65), xi)[0]
    # the integrator's pieces (8-point Gauss-Legendre, 5 % wide, cut at the kinks) against
    # quad at 1e-12: as for ln mu linear (test_annealing.py), far below 1e-8
    assert t == pytest.approx(_coupled_by_quadrature(material, T65, xi, p), rel=1e-8)


def test_the_65_C_band_holds_the_interpolation_spread_and_says_which_anneal_closes_it(
        annealed_card):
    # issue 21's acceptance: the coupled band at 65 °C includes the law between the states
    from plgafit.pipeline.prediction import predict

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        spread = predict(fig9_pore(), card=annealed_card, temperatures=[T65],
                         bands=[95.0]).entries[0]
        fixed = predict(fig9_pore(), card=annealed_card, temperatures=[T65], bands=[95.0],
                        between="ln_mu").entries[0]
    band, laws = spread["band"], spread["band"]["interpolation"]["times_s"]
    lo, hi = band["low_s"]["95"][0], band["high_s"]["95"][0]
    # the three laws' own times at the card's values, each an independent quadrature above
    xi = xi85()
    from plgafit.healing.material.annealing import AnnealedMaterial

    m = AnnealedMaterial.from_card(annealed_card)
    for name, p in (("mu", 1.0), ("inverse_mu", -1.0)):
        # the bands' integrator: pieces of ratio 1.25 shared by the draws, each state's kink
        # inside one (measured in test_annealing.py at under 1e-3; here 5e-5)
        assert laws[name][0] == pytest.approx(_coupled_by_quadrature(m, T65, xi, p), rel=1e-4)
    # the 95 % band holds the laws' range shrunk by the parameters' own spread (the extreme
    # laws are the ends of a uniform p, so the band reaches to within its 2.5 % tails)
    assert lo < laws["ln_mu"][0] < hi
    assert lo < 1.2 * laws["inverse_mu"][0] and hi > laws["mu"][0] / 1.2
    # with the law held, the band is the parameters' alone and much narrower: the law between
    # the states is most of the width here (the 1/mu and mu laws differ by 4.5x)
    f_lo, f_hi = fixed["band"]["low_s"]["95"][0], fixed["band"]["high_s"]["95"][0]
    assert math.log(hi / lo) > 2.0 * math.log(f_hi / f_lo)
    assert spread["band"]["interpolation"]["share_of_variance"][0] > 0.5
    gap = next(n for n in band["notes"] if "decides this time" in n)
    # the film heals in the first gap, X 0 to 0.805, which the 0.5 h anneal bounds: a state
    # at a few minutes at 65 °C closes it
    assert "unannealed and 0.5 h at 65 °C" in gap and "min at 65 °C" in gap, gap


def _slow_middle(card: dict, factor: float) -> dict:
    """The card with its 1 h state's tau_m (and so its mu) ``factor`` times the measured."""
    out = copy.deepcopy(card)
    state = next(s for s in out["annealed"] if s["hours"] == 1.0)
    g = state["viscoelastic"]["tau_m"]
    g["at_T_ref"]["value"] *= factor
    g["prefactor"]["value"] *= factor
    return out


def test_a_non_monotone_card_heals_outside_the_extremes_and_says_why(annealed_card):
    # issue 21's acceptance: a state slower than the last makes the coupled time longer than
    # both extremes; the output names the states and why
    from plgafit.healing.material.annealing import AnnealedMaterial
    from plgafit.pipeline.prediction import predict

    slow = _slow_middle(annealed_card, 30.0)
    a0, T = 10e-6, ZERO_CELSIUS + 60.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        entry = predict(fig9_pore(a0), card=slow, temperatures=[T]).entries[0]
        monotone = predict(fig9_pore(a0), card=slow, temperatures=[T],
                           monotone=True).entries[0]
    info = entry["annealing"]
    t = entry["healing"][0]["t_s"]
    none, full = info["extremes_s"]["none"][0], info["extremes_s"]["full"][0]
    # the coupled time against the quadrature of the same states, independently
    m = AnnealedMaterial.from_card(slow)
    assert t == pytest.approx(_coupled_by_quadrature(m, T, xi85(a0), 0.0), rel=1e-6)
    assert t > max(none, full) and info["outside_extremes"]
    assert not info["monotone_in_X"]
    why = info["notes"][-1]
    assert "longer than both extremes" in why and "1 h at 65 °C" in why, why
    # the monotone property model pools the slow state with the last: gamma falls and mu
    # rises with X, so the rate falls monotonically and the time lies between its own
    # extremes (the fitted end states)
    t_m, ends = monotone["healing"][0]["t_s"], monotone["annealing"]["extremes_s"]
    assert ends["none"][0] < t_m < ends["full"][0]
    assert not monotone["annealing"]["outside_extremes"]


def test_the_shipped_states_are_non_monotone_beyond_their_errors(material):
    # Table 2 itself: the 0.5 h state is the most viscous above 45 °C, by far more than the
    # synthetic data's stderr (data/plga-annealed/README.md)
    from plgafit.healing.material.property_model import non_monotone

    found = non_monotone(material, [T65])
    pairs = {(v["lower"], v["higher"]) for v in found}
    assert ("0.5 h at 65 °C", "1 h at 65 °C") in pairs
    # the truth's ratio of the two states' mu at 65 °C, from Table 2's eta_m0 and Q_m with the
    # SLS arm's small share: at least 2x (eta_m alone: e^(-45.36 + 49.80 + 49.96 - 53.35))
    v = next(v for v in found if v["higher"] == "1 h at 65 °C")
    assert v["ratio"] > 2.0 and v["z"] > 2.0


def test_the_extremes_crossing_is_where_their_rates_meet(annealed_card):
    # a 2 h state 20x faster in tau_m crosses the unannealed film inside 10-65 °C; the card's
    # own crossing against brentq on the two cards' flow laws (FlowLaw, not the draws' code),
    # and the draws' 95 % interval holds it
    from scipy.optimize import brentq

    from plgafit.healing import FlowLaw
    from plgafit.healing.uncertainty.crossing import crossing_words, extremes_crossing

    fast = copy.deepcopy(annealed_card)
    g = next(s for s in fast["annealed"] if s["hours"] == 2.0)["viscoelastic"]["tau_m"]
    g["at_T_ref"]["value"] /= 20.0
    g["prefactor"]["value"] /= 20.0
    none = FlowLaw.from_card(fast)
    full = FlowLaw.from_card(next(s for s in fast["annealed"] if s["hours"] == 2.0) | {
        k: v for k, v in fast.items() if k not in ("annealed", "viscoelastic", "surface",
                                                   "thermal")})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        T_x = brentq(lambda T: math.log(float(none.rate(T)) / float(full.rate(T))),
                     ZERO_CELSIUS + 10, ZERO_CELSIUS + 65, xtol=1e-9)
        T = ZERO_CELSIUS + np.arange(10.0, 65.01, 0.5)
        c = extremes_crossing(fast, T, n=4000)
    # linear interpolation of a smooth ln-ratio over 0.5 K: within 1e-3 K
    assert c["card_C"] == pytest.approx(T_x - ZERO_CELSIUS, abs=1e-3)
    lo, hi = c["interval_95_C"]
    assert lo < c["card_C"] < hi and c["share"] > 0.5
    assert "cross at" in crossing_words(c)
    # the shipped card's extremes do not cross (PHYSICS.md §4): under 5 % of draws do
    shipped = extremes_crossing(annealed_card, T, n=4000)
    assert shipped["card_C"] is None and shipped["share"] < 0.05
    assert "do not cross" in crossing_words(shipped)
