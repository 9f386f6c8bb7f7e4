"""The trust check on the hard NIST StRD problems (BAD_INPUTS.md N3, N4, N5).

plgafit fits no VFT law, no free sum of exponentials and no Gaussian peak, but its judge of a
least-squares end point, :func:`plgafit.fitting.trust.trust_check`, is written for any
solver and any model. Here scipy's trust-region solver fits MGH10 and Nelson (N3), Lanczos1-3
(N4), and Eckerle4 and Gauss3 (N5) from both NIST starts, with analytic Jacobians, and the
check judges each end point. The property NIST's sets are made to test: an end point the check
trusts is the certified minimum (parameters to 6 digits, the covariance of
:func:`plgafit.fitting.trust.covariance` giving the certified standard deviations), and one
it does not trust is refused loudly — never a trusted wrong answer.

Reference: NIST/ITL StRD nonlinear regression, certified values (tests/data/nist-strd).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import least_squares

from plgafit.fitting.trust import covariance, trust_check

DATA = Path(__file__).resolve().parents[1] / "data" / "nist-strd"


def _mgh10(b, x):
    e = np.exp(b[1] / (x + b[2]))
    return b[0] * e, np.column_stack([e, b[0] * e / (x + b[2]),
                                      -b[0] * b[1] * e / (x + b[2]) ** 2])


def _nelson(b, x):
    x1, x2 = x
    e = np.exp(-b[2] * x2)
    return b[0] - b[1] * x1 * e, np.column_stack([np.ones_like(x1), -x1 * e, b[1] * x1 * x2 * e])


def _lanczos(b, x):
    f, cols = 0.0, []
    for a, k in zip(b[0::2], b[1::2], strict=True):
        e = np.exp(-k * x)
        f = f + a * e
        cols += [e, -a * x * e]
    return f, np.column_stack(cols)


def _eckerle4(b, x):
    u = (x - b[2]) / b[1]
    e = np.exp(-0.5 * u * u)
    return b[0] / b[1] * e, np.column_stack([e / b[1], b[0] / b[1] ** 2 * e * (u * u - 1.0),
                                             b[0] / b[1] ** 2 * e * u])


def _gauss3(b, x):
    e1 = np.exp(-b[1] * x)
    g1 = np.exp(-((x - b[3]) ** 2) / b[4] ** 2)
    g2 = np.exp(-((x - b[6]) ** 2) / b[7] ** 2)
    f = b[0] * e1 + b[2] * g1 + b[5] * g2
    return f, np.column_stack([
        e1, -b[0] * x * e1, g1, b[2] * g1 * 2 * (x - b[3]) / b[4] ** 2,
        b[2] * g1 * 2 * (x - b[3]) ** 2 / b[4] ** 3, g2, b[5] * g2 * 2 * (x - b[6]) / b[7] ** 2,
        b[5] * g2 * 2 * (x - b[6]) ** 2 / b[7] ** 3])


MODELS = {"MGH10": _mgh10, "Nelson": _nelson, "Lanczos1": _lanczos, "Lanczos2": _lanczos,
          "Lanczos3": _lanczos, "Eckerle4": _eckerle4, "Gauss3": _gauss3}


def _solve(name: str, start: str):
    d = json.loads((DATA / f"{name}.json").read_text(encoding="utf-8"))
    cols = d["predictor_columns"]
    x = np.asarray(d["data"][cols[0]]) if len(cols) == 1 else tuple(
        np.asarray(d["data"][c]) for c in cols)
    y = np.asarray(d["data"][d["response_column"]], dtype=float)
    if name == "Nelson":
        y = np.log(y)  # NIST's response is log[y]
    model = MODELS[name]
    b0 = np.asarray(d["start_values"][start], dtype=float)
    sol = least_squares(lambda b: model(b, x)[0] - y, b0, jac=lambda b: model(b, x)[1],
                        method="trf", x_scale="jac", ftol=1e-15, xtol=1e-15, gtol=1e-15,
                        max_nfev=20000)
    f, J = model(sol.x, x)
    r = f - y
    check = trust_check(J, list(sol.x), residual=r, start=list(b0), converged=sol.status > 0)
    return d, sol, J, r, check


CASES = [(name, start) for name in MODELS for start in ("start1", "start2")]


@pytest.mark.parametrize(("name", "start"), CASES, ids=[f"{n}-{s}" for n, s in CASES])
def test_a_trusted_end_point_is_the_certified_minimum(name, start):
    d, sol, J, r, check = _solve(name, start)
    cert = d["certified"]
    rss = float(r @ r)
    if not check.trustworthy:
        # refused loudly: a flag and a reason, never a silent wrong answer
        assert check.flags and check.reasons, (name, start)
        return
    values = np.array([p["value"] for p in cert["parameters"].values()])
    if name == "Lanczos1":
        # exact data: the certified RSS (1.4e-25) is rounding, so it is compared loosely, and
        # the parameters to 6 digits (NIST's bar for this set)
        assert rss < 1e-20
        np.testing.assert_allclose(sol.x, values, rtol=1e-6)
        return
    # a trusted end point must be the minimum: RSS to 6 digits (never a higher local minimum)
    assert rss == pytest.approx(cert["residual_sum_of_squares"], rel=1e-6), (name, start)
    np.testing.assert_allclose(sol.x, values, rtol=1e-6, err_msg=f"{name} {start}")
    # the certified SDs: sqrt(diag(RSS/dof (JᵀJ)⁻¹)); 1e-5 is what 6-digit parameters leave of
    # a covariance formed at them
    cov = covariance(J, rss / cert["degrees_of_freedom"])
    sds = np.array([p["sd"] for p in cert["parameters"].values()])
    np.testing.assert_allclose(np.sqrt(np.diag(cov)), sds, rtol=1e-5, err_msg=name)


@pytest.mark.parametrize("name", ["MGH10", "Eckerle4", "Gauss3", "Lanczos2", "Nelson"])
def test_the_second_start_converges(name):
    # NIST's start 2 is the easy one: from it every set must be solved and trusted (N3, N5)
    _, _, _, _, check = _solve(name, "start2")
    assert check.trustworthy, check.reasons


def test_nelson_b2_is_not_significant():
    # N3: Nelson's b2 is certified as 5.6e-9 ± 6.1e-9, a relative SD over 100 %: the data do
    # not fix it, which the stderr must show (the fitters flag it "parameter not significant")
    d, sol, J, r, _ = _solve("Nelson", "start2")
    cov = covariance(J, float(r @ r) / d["certified"]["degrees_of_freedom"])
    assert np.sqrt(cov[1, 1]) > abs(sol.x[1])
