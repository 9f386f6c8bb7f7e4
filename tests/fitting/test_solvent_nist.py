"""NIST StRD Misra1a and BoxBOD: the TGA model y = b1 (1 − exp(−b2 x)) (paper Eq. 14).

BAD_INPUTS.md N1 (certified parameters, SDs and RSS to ≥ 6 digits from both NIST starts),
N2 (BoxBOD start 1 with Levenberg-Marquardt must not pass as a fit) and N11 (analytic versus
finite-difference standard deviations). Data: tests/data/nist-strd (see its README).

LRE = −log10(|estimate − certified| / |certified|), the number of correct significant digits.
NIST prints 11 significant digits, so an LRE near 10-11 is "every printed digit". Each bar is
set about one digit under the LRE measured on scipy 1.17.1 / lmfit 1.3.4 / numpy 2.4.6
(x86-64), and never under the acceptance bar of 6 digits.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import lmfit
import numpy as np
import pytest
from scipy.optimize import leastsq

from plgafit.fitting.solvent import fit_solvent_escape, guess_start
from plgafit.fitting.trust import trust_check
from plgafit.models.solvent import solvent_loss_jacobian

DATA = Path(__file__).resolve().parents[1] / "data" / "nist-strd"
ACCEPT = 6.0  # BAD_INPUTS.md N1: at least 6 significant digits
NAMES = {"C1": "b1", "A": "b2"}


def _load(name: str) -> dict:
    return json.loads((DATA / f"{name}.json").read_text(encoding="utf-8"))


def _xy(d: dict) -> tuple[np.ndarray, np.ndarray]:
    return np.array(d["data"]["x"], dtype=float), np.array(d["data"]["y"], dtype=float)


def lre(estimate: float, certified: float) -> float:
    """Log relative error; 15.9 (all of double precision) when they agree exactly."""
    if estimate == certified:
        return 15.9
    return -math.log10(abs(estimate - certified) / abs(certified))


# Measured LREs (b1, b2, sd b1, sd b2, RSS) for plgafit's fit; the bars are a digit under.
#   Misra1a start1: 10.5 10.3 | 10.0 12.4 | 10.5
#   Misra1a start2: 11.3 11.1 | 10.8 11.6 | 10.5
#   Misra1a auto  : 10.0 10.0 |  9.7 10.9 | 10.5
#   BoxBOD  start1:  9.0  8.3 |  8.5  8.3 | 10.4
#   BoxBOD  start2:  9.9  9.2 |  9.4  9.2 | 10.4
#   BoxBOD  auto  :  8.7  8.0 |  8.2  8.0 | 10.4
BARS = {
    ("Misra1a", "start1"): (9.0, 9.0, 9.0, 9.0, 9.0),
    ("Misra1a", "start2"): (10.0, 10.0, 9.0, 10.0, 9.0),
    ("Misra1a", "auto"): (9.0, 9.0, 8.5, 9.5, 9.0),
    ("BoxBOD", "start1"): (8.0, 7.0, 7.5, 7.0, 9.0),
    ("BoxBOD", "start2"): (8.5, 8.0, 8.0, 8.0, 9.0),
    ("BoxBOD", "auto"): (7.5, 7.0, 7.0, 7.0, 9.0),
}


@pytest.mark.parametrize(("name", "start"), sorted(BARS))
def test_certified_values(name, start):
    d = _load(name)
    x, y = _xy(d)
    cert = d["certified"]
    p0 = None if start == "auto" else d["start_values"][start]
    res = fit_solvent_escape(x, y, window=None, start=p0, name=name)
    assert res.success, res.message
    assert not [f for f in res.flags if f.startswith("not trustworthy")]
    got = []
    for ours in ("C1", "A"):
        got.append(lre(res.values[ours], cert["parameters"][NAMES[ours]]["value"]))
    for ours in ("C1", "A"):
        got.append(lre(res.stderr[ours], cert["parameters"][NAMES[ours]]["sd"]))
    got.append(lre(res.statistics["chisqr"], cert["residual_sum_of_squares"]))
    bars = BARS[(name, start)]
    assert min(bars) >= ACCEPT
    labels = ("b1", "b2", "sd b1", "sd b2", "RSS")
    for label, g, bar in zip(labels, got, bars, strict=True):
        assert g >= bar, f"{name} {start} {label}: LRE {g:.2f} < {bar}"
    # the certified residual SD and dof follow from the same numbers
    assert res.statistics["nfree"] == cert["degrees_of_freedom"]
    assert lre(res.statistics["residual_sd"], cert["residual_standard_deviation"]) >= ACCEPT


@pytest.mark.parametrize("name", ["Misra1a", "BoxBOD"])
def test_lmfit_result_agrees(name):
    # lmfit's own stderr (inv(JᵀJ)·redchi from scipy's final, here analytic, Jacobian) must
    # agree with plgafit's SVD covariance: 1e-8 relative is far looser than either's rounding
    # (measured agreement ~1e-12) and far tighter than any finite-difference Jacobian (1e-5).
    d = _load(name)
    x, y = _xy(d)
    res = fit_solvent_escape(x, y, window=None, start=d["start_values"]["start2"])
    assert isinstance(res.lmfit_result, lmfit.minimizer.MinimizerResult)
    assert res.lmfit_result.method == "least_squares"
    for k in ("C1", "A"):
        assert res.lmfit_result.params[k].value == res.values[k]
        assert res.lmfit_result.params[k].stderr == pytest.approx(res.stderr[k], rel=1e-8)


@pytest.mark.parametrize("name", ["Misra1a", "BoxBOD"])
def test_automatic_start_is_close(name):
    # The integral linearization lands within 5 % of the certified values on both sets
    # (measured: Misra1a 0.1 %, BoxBOD 5 % on b2), well inside trf's basin.
    d = _load(name)
    x, y = _xy(d)
    g = guess_start(x, y)
    for ours, theirs in NAMES.items():
        cert = d["certified"]["parameters"][theirs]["value"]
        assert g[ours] == pytest.approx(cert, rel=0.06)


def _naive_residual(b, x, y):
    # The model exactly as NIST prints it, exp() unguarded: what a naive user writes.
    return b[0] * (1.0 - np.exp(-b[1] * x)) - y


def test_boxbod_start1_lm_stopping_point_is_refused():
    # N2. With a finite-difference Jacobian, scipy's Levenberg-Marquardt from start1 stops at
    # b1 = 172.5 (the mean of y), b2 ≈ 111, RSS 8.37 × the certified minimum, and reports success
    # (measured on scipy 1.17.1; scipy 1.11 happens to reach the minimum, the shared README saw
    # b2 ≈ 88 with another variant). Where the solver stops is scipy's business; that point is
    # plgafit's: exp(−b2 x) ≤ 6e-49 there, so b2 has no effect and the trust check must refuse it
    d = _load("BoxBOD")
    x, y = _xy(d)
    rss_min = d["certified"]["residual_sum_of_squares"]
    b = np.array([y.mean(), 111.0])
    assert y.mean() == pytest.approx(172.5, rel=1e-12)  # BoxBOD's six y values
    with np.errstate(all="ignore"):
        fun = _naive_residual(b, x, y)
        # the solver's own kind of Jacobian: forward differences, step √eps relative
        step = np.sqrt(np.finfo(float).eps) * np.abs(b)
        fd = np.column_stack([(_naive_residual(b + h, x, y) - fun) / h[k]
                              for k, h in enumerate(np.diag(step))])
    assert np.sum(fun ** 2) > 5 * rss_min  # far from the minimum (8.37 × there)
    for J in (fd, solvent_loss_jacobian(x, *b)):  # differenced, or the analytic one
        check = trust_check(J, b, residual=fun, names=("b1", "b2"), converged=True)
        assert not check.trustworthy
        assert "not trustworthy: singular jacobian" in check.flags
        assert check.no_effect == ("b2",)
        assert check.rank == 1


def test_boxbod_start1_leastsq_is_refused():
    # The same trap through scipy.optimize.leastsq (MINPACK lmdif): ier = 2 ("success").
    d = _load("BoxBOD")
    x, y = _xy(d)
    with np.errstate(all="ignore"):
        p, _cov, info, _msg, ier = leastsq(_naive_residual, d["start_values"]["start1"],
                                           args=(x, y), full_output=True)
    assert ier in (1, 2, 3, 4)
    check = trust_check(solvent_loss_jacobian(x, *p), {"C1": p[0], "A": p[1]},
                        residual=info["fvec"], converged=True)
    assert not check.trustworthy
    assert check.no_effect == ("A",)


def test_boxbod_start1_lmfit_leastsq_is_refused():
    # ... and through lmfit's leastsq, whose MinimizerResult says success=True: trust_check
    # accepts lmfit Parameters directly.
    d = _load("BoxBOD")
    x, y = _xy(d)
    pars = lmfit.Parameters()
    pars.add("b1", value=1.0)
    pars.add("b2", value=1.0)
    with np.errstate(all="ignore"):
        out = lmfit.minimize(lambda p: _naive_residual([p["b1"].value, p["b2"].value], x, y),
                             pars, method="leastsq")
    assert out.success
    J = solvent_loss_jacobian(x, out.params["b1"].value, out.params["b2"].value)
    check = trust_check(J, out.params, residual=out.residual)
    assert not check.trustworthy
    assert check.no_effect == ("b2",)


def test_trust_check_accepts_the_certified_solution():
    # The converse: at the certified BoxBOD solution the Jacobian is well conditioned
    # (condition number of the |p|-scaled Jacobian measured 5.1).
    d = _load("BoxBOD")
    x, _ = _xy(d)
    b = [d["certified"]["parameters"][k]["value"] for k in ("b1", "b2")]
    check = trust_check(solvent_loss_jacobian(x, *b), b)
    assert check.trustworthy
    assert check.flags == ()
    assert check.condition_number < 100


@pytest.mark.parametrize("start", ["start1", "start2"])
def test_finite_difference_sd_worse_than_analytic(start):
    # N11 on Misra1a. lmfit's least_squares without a Jacobian (scipy '2-point' differences)
    # gives SDs to only 4.6 digits (measured 4.58 / 4.65 for b1 / b2 from both starts);
    # plgafit's analytic path gives ≥ 9.7 (test_certified_values). The FD bar (< 5.5) sits
    # a digit above what FD reaches, the analytic one at the acceptance bar of 6.
    d = _load("Misra1a")
    x, y = _xy(d)
    cert = d["certified"]["parameters"]
    pars = lmfit.Parameters()
    pars.add("b1", value=d["start_values"][start][0])
    pars.add("b2", value=d["start_values"][start][1])
    fd = lmfit.minimize(lambda p: _naive_residual([p["b1"].value, p["b2"].value], x, y),
                        pars, method="least_squares", x_scale="jac",
                        ftol=1e-15, xtol=1e-15, gtol=1e-15)
    ours = fit_solvent_escape(x, y, window=None, start=d["start_values"][start])
    for mine, theirs in NAMES.items():
        fd_lre = lre(fd.params[theirs].stderr, cert[theirs]["sd"])
        an_lre = lre(ours.stderr[mine], cert[theirs]["sd"])
        assert an_lre >= ACCEPT
        assert fd_lre < 5.5
        assert an_lre > fd_lre + 3.0  # measured gap 5.1-7.7 digits
