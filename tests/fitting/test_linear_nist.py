"""The QR least-squares path against the NIST StRD linear sets (BAD_INPUTS.md N6, N8, V9, V11).

Accuracy is scored as in lmfit's NIST tests, by the log relative error
LRE = −log10(|estimate − certified| / |certified|) (the number of matching significant digits),
capped at 15 because NIST prints 15 significant digits.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from plgafit.errors import FitError
from plgafit.fitting.linear import LinearFit, lstsq, polynomial_design

DATA = Path(__file__).resolve().parents[1] / "data" / "nist-strd"

# Minimum LRE (parameters, parameter SDs, residual SD) required per set. Each bar is about one
# digit below what this implementation measured (numpy 2.4 / OpenBLAS LAPACK, x86-64), to leave
# room for other LAPACK builds, except Filip's parameter bar, which is the acceptance bar of
# BAD_INPUTS.md N6 (≥ 7 digits with scaled QR). Measured minima over the parameters:
#   Filip    7.85 / 8.43 / 8.38    (scaled condition number 5.2e9)
#   Longley 10.86 / 11.94 / 12.06  Norris 12.09 / 14.20 / 14.19  Pontius 11.68 / 12.62 / 12.63
#   Wampler1 9.57 / exact / exact  Wampler2 12.62 / exact / exact
#   Wampler3 10.38 / 13.53 / 14.35 Wampler4 7.57 / 13.59 / 14.87 Wampler5 5.57 / 13.58 / 14.80
#   NoInt1  14.72 / 14.98 / 15     NoInt2 15 / 15 / 15
# Wampler4/5 lose parameter digits by design of the sets: the certified coefficients are all 1
# while their SDs are up to 2e5 (huge residuals), and the forward error of *any* backward-stable
# least-squares method carries a term eps·κ²·‖r‖/(‖X‖‖b‖) (Golub & Van Loan §5.3.8). Measured in
# units of the parameter SD their error is ~1e-13 (checked below).
BARS = {
    "Filip": (7, 7, 7),
    "Longley": (9, 10, 11),
    "Norris": (11, 13, 13),
    "Pontius": (10, 11, 11),
    "Wampler1": (8, None, None),
    "Wampler2": (11, None, None),
    "Wampler3": (9, 12, 13),
    "Wampler4": (6, 12, 13),
    "Wampler5": (4, 12, 13),
    "NoInt1": (13, 13, 14),
    "NoInt2": (14, 14, 14),
}
EXACT = {"Wampler1", "Wampler2"}  # certified residual SD 0 (BAD_INPUTS.md N8)


def lre(estimate: float, certified: float) -> float:
    """Matching significant digits, capped at 15 (NIST's printed precision)."""
    if estimate == certified:
        return 15.0
    if certified == 0.0:
        return min(15.0, -math.log10(abs(estimate)))
    return min(15.0, -math.log10(abs(estimate - certified) / abs(certified)))


def load(name: str) -> dict:
    with (DATA / f"{name}.json").open(encoding="utf-8") as fh:
        return json.load(fh)


def design(d: dict) -> np.ndarray:
    spec, data = d["design"], d["data"]
    if spec["design"] == "polynomial":
        return polynomial_design(data["x"], spec["degree"], spec["intercept"])
    cols = [data[c] for c in spec["predictors"]]
    if spec["intercept"]:
        cols.insert(0, np.ones(len(data["y"])))
    return np.column_stack(cols)


def fit_set(name: str) -> tuple[dict, LinearFit]:
    d = load(name)
    return d, lstsq(design(d), d["data"]["y"], names=d["parameters"])


@pytest.mark.parametrize("name", sorted(BARS))
def test_certified_values(name):
    check_certified(name, BARS[name], filip_err=1e-6)


# The blocked path (a design of more rows than linear._CHUNK_ROWS, factorised a block at a time)
# on the same sets, with blocks of 5 rows so that every set takes it (Filip's 11 columns span
# three blocks). Measured minima with 3, 5 and 7 rows a block: the bars of BARS hold, except
# Filip's parameters (6.8 digits with 7-row blocks, 7.5 with 3): each block's reduction adds
# rounding of order eps·κ on a set of κ = 5.2e9, so its bar is one digit lower, 6, and its
# error in units of the SD (measured up to 7e-7 with blocks of 3 to 13 rows) is held to 1e-5.
BLOCKED_BARS = {**BARS, "Filip": (6, 7, 7)}


@pytest.mark.parametrize("name", sorted(BARS))
def test_certified_values_by_blocks_of_rows(name, monkeypatch):
    from plgafit.fitting import linear

    monkeypatch.setattr(linear, "_CHUNK_ROWS", 5)
    check_certified(name, BLOCKED_BARS[name], filip_err=1e-5)


def check_certified(name, bars, filip_err):
    d, fit = fit_set(name)
    cert = d["certified"]
    bar_p, bar_sd, bar_rsd = bars
    assert fit.dof == cert["degrees_of_freedom"]
    assert fit.rank == len(d["parameters"])
    params = cert["parameters"]
    lre_p = {p: lre(fit.coef[i], params[p]["value"]) for i, p in enumerate(d["parameters"])}
    assert min(lre_p.values()) >= bar_p, lre_p
    if name in EXACT:
        # Exact fit: the SDs are exactly zero, reported as exact, not as 0/0 = NaN or rounding.
        assert fit.exact_fit
        assert fit.residual_sd == 0.0
        assert fit.rss == 0.0
        assert np.all(fit.stderr == 0.0)
        assert all(params[p]["sd"] == 0.0 for p in d["parameters"])
        assert cert["residual_standard_deviation"] == 0.0
        return
    assert not fit.exact_fit
    lre_sd = {p: lre(fit.stderr[i], params[p]["sd"]) for i, p in enumerate(d["parameters"])}
    assert min(lre_sd.values()) >= bar_sd, lre_sd
    assert lre(fit.residual_sd, cert["residual_standard_deviation"]) >= bar_rsd
    # The error in units of the SD is what matters statistically. Measured maxima: Filip 6.9e-8,
    # Pontius 1.3e-11, Norris 9.3e-12, Longley 2.4e-12, the others < 3e-13; each bar is about a
    # digit above (filip_err for Filip, 1e-10 for the rest).
    err = np.array([abs(fit.coef[i] - params[p]["value"]) / params[p]["sd"]
                    for i, p in enumerate(d["parameters"])])
    assert err.max() < (filip_err if name == "Filip" else 1e-10)


def test_filip_condition_number_is_reported():
    # Filip's raw design has κ ≈ 1.8e15; column scaling brings it to ≈ 5.2e9 (measured). Both
    # are far from 1/eps-level problems after scaling, which is why QR keeps 7-8 digits.
    d, fit = fit_set("Filip")
    assert 1e9 < fit.condition_number < 1e11
    assert np.linalg.cond(design(d)) > 1e14


def test_normal_equations_fail_filip():
    # The regression this suite must catch: solving (XᵀX) b = Xᵀy squares κ (≈ 3e30 ≫ 1/eps),
    # so no digit survives (measured LRE ≈ −0.1; README of the NIST collection: "0 correct
    # digits"). Asserting < 3 is robust to the BLAS used, and far below the bar of 7 above.
    d = load("Filip")
    X, y = design(d), np.asarray(d["data"]["y"])
    b = np.linalg.solve(X.T @ X, X.T @ y)
    params = d["certified"]["parameters"]
    worst = min(lre(b[i], params[p]["value"]) for i, p in enumerate(d["parameters"]))
    assert worst < 3
    assert worst < BARS["Filip"][0]


def test_reproducible_bit_for_bit():
    # BAD_INPUTS.md N14: the same input gives the same output on one platform.
    _, a = fit_set("Filip")
    _, b = fit_set("Filip")
    assert np.array_equal(a.coef, b.coef) and np.array_equal(a.covariance, b.covariance)


def test_names_and_result_is_frozen():
    _, fit = fit_set("Norris")
    assert fit.names == ("B0", "B1")
    with pytest.raises(ValueError):
        fit.coef[0] = 1.0  # read-only array
    with pytest.raises(AttributeError):
        fit.rss = 0.0


# ---- weights (absolute-sigma semantics) ----------------------------------------------------------

def test_weighted_covariance_is_absolute():
    # A straight line with known σ: cov = (XᵀWX)⁻¹, independent of the scatter. Reference from
    # the closed form of weighted linear regression (S = Σw, Sx = Σwx, Sxx = Σwx², Δ = S·Sxx − Sx²):
    # var(a) = Sxx/Δ, var(b) = S/Δ, cov(a, b) = −Sx/Δ. Agreement to 1e-12 relative: both are a few
    # dozen roundings of well-conditioned sums.
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    sigma = np.array([0.1, 0.2, 0.1, 0.3, 0.2])
    w = 1 / sigma**2
    S, Sx, Sxx = w.sum(), (w * x).sum(), (w * x * x).sum()
    delta = S * Sxx - Sx**2
    expected = np.array([[Sxx, -Sx], [-Sx, S]]) / delta
    X = polynomial_design(x, 1)
    for scatter in (0.0, 1.0, 100.0):
        y = 2.0 + 3.0 * x + scatter * np.array([1, -1, 1, -1, 0.5]) * sigma
        fit = lstsq(X, y, sigma)
        assert fit.weighted
        np.testing.assert_allclose(fit.covariance, expected, rtol=1e-12)


def test_equal_weights_give_the_unweighted_coefficients():
    d = load("Pontius")
    X, y = design(d), np.asarray(d["data"]["y"])
    plain = lstsq(X, y)
    weighted = lstsq(X, y, sigma=plain.residual_sd)
    # Same least-squares problem up to a constant row factor: same coefficients to rounding
    # (1e-10 relative, given LRE ≈ 11.7 above), and the covariance with σ = s equals s²(XᵀX)⁻¹.
    np.testing.assert_allclose(weighted.coef, plain.coef, rtol=1e-10)
    np.testing.assert_allclose(weighted.covariance, plain.covariance, rtol=1e-10)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_invalid_sigma_is_an_error(bad):
    # BAD_INPUTS.md V11: a zero sigma never becomes an infinite weight.
    sigma = np.array([1.0, bad, 1.0, 1.0])
    with pytest.raises(FitError, match=r"uncertainties must be finite and > 0.*rows 2"):
        lstsq(polynomial_design([1.0, 2.0, 3.0, 4.0], 1), [1.0, 2.0, 2.5, 4.0], sigma)


# ---- identifiability, exactness, degenerate shapes -----------------------------------------------

def test_all_x_identical_is_not_identifiable():
    # BAD_INPUTS.md V9: a straight line through points at one x.
    X = polynomial_design(np.full(5, 3.0), 1)
    with pytest.raises(FitError, match=r"model not identifiable: column 'b' \(#2\)"):
        lstsq(X, [1.0, 2.0, 3.0, 4.0, 5.0], names=("a", "b"))


def test_zero_column_is_not_identifiable():
    X = np.column_stack([np.ones(4), np.zeros(4)])
    with pytest.raises(FitError, match=r"model not identifiable: column 'c1' \(#2\) is all zero"):
        lstsq(X, [1.0, 2.0, 3.0, 4.0])


def test_constant_y_is_an_exact_fit_not_an_error():
    # A linear model stays identifiable when y is constant: the slope is exactly 0 (the
    # "constant y" rule of V9 belongs to fitters where that means "no information").
    fit = lstsq(polynomial_design([1.0, 2.0, 3.0], 1), [5.0, 5.0, 5.0])
    assert fit.exact_fit and fit.residual_sd == 0.0
    np.testing.assert_allclose(fit.coef, [5.0, 0.0], atol=1e-14)  # a few roundings of 5
    assert np.all(fit.stderr == 0.0)


def test_zero_dof_has_no_stderr():
    fit = lstsq(polynomial_design([1.0, 2.0], 1), [1.0, 3.0])
    assert fit.dof == 0 and fit.covariance is None and fit.stderr is None
    assert math.isnan(fit.residual_sd)
    np.testing.assert_allclose(fit.coef, [-1.0, 2.0], rtol=1e-14)


def test_too_few_points_and_non_finite_data():
    with pytest.raises(FitError, match="need >= 3 points"):
        lstsq(polynomial_design([1.0, 2.0], 2), [1.0, 2.0])
    with pytest.raises(FitError, match="y is not finite at rows 2"):
        lstsq(polynomial_design([1.0, 2.0, 3.0], 1), [1.0, math.nan, 2.0])


def test_polynomial_design_columns():
    X = polynomial_design([2.0, 3.0], 3, intercept=False)
    np.testing.assert_array_equal(X, [[2, 4, 8], [3, 9, 27]])
    np.testing.assert_array_equal(polynomial_design([2.0], 2)[0], [1, 2, 4])


def test_collinear_column_is_named():
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    X = np.column_stack([np.ones_like(x), x, 2 * x + 1])
    with pytest.raises(FitError, match=r"column 'c2' \(#3\) is a linear combination"):
        lstsq(X, x**2)


def test_covariance_is_symmetric_with_non_negative_variances():
    # BAD_INPUTS.md N9: R⁻¹R⁻ᵀ is formed so that the covariance is exactly symmetric and its
    # diagonal a sum of squares, even for Filip (scaled κ ≈ 5e9): never a "± nan".
    _, fit = fit_set("Filip")
    assert np.array_equal(fit.covariance, fit.covariance.T)
    assert np.all(np.diag(fit.covariance) > 0)
