"""The thin-film level (issue 12 §1): long-wave theory of a wide pore in a thin film.

References: the small-slope (linear) level, exact as b0 → 0, which the long-wave theory must
reach at small amplitude; the film's own volume, which the finite volumes conserve; a grid
convergence study; and, in the slow tier, the nonlinear level (the full free-boundary Stokes
problem by boundary integrals) on thin films where both run.
"""

from __future__ import annotations

import numpy as np
import pytest

from plgafit.errors import UsageError
from plgafit.healing import FlowLaw, PoreGeometry, TemperatureHistory, heal
from plgafit.healing.levels import small_slope as linear
from plgafit.healing.levels import thinfilm

UNIT = FlowLaw(gamma_over_eta=1.0)            # γ/μ = 1 m/s: time is the reduced time ξ
ISO = TemperatureHistory.isothermal(300.0)
UM = 1e-6


@pytest.mark.parametrize("A", [5.0, 10.0])
def test_a_shallow_pore_on_a_free_slip_base_heals_as_the_linear_level(A):
    run = thinfilm.simulate(A * UM, 0.01 * UM, UM, base="free-slip", fractions=(0.5, 0.85))
    lin = linear.healing_times([0.5, 0.85], 1.0 / A, base="free-slip") * A * UM
    # b0/H0 = 0.01: the amplitude is linear; what is left is the sheet's long-wave error
    # (F = kH/2 − (kH)⁵/90: below 1e-3 here), the wall at S0 = 10 a0 against the linear
    # level's unbounded film, and the grid (0.1 %, next test): measured 0.3-0.6 %
    np.testing.assert_allclose(run.events, lin, rtol=0.01)


@pytest.mark.parametrize("A", [10.0, 20.0])
def test_lubrication_on_a_no_slip_base_is_the_linear_level_to_its_long_wave_error(A):
    run = thinfilm.simulate(A * UM, 0.01 * UM, UM, base="no-slip", fractions=(0.5, 0.85))
    lin = linear.healing_times([0.5, 0.85], 1.0 / A, base="no-slip") * A * UM
    err = np.abs(run.events / lin - 1.0)
    # the stated long-wave error NO_SLIP_C (H0/a0)² bounds the departure (measured 6.0 %
    # and 0.5 % in t50 at a0/H0 = 10 and 20), and it shrinks as (H0/a0)²
    assert np.all(err <= thinfilm.NO_SLIP_C / A**2)
    geometry = PoreGeometry(A * UM, 0.01 * UM, UM, base="no-slip")
    assert thinfilm.error_estimate(geometry) == pytest.approx(thinfilm.NO_SLIP_C / A**2)


@pytest.mark.slow  # a convergence study: three grids, 4-20 s of CPU
def test_the_grid_converges():
    runs = [thinfilm.simulate(5 * UM, 0.5 * UM, UM, fractions=(0.5, 0.85), cells=n)
            for n in (200, 400, 800)]
    e = [r.events for r in runs]
    d1, d2 = np.abs(e[0] / e[2] - 1), np.abs(e[1] / e[2] - 1)
    # the default 40 cells per a0 (400 here) is within 0.2 % of twice the cells, and the
    # change shrinks as the grid is refined (the rim's vertical slope limits the order)
    assert np.all(d2 < 2e-3) and np.all(d2 < 0.6 * d1)
    assert runs[1].cells == 400


def test_the_film_keeps_its_volume():
    # finite volumes with no flux through the axis or the wall conserve the film exactly
    edges = np.linspace(0.0, 50.0, 401)
    rc = 0.5 * (edges[:-1] + edges[1:])
    h0 = 1.0 - 0.5 * np.sqrt(np.clip(1 - (rc / 5.0) ** 2, 0, None))
    for rhs in (thinfilm._rhs_free_slip, thinfilm._rhs_no_slip):
        dv = np.sum(rhs(h0, edges, rc, edges[1]) * rc)
        assert abs(dv) < 1e-12 * np.sum(h0 * rc)


def test_auto_takes_the_thin_film_level_within_its_error_and_refuses_what_it_cannot_do():
    thin = PoreGeometry(20 * UM, 0.5 * UM, UM)   # a0/H0 = 20, outside the table
    res = heal(thin, UNIT, ISO, fractions=(0.85,), rtol=0.03)
    assert res.level == "thinfilm" and "thin film" in res.reason
    assert "no flux" in res.datum
    # a tolerance tighter than its 2 % sends the pore to the nonlinear level (not run here)
    assert thinfilm.error_estimate(thin) == thinfilm.ERROR_FREE_SLIP
    assert thinfilm.error_estimate(PoreGeometry(3 * UM, 0.5 * UM, UM)) is None  # not thin
    assert thinfilm.error_estimate(PoreGeometry(10 * UM, 0.9 * UM, UM)) is None  # too deep
    with pytest.raises(UsageError):
        heal(thin, UNIT, ISO, level="thinfilm", profiles=[1.0])
    with pytest.raises(UsageError):
        thinfilm.simulate(5 * UM, UM, UM)


#: Thin films where both levels run (a0/H0, b0/H0); the nonlinear runs take 6-35 s each.
THIN = [(5, 0.25), (5, 0.5), (5, 0.75), (7, 0.25), (7, 0.5), (10, 0.25)]


@pytest.mark.slow
@pytest.mark.parametrize(("A", "B"), THIN)
def test_the_sheet_agrees_with_the_nonlinear_level_on_thin_films(A, B):
    g = PoreGeometry(A * UM, B * UM, UM)
    full = heal(g, UNIT, ISO, level="nonlinear", rtol=0.01, fractions=(0.5, 0.85))
    thin = heal(g, UNIT, ISO, level="thinfilm", fractions=(0.5, 0.85))
    # the stated ERROR_FREE_SLIP (2 %) against the nonlinear level at its rtol of 1 %
    # (measured: 0.07-1.1 %, falling as (H0/a0)², the long-wave error)
    np.testing.assert_allclose(thin.xi, full.xi, rtol=thinfilm.ERROR_FREE_SLIP)
