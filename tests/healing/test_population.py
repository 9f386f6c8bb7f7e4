"""Pore populations (issue 12 §1): the sealed fraction of a batch of pores.

References: each pore's own healing time from :func:`plgafit.healing.heal` on its geometry
(the single-pore path), Eq. 7 for internal voids, the small-slope level's own root-finding for
shallow pores, and the quantiles of a log-normal distribution.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import LoaderError, PlgafitWarning, UsageError
from plgafit.healing import FlowLaw, PoreGeometry, TemperatureHistory, heal
from plgafit.healing.levels import small_slope as linear
from plgafit.healing.process.population import (
    ASPECT_MIN,
    PorePopulation,
    heal_population,
    pore_levels,
    reduced_times,
)

#: γ/μ of the shipped card at 50 °C would do; a round law keeps the expected times obvious
LAW = FlowLaw.from_rate_prefactor(7.9e21, 193e3)
HOLD = TemperatureHistory.isothermal(ZERO_CELSIUS + 50.0)
FIG9 = PoreGeometry.from_volume(91.6e-18, 2.5 / 7, 25e-6)


def _one(g: PoreGeometry, **kw) -> PorePopulation:
    return PorePopulation(np.array([g.a0]), np.array([g.b0]), np.array([g.H0]), np.ones(1),
                          np.zeros(1, bool), np.zeros(1, bool), **kw)


def test_a_single_size_steps_from_zero_to_one_at_its_healing_time():
    ref = heal(FIG9, LAW, HOLD, level="table").t_s[0]
    res = heal_population(_one(FIG9), LAW, HOLD)
    # the same table and quadrature: equal to rounding
    assert res.t_s[0] == pytest.approx(ref, rel=1e-12)
    for by in ("number", "volume"):
        before, after = res.sealed([ref * (1 - 1e-9), ref * (1 + 1e-9)], by=by)
        assert (before, after) == (0.0, 1.0)
    assert res.time_to_seal(1.0)[0] == pytest.approx(ref, rel=1e-12)


@pytest.mark.parametrize("gsd", [1.2, 1.6])
def test_a_wider_distribution_spreads_the_sealing_as_t_of_a0_predicts(gsd):
    """At a fixed aspect ratio and film the healing time rises monotonically with a0, so the
    share q of the pores has sealed when the pore at the q-quantile of a0 has: t_q = t(a0_q),
    with each t(a0_q) from heal() on that pore alone."""
    from scipy.special import ndtri

    median = 2.0e-6
    pop = PorePopulation.lognormal(median, gsd, aspect=1.0, H0=20e-6, n=20_001, seed=None)
    res = heal_population(pop, LAW, HOLD)
    # only the deepest few, too deep for the table's thinnest film (H0/b0 = 1.5), are left
    assert res.undetermined["number"] == pytest.approx(np.mean(pop.H0 / pop.b0 < 1.5))
    qs = np.array([0.16, 0.5, 0.84])
    want = []
    for q in qs:
        a0 = median * gsd ** float(ndtri(q))
        want.append(heal(PoreGeometry(a0, a0, 20e-6), LAW, HOLD, level="table").t_s[0])
    got = res.time_to_seal(qs)
    # the stratified sample puts a pore every Δq = 1/n: a0 is off by ln(gsd) Δz (Δz ≤ 2.5e-4
    # at these q), and t ∝ a0 roughly, so 2e-4 relative
    np.testing.assert_allclose(got, want, rtol=2e-4)
    # the direction: the spread is the spread of t(a0), wider for the wider distribution,
    # and close to t ∝ a0 (a thick film: H0/b0 from 5 to 16 at these quantiles)
    spread = math.log(got[2] / got[0]) / (2 * math.log(gsd))
    assert 0.9 < spread < 1.1


def test_by_volume_weighs_each_pore_by_its_open_volume():
    small = PoreGeometry(1e-6, 1e-6, 20e-6)
    big = PoreGeometry(3e-6, 3e-6, 60e-6)
    pop = PorePopulation([small.a0, big.a0], [small.b0, big.b0], [small.H0, big.H0],
                         [9.0, 1.0], [False, False], [False, False])
    res = heal_population(pop, LAW, HOLD)
    t_small, t_big = res.t_s
    assert t_small < t_big
    mid = math.sqrt(t_small * t_big)
    assert res.sealed(mid, by="number") == pytest.approx(0.9, rel=1e-12)
    # volumes 1:27, counts 9:1: the small pores hold 9/(9 + 27) of the open volume
    assert res.sealed(mid, by="volume") == pytest.approx(9 / 36, rel=1e-12)
    assert res.largest_sealed(mid)["a0_m"] == pytest.approx(small.a0)
    assert res.largest_sealed(0.5 * t_small) == {"a0_m": None, "V0_m3": None}


def test_voids_follow_eq_7_and_shallow_pores_the_small_slope_level():
    a = np.array([1e-6, 2e-6, 40e-6, 60e-6])
    b = np.array([1e-6, 2e-6, 0.2e-6, 0.3e-6])      # two voids; two shallow, wide pores
    H = np.array([1.0, 1.0, 400e-6, 90e-6])
    pop = PorePopulation(a, b, H, np.ones(4), [True, True, False, False], False)
    level, xi, _ = pore_levels(pop, 0.85, rtol=0.01)
    assert list(level) == [2, 2, 1, 1]
    # Eq. 7: a = a0 − ξ/2, so 85 % closed at ξ = 1.7 a0
    np.testing.assert_allclose(xi[:2], 1.7 * a[:2], rtol=1e-15)
    direct = [linear.healing_times([0.85], h / w)[0] * w for w, h in zip(a[2:], H[2:],
                                                                          strict=True)]
    # the spline of ln τ against ln(H/a0) on 33 nodes per factor-of-2 span: 1e-5
    np.testing.assert_allclose(xi[2:], direct, rtol=1e-5)


def test_pores_outside_every_level_are_counted_by_reason_never_dropped():
    a = np.array([2.5e-6, 1.0e-6, 2.0e-6, 30e-6, 2.5e-6])
    b = np.array([7.0e-6, 5.0e-6, 30e-6, 3.0e-6, 7.0e-6])
    H = np.array([25e-6, 25e-6, 25e-6, 4.0e-6, 30e-6])
    particle = np.array([False, False, False, False, True])
    w = np.array([10.0, 2.0, 3.0, 4.0, 5.0])
    pop = PorePopulation(a, b, H, w, False, particle)
    rt = reduced_times(pop)
    assert list(rt.level) == [0, 3, 3, 3, 3]
    by = {k.split(" (")[0].split(":")[0]: v["weight"] for k, v in rt.reasons.items()}
    assert by == {"walls that coalesce": 2.0, "deeper than the film under it": 3.0,
                  "a thin film under a wide pore": 4.0,
                  "a surface pore wider than 0.05 of its particle's radius": 5.0}
    assert 1.0 / 5.0 < ASPECT_MIN  # row 2, a0/b0 = 0.2, is below the narrowest level
    res = rt.along(LAW, HOLD)
    assert res.undetermined["number"] == pytest.approx(14 / 24)
    assert res.sealed(1e30) == pytest.approx(10 / 24)  # the undetermined count as not sealed
    assert np.isinf(res.time_to_seal(0.5)[0])


def test_a_surface_pore_on_a_large_particle_uses_the_deepest_table_film():
    """Deeper than the table's H0/b0 = 20, the film's thickness no longer matters: the pore
    heals as at H0/b0 = 20 when the small-slope theory says so within the tolerance."""
    g = PoreGeometry(2.5e-6, 7e-6, 20 * 7e-6)
    particle = PorePopulation([2.5e-6], [7e-6], [400e-6], [1.0], [False], [True])
    level, xi, _ = pore_levels(particle)
    assert level[0] == 0
    ref = heal(g, FlowLaw(gamma_over_eta=1.0), TemperatureHistory.isothermal(300.0),
               level="table").xi[0]
    assert xi[0] == pytest.approx(ref, rel=1e-12)


def test_a_log_normal_sample_has_the_stated_median_and_spread():
    pop = PorePopulation.lognormal(2e-6, 1.5, aspect=0.7, aspect_gsd=1.2, H0=30e-6,
                                   n=40_000, seed=3)
    la, lasp = np.log(pop.a0), np.log(pop.a0 / pop.b0)
    # 40,000 draws: the sample mean of ln a0 is off by σ/√n = 0.002, its SD by 0.0014
    assert np.mean(la) == pytest.approx(math.log(2e-6), abs=0.01)
    assert np.std(la) == pytest.approx(math.log(1.5), abs=0.01)
    assert np.mean(lasp) == pytest.approx(math.log(0.7), abs=0.01)
    assert np.std(lasp) == pytest.approx(math.log(1.2), abs=0.01)
    with pytest.raises(UsageError):
        PorePopulation.lognormal(2e-6, 0.9, aspect=0.7, H0=30e-6)


def test_measured_pores_are_read_with_units_counts_and_a_line_for_every_error(tmp_path):
    p = tmp_path / "pores.csv"
    p.write_text("a0 [um],b0 [um],count\n2.5,7,3\n5,5,1\n", encoding="utf-8")
    pop = PorePopulation.read(p, H0=25e-6)
    np.testing.assert_allclose(pop.a0, [2.5e-6, 5e-6])
    np.testing.assert_allclose(pop.weight, [3, 1])
    q = tmp_path / "volumes.csv"
    q.write_text("volume [um3],aspect,H0 [um]\n91.6,0.357142857,25\n", encoding="utf-8")
    vol = PorePopulation.read(q)
    assert vol.a0[0] == pytest.approx(FIG9.a0, rel=1e-8)
    assert vol.b0[0] == pytest.approx(FIG9.b0, rel=1e-8)
    bad = tmp_path / "bad.csv"
    bad.write_text("a0 [um],b0 [um]\n2.5,7\n2.5,x\n", encoding="utf-8")
    with pytest.raises(LoaderError) as err:
        PorePopulation.read(bad, H0=25e-6)
    assert "bad.csv:3:" in str(err.value)  # the file and its line
    with pytest.raises(UsageError, match="no film thickness"):
        PorePopulation.read(p)
    mixed = tmp_path / "mixed.csv"
    mixed.write_text("a0 [um],b0 [um],volume [um3]\n1,1,1\n", encoding="utf-8")
    with pytest.raises(LoaderError, match="one pair"):
        PorePopulation.read(mixed, H0=25e-6)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PlgafitWarning)
        PorePopulation.read(p, radius=100e-6)   # particles: no warning for a0 ≪ R


@pytest.mark.slow  # thin-film runs of several geometries (2 s of the fast tier)
def test_thin_films_take_the_thin_film_level_once_per_distinct_geometry():
    from plgafit.healing.process.population import THIN_RUNS_MAX

    # two films of different thickness with the same shape: one run serves both (ξ ∝ H0)
    a = np.array([10e-6, 20e-6, 10e-6])
    b = np.array([0.5e-6, 1.0e-6, 0.25e-6])
    H = np.array([1e-6, 2e-6, 1e-6])
    pop = PorePopulation(a, b, H, np.ones(3), False, False)
    level, xi, _ = pore_levels(pop, 0.85, rtol=0.03)    # the sheet's stated error is 2 %
    assert list(level) == [4, 4, 4]
    for i in range(3):
        g = PoreGeometry(a[i], b[i], H[i])
        ref = heal(g, FlowLaw(gamma_over_eta=1.0), TemperatureHistory.isothermal(300.0),
                   level="thinfilm").xi[0]
        # the same solver on the same shape in units of H0: equal to its integration tolerance
        assert xi[i] == pytest.approx(ref, rel=1e-5)
    # at 1 % the sheet's 2 % is too coarse: outside, and said why
    level, _, why = pore_levels(pop, 0.85, rtol=0.01)
    assert list(level) == [3, 3, 3] and all("thin film" in w for w in why)
    many = PorePopulation(np.linspace(10e-6, 14e-6, THIN_RUNS_MAX + 1), 0.5e-6, 1e-6, 1.0,
                          False, False)
    level, _, why = pore_levels(many, 0.85, rtol=0.03)
    assert np.all(level == 3) and f"more than the {THIN_RUNS_MAX}" in why[0]
