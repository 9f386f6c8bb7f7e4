"""The nonlinear level (plgafit.healing.levels.film) against exact and independent results.

- the ring kernels in closed form against direct azimuthal quadrature;
- a small-amplitude J0(kr) surface mode against the linear decay rate s = (γk/2η) F(kH) of
  PHYSICS.md §3, which is exact with a free-slip wall at a zero of J1 (HEALING_NUMERICS.md),
  and its convergence order;
- a shallow pore against the small-slope theory with the same wall and datum (bounded.py);
- the liquid volume, which free slip on the substrate and the wall conserves exactly;
- the rim fillet, whose radius must not matter;
- the singularity of narrow pores, which must stop with a clear error.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import j0, jn_zeros

from plgafit.errors import HealingError, PlgafitError, UsageError
from plgafit.healing.levels import bounded, film
from plgafit.healing.levels import small_slope as linear
from plgafit.healing.levels._ring import ring_kernels
from tests.healing.void_reference import ring_moments


def test_ring_kernels_match_azimuthal_quadrature():
    rng = np.random.default_rng(7)
    x0, s0 = rng.uniform(-1, 1, 30), rng.uniform(1e-3, 2, 30)
    x, s = rng.uniform(-3, 3, 40), rng.uniform(1e-3, 2, 40)
    th = rng.uniform(0, 2 * np.pi, 40)
    # near pairs too, where the elliptic branch and its recurrence are used
    x, s = np.concatenate([x, x0 + 1e-3]), np.concatenate([s, s0 + 2e-3])
    th = np.concatenate([th, np.full(30, 0.9)])
    nx, ns = np.cos(th), np.sin(th)
    M, T, T0 = ring_moments(x0, s0, x, s, nx, ns)
    M2, T2, T02 = ring_kernels(x0[:, None], s0[:, None], x[None], s[None], nx[None], ns[None],
                               constant_density=True)
    # the quadrature reference is good to ~1e-10 relative (48-point sinh-mapped Gauss);
    # measured agreement 1.4e-13 (M), 1.5e-12 (T), 4e-12 (T0) of each kernel's largest entry
    for a, b in ((M, M2), (T, T2), (T0, T02)):
        scale = np.abs(a).max(axis=(0, 1))
        assert np.max(np.abs(a - b) / scale) < 1e-9


def _j0_mode(kH: float, per_wavelength: int, eps: float = 1e-5):
    """Relative error of the decay rate of z = H + eps H J0(kr) (H = 1), axis and nodes."""
    k = kH
    S = jn_zeros(1, 2)[-1] / k               # the wall at the second zero of J1
    h = min(2 * np.pi / k / per_wavelength, 0.5)
    r = np.linspace(0.0, S, int(np.ceil(S / h)) + 1)
    z = 1.0 + eps * j0(k * r)
    u, surf = film.solve_velocity(r, z, S, (0.5, 0.2))
    g = surf.at(surf.t)
    rate = (u[0] * g["nz"] + u[1] * g["nr"]) / (eps * j0(k * r))
    exact = 0.5 * k * linear.growth_factor(kH)
    big = np.abs(j0(k * r)) > 0.3          # away from the nodal lines of the mode
    return abs(rate[0] / exact - 1), float(np.max(np.abs(rate[big] / exact - 1)))


@pytest.mark.parametrize("kH", [0.3, 1.0, 3.0, 10.0])
def test_j0_mode_decays_at_the_linear_rate(kH):
    axis, worst = _j0_mode(kH, 16)
    # acceptance: within 0.5 %. Measured on the axis <= 1e-5 (the O(eps) nonlinearity at
    # eps = 1e-5 H is 1e-5, HEALING_NUMERICS.md), at any node <= 6.1e-4 (next to the wall
    # corner). The bounds sit a factor 10 and 3 above: a first-order slip (panel kinks, a
    # wrong free term at the corner) shows up as percent-level errors and fails them.
    assert axis < 1e-4
    assert worst < 2e-3


def test_j0_mode_converges_at_second_order():
    errs = [_j0_mode(3.0, m)[1] for m in (8, 16, 32)]
    order = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    # measured 1.37e-3, 3.2e-4, 8.2e-5: order 2.1 and 2.0 (the quintic spline is exact to
    # higher order; the corner's one-sided fields limit the nodes next to it to second)
    assert np.all(order > 1.7), (errs, order)


@pytest.fixture(scope="module")
def shallow():
    """b0/a0 = 0.05 in a film H0 = 2 a0 (H0/b0 = 40), wall at 10 a0: a converged run."""
    return film.simulate(1.0, 0.05, 2.0, fractions=(0.15, 0.5, 0.85),
                         resolution=film.Resolution(n=16, rtol=1e-4))


@pytest.mark.slow  # an accuracy study of the full problem (10 s of CPU)
def test_shallow_pore_agrees_with_the_small_slope_theory(shallow):
    lin = bounded.healing_times_bounded([0.15, 0.5, 0.85], 2.0, 10.0, datum="wall")
    rel = shallow.events / lin - 1.0
    # acceptance: within 1 % in the healing time for b0/a0 <= 0.05. Measured +1.09 %, +0.70 %,
    # +0.85 % at 15/50/85 % (n = 24 and 32 agree to 0.03 %: this is the nonlinearity, about
    # 0.17 b0/a0 at 85 %, not discretisation; at b0/a0 = 0.01 it falls to +0.2 %). The early
    # 15 % time feels the rim, where the slope is never small, most: 2 % for it.
    assert abs(rel[1]) < 0.01 and abs(rel[2]) < 0.01, rel
    assert abs(rel[0]) < 0.02, rel
    assert np.all(rel > 0)


@pytest.mark.slow  # an accuracy study of the full problem (10 s of CPU)
def test_volume_is_conserved(shallow):
    # free slip on the substrate and the wall: the liquid volume is exact. Acceptance 1e-4 of
    # V0; measured 3.8e-5 here, 2.9e-5 for the paper's deep pore at n = 24
    assert shallow.volume_drift < 1e-4


@pytest.fixture(scope="module")
def fig5a():
    """The paper's Fig. 5a pore, a0/b0 = 5/14, H0/b0 = 25/7, at n = 16, by fillet radius.

    Each run is made when a test first asks for it: the fast tier needs one (16 s here).
    """
    runs = {}

    def run(rho):
        if rho not in runs:
            runs[rho] = film.simulate(5.0, 14.0, 50.0, fractions=(0.15, 0.5, 0.85),
                                      resolution=film.Resolution(n=16, rtol=1e-3), fillet=rho)
        return runs[rho]
    return run


@pytest.mark.slow
def test_rim_fillet_does_not_matter(fig5a):
    rel = fig5a(0.05).events / fig5a(0.025).events - 1.0
    # HEALING_NUMERICS.md: fillets of 0.025-0.05 a0 move the 15/50/85 % times by < 0.1 %
    assert np.all(np.abs(rel) < 1e-3), rel


@pytest.mark.slow  # an accuracy study of the full problem (10 s of CPU)
def test_deep_pore_departs_from_the_small_slope_theory(fig5a):
    run = fig5a(0.025)
    lin = 5.0 * bounded.healing_times_bounded([0.85], 10.0, 10.0, datum="wall")[0]
    # the small-slope theory knows nothing of b0 (PHYSICS.md §3); at b0/a0 = 2.8 the full
    # problem heals about 19 % slower at 85 %: far outside the 1 % of the shallow pore
    assert run.events[-1] / lin - 1.0 > 0.1
    # free slip conserves the volume exactly; at n = 16, rtol = 1e-3 the benchmark measures
    # 1.0e-4 V0 on this pore, so 2e-4 leaves a factor 2 for the fillet radius
    assert run.volume_drift < 2e-4


@pytest.mark.slow  # a nonlinear run up to the zipping tip (2 s of the fast tier)
def test_a_narrow_pore_is_refused_and_a_zipping_tip_stops_with_a_clear_error(monkeypatch):
    with pytest.raises(UsageError, match="zip shut"):
        film.simulate(0.1, 1.0, 2.0)        # a0/b0 = 0.1: below the level's range
    # the run-time guard, with its threshold raised above the smallest tip radius of this
    # pore (0.013 b0 at n = 16): it must stop, or return what it has
    monkeypatch.setattr(film, "TIP_RADIUS_MIN", 0.02)
    with pytest.raises(HealingError, match="zip shut"):
        film.simulate(5.0, 14.0, 25.0, resolution=film.Resolution(n=8, rtol=3e-3))
    part = film.simulate(5.0, 14.0, 25.0, fractions=(0.1, 0.85),
                         resolution=film.Resolution(n=8, rtol=3e-3), partial=True)
    assert np.isfinite(part.events[0]) and np.isnan(part.events[1])
    assert "zip shut" in part.stopped


def test_a_work_budget_spent_at_the_first_solve_is_a_healing_error():
    # the cheapest budget case: no Stokes solve allowed. It raised a NameError (the message read
    # the depth history before the first step had made it)
    with pytest.raises(HealingError, match="more than 0 Stokes solves") as caught:
        film.simulate(5.0, 14.0, 25.0, resolution=film.Resolution(n=8, rtol=3e-3),
                      max_solves=0)
    assert isinstance(caught.value, PlgafitError)
    assert "depth 1 b0 at xi = 0" in str(caught.value)


def test_bad_requests():
    with pytest.raises(UsageError):
        film.simulate(1.0, 1.0, 0.5)                    # pore deeper than the film
    with pytest.raises(UsageError):
        film.simulate(1.0, 1.0, 2.0, fractions=(1.2,))
    with pytest.raises(UsageError):
        film.simulate(1.0, 1.0, 2.0, fillet=0.0)
    with pytest.raises(UsageError):
        film.Resolution(n=3)
