"""The library refuses what the CLI refuses (issue 18 §2; BAD_INPUTS.md V12, V15): one rule for
the Python API and every command. Each of these gave an answer before: 6.4e294 s, 1.0, a void."""

from __future__ import annotations

import numpy as np
import pytest

from plgafit.errors import UsageError
from plgafit.healing import FlowLaw, PoreGeometry, TemperatureHistory
from plgafit.healing.process.population import PorePopulation, heal_population

UM = 1e-6


@pytest.mark.parametrize(("make", "words"), [
    (lambda: FlowLaw(gamma_over_eta=1e-300), "gamma/eta 1e-300 is outside"),
    (lambda: FlowLaw.from_prefactor(1e10, 1e-25, 2e5), "gamma 10000000000.0 is outside"),
    (lambda: FlowLaw.from_prefactor(0.03, 1e-25, -1.0), "Q -1.0 is outside"),
    (lambda: FlowLaw.from_rate_prefactor(7.9e21, -1.0), "Q -1.0 is outside"),
])
def test_V12_a_flow_law_outside_the_plausible_range_is_refused(make, words):
    with pytest.raises(UsageError, match=words):
        make()


def _population(**kw):
    args = dict(a0=[2.5 * UM, 3 * UM], b0=[7 * UM, 7 * UM], H0=25 * UM, weight=[1.0, 2.0],
                void=False, particle=False)
    args.update(kw)
    return PorePopulation(**args)


def test_V15_void_flags_are_booleans_and_weights_must_sum_in_a_float():
    with pytest.raises(UsageError, match="void must be True/False"):
        _population(void=["no", "no"])  # 'no' made both pores internal voids
    with pytest.raises(UsageError, match="sum to more than a float holds"):
        _population(weight=[1e308, 1e308])  # the sum overflowed: every share became 0


def test_V15_the_sealed_share_at_nan_or_a_negative_time_is_refused():
    healed = heal_population(_population(), FlowLaw(gamma_over_eta=1e-12),
                             TemperatureHistory.isothermal(330.0))
    for t in (np.nan, -1.0):
        with pytest.raises(UsageError, match="sealed"):
            healed.sealed(t)  # nan gave 1.0: every pore sealed
    # the reference: with no time past, nothing has sealed; at inf, every pore covered has
    assert healed.sealed(0.0) == 0.0 and healed.sealed(np.inf) == pytest.approx(1.0)


def test_a_history_past_30000_years_is_refused():
    # a breakpoint at 1e308 s ended in an OverflowError (an internal error) in time_at
    with pytest.raises(UsageError, match="at most 1e\\+12 s"):
        TemperatureHistory((0.0, 1e308), (330.0, 340.0))


@pytest.mark.parametrize("median", [1e-300, 1e300])
def test_a_lognormal_median_outside_the_plausible_range_is_refused(median):
    # a median a0 of 1e-300 m failed inside scipy
    with pytest.raises(UsageError, match="median a0"):
        PorePopulation.lognormal(median, 1.5, aspect=0.3, H0=25 * UM)


def test_time_to_seal_with_no_pore_covered_is_inf():
    # every pore outside every level: an IndexError before
    narrow = PorePopulation([0.01 * UM], [7 * UM], [25 * UM], [1.0], [False], [False])
    healed = heal_population(narrow, FlowLaw(gamma_over_eta=1e-12),
                             TemperatureHistory.isothermal(330.0))
    assert np.all(np.isnan(healed.t_s))  # no level covers a0/b0 = 0.0014
    assert healed.time_to_seal(0.5)[0] == np.inf


@pytest.mark.parametrize(("make", "words"), [
    # H0 = 25.0 is 25 m: PoreGeometry accepted it (the CLI refuses 25 m)
    (lambda: PoreGeometry(2.5 * UM, 7 * UM, 25.0), "H0 = 25 m is outside the plausible range"),
    (lambda: PoreGeometry(1e-300, 1e-300, 25 * UM), "a0 = 1e-300 m is outside"),
    # the CLI's --volume/--aspect rule, now the type's (issue 19): the same words from both
    (lambda: PoreGeometry.from_volume(91.6e-18, 1e-300, 25 * UM),
     "aspect a0/b0 = 1e-300 is outside the plausible range 0.001-1000"),
    (lambda: PoreGeometry.from_volume(1.0, 0.357, 25 * UM), "V0 = 1.0 m3 is outside"),
    (lambda: _population(H0=25.0), "pore 1: H0 = 25 m is outside"),
    (lambda: _population(a0=[[2.5 * UM, 3 * UM]]), r"a0 is one length per pore \(1-D\)"),
    (lambda: _population(b0=[7 * UM, 7 * UM, 7 * UM]), "b0 holds 3 values"),
])
def test_V15_pores_outside_the_plausible_lengths_or_of_the_wrong_shape_are_refused(make, words):
    # the shapes gave numpy's broadcast errors; the lengths gave answers
    with pytest.raises(UsageError, match=words):
        make()


def test_V15_bands_refuse_a_nan_or_2d_temperature_and_a_negative_reduced_time(example):
    from plgafit.healing.uncertainty.bands import healing_time_bands

    card = example.card()
    # T = NaN came back as NaN bands; 2-D T a broadcast error; ξ < 0 a NaN with a warning
    for xi, T, name in (([1e-6], [float("nan")], "T:"), ([1e-6], [[320.0, 330.0]], "T:"),
                        ([-1e-6], [320.0], "xi:"), ([[1e-6]], [320.0], "xi:")):
        with pytest.raises(UsageError, match=name):
            healing_time_bands(card, xi, T)
