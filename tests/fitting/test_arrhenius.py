"""Centred Arrhenius fits (paper Eqs. 1-2, PHYSICS.md §1; BAD_INPUTS.md V5, V9-V11, N7-N9, N12-N14).

Reference values come from the physics (paper Table 1 through the independent model functions of
:mod:`plgafit.models`), from closed-form least-squares formulas, or from Monte Carlo.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats
from uncertainties import correlation_matrix, ufloat

from plgafit.constants import ZERO_CELSIUS, R
from plgafit.errors import CardError, ExtrapolationWarning, FitError, PlgafitWarning, UsageError
from plgafit.fitting.arrhenius import ArrheniusLaw, fit_arrhenius
from plgafit.models.arrhenius import tau
from plgafit.models.solvent import solvent_rate

Q_M, TAU_M0 = 206e3, 6.4e-32  # paper Table 1 (PHYSICS.md §1)
T_TABLE1 = np.arange(40.0, 66.0, 5.0) + ZERO_CELSIUS  # 40-65 °C, the stress-relaxation range
T50 = 50.0 + ZERO_CELSIUS


def _design_rms(T: np.ndarray, T_ref: float) -> float:
    """√Σ(1/T − 1/T_ref)², the spread of the centred regressor."""
    return float(np.sqrt(np.sum((1 / T - 1 / T_ref) ** 2)))


# ---- exact data from the paper -------------------------------------------------------------------

def test_table1_exact_data_are_recovered():
    y = tau(T_TABLE1, Q_M, TAU_M0)
    res = fit_arrhenius(T_TABLE1, y, name="tau_m")
    # The data are built in floating point from the uncentred law, so ln τ carries absolute
    # errors of ~ (Q/RT ≈ 79)·eps ≈ 2e-14; over Δ(1/T) ≈ 2.4e-4 that moves Q by ~1e-13
    # relative, and ln τ0 = ln τ_ref − Q/(R T_ref) by ~76 × that. 1e-10 leaves ≥ 2 digits.
    assert res.values["Q"] == pytest.approx(Q_M, rel=1e-10)
    assert res.values["prefactor"] == pytest.approx(TAU_M0, rel=1e-10)
    assert res.values["ln_prefactor"] == pytest.approx(math.log(TAU_M0), abs=1e-10)
    assert res.flags == ("exact fit",)
    assert res.success
    # Exact, not estimated: zero stderr and residual SD, no NaN from 0/0 (N8).
    assert res.stderr["Q"] == 0.0 and res.stderr["ln_at_T_ref"] == 0.0
    assert res.stderr["prefactor"] == 0.0
    assert res.statistics["residual_sd"] == 0.0
    assert np.all(np.isfinite(res.correlation))
    assert res.units["Q"] == "J/mol" and res.units["at_T_ref"] == "s"
    # τ_m at 40, 50, 65 °C as PHYSICS.md prints them (4, 3, 3 significant digits).
    law = ArrheniusLaw.from_fit(res)
    got = law.value(np.array([40.0, 50.0, 65.0]) + ZERO_CELSIUS)
    assert [float(f"{g:.4g}") for g in got[:1]] == [1469.0]
    assert [float(f"{g:.3g}") for g in got[1:]] == [127.0, 4.23]


def test_default_T_ref_is_inside_the_data_and_exact():
    res = fit_arrhenius(T_TABLE1, tau(T_TABLE1, Q_M, TAU_M0))
    T_ref = res.values["T_ref"]
    assert T_TABLE1.min() < T_ref < T_TABLE1.max()
    # 1/T_ref is the mean of 1/T, to a couple of roundings.
    assert 1 / T_ref == pytest.approx(np.mean(1 / T_TABLE1), rel=1e-15)
    assert res.stderr["T_ref"] == 0.0 and res.units["T_ref"] == "K"
    assert res.names == ("ln_at_T_ref", "Q")


# ---- N7: tiny prefactor, 10-25 K span ------------------------------------------------------------

@pytest.mark.parametrize("Q", [150e3, 206e3, 250e3])
@pytest.mark.parametrize("span", [10.0, 25.0])
def test_narrow_range_fit_is_centred_and_reports_the_correlation(Q, span):
    rng = np.random.default_rng(20240607)
    T = np.linspace(313.15, 313.15 + span, 6)
    y = tau(T, Q, TAU_M0) * np.exp(rng.normal(0.0, 0.05, T.size))
    with np.errstate(all="raise"):  # no overflow, underflow or invalid operation anywhere
        res = fit_arrhenius(T, y)
    # At the centred T_ref the estimates are uncorrelated by construction: what remains is
    # rounding in Σ(1/T − 1/T_ref) (measured ~1e-14).
    assert abs(res.values["correlation"]) < 1e-12
    assert res.details["correlation"] == res.values["correlation"]
    # The uncentred pair (ln τ0, Q) is almost perfectly anti-correlated (measured −0.99994 for
    # 10 K, −0.9997 for 25 K): that is why τ0 alone is meaningless (PHYSICS.md §1).
    u = res.uvars
    assert correlation_matrix([u["ln_prefactor"], u["Q"]])[0, 1] < -0.999
    # ln τ0 is far less certain than ln τ_ref; with corr = 0 the ratio is fixed by the design:
    # √(1 + n/(T_ref² Σu²)) ≈ 90 (10 K) or 38 (25 K). 1e-10: a few roundings of O(1) numbers.
    T_ref = res.values["T_ref"]
    ratio = res.stderr["ln_prefactor"] / res.stderr["ln_at_T_ref"]
    expected = math.sqrt(1 + T.size / (T_ref * _design_rms(T, T_ref)) ** 2)
    assert ratio == pytest.approx(expected, rel=1e-10)
    assert ratio > 30
    # ... so the derived prefactor has a large relative uncertainty (measured 50-215 %).
    assert res.stderr["prefactor"] / res.values["prefactor"] > 0.3
    # and the truth lies within the 99.99 % Student-t interval of the 4-dof fit (t ≈ 8.6).
    t = stats.t.ppf(1 - 0.5e-4, res.statistics["nfree"])
    assert abs(res.values["ln_prefactor"] - math.log(TAU_M0)) < t * res.stderr["ln_prefactor"]
    assert abs(res.values["Q"] - Q) < t * res.stderr["Q"]


def test_out_of_float_range_prefactor_is_reported_in_log_space():
    # A hypothetical Q = 2.5 MJ/mol: exp(Q/RT) ≈ e^960 overflows and τ0 ≈ e^−920 underflows,
    # yet τ(T) ~ 100 s is ordinary. No warning, no exception: ln τ0 carries the information.
    T = np.linspace(313.15, 323.15, 5)
    ln_y = np.log(100.0) + (2.5e6 / R) * (1 / T - 1 / 318.0)
    with np.errstate(all="raise"):
        res = fit_arrhenius(T, np.exp(ln_y))
    assert res.values["Q"] == pytest.approx(2.5e6, rel=1e-10)  # as in the Table 1 test
    assert math.isfinite(res.values["ln_prefactor"]) and res.values["ln_prefactor"] < -745
    assert res.values["prefactor"] == 0.0 and res.stderr["prefactor"] is None
    assert any("outside the float range" in w for w in res.details["warnings"])
    with pytest.raises(CardError, match="outside the float range"):
        ArrheniusLaw.from_fit(res).to_card()  # the card schema needs a positive float


# ---- Monte Carlo: reported stderr against the scatter of refits ----------------------------------

def test_reported_stderr_matches_monte_carlo():
    rng = np.random.default_rng(12345)
    n_rep, sigma = 2000, 0.1  # 10 % scatter in τ, typical of repeated relaxation tests
    truth = np.log(tau(T_TABLE1, Q_M, TAU_M0))
    noise = rng.normal(0.0, sigma, (n_rep, T_TABLE1.size))
    fits = [fit_arrhenius(T_TABLE1, np.exp(truth + e)) for e in noise]
    est = {k: np.array([f.values[k] for f in fits]) for k in ("Q", "ln_at_T_ref", "ln_prefactor")}
    # With equal σ the weighted fit has the same estimates and T_ref, and its (absolute-σ)
    # stderr is the exact SD of the estimator.
    ref = fit_arrhenius(T_TABLE1, np.exp(truth), sigma_ln=sigma)
    # Sampling error of an SD from N normal draws: 1/√(2(N−1)) = 1.6 % (N = 2000). The RMS of the
    # unweighted stderr adds the scatter of s² over N fits of 4 dof: √(1/(2·dof·N)) = 0.8 %.
    # Bars at 4 combined standard errors: 6.4 % and 7.1 %.
    tol_abs = 4 / math.sqrt(2 * (n_rep - 1))
    dof = T_TABLE1.size - 2
    tol_rms = 4 * math.sqrt(1 / (2 * (n_rep - 1)) + 1 / (2 * dof * n_rep))
    for k in est:
        sd = np.std(est[k], ddof=1)
        assert ref.stderr[k] / sd == pytest.approx(1, abs=tol_abs), k
        rms = math.sqrt(np.mean([f.stderr[k] ** 2 for f in fits]))
        assert rms / sd == pytest.approx(1, abs=tol_rms), k
    # Correlations: centred pair ≈ 0, uncentred pair ≈ reported; the SE of a sample correlation
    # is (1 − ρ²)/√N, so 4/√N = 0.09 for ρ ≈ 0 and far less for ρ ≈ −1 (bar 1e-3 there).
    emp = np.corrcoef(est["Q"], est["ln_at_T_ref"])[0, 1]
    assert abs(emp) < 4 / math.sqrt(n_rep)
    emp_pref = np.corrcoef(est["Q"], est["ln_prefactor"])[0, 1]
    u = ref.uvars  # one call: each call of FitResult.uvars makes a new, independent set
    rep_pref = correlation_matrix([u["Q"], u["ln_prefactor"]])[0, 1]
    assert emp_pref == pytest.approx(rep_pref, abs=1e-3)


def test_independent_propagation_overstates_the_uncertainty():
    # PHYSICS.md §1 with the paper's ±: τ_m0 = 6.4 ± 0.2e-32 s and Q_m = 206 ± 6 kJ/mol taken as
    # independent give σ(ln τ) at 50 °C = 2.2, a factor ~9 in τ or η.
    paper = ufloat(math.log(TAU_M0), 0.2 / 6.4) + ufloat(Q_M, 6e3) / (R * T50)
    assert round(paper.std_dev, 1) == 2.2
    assert round(math.exp(paper.std_dev)) == 9
    # A fit with the same σ(Q) = 6 kJ/mol over the paper's 40-65 °C: choose the absolute σ of
    # ln τ that gives it (stderr(Q) = R σ / √Σu² for the centred design).
    T_ref = 1 / np.mean(1 / T_TABLE1)
    sigma = 6e3 * _design_rms(T_TABLE1, T_ref) / R  # ≈ 0.14
    rng = np.random.default_rng(9)
    y = tau(T_TABLE1, Q_M, TAU_M0) * np.exp(rng.normal(0.0, sigma, T_TABLE1.size))
    res = fit_arrhenius(T_TABLE1, y, sigma_ln=sigma)
    assert res.stderr["Q"] == pytest.approx(6e3, rel=1e-12)  # closed form, a few roundings
    law = ArrheniusLaw.from_fit(res)
    v = law.uvalue(T50)
    sd_correlated = v.std_dev / v.nominal_value  # first-order σ(ln τ)
    # Centred closed form: σ² = σ_ref² + (σ_Q/R)²(1/T − 1/T_ref)² (corr = 0), to rounding.
    expected = math.hypot(res.stderr["ln_at_T_ref"],
                          res.stderr["Q"] / R * (1 / T50 - 1 / res.values["T_ref"]))
    assert sd_correlated == pytest.approx(expected, rel=1e-10)
    # Independent (ln τ0, Q) from the same fit: at least the Q term 6 kJ/mol / (R·323 K) = 2.2.
    indep = (ufloat(res.values["ln_prefactor"], res.stderr["ln_prefactor"])
             + ufloat(res.values["Q"], res.stderr["Q"]) / (R * T50))
    assert indep.std_dev > 2.2 > 30 * sd_correlated  # measured 3.1 vs 0.06
    # The derived uvars keep the correlation and reproduce the centred result exactly.
    u = res.uvars
    back = u["ln_prefactor"] + u["Q"] / (R * T50)
    assert back.std_dev == pytest.approx(expected, rel=1e-9)  # cancellation of terms ~2.2


# ---- degenerate inputs (V5, V9, V10, V11) --------------------------------------------------------

def test_two_temperatures_give_values_without_stderr():
    T = np.array([313.15, 338.15])
    with pytest.warns(PlgafitWarning, match="0 degrees of freedom"):
        res = fit_arrhenius(T, tau(T, Q_M, TAU_M0))
    assert res.values["Q"] == pytest.approx(Q_M, rel=1e-10)  # as in the Table 1 test
    assert "no stderr (0 dof)" in res.flags and "exact fit" not in res.flags
    assert res.covariance is None
    for k in ("Q", "ln_at_T_ref", "at_T_ref", "prefactor", "ln_prefactor"):
        assert res.stderr[k] is None
    law = ArrheniusLaw.from_fit(res)
    assert math.isnan(law.uvalue(320.0).std_dev)  # unknown, never a fabricated 0
    card = law.to_card()
    assert card["Q"]["stderr"] is None and card["correlation"] is None
    assert card["prefactor"]["stderr"] is None and card["ln_at_T_ref_stderr"] is None
    assert card["flags"] == ["no stderr (0 dof)"]


def test_two_temperatures_with_stated_sigma_propagate_it():
    # Design decision: with user-supplied σ the covariance is the propagated one (not invented),
    # so a 2-point fit has a stderr: σ_Q = R σ √2 / |1/T1 − 1/T2| for two points.
    T = np.array([313.15, 338.15])
    res = fit_arrhenius(T, tau(T, Q_M, TAU_M0), sigma_ln=0.1)
    assert "no stderr (0 dof)" not in res.flags
    expected = R * 0.1 * math.sqrt(2) / abs(1 / T[0] - 1 / T[1])
    assert res.stderr["Q"] == pytest.approx(expected, rel=1e-12)


def test_exact_data_with_stated_sigma_keep_the_sigma_stderr():
    # Absolute-σ semantics: zero scatter does not make the stderr zero, so no "exact fit" flag;
    # the stderr is the closed form R σ / √Σu² (a few roundings: 1e-12).
    res = fit_arrhenius(T_TABLE1, tau(T_TABLE1, Q_M, TAU_M0), sigma_ln=0.1)
    assert "exact fit" not in res.flags
    assert res.stderr["Q"] == pytest.approx(
        R * 0.1 / _design_rms(T_TABLE1, res.values["T_ref"]), rel=1e-12)
    assert any("exactly on the law" in w for w in res.details["warnings"])


@pytest.mark.parametrize("T", [[330.0], [330.0, 330.0, 330.0]])
def test_one_temperature_is_an_error(T):
    with pytest.raises(FitError, match="single temperature"):
        fit_arrhenius(T, np.linspace(1.0, 2.0, len(T)))


def test_celsius_looking_temperatures_warn():
    T_c = np.array([40.0, 50.0, 65.0])
    with pytest.warns(PlgafitWarning, match="look like °C"):
        res = fit_arrhenius(T_c, [1469.0, 127.0, 4.23])
    assert any("look like °C" in w for w in res.details["warnings"])


@pytest.mark.parametrize("bad", [0.0, -273.15])
def test_non_positive_temperature_is_an_error(bad):
    with pytest.raises(FitError, match="T must be > 0 K"):
        fit_arrhenius([bad, 320.0, 330.0], [1.0, 2.0, 3.0])


@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_non_positive_y_is_an_error(bad):
    with pytest.raises(FitError, match=r"y must be > 0.*points 2"):
        fit_arrhenius([310.0, 320.0, 330.0], [1.0, bad, 3.0])


def test_non_finite_input_and_bad_sigma_are_errors():
    with pytest.raises(FitError, match="not finite at points 3"):
        fit_arrhenius([310.0, 320.0, math.nan], [1.0, 2.0, 3.0])
    with pytest.raises(FitError, match="sigma_ln must be finite and > 0"):
        fit_arrhenius([310.0, 320.0, 330.0], [3.0, 2.0, 1.0], sigma_ln=[0.1, 0.0, 0.1])


def test_constant_y_is_not_identifiable():
    with pytest.raises(FitError, match="model not identifiable"):
        fit_arrhenius([310.0, 320.0, 330.0], [5.0, 5.0, 5.0])


def test_unknown_kind_is_a_usage_error():
    with pytest.raises(UsageError, match="kind"):
        fit_arrhenius([310.0, 320.0, 330.0], [3.0, 2.0, 1.0], kind="viscosity")


# ---- rates, scaling, weighting, reproducibility --------------------------------------------------

def test_rate_kind_recovers_solvent_escape_energy():
    # Paper §4 / PHYSICS.md §2: the TGA rate constant A(T) is Arrhenius with 55 kJ/mol, and a
    # rate *grows* with T. The reference values come from the model function, not the fitter.
    T = np.array([50.0, 55.0, 65.0]) + ZERO_CELSIUS
    A = solvent_rate(T, 55e3, 1 / 1200.0, 328.15)
    res = fit_arrhenius(T, A, kind="rate", name="A_solvent")
    assert res.values["Q"] == pytest.approx(55e3, rel=1e-10)  # exact data, as for Table 1
    assert res.flags == ("exact fit",)
    assert res.units["at_T_ref"] == "1/s" and res.units["prefactor"] == "1/s"
    # y_0 = A_ref exp(+Q/(R T_ref)) for a rate: check at_T_ref and the prefactor independently.
    T_ref = res.values["T_ref"]
    assert res.values["at_T_ref"] == pytest.approx(float(solvent_rate(T_ref, 55e3, 1 / 1200.0,
                                                                      328.15)), rel=1e-12)
    assert res.values["prefactor"] == pytest.approx(
        (1 / 1200.0) * math.exp(55e3 / (R * 328.15)), rel=1e-11)
    law = ArrheniusLaw.from_fit(res)
    assert law.value(T[-1]) > law.value(T[0])
    # The same data read as a time give −Q: the sign convention is explicit, not guessed.
    assert fit_arrhenius(T, A).values["Q"] == pytest.approx(-55e3, rel=1e-10)


def test_scaling_y_changes_only_the_reference_value():
    # N12: τ in s vs µs (× 1e6). ln y shifts by ln 1e6 ≈ 13.8, adding ≲ 14·eps of rounding to
    # each ln y; that moves Q by ~1e-15 relative (measured 8e-16) and ln τ_ref by ~1e-15 (2e-15).
    rng = np.random.default_rng(3)
    y = tau(T_TABLE1, Q_M, TAU_M0) * np.exp(rng.normal(0.0, 0.1, T_TABLE1.size))
    a, b = fit_arrhenius(T_TABLE1, y), fit_arrhenius(T_TABLE1, y * 1e6, unit="us")
    assert b.values["Q"] == pytest.approx(a.values["Q"], rel=1e-12)
    assert b.values["ln_at_T_ref"] - a.values["ln_at_T_ref"] == pytest.approx(math.log(1e6),
                                                                              abs=1e-12)
    assert b.values["prefactor"] == pytest.approx(1e6 * a.values["prefactor"], rel=1e-11)
    for k in ("Q", "ln_at_T_ref", "ln_prefactor"):
        assert b.stderr[k] == pytest.approx(a.stderr[k], rel=1e-10), k
    # The design does not depend on y: its condition number is identical, and it is 1 at the
    # centred T_ref (orthogonal columns after scaling).
    assert b.statistics["condition_number"] == a.statistics["condition_number"]
    assert a.statistics["condition_number"] == pytest.approx(1.0, abs=1e-12)
    assert b.units["at_T_ref"] == "us"


def test_weighted_default_T_ref_decorrelates():
    sigma = np.array([0.05, 0.1, 0.2, 0.05, 0.1, 0.3])
    rng = np.random.default_rng(5)
    y = tau(T_TABLE1, Q_M, TAU_M0) * np.exp(rng.normal(0.0, sigma))
    res = fit_arrhenius(T_TABLE1, y, sigma_ln=sigma)
    assert abs(res.values["correlation"]) < 1e-12  # rounding only, as in the N7 test
    assert res.statistics["weighted"] is True


def test_given_T_ref_outside_the_data_is_correlated():
    y = tau(T_TABLE1, Q_M, TAU_M0) * np.exp(np.array([0.1, -0.1, 0.05, 0.0, -0.05, 0.1]))
    far = fit_arrhenius(T_TABLE1, y, T_ref=1e6)  # ≈ the uncentred form
    near = fit_arrhenius(T_TABLE1, y)
    assert far.values["correlation"] < -0.999
    # The physics is the same whatever T_ref: Q and the curve agree to rounding (ln τ0 of ~−72
    # formed from terms of ~80: 1e-12 relative is several digits of margin).
    assert far.values["Q"] == pytest.approx(near.values["Q"], rel=1e-10)
    assert far.values["ln_prefactor"] == pytest.approx(near.values["ln_prefactor"], rel=1e-10)
    assert far.stderr["Q"] == pytest.approx(near.stderr["Q"], rel=1e-8)


def test_reproducible_bit_for_bit():
    # N14: same input, same output on one platform.
    rng = np.random.default_rng(11)
    y = tau(T_TABLE1, Q_M, TAU_M0) * np.exp(rng.normal(0.0, 0.1, T_TABLE1.size))
    assert fit_arrhenius(T_TABLE1, y).summary() == fit_arrhenius(T_TABLE1, y).summary()


# ---- the law object ------------------------------------------------------------------------------

def _noisy_law() -> tuple[ArrheniusLaw, object]:
    y = tau(T_TABLE1, Q_M, TAU_M0) * np.exp(np.array([0.1, -0.1, 0.05, 0.0, -0.05, 0.1]))
    res = fit_arrhenius(T_TABLE1, y, name="tau_m")
    return ArrheniusLaw.from_fit(res), res


def test_law_extrapolation_warns_and_range_edges_do_not():
    law, _ = _noisy_law()
    assert law.T_range == (T_TABLE1.min(), T_TABLE1.max())
    law.value([40.0 + ZERO_CELSIUS, 65.0 + ZERO_CELSIUS])  # edges: no warning (-W error)
    with pytest.warns(ExtrapolationWarning, match="outside the fitted range"):
        law.value(25.0 + ZERO_CELSIUS)
    with pytest.warns(ExtrapolationWarning):
        law.uvalue(np.array([300.0, 320.0]))


def test_law_values_are_correlated_and_match_the_fit():
    law, res = _noisy_law()
    T = np.array([315.0, 325.0, 335.0])
    ln_expected = res.values["ln_at_T_ref"] + res.values["Q"] / R * (1 / T - res.values["T_ref"]
                                                                       ** -1)
    np.testing.assert_allclose(np.log(law.value(T)), ln_expected, rtol=1e-13)  # rounding
    uv = law.uvalue(T)
    assert uv.shape == (3,)
    # Values from one law share their inputs: corr(τ(315 K), τ(335 K)) is that of the model,
    # negative here because the two ends pivot about T_ref.
    assert correlation_matrix(list(uv))[0, 2] < 0
    assert law.uvalue(res.values["T_ref"]).std_dev == pytest.approx(
        res.values["at_T_ref"] * res.stderr["ln_at_T_ref"], rel=1e-12)


def test_card_contract():
    law, res = _noisy_law()
    card = law.to_card()
    # The keys the card schema requires, plus its optional extras.
    assert {"Q", "T_ref", "at_T_ref", "prefactor", "correlation"} <= set(card)
    assert set(card) <= {"Q", "T_ref", "at_T_ref", "prefactor", "correlation",
                         "ln_at_T_ref_stderr", "T_range", "sign", "flags"}
    for key in ("Q", "T_ref", "at_T_ref", "prefactor"):
        assert set(card[key]) == {"value", "unit", "stderr"}
    assert card["Q"]["unit"] == "J/mol" and card["T_ref"]["unit"] == "K"
    assert card["at_T_ref"]["unit"] == "s" and card["prefactor"]["unit"] == "s"
    assert card["T_ref"]["stderr"] == 0.0 and card["sign"] == 1
    assert card["T_range"] == [T_TABLE1.min(), T_TABLE1.max()]
    # The stderrs are those of the fit (same covariance, same linearisation): 1e-12 = rounding.
    assert card["Q"]["stderr"] == pytest.approx(res.stderr["Q"], rel=1e-12)
    assert card["at_T_ref"]["stderr"] == pytest.approx(res.stderr["at_T_ref"], rel=1e-12)
    assert card["prefactor"]["stderr"] == pytest.approx(res.stderr["prefactor"], rel=1e-12)
    assert card["ln_at_T_ref_stderr"] == pytest.approx(res.stderr["ln_at_T_ref"], rel=1e-12)
    assert isinstance(card["correlation"], float)
    json.dumps(card, allow_nan=False)  # plain JSON types only
    # η = E·τ: an exact scale changes the reference value and prefactor, not Q or the
    # relative uncertainty.
    scaled = law.to_card(scale=1.5e6, unit="Pa s")
    assert scaled["at_T_ref"]["unit"] == "Pa s"
    assert scaled["at_T_ref"]["value"] == pytest.approx(1.5e6 * card["at_T_ref"]["value"],
                                                        rel=1e-14)
    assert scaled["Q"] == card["Q"]
    assert (scaled["prefactor"]["stderr"] / scaled["prefactor"]["value"]
            == pytest.approx(card["prefactor"]["stderr"] / card["prefactor"]["value"],
                             rel=1e-12))
    with pytest.raises(UsageError):
        law.to_card(scale=2.0)


def test_rate_card_has_sign_and_unit():
    T = np.array([50.0, 55.0, 65.0]) + ZERO_CELSIUS
    rng = np.random.default_rng(8)
    A = solvent_rate(T, 55e3, 1 / 1200.0, 328.15) * np.exp(rng.normal(0.0, 0.02, T.size))
    card = ArrheniusLaw.from_fit(fit_arrhenius(T, A, kind="rate")).to_card()
    assert card["sign"] == -1 and card["at_T_ref"]["unit"] == "1/s"
    assert card["prefactor"]["unit"] == "1/s" and card["Q"]["value"] > 0


def test_from_fit_rejects_other_models():
    _, res = _noisy_law()
    from dataclasses import replace

    with pytest.raises(UsageError):
        ArrheniusLaw.from_fit(replace(res, model="sls"))


# ---- issue 10 §1: the whole range a lab meets -----------------------------------------------

@pytest.mark.parametrize("Q", [20e3, 100e3, 500e3])
@pytest.mark.parametrize(("T_lo", "T_hi"), [(0.0, 40.0), (100.0, 250.0), (0.0, 250.0)])
def test_exact_data_over_the_lab_range_are_recovered(Q, T_lo, T_hi):
    # 20-500 kJ/mol over 0-250 °C: τ spans up to Q/R (1/273 − 1/523)/ln 10 = 38 decades at
    # 500 kJ/mol. Exact data: Q to rounding. ln τ is ~100 at 0 °C and the fit is centred, so
    # the rounding of ln y (1e-14 relative) over a 1/T spread of 1.7e-3 gives Q to ~1e-9.
    T = np.linspace(T_lo, T_hi, 8) + ZERO_CELSIUS
    y = tau(T, Q, 1e-20)
    res = fit_arrhenius(T, y)
    assert res.values["Q"] == pytest.approx(Q, rel=1e-9)
    assert math.isfinite(res.values["ln_at_T_ref"]) and res.success


@pytest.mark.slow
@pytest.mark.parametrize("Q", [20e3, 500e3])
@pytest.mark.parametrize("sigma", [0.01, 0.2])
def test_stderr_coverage_over_the_lab_range(Q, sigma):
    # 1 % and 20 % scatter in τ, 0-250 °C, 30+ decades at 500 kJ/mol: the truth lies within
    # 2 stderr in 95.4 % of 1000 fits if the (t-scaled) stderr is right. With 6 dof the
    # unscaled stderr covers only ~90 %; the card's t(dof)/z factor restores 95.4 %.
    from plgafit.card import coverage_factor

    rng = np.random.default_rng(int(Q) + int(100 * sigma))
    T = np.linspace(0.0, 250.0, 8) + ZERO_CELSIUS
    truth = np.log(tau(T, Q, 1e-20))
    k = coverage_factor(T.size - 2)
    hits = 0
    for _ in range(1000):
        res = fit_arrhenius(T, np.exp(truth + rng.normal(0.0, sigma, T.size)))
        hits += abs(res.values["Q"] - Q) <= 2 * k * res.stderr["Q"]
    # binomial SD at p = 0.954, N = 1000: 0.66 %; 4 SD either side
    assert 0.954 - 0.027 <= hits / 1000 <= 0.954 + 0.027
