"""The alias table of :mod:`plgafit.io.columns`: each alias once, spellings folded by _norm."""

from __future__ import annotations

import pytest

from plgafit.io.columns import LABELS, QUANTITIES, _norm, find_column


@pytest.mark.parametrize(
    ("quantity", "aliases"),
    [(q, a) for q, (_, a) in QUANTITIES.items()] + list(LABELS.items()),
)
def test_no_alias_is_listed_twice(quantity, aliases):
    # Names are compared after _norm(), so 'ca_left' and 'ca left' are one alias: a second
    # spelling can never match a column the first did not.
    normed = [_norm(a) for a in aliases]
    repeated = sorted({a for a in normed if normed.count(a) > 1})
    assert not repeated, f"{quantity}: {repeated}"


@pytest.mark.parametrize(
    ("name", "quantity"),
    [("CA_left", "angle_left"), ("Theta_Right", "angle_right"), ("Angle_Left", "angle_left"),
     ("tan_delta", "tan_delta"), ("E_loss", "loss"), ("CA(M)", "angle")],
)
def test_underscore_and_case_spellings_still_match(name, quantity):
    assert find_column(["Sample", name], quantity) == 1
