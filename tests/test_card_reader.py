"""The typed card reader (issue 19): one decoding of the card for every consumer, which names
every missing pointer at once and raises the card's error class."""

import copy
import math

import pytest

from plgafit.card import Card, read
from plgafit.constants import R
from plgafit.errors import CardError, PlgafitError, UsageError
from plgafit.healing import FlowLaw


@pytest.fixture(scope="module")
def card(annealed_example):
    return annealed_example.card()


def test_a_card_without_what_healing_needs_lists_every_missing_pointer(card):
    bad = copy.deepcopy(card)
    del bad["surface"]["gamma"]
    del bad["viscoelastic"]["tau_m"]["T_ref"]
    with pytest.raises(CardError) as err:
        FlowLaw.from_card(bad)
    text = str(err.value)
    # both at once, with their pointers, and what needs them
    assert "lacks /surface/gamma, /viscoelastic/tau_m/T_ref/value: healing needs" in text
    # a data error (exit 1), not a usage error (exit 2) as before
    assert not isinstance(err.value, UsageError) and err.value.exit_code == 1


def test_an_annealed_states_missing_pointer_names_the_state(card):
    bad = copy.deepcopy(card)
    del bad["annealed"][1]["viscoelastic"]["E_r"]
    from plgafit.healing.material.annealing import AnnealedMaterial

    with pytest.raises(CardError, match="lacks /annealed/1/viscoelastic/E_r:"):
        AnnealedMaterial.from_card(bad)


def test_a_prony_series_needs_the_sls_arm_and_says_so_once(card):
    from plgafit.pipeline import prony_at

    bad = copy.deepcopy(card)
    del bad["viscoelastic"]["E_s"], bad["viscoelastic"]["tau_s"]
    with pytest.raises(CardError, match="lacks /viscoelastic/E_s, /viscoelastic/tau_s:"):
        prony_at(bad, 330.0)
    assert isinstance(CardError("x"), PlgafitError)


def test_the_views_values_are_the_cards_in_si(card):
    view = read(card)
    assert read(view) is view and isinstance(view, Card)
    m = view.material()
    v = card["viscoelastic"]
    assert m.gamma.value == card["surface"]["gamma"]["value"] and m.arm
    assert m.E_r.pointer == "/viscoelastic/E_r" and m.E_r.unit == "Pa"
    # Eq. 2 centred on T_ref: ln tau(T) = ln tau_ref + (Q/R)(1/T - 1/T_ref), from the law
    Q, ln_ref, T_ref = m.tau_m.law()
    T = 330.0
    direct = math.log(v["tau_m"]["at_T_ref"]["value"]) + v["tau_m"]["Q"]["value"] / R * (
        1 / T - 1 / v["tau_m"]["T_ref"]["value"])
    assert ln_ref + Q / R * (1 / T - 1 / T_ref) == pytest.approx(direct, rel=1e-14)  # rounding
    rate = view.solvent().rate
    assert rate.sign == -1 and rate.law()[0] == -rate.Q.value   # a rate falls as 1/T grows
    labels = [s.label for s in view.states()]
    assert labels == ["0.5 h at 65 °C", "1 h at 65 °C", "2 h at 65 °C"]
    assert view.states()[2].card.material().E_r.pointer == "/annealed/2/viscoelastic/E_r"


def test_a_stderr_is_unscaled_by_the_t_quantile_of_its_dof():
    # CARD.md: the card states stderr * t(0.977, dof)/z(0.977); sd undoes it. scipy.stats is the
    # independent computation of the quantiles (the reader uses scipy.special).
    from scipy import stats

    view = read({"surface": {"gamma": {"value": 0.03, "unit": "N/m", "stderr": 0.002,
                                       "dof": 4}}})
    q = view.quantity("/surface/gamma", "a test")
    p = stats.norm.cdf(2.0)
    assert q.sd == pytest.approx(0.002 / (stats.t.ppf(p, 4) / stats.norm.ppf(p)), rel=1e-12)
    assert view.find("/surface/contact_angle") is None
    with pytest.raises(CardError, match="a material card is a JSON object, not list"):
        read([1, 2])
