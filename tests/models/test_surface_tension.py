"""Berthelot combining rule (paper Eq. 10) against PHYSICS.md §2."""

from __future__ import annotations

import math

import numpy as np
import pytest

from plgafit.constants import GAMMA_WATER
from plgafit.models.surface_tension import (
    berthelot_gamma,
    berthelot_slope,
    berthelot_theta,
    owrk_roots,
)


def test_dry_plga_surface_tension_is_31_3_mN_per_m():
    # PHYSICS.md §2: θ = 71.8°, γ_w = 72.70 mN/m give 31.3 mN/m (3 significant digits printed).
    assert float(f"{berthelot_gamma(71.8, 72.70e-3) * 1e3:.3g}") == 31.3


def test_propagated_uncertainty_is_1_1_mN_per_m():
    # dγ/dθ = −γ_w (1 + cos θ) sin θ / 2 per radian (derivative of Eq. 10); ±1.4° gives
    # ±1.1 mN/m as PHYSICS.md §2 prints (2 significant digits).
    theta = math.radians(71.8)
    dgamma = GAMMA_WATER * (1 + math.cos(theta)) * math.sin(theta) / 2 * math.radians(1.4)
    assert float(f"{dgamma * 1e3:.2g}") == 1.1
    # The same slope by a central difference of the implementation; step 1e-4° makes the
    # truncation error ~1e-9 relative, rounding ~1e-12/1e-4 ≈ 1e-8: rel 1e-6 is safe.
    h = 1e-4
    numeric = (berthelot_gamma(71.8 - h) - berthelot_gamma(71.8 + h)) / (2 * h) * 1.4
    assert numeric == pytest.approx(dgamma, rel=1e-6)


def test_limits():
    assert berthelot_gamma(0.0) == pytest.approx(GAMMA_WATER, rel=1e-15)  # cos 0 = 1 exactly
    # cos(π) rounds to −1 within 1 ulp, so (1 + cos θ)² is below 1e-30.
    assert berthelot_gamma(180.0) < 1e-30
    assert berthelot_gamma(90.0) == pytest.approx(GAMMA_WATER / 4, rel=1e-15)


def test_inverse_round_trip():
    theta = np.linspace(5.0, 175.0, 171)
    # arccos amplifies rounding by 1/sin θ ≤ 11.5 on this range: errors ≲ 1e-13 degrees.
    np.testing.assert_allclose(berthelot_theta(berthelot_gamma(theta)), theta, atol=1e-10)


def test_inverse_rejects_impossible_tension():
    with pytest.raises(ValueError, match="gamma_w"):
        berthelot_theta(0.1)
    with pytest.raises(ValueError, match="gamma_w"):
        berthelot_theta(-1e-3)


def test_berthelot_slope_is_the_derivative_of_eq_10():
    # Central difference of Eq. 10 itself over ±1e-4°: truncation ~1e-9 relative, rounding
    # ~1e-16/1e-4 ≈ 1e-12; rel 1e-7 separates a right slope from a wrong factor (π/180, 2).
    for theta in (5.0, 71.8, 120.0, 175.0):
        h = 1e-4
        numeric = (berthelot_gamma(theta + h) - berthelot_gamma(theta - h)) / (2 * h)
        assert berthelot_slope(theta) == pytest.approx(numeric, rel=1e-7)


def test_owrk_recovers_a_solid_from_the_angles_it_gives():
    # Forward OWRK by hand: a solid with γ_s^d = 28, γ_s^p = 6 mN/m, probed by water
    # (72.7/21.8/50.9) and diiodomethane (50.8/50.8/0) (Ström et al. 1987), gives two angles;
    # the inverse must return the solid to rounding (a 2x2 solve, condition ~5: rel 1e-12).
    gd, gp = 28e-3, 6e-3
    liquids = [(72.70e-3, 21.8e-3, 50.9e-3), (50.8e-3, 50.8e-3, 0.0)]
    theta = [math.degrees(math.acos(2 * (math.sqrt(gd * ld) + math.sqrt(gp * lp)) / gl - 1))
             for gl, ld, lp in liquids]
    gl, ld, lp = zip(*liquids, strict=True)
    x = owrk_roots(theta, gl, ld, lp)
    assert x**2 == pytest.approx([gd, gp], rel=1e-12)
    # A purely dispersive liquid alone is Berthelot (Eq. 10): √γ_s^d = √γ_l (1 + cos θ)/2.
    assert x[0] ** 2 == pytest.approx(berthelot_gamma(theta[1], 50.8e-3), rel=1e-12)
