"""Fixtures and helpers the annealing tests share: the annealed example's card and material,
and the Fig. 9-shaped pore with its reduced time to 85 % (table level, unit rate)."""

from __future__ import annotations

import pytest

from plgafit.healing import FlowLaw, PoreGeometry, TemperatureHistory, heal


@pytest.fixture(scope="module")
def annealed_card(annealed_example):
    return annealed_example.card()


@pytest.fixture(scope="module")
def material(annealed_card):
    from plgafit.healing.material.annealing import AnnealedMaterial

    return AnnealedMaterial.from_card(annealed_card)


def fig9_pore(a0: float = 2.5e-6) -> PoreGeometry:
    """The Fig. 9 shape (a0/b0 = 2.5/7, H0 = 10 a0), scaled to ``a0``."""
    return PoreGeometry(a0, a0 * 7 / 2.5, 25e-6 * a0 / 2.5e-6)


def xi85(a0: float = 2.5e-6) -> float:
    """The reduced time (m) of :func:`fig9_pore` to 85 % healed, table level."""
    return heal(fig9_pore(a0), FlowLaw(gamma_over_eta=1.0),
                TemperatureHistory.isothermal(300.0), level="table").xi[0]
