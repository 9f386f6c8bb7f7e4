"""Solvent escape (paper Eq. 14) against NIST StRD certified values and analytic limits."""

from __future__ import annotations

import numpy as np
import pytest

from plgafit.constants import ZERO_CELSIUS
from plgafit.models.solvent import solvent_loss, solvent_rate

# NIST StRD Misra1a and BoxBOD (public domain): the model y = b1 (1 − exp(−b2 x)) is Eq. 14.
# Data and certified values as printed by NIST (tests/data/nist-strd/Misra1a.json, BoxBOD.json).
MISRA1A_X = [77.6, 114.9, 141.1, 190.8, 239.9, 289.0, 332.8, 378.4, 434.8, 477.3, 536.8, 593.1,
             689.1, 760.0]
MISRA1A_Y = [10.07, 14.73, 17.94, 23.93, 29.61, 35.18, 40.02, 44.82, 50.76, 55.05, 61.01, 66.40,
             75.47, 81.78]
MISRA1A = (2.3894212918e02, 5.5015643181e-04, 1.2455138894e-01)  # b1, b2, certified RSS
BOXBOD_X = [1.0, 2.0, 3.0, 5.0, 7.0, 10.0]
BOXBOD_Y = [109.0, 149.0, 149.0, 191.0, 213.0, 224.0]
BOXBOD = (2.1380940889e02, 5.4723748542e-01, 1.1680088766e03)


@pytest.mark.parametrize(
    ("x", "y", "certified"),
    [(MISRA1A_X, MISRA1A_Y, MISRA1A), (BOXBOD_X, BOXBOD_Y, BOXBOD)],
    ids=["Misra1a", "BoxBOD"],
)
def test_rss_at_certified_parameters(x, y, certified):
    b1, b2, rss = certified
    residual = np.asarray(y) - solvent_loss(np.asarray(x), b1, b2)
    # The parameters are printed to 11 digits, so the RSS at them is reproducible to about
    # 10 digits (tests/data/nist-strd/README.md: 10-11); 1e-8 leaves margin.
    assert float(residual @ residual) == pytest.approx(rss, rel=1e-8)


def test_early_time_keeps_relative_precision():
    C1, A, t = 0.017, 5e-4, np.array([2e-9, 2e-6, 2e-3])
    x = A * t
    # Taylor series of 1 − e^{−x} to x³; the next term, x⁴/24, is below 1e-19 relative here.
    # 1 − exp(−x) would lose log10(1/x) digits (12 at the first point). rtol 1e-15 allows the
    # few ulps of expm1 and of the products.
    expected = C1 * x * (1 - x / 2 + x * x / 6)
    np.testing.assert_allclose(solvent_loss(t, C1, A), expected, rtol=1e-15)


def test_long_time_limit_and_start():
    assert solvent_loss(0.0, 0.017, 5e-4) == 0.0
    # e^{−A t} = e^{−50} ≈ 2e-22 is below the double resolution of 1.
    assert solvent_loss(1e5, 0.017, 5e-4) == pytest.approx(0.017, rel=1e-15)


def test_rate_at_the_reference_and_at_the_tga_temperatures():
    T_ref = 55.0 + ZERO_CELSIUS
    # exp(0) = 1 after one log and one exp: within a couple of ulps.
    assert solvent_rate(T_ref, 55e3, 5e-4, T_ref) == pytest.approx(5e-4, rel=1e-15)
    # The brief's rounded values: 3.7e-4 1/s at 50 °C (2 digits) and 9e-4 1/s at 65 °C (1 digit).
    assert float(f"{solvent_rate(50.0 + ZERO_CELSIUS, 55e3, 5e-4, T_ref):.2g}") == 3.7e-4
    assert float(f"{solvent_rate(65.0 + ZERO_CELSIUS, 55e3, 5e-4, T_ref):.1g}") == 9e-4
