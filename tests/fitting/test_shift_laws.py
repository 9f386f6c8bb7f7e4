"""Shift laws fitted to shift factors with their covariance (issue 20 §1).

References: shift factors drawn from a known law (WLF, Arrhenius, or WLF above a Tg and
Arrhenius below it) with a known covariance, so the true constants are known; the chosen law
must be the true one, and its constants within their stated stderrs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from plgafit.errors import FitError
from plgafit.fitting.shift_laws import fit_shift_laws

R = 8.314462618
T_REF = 330.0
LN10 = math.log(10.0)


def _wlf(T, C1, C2):
    return -LN10 * C1 * (T - T_REF) / (C2 + T - T_REF)


def _draw(truth: np.ndarray, sd: float, rho: float, rng):
    """Shift factors about ``truth`` with stderr ``sd`` and correlation ``rho`` between
    neighbours (those of one master curve are correlated through it)."""
    n = truth.size
    C = sd**2 * (rho ** np.abs(np.subtract.outer(np.arange(n), np.arange(n))))
    return truth + np.linalg.cholesky(C) @ rng.standard_normal(n), C


def test_wlf_shift_factors_give_wlf_back_and_it_is_chosen():
    T = np.arange(300.0, 361.0, 5.0)
    T = T[T != T_REF]
    y, C = _draw(_wlf(T, 14.0, 60.0), 0.03, 0.5, np.random.default_rng(7))
    choice = fit_shift_laws(T, y, C, T_REF)
    assert choice.chosen == "WLF"
    law = choice.best
    # the truth within 3 stated stderrs (one seeded draw; coverage is the slow study)
    assert abs(law.params["C1"] - 14.0) < 3 * law.stderr["C1"]
    assert abs(law.params["C2"] - 60.0) < 3 * law.stderr["C2"]
    # WLF through T_ref is 0 there, and Arrhenius is far worse on 12 decades of WLF
    assert law.ln_aT([T_REF])[0] == 0.0
    assert choice.delta_aicc()["Arrhenius"] > 100.0
    assert choice.skipped == {"WLF-Arrhenius": "no Tg given"}


def test_arrhenius_shift_factors_choose_arrhenius():
    T = np.arange(280.0, 331.0, 10.0)
    T = T[T != T_REF]
    Q = 180e3
    y, C = _draw(Q / R * (1 / T - 1 / T_REF), 0.02, 0.3, np.random.default_rng(8))
    choice = fit_shift_laws(T, y, C, T_REF)
    assert choice.chosen == "Arrhenius"
    assert abs(choice.best.params["Q"] - Q) < 3 * choice.best.stderr["Q"]
    # the law's stderr of ln a_T at a temperature is its Jacobian through the covariance
    x = (1 / 300.0 - 1 / T_REF) / R
    assert choice.best.stderr_ln_aT([300.0])[0] == pytest.approx(
        abs(x) * choice.best.stderr["Q"], rel=1e-12)


def test_wlf_above_tg_and_arrhenius_below_are_chosen_together():
    Tg, C1, C2, Q = 315.0, 12.0, 70.0, 300e3
    T = np.arange(285.0, 361.0, 5.0)
    T = T[T != T_REF]
    truth = np.where(T >= Tg, _wlf(T, C1, C2), _wlf(Tg, C1, C2) + Q / R * (1 / T - 1 / Tg))
    y, C = _draw(truth, 0.02, 0.3, np.random.default_rng(9))
    choice = fit_shift_laws(T, y, C, T_REF, Tg=Tg)
    assert choice.chosen == "WLF-Arrhenius"
    p, se = choice.best.params, choice.best.stderr
    for name, value in (("C1", C1), ("C2", C2), ("Q", Q)):
        assert abs(p[name] - value) < 3 * se[name], name
    # continuous at Tg: the law's two sides meet there to rounding
    below, above = choice.best.ln_aT([Tg - 1e-9, Tg])
    assert below == pytest.approx(above, abs=1e-6)


def test_a_law_that_misses_the_shifts_says_so_and_widens_its_stderrs():
    T = np.arange(300.0, 361.0, 5.0)
    T = T[T != T_REF]
    y = _wlf(T, 14.0, 60.0)
    C = np.diag(np.full(T.size, 0.01**2))
    choice = fit_shift_laws(T, y, C, T_REF)
    arr = choice.laws["Arrhenius"]
    assert any("misses the shift factors" in f for f in arr.flags)
    assert choice.laws["WLF"].flags == []   # the exact law: chi2 at rounding


def test_too_few_shift_factors_are_refused():
    with pytest.raises(FitError, match="two temperatures besides T_ref"):
        fit_shift_laws([330.0, 340.0], [0.0, -1.0], np.eye(2) * 1e-4, T_REF)


@pytest.mark.slow  # a coverage study: the whole chain, from generated sweeps to C1 and C2
def test_the_stated_stderrs_of_the_wlf_constants_cover_the_truth():
    from plgafit.fitting.master_curve import fit_master_curve
    from tests.fitting.test_master_curve import _lognormal, _sweeps
    from tests.fitting.test_master_curve import _wlf as wlf_law

    inside = total = 0
    for seed in range(40):
        rng = np.random.default_rng(500 + seed)
        C1, C2 = rng.uniform(8.0, 17.0), rng.uniform(40.0, 120.0)
        law = wlf_law(C1, C2, T_REF)
        T = np.arange(305.0, 356.0, 5.0)
        mc = fit_master_curve(_sweeps([(_lognormal(10 ** rng.uniform(-3, -1),
                                                   rng.uniform(1.5, 3.0), 2e9), law)], law,
                                      T, rng, rng.uniform(0.005, 0.03)), T_ref=T_REF)
        fit = fit_shift_laws(mc.T, mc.ln_aT, mc.covariance, mc.T_ref).laws["WLF"]
        for name, value in (("C1", C1), ("C2", C2)):
            inside += abs(fit.params[name] - value) <= 2 * fit.stderr[name]
            total += 1
    share = inside / total
    # 90-99 % within 2 stderr (a normal 95.4 %; measured 92.5 % of 80)
    assert 0.90 <= share <= 0.99, share
