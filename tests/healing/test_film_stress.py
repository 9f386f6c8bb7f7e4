"""Stress tests of the nonlinear level: extreme shapes and films, healing to 99.9 %.

At coarse resolution (n = 8), so that they run fast: what is checked is that nothing crashes,
nothing is NaN, the volume holds, the curve is monotone and the order of events is right; the
accuracy of each resolution is the work-precision benchmark's business. Requests outside the
model's range must fail with a clear error instead.
"""

from __future__ import annotations

import numpy as np
import pytest

from plgafit.errors import UsageError
from plgafit.healing.levels import film


@pytest.mark.slow
@pytest.mark.parametrize("aspect, thickness, fractions, n", [
    (1.0, 1.2, (0.5, 0.85, 0.999), 8),      # the thinnest film, healed to 99.9 %
    (2.0, 3.0, (0.85, 0.999), 8),
    (0.35, 20.0, (0.5, 0.85), 12),          # a narrow pore: its sharp tip needs n >= 12
])
def test_extreme_pores_heal_without_nan(aspect, thickness, fractions, n):
    # healing to 99.9 % needs the wall datum: from the initial surface the depth tends to
    # V0/(π S0²) = b0/150 at S0 = 10 a0 (see the next test)
    run = film.simulate(aspect, 1.0, thickness, fractions=fractions,
                        resolution=film.Resolution(n=n, rtol=3e-3), datum="wall")
    assert np.all(np.isfinite(run.events)) and np.all(np.diff(run.events) > 0)
    assert np.all(np.isfinite(run.depth)) and np.all(np.isfinite(run.xi))
    # the depth falls monotonically to the last fraction (the run stops there)
    assert np.all(np.diff(run.depth) < 1e-9)
    assert run.depth[-1] <= 1 - fractions[-1] + 1e-12
    # the volume holds even at this coarse resolution (measured 2.0e-3, 2.7e-3 and 5.4e-4
    # V0; at n = 8 the narrow pore's tip is under-resolved and drifts by 14 %)
    assert run.volume_drift < 1e-2


def test_a_fraction_beyond_the_sunken_surface_is_a_clear_error():
    # with the initial datum the depth tends to V0/(π S0²) = (2/3) b0 (a0/S0)² = b0/150 at
    # S0 = 10 a0: 99.5 % (a depth of b0/200) is never reached, 99 % is
    with pytest.raises(UsageError, match=r"never reached .* tends to 0\.006[67]\d* b0"):
        film.simulate(1.0, 1.0, 3.0, fractions=(0.995,))


def test_outside_the_range_is_a_clear_error():
    with pytest.raises(UsageError, match=r"below 0\.3"):
        film.simulate(0.1, 1.0, 20.0)
    with pytest.raises(UsageError, match=r"inside the film"):
        film.simulate(1.0, 1.0, 1.0)
    with pytest.raises(UsageError, match="S0"):
        film.simulate(1.0, 1.0, 2.0, S0=1.2)
