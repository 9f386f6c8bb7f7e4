"""A card that passes the schema but contradicts itself is refused, with its JSON pointer and
both values (issue 18 §2; BAD_INPUTS.md V14). Each of these gave a healing time before: a T_ref
of 500 K gave 7.5e15 s instead of 2.2e4 s, a flipped sign healed 20x too fast."""

from __future__ import annotations

import math

import pytest

from plgafit.card import validate_card
from plgafit.cli import main
from plgafit.errors import CardError


def _edit(card, how):
    g = card["viscoelastic"]["tau_m"]
    if how == "T_ref":
        g["T_ref"]["value"] = 500.0  # the group was fitted at 313-338 K
    elif how == "sign":
        g["sign"] = -1
    elif how == "prefactor":
        g["prefactor"]["value"] *= 2.0
    elif how == "subnormal":
        card["surface"]["gamma"]["stderr"] = 1e-320
    return card


@pytest.mark.parametrize(("how", "pointer", "words"), [
    ("T_ref", "/viscoelastic/tau_m/T_ref", "outside the group's own fitted range"),
    ("sign", "/viscoelastic/tau_m/sign", "expected 1"),
    ("prefactor", "/viscoelastic/tau_m/prefactor", "expected the two to agree"),
    ("subnormal", "/surface/gamma/stderr", "subnormal"),
])
def test_V14_a_self_contradictory_card_is_refused_with_its_pointer(example, how, pointer, words):
    card = example.card()
    validate_card(card)  # the shipped card is consistent
    with pytest.raises(CardError, match=words) as caught:
        validate_card(_edit(card, how))
    assert pointer in str(caught.value)


def test_V14_heal_refuses_the_card_that_validate_card_refuses(example, tmp_path, capsys):
    import json

    path = tmp_path / "card.json"
    path.write_text(json.dumps(_edit(example.card(), "T_ref")), encoding="utf-8")
    argv = ["heal", "--card", str(path), "--a0", "2.5um", "--b0", "7um", "--H0", "25um",
            "--temperature", "50"]
    assert main(argv) == 1
    assert "/viscoelastic/tau_m/T_ref" in capsys.readouterr().err


def test_the_consistency_rule_holds_for_the_prefactor_the_card_writes(example):
    # the reference: ln τ0 = ln τ(T_ref) − Q/(R T_ref), Eq. 2 written out here, for every group
    card = example.card()
    for section, name in (("viscoelastic", "tau_m"), ("solvent", "rate")):
        g = card[section][name]
        ln0 = math.log(g["at_T_ref"]["value"]) - g["sign"] * g["Q"]["value"] / (
            8.314462618 * g["T_ref"]["value"])
        # 17-digit values through exp and log: a few ulps of ln τ0 (|ln τ0| up to ~70)
        assert math.log(g["prefactor"]["value"]) == pytest.approx(ln0, abs=1e-10)
