"""The solvent state X(t) along a temperature history (issue 11 §1.1; paper Eq. 14).

References: Eq. 14 itself for a hold, the closed form of a stepped history, and
scipy.integrate.quad of A(T(t)) for a ramp.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import ExtrapolationWarning, PlgafitWarning, UsageError
from plgafit.healing import TemperatureHistory
from plgafit.healing.annealing import SolventKinetics
from plgafit.pipeline import characterize
from tests.conftest import EXAMPLE

R = 8.314462618


@pytest.fixture(scope="module")
def kinetics():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        card = characterize([EXAMPLE])[0]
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
    with pytest.raises(UsageError, match="/solvent/C1"):
        SolventKinetics.from_card({"solvent": {}})
