"""The free-slip wall at S0 (the paper's outer boundary) against the unbounded film.

References: the unbounded small-slope solution (its exact infinite-depth form, PHYSICS.md §3),
volume conservation (the plateau V0/(π S0²)), and HEALING_NUMERICS.md's 0.3 % for t85.
"""

import math

import numpy as np
import pytest

from plgafit.errors import HealingError, UsageError
from plgafit.healing.levels import small_slope as linear
from plgafit.healing.levels.bounded import depth_ratio_bounded, healing_times_bounded, wall_effect


def test_far_wall_converges_to_the_unbounded_film():
    tau = np.array([0.5, 1.0, 2.57242, 5.0])
    far = depth_ratio_bounded(tau, math.inf, 300.0)
    # At S0 = 300 a0 the volume offset is (2/3)/300² = 7e-6 b0 and the discrete modes sample
    # the Hankel integral finely: agreement to 2e-5.
    np.testing.assert_allclose(far, linear.depth_ratio(tau, math.inf), atol=2e-5)


def test_volume_is_conserved_the_depth_tends_to_V0_over_pi_S0_squared():
    # V0/(π S0² b0) = (2/3)(a0/S0)² = 1/150 at S0 = 10 a0 (HEALING_NUMERICS.md).
    assert depth_ratio_bounded([1e7])[0] == pytest.approx(1 / 150, rel=1e-12)


def test_wall_at_ten_pore_widths_delays_t85_by_about_0_3_percent():
    # HEALING_NUMERICS.md: "this moves the 85 % healing time by about 0.3 % in linear theory";
    # measured here 0.302 %. The band 0.25-0.35 % keeps the statement's one digit.
    assert 0.0025 < wall_effect(0.85) < 0.0035


def test_mode_count_is_converged():
    a = healing_times_bounded([0.85], n_modes=2000)[0]
    b = healing_times_bounded([0.85], n_modes=8000)[0]
    assert a == pytest.approx(b, rel=1e-10)  # the default keeps modes whose weight > e^-200τ


def test_a_fraction_below_the_plateau_is_unreachable():
    with pytest.raises(HealingError, match="never reached"):
        healing_times_bounded([0.999], math.inf, 3.0)  # plateau (2/3)/9 = 0.074 > 0.001


def test_a_wall_inside_the_pore_and_an_unknown_datum_are_usage_errors():
    with pytest.raises(UsageError, match="outside the pore"):
        depth_ratio_bounded([1.0], math.inf, 0.5)
    with pytest.raises(UsageError, match="datum must be"):
        depth_ratio_bounded([1.0], datum="surface")
