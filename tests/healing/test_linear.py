"""Small-slope theory of a healing surface pore (plgafit.healing.levels.small_slope, .profiles and
.viscoelastic; PHYSICS.md §3).

Reference values come from exact results (the deep-film half-ellipsoid D = 1 − p arctan(1/p)),
from independent adaptive quadrature (QUADPACK) of the defining Hankel integrals, from
high-precision (60-digit) evaluation of the closed forms, and from an independent ODE
integration of the viscoelastic mode equation. Every tolerance says why it is what it is.
"""

from __future__ import annotations

import dataclasses
import math
from decimal import Decimal, getcontext

import numpy as np
import pytest
from scipy import integrate, optimize, special

from plgafit.constants import R
from plgafit.errors import HealingError, UsageError
from plgafit.healing.levels import correspondence as VE
from plgafit.healing.levels import profiles
from plgafit.healing.levels import small_slope as L
from plgafit.models.prony import PronySeries


def deep_exact(tau):
    """PHYSICS.md §3: D = 1 − p arctan(1/p), p = γt/(2ηa0) = τ/2 (naive form, fine for τ ≤ 100)."""
    p = np.asarray(tau, dtype=float) / 2.0
    return 1.0 - p * np.arctan(1.0 / p)


def j1(k):
    return special.spherical_jn(1, k)


def hankel_axis_quad(tau, h=math.inf, base="free-slip"):
    """∫₀^∞ j1(k) exp(−k F(kh) τ/2) dk by QUADPACK: the defining integral, no splitting."""
    def f(k):
        F = 1.0 if math.isinf(h) else L.growth_factor(k * h, base)
        return j1(k) * math.exp(-k * F * tau / 2.0)

    top = 90.0 / tau  # exp(−45) < 3e-20: the rest is negligible
    val, err = integrate.quad(f, 0.0, top, limit=5000, epsabs=1e-14, epsrel=1e-13)
    assert err < 1e-11
    return val


# ----------------------------------------------------------------------------- growth factor
def _F_decimal(x: float, base: str) -> float:
    """The PHYSICS.md closed forms evaluated in 60-digit decimal arithmetic."""
    getcontext().prec = 60
    X = Decimal(x)
    e, em = X.exp(), (-X).exp()
    sh = (e - em) / 2
    e2, em2 = (2 * X).exp(), (-2 * X).exp()
    sh2, ch2 = (e2 - em2) / 2, (e2 + em2) / 2
    if base == "free-slip":
        return float(2 * sh * sh / (sh2 + 2 * X))
    return float((sh2 - 2 * X) / (ch2 + 1 + 2 * X * X))


@pytest.mark.parametrize("base", L.BASES)
def test_growth_factor_matches_high_precision_closed_form(base):
    # rtol 2e-15: the exp(−2kH) forms (and the sinh y − y series for no slip) have no
    # cancellation, so F is good to a few ulp from kH = 1e-6 to 200 (measured ≤ 4.4e-16).
    x = np.geomspace(1e-6, 200.0, 80)
    ref = np.array([_F_decimal(v, base) for v in x])
    np.testing.assert_allclose(L.growth_factor(x, base), ref, rtol=2e-15, atol=0)


def test_growth_factor_thin_film_series():
    # Series derived by exact rational power-series division of the closed forms:
    # free slip F = x/2 − x⁵/90 + 2x⁷/945 − x⁹/14175 − 8x¹¹/155925 + …  (a sheet in plug flow,
    # Trouton viscosity 4η: s = γk²H/4η);
    # no slip  F = (2/3)x³ − (6/5)x⁵ + (46/21)x⁷ − (1624/405)x⁹ + (25436/3465)x¹¹ − …
    # (lubrication: s = γk⁴H³/3η).
    # So the thin-film law (2/3)(kH)³ is the *no-slip* limit; on free slip F is linear in kH.
    # At x ≤ 0.05 the first omitted terms are 6e-21 (free) and 2e-12 (no slip) relative to the
    # leading one; tolerances: rounding (1e-14) and that truncation bound (5e-12).
    x = np.geomspace(1e-4, 0.05, 20)
    fs = x / 2 - x**5 / 90 + 2 * x**7 / 945 - x**9 / 14175 - 8 * x**11 / 155925
    ns = (2 / 3 * x**3 - 6 / 5 * x**5 + 46 / 21 * x**7 - 1624 / 405 * x**9
          + 25436 / 3465 * x**11)
    np.testing.assert_allclose(L.growth_factor(x, "free-slip"), fs, rtol=1e-14)
    np.testing.assert_allclose(L.growth_factor(x, "no-slip"), ns, rtol=5e-12)


def test_growth_factor_thick_film_limit_and_no_overflow():
    # Exactly, 1 − F = (2q − 2q² + 4xq)/(1 − q² + 4xq) (free) and
    # (2q + 2q² + 4xq + 4x²q)/((1 + q)² + 4x²q) (no slip), q = e^{−2x}: to leading order
    # (2 + 4x) q and (2 + 4x + 4x²) q, with relative corrections ≈ −(4x + 2/(2 + 4x)) q and
    # ≈ −(4x² + 2) q, bounded by (4x + 1) q and (4x² + 3) q. At x = 6..8, 1 − F ≥ 4e-6, so
    # F's rounding (1e-16) is < 3e-11 of it: rtol 1e-10 against the exact forms.
    x = np.array([6.0, 7.0, 8.0])
    q = np.exp(-2 * x)
    one_fs = 1 - L.growth_factor(x, "free-slip")
    one_ns = 1 - L.growth_factor(x, "no-slip")
    np.testing.assert_allclose(one_fs, (2 * q - 2 * q * q + 4 * x * q) / (1 - q * q + 4 * x * q),
                               rtol=1e-10)
    np.testing.assert_allclose(
        one_ns, (2 * q + 2 * q * q + 4 * x * q + 4 * x * x * q) / ((1 + q) ** 2 + 4 * x * x * q),
        rtol=1e-10)
    assert np.all(np.abs(one_fs / ((2 + 4 * x) * q) - 1) < (4 * x + 1) * q)
    assert np.all(np.abs(one_ns / ((2 + 4 * x + 4 * x * x) * q) - 1) < (4 * x * x + 3) * q)
    big = np.array([24.0, 1e3, 1e300, np.inf])
    for base in L.BASES:  # pytest turns any overflow RuntimeWarning into an error
        assert np.all(L.growth_factor(big, base) == 1.0)
        assert L.growth_factor(0.0, base) == 0.0
        F = L.growth_factor(np.linspace(0, 30, 3001), base)
        assert np.all(np.diff(F) >= 0)
    assert L.growth_factor(1e-300, "free-slip") == 5e-301  # no underflow of the x/2 law


def test_growth_factor_rejects_bad_input():
    with pytest.raises(UsageError, match="base"):
        L.growth_factor(1.0, "sticky")
    with pytest.raises(UsageError):
        L.growth_factor(-1.0)


def test_decay_rate_in_si_units():
    # s = γk/(2η) F(kH) exactly as written in PHYSICS.md §3; deep film F = 1.
    k = 2 * np.pi / 10e-6
    s = L.decay_rate(k, 31e-3, 1e8, 16e-6, "no-slip")
    assert s == pytest.approx(31e-3 * k / 2e8 * L.growth_factor(k * 16e-6, "no-slip"), rel=1e-15)
    assert L.decay_rate(k, 31e-3, 1e8) == pytest.approx(31e-3 * k / 2e8, rel=1e-15)


# ----------------------------------------------------------------------------- deep film
def test_deep_film_half_ellipsoid_is_exact_at_many_times():
    # atol 2e-15: the implementation evaluates the exact result (series above p = 2), the
    # reference its naive form, good to a few ulp of 1 for τ ≤ 100.
    tau = np.geomspace(1e-4, 100.0, 300)
    np.testing.assert_allclose(L.depth_ratio(tau), deep_exact(tau), rtol=0, atol=2e-15)
    assert L.depth_ratio(0.0) == 1.0


def test_deep_film_exact_result_is_the_hankel_integral():
    # Independently of the closed form: QUADPACK on ∫ j1(k) e^{−kτ/2} dk, the PHYSICS.md
    # statement "the Laplace transform of j1". atol 1e-12: quad's own error bound (< 1e-11
    # asserted, typically 1e-14) at the slowly converging small τ.
    for tau in (0.02, 0.3, 0.85796, 2.57242, 10.0):
        assert L.depth_ratio(tau) == pytest.approx(hankel_axis_quad(tau), abs=1e-12)


def test_deep_film_large_time_asymptote():
    # D = 1/(3p²) − 1/(5p⁴) + 1/(7p⁶) − 1/(9p⁸) + … for p = τ/2 ≫ 1: the series branch
    # avoids the cancellation of 1 − p arctan(1/p) (which would lose ~p² ulps). The first
    # omitted term is 3/(11p⁸) ≤ 7e-15 of the leading one at p ≥ 50: rtol 2e-14.
    p = np.array([50.0, 1e3, 1e6, 1e9])
    ref = 1 / (3 * p**2) - 1 / (5 * p**4) + 1 / (7 * p**6) - 1 / (9 * p**8)
    np.testing.assert_allclose(L.depth_ratio(2 * p), ref, rtol=2e-14)


def test_quoted_healing_times():
    # PHYSICS.md quotes D = 0.5 at τ = 0.85796 and D = 0.15 at τ = 2.57242 (5 digits).
    # Against brentq on the exact formula, rtol 1e-11 (both roots are found to 1e-12).
    t = L.healing_times([0.5, 0.85])
    ref = [optimize.brentq(lambda x, d=d: deep_exact(x) - d, 0.1, 10, xtol=1e-15, rtol=1e-15)
           for d in (0.5, 0.15)]
    np.testing.assert_allclose(t, ref, rtol=1e-11)
    assert np.round(t, 5).tolist() == [0.85796, 2.57242]
    # the default fraction is the paper's 85 %
    assert L.healing_times()[0] == pytest.approx(ref[1], rel=1e-11)
    np.testing.assert_allclose(L.depth_ratio(t), [0.5, 0.15], atol=1e-12)


# ----------------------------------------------------------------------------- finite depth
@pytest.mark.parametrize("base", L.BASES)
@pytest.mark.parametrize("h", [0.5, 2.0, 6.4])
def test_finite_depth_matches_independent_quadrature(base, h):
    # The split (closed-form deep film + Gauss-Legendre correction) against QUADPACK on the
    # unsplit integral; atol 1e-13: the measured agreement is 2e-15, QUADPACK's own error
    # estimate on these integrands is ~1e-14.
    tau = np.array([0.05, 0.4, 2.0, 8.0])
    ref = [hankel_axis_quad(t, h, base) for t in tau]
    np.testing.assert_allclose(L.depth_ratio(tau, h, base=base), ref, rtol=0, atol=1e-13)


@pytest.mark.parametrize("base", L.BASES)
def test_finite_depth_converges_to_deep_film(base):
    # For τ ≪ h only modes with kh ≲ 1 feel the substrate; there e^{−kFτ/2} − e^{−kτ/2}
    # ≈ (kτ/2)(1 − F), so D_h − D_∞ → Ŵ(0)(τ/2) h⁻³ ∫₀^∞ x²(1 − F(x)) dx, Ŵ(0) = 1/3.
    # The h⁻³ law is checked to 2 % at h = 3000 (the next correction is O(τ/h) ~ 3e-4 and
    # O(h⁻¹) from Ŵ(k) − Ŵ(0) ~ k²; 2 % leaves room for both with margin).
    integral, _ = integrate.quad(lambda x: x * x * (1 - L.growth_factor(x, base)), 0, 60)
    tau = 1.0
    d = []
    for h in (10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0):
        d.append(L.depth_ratio(tau, h, base=base) - L.depth_ratio(tau))
    d = np.array(d)
    assert np.all(d > 0) and np.all(np.diff(d) < 0)
    assert d[-1] * 3000.0**3 == pytest.approx(tau / 6 * integral, rel=0.02)


@pytest.mark.parametrize(("base", "exponent", "rate"), [("free-slip", 2, 0.25),
                                                        ("no-slip", 4, 1 / 3)])
def test_thin_film_limit(base, exponent, rate):
    # h → 0: s τ = (k/2) F τ → k² h τ/4 (free slip) or k⁴ h³ τ/3 (no slip), so
    # D → ∫ j1(k) exp(−rate k^n h^(n−1) τ) dk. At h = 0.01 the relevant k ~ (hτ)^(−1/2) or
    # (h³τ)^(−1/4) give kh ≤ 0.1 and the next series term is ≤ 2 % (free: x⁴/45) or 2·(9/5)x²
    # … so we compare where D has fallen to 0.5 ± 0.3 and allow 2e-3 absolute.
    h = 0.01
    scale = h ** (exponent - 1)
    for T in (1.0, 5.0, 30.0):  # T = rate·h^(n−1)·τ·k^n time units
        tau = T / scale

        def f(k, tau=tau):
            return j1(k) * math.exp(-rate * k**exponent * scale * tau)

        ref, _ = integrate.quad(f, 0, 60 / (rate * scale * tau) ** (1 / exponent) + 60,
                                limit=2000)
        assert L.depth_ratio(tau, h, base=base) == pytest.approx(ref, abs=2e-3)


@pytest.mark.parametrize("h", [math.inf, 6.4, 1.0, 0.3, 0.1])
def test_free_slip_decay_is_monotone(h):
    tau = np.linspace(0, 60, 3001)
    D = L.depth_ratio(tau, h)
    assert D[0] == 1.0 and np.all(np.diff(D) < 0) and D[-1] > 0


def test_no_slip_thin_film_overshoots_first():
    # A bonded thin film obeys ∂w/∂t = −(γH³/3η)∇⁴w, which has no maximum principle: the
    # ellipsoid's steep rim sends material outwards first and the axis deepens by 5 % at
    # h = 0.1 (0.03 % at h = 0.3) before it heals. Thick no-slip films decay monotonically.
    tau = np.linspace(0, 60, 3001)
    assert L.depth_ratio(tau, 0.1, base="no-slip").max() > 1.04
    assert np.all(np.diff(L.depth_ratio(tau, 1.0, base="no-slip")) < 0)
    # healing_times takes the first crossing after the overshoot
    t = L.healing_times(0.5, 0.1, base="no-slip")[0]
    assert L.depth_ratio(t, 0.1, base="no-slip") == pytest.approx(0.5, abs=1e-12)
    assert np.all(L.depth_ratio(np.linspace(0, t, 400)[:-1], 0.1, base="no-slip") > 0.5)


def test_vectorised_shapes():
    tau = np.array([[0.0, 1.0], [2.0, 3.0]])
    D = L.depth_ratio(tau, 6.4)
    assert D.shape == (2, 2) and D[0, 0] == 1.0
    assert isinstance(L.depth_ratio(1.0, 6.4), float)


def test_bad_times_and_geometry():
    with pytest.raises(UsageError):
        L.depth_ratio(-1.0)
    with pytest.raises(UsageError):
        L.depth_ratio(np.nan)
    with pytest.raises(UsageError):
        L.depth_ratio(1.0, 0.0)
    with pytest.raises(UsageError):
        L.healing_times(0.0)
    with pytest.raises(UsageError):
        L.depth_ratio(1.0, profile="ellipse")


# ----------------------------------------------------------------------------- profiles
def test_sampled_half_ellipsoid_reproduces_closed_form_transform():
    # Sampling error of the piecewise-linear interpolant: the rim's infinite slope makes it
    # O(n^-3/2) for uniform samples (measured 8.2e-4, 1.0e-4, 1.3e-5 at n = 50, 200, 800) and
    # O(n^-2) for samples r = sin θ clustered at the rim (5.2e-6 at n = 200). The bounds are
    # 1.5× those scalings.
    E = profiles.HalfEllipsoid()
    k = np.linspace(0, 30, 301)
    for n, bound in ((50, 1.3e-3), (200, 1.6e-4), (800, 2.0e-5)):
        r = np.linspace(0, 1, n)
        S = profiles.SampledProfile(r, np.sqrt(1 - r * r))
        assert np.max(np.abs(S.hankel(k) - E.hankel(k))) < bound
    th = np.linspace(0, np.pi / 2, 200)
    S = profiles.SampledProfile(np.sin(th), np.cos(th))
    assert np.max(np.abs(S.hankel(k) - E.hankel(k))) < 8e-6
    # and so the sampled pore heals like the ellipsoid to the same order (D error 3e-6 at
    # n = 200 clustered; bound 1e-5)
    tau = np.array([0.1, 0.85796, 2.57242, 10.0])
    np.testing.assert_allclose(L.depth_ratio(tau, 6.4, profile=S), L.depth_ratio(tau, 6.4),
                               atol=1e-5)


def test_sampled_transform_is_exact_for_the_interpolant():
    # The closed-form transform and deep-film axis value against QUADPACK on the
    # interpolant itself (breakpoints given): both exact, so atol 1e-14 (quad's accuracy).
    r = np.array([0, 0.3, 0.7, 1.0, 1.5, 2.0])
    w = np.array([1, 0.9, 0.5, -0.1, -0.05, 0.0])
    S = profiles.SampledProfile(r, w)
    for k in (0.0, 0.01, 1.0, 7.0, 40.0):
        ref, _ = integrate.quad(lambda x, k=k: S(x) * special.j0(k * x) * x, 0, 2,
                                points=r[1:-1], limit=500, epsabs=1e-15, epsrel=1e-13)
        assert S.hankel(np.array([k]))[0] == pytest.approx(ref, abs=1e-14)
    for z in (0.01, 0.3, 2.0, 50.0):
        ref, _ = integrate.quad(lambda x, z=z: S(x) * z * x / (x * x + z * z) ** 1.5, 0, 2,
                                points=r[1:-1], epsabs=1e-15, epsrel=1e-13)
        assert S.deep_axis(np.array([z]))[0] == pytest.approx(ref, abs=1e-14)


def test_gaussian_lip_transform():
    # Closed form against QUADPACK (atol 1e-14, quad's accuracy); lip = 1 has zero volume.
    G = profiles.GaussianPit(lip=1.0)
    for k in (0.01, 1.0, 3.0, 7.0):
        ref, _ = integrate.quad(lambda x, k=k: G(x) * special.j0(k * x) * x, 0, 12,
                                limit=500, epsabs=1e-15, epsrel=1e-13)
        assert G.hankel(np.array([k]))[0] == pytest.approx(ref, abs=1e-14)
    assert G.hankel(np.array([0.0]))[0] == 0.0
    assert G(2.0) < 0  # the lip


def test_lip_profile_heals_and_unreachable_fractions_raise():
    G = profiles.GaussianPit(lip=1.0)
    t = L.healing_times([0.5, 0.85, 0.99], profile=G)
    assert np.all(np.diff(t) > 0)
    np.testing.assert_allclose(L.depth_ratio(t, profile=G), [0.5, 0.15, 0.01], atol=1e-12)
    # A volume-neutral indent: every mode decays and its axis tends to 0 from above, never
    # below it, so "100 % healed" is never reached.
    with pytest.raises(HealingError, match="never falls to 0"):
        L.healing_times(1.0, profile=G)
    # With more volume in the lip than in the pit the axis overshoots above the surface
    # (min D ≈ −0.017): 100 % and 101 % are reached, 150 % is not.
    G2 = profiles.GaussianPit(lip=1.5)
    t2 = L.healing_times([0.85, 1.0, 1.01], profile=G2)
    np.testing.assert_allclose(L.depth_ratio(t2, profile=G2), [0.15, 0.0, -0.01], atol=1e-12)
    with pytest.raises(HealingError, match="smallest value"):
        L.healing_times(1.5, profile=G2)


@pytest.mark.parametrize("h", [math.inf, 3.0, 0.5])
def test_sampled_lip_profile_matches_closed_form(h):
    # A sampled copy of the Gaussian lip goes through the other code path (exact
    # piecewise-linear deep axis + correction) and must agree to the interpolation error at
    # the axis, Δr² |w''(0)|/8 = (3e-3)²·4/8 = 4.5e-6.
    G = profiles.GaussianPit(lip=1.0)
    r = np.linspace(0, 6, 2001)
    S = profiles.SampledProfile(r, G(r))
    tau = np.array([0.01, 0.1, 1.0, 10.0, 100.0])
    np.testing.assert_allclose(L.depth_ratio(tau, h, profile=S),
                               L.depth_ratio(tau, h, profile=G), atol=5e-6)


def test_surface_profile_of_the_ellipsoid():
    E = profiles.HalfEllipsoid()
    r = np.linspace(0, 4, 9)
    np.testing.assert_array_equal(L.surface_profile(r, 0.0, 2.0), E(r))
    h = 2.0
    for tau in (0.5, 2.0):
        P = L.surface_profile(r, tau, h)

        def f(k, rr, tau=tau):
            return j1(k) * math.exp(-k * L.growth_factor(k * h) * tau / 2) * special.j0(k * rr)

        # QUADPACK on the defining integral; atol 1e-12 (its accuracy on this oscillatory
        # integrand truncated at exp(−60))
        ref = [integrate.quad(f, 0, 120 / tau, args=(rr,), limit=4000, epsabs=1e-14)[0]
               for rr in r]
        np.testing.assert_allclose(P, ref, atol=1e-12)
    # the axis of the profile is the depth ratio
    tau = np.array([0.3, 1.0, 3.0])
    np.testing.assert_allclose(L.surface_profile([0.0], tau, h)[:, 0], L.depth_ratio(tau, h),
                               atol=1e-15)


def test_surface_profile_of_a_sampled_pore():
    # Direct inversion of a sampled ellipsoid (sin θ clustered, n = 400) against the
    # ellipsoid's split solution: sampling error O(n⁻²) ≈ 1.4e-6 measured; bound 5e-6.
    th = np.linspace(0, np.pi / 2, 400)
    S = profiles.SampledProfile(np.sin(th), np.cos(th))
    r = np.linspace(0, 4, 9)
    tau = [0.5, 2.0]
    np.testing.assert_allclose(L.surface_profile(r, tau, 2.0, profile=S),
                               L.surface_profile(r, tau, 2.0), atol=5e-6)
    G = profiles.GaussianPit(lip=1.0)
    np.testing.assert_allclose(L.surface_profile(r, 0.0, profile=G), G(r), atol=0)


def test_sampled_profile_validation():
    with pytest.raises(UsageError, match="axis"):
        profiles.SampledProfile([0.1, 1.0], [1.0, 0.0])
    with pytest.raises(UsageError, match="increase"):
        profiles.SampledProfile([0.0, 1.0, 1.0], [1.0, 0.5, 0.0])
    with pytest.raises(UsageError, match="flat surface"):
        profiles.SampledProfile([0.0, 1.0], [1.0, 0.5])
    with pytest.raises(UsageError, match="axis depth"):
        profiles.SampledProfile([0.0, 1.0], [-1.0, 0.0])
    S = profiles.SampledProfile.from_heights([0.0, 0.5, 1.0], [3.0, 3.5, 4.0])
    np.testing.assert_array_equal(S.w, [1.0, 0.5, 0.0])
    assert S == profiles.SampledProfile([0.0, 0.5, 1.0], [1.0, 0.5, 0.0])


# ----------------------------------------------------------------------------- viscoelastic
def _plga_50C(E_inf=0.0):
    """Dry PLGA at 50 °C, Table 1 (PHYSICS.md §1), as the exact two-term Prony series."""
    T = 323.15
    tau_s = 6.6e-44 * math.exp(250e3 / (R * T))
    tau_m = 6.4e-32 * math.exp(206e3 / (R * T))
    return PronySeries.from_plga(1.6e9, 1.5e6, tau_s, tau_m, T, E_inf=E_inf)


GAMMA, A0, H0 = 31e-3, 2.5e-6, 16e-6


@pytest.mark.slow  # a stiff ODE integration of every mode against the closed form
def test_mode_amplitude_matches_direct_ode_integration():
    # The partial-fraction solution against Radau on the arm-stress ODEs (docstring):
    # q_i' = G_i u' − q_i/τ_i, (G0 + c) u' = Σ q_i/τ_i, u(0+) = c/(G0 + c), q_i(0+) = G_i u(0+),
    # A/A0 = 1 − u. rtol 1e-11 of the integrator → atol 1e-9 on A (stiff: τ spans 1e4).
    s = PronySeries(E=(3e8, 6e5, 9e4), tau=(1e-2, 5.0, 40.0), E_inf=3e3, temperature=300.0)
    G = np.array(s.E) / 3
    tau = np.array(s.tau)
    G_inf = s.E_inf / 3
    G0 = G.sum() + G_inf
    t_out = np.array([1e-3, 0.1, 2.0, 20.0, 200.0, 2000.0])
    for c in (1e2, 5e3, 4e4):
        u0 = c / (G0 + c)

        def rhs(_t, y, c=c):
            q = y[:-1]  # arm stresses; y[-1] = u = 1 − A/A0
            du = np.sum(q / tau) / (G0 + c)
            return np.concatenate((G * du - q / tau, [du]))

        y0 = np.concatenate((G * u0, [u0]))
        sol = integrate.solve_ivp(rhs, (0, t_out[-1]), y0, method="Radau", t_eval=t_out,
                                  rtol=1e-11, atol=1e-14)
        A_ode = 1 - sol.y[-1]
        A = VE.viscoelastic_mode_amplitude(t_out, c, s)[:, 0]
        np.testing.assert_allclose(A, A_ode, atol=1e-9)
        # t = 0+: the glassy response G0/(G0 + c); t → ∞: the elastic equilibrium
        assert VE.viscoelastic_mode_amplitude(1e-12, c, s)[0] == pytest.approx(
            G0 / (G0 + c), rel=1e-9)
        assert VE.viscoelastic_mode_amplitude(1e7, c, s)[0] == pytest.approx(
            G_inf / (G_inf + c), rel=1e-13)


def test_single_maxwell_mode_is_exact():
    # One arm (G, τ): the root of c(1 + sτ) + Gsτ = 0 is s = −c/(Gτ(1 + c/G)) and the residue
    # gives A/A0 = G/(G + c) exp(−ct/(Gτ(1 + c/G))). rtol 1e-13: both are closed forms; the
    # Newton root is good to ~4 ulp.
    E, tau = 1.2e9, 0.3
    s = PronySeries(E=(E,), tau=(tau,), temperature=300.0)
    G = E / 3
    c = np.array([1.0, 1e3, 1e6, 1e8])
    t = np.array([0.0, 1e-3, 1.0, 100.0])
    A = VE.viscoelastic_mode_amplitude(t, c, s)
    ref = G / (G + c) * np.exp(-np.outer(t, c) / (G * tau * (1 + c / G)))
    ref[0] = 1.0
    np.testing.assert_allclose(A, ref, rtol=1e-13, atol=1e-300)


@pytest.mark.parametrize("shear_factor", [1 / 3, 1.0])
@pytest.mark.parametrize("E", [1e9, 1e12])
def test_maxwell_film_reduces_to_viscous(E, shear_factor):
    # One Maxwell arm with shear viscosity G τ = η (G = shear_factor·E; E τ = 3η for the
    # incompressible default, E τ = η for shear_factor = 1) heals like the viscous film of
    # PHYSICS.md §3. The only difference is the elastic compliance: per mode the amplitude is
    # G/(G + c) e^{−ct/(η(1 + c/G))}, a relative change O(c/G) with c ~ γ/(2a0) for the modes
    # that matter, so |ΔD| ≲ γ/(a0 G) (measured 0.7 γ/(a0 G) = 2.6e-5 for E = 1 GPa).
    eta = 1e8
    G = shear_factor * E
    s = PronySeries(E=(E,), tau=(eta / G,), temperature=300.0)
    t_ref = eta * A0 / GAMMA
    tau = np.array([0.1, 0.5, 0.85796, 2.57242, 10.0, 100.0])
    D = VE.viscoelastic_depth_ratio(tau * t_ref, s, GAMMA, A0, H0, shear_factor=shear_factor)
    bound = GAMMA / (A0 * G)
    np.testing.assert_allclose(D, L.depth_ratio(tau, H0 / A0), atol=bound)
    t85 = VE.viscoelastic_healing_times(0.85, s, GAMMA, A0, H0, shear_factor=shear_factor)[0]
    assert t85 / t_ref == pytest.approx(L.healing_times(0.85, H0 / A0)[0], rel=bound)


def test_plateau_value_equals_elastic_equilibrium():
    # With E_inf > 0 each mode settles at G∞/(G∞ + c) (derived in the docstring), so
    # D(∞) = ∫ j1(k)/(1 + βkF(kh)) dk, β = γ/(2 a0 G∞). Reference: QUADPACK on [0, 200] plus
    # the Fourier-weighted tail (QAWF) of j1 = sin k/k² − cos k/k; atol 1e-10 (QAWF accuracy).
    s = _plga_50C(E_inf=3e3)
    G_inf = s.E_inf / 3
    beta = GAMMA / (2 * A0 * G_inf)
    for H in (math.inf, H0):
        h = H / A0

        def P(k, h=h):
            F = 1.0 if math.isinf(h) else L.growth_factor(k * h)
            return 1.0 / (1.0 + beta * k * F)

        head, _ = integrate.quad(lambda k: j1(k) * P(k), 0, 200, limit=2000, epsabs=1e-13)
        tail_s, _ = integrate.quad(lambda k: P(k) / k**2, 200, np.inf, weight="sin", wvar=1)
        tail_c, _ = integrate.quad(lambda k: P(k) / k, 200, np.inf, weight="cos", wvar=1)
        ref = head + tail_s - tail_c
        plateau = VE.viscoelastic_plateau(s, GAMMA, A0, H)
        assert plateau == pytest.approx(ref, abs=1e-10)
        # the healing curve levels off there (t = 1e4 τ_m: every transient is gone)
        D_late = VE.viscoelastic_depth_ratio(1e4 * s.tau[1], s, GAMMA, A0, H)
        assert D_late == pytest.approx(plateau, abs=1e-10)
    # deep film, E∞ ≪ γ/a0: D(∞) → π/(4β) (docstring), to O(ln β/β) relative
    small = _plga_50C(E_inf=1.0)
    b = GAMMA / (2 * A0 * (1.0 / 3))
    assert VE.viscoelastic_plateau(small, GAMMA, A0) == pytest.approx(math.pi / (4 * b),
                                                                     rel=3 * math.log(b) / b)


def test_plateau_above_target_raises():
    s = _plga_50C(E_inf=1e4)  # the "~10 kPa" of a naive FE choice: healing stops near 30 %
    plateau = VE.viscoelastic_plateau(s, GAMMA, A0, H0)
    assert plateau > 0.15
    with pytest.raises(HealingError, match="long-term modulus"):
        VE.viscoelastic_healing_times(0.85, s, GAMMA, A0, H0)


def test_dry_plga_at_50C_viscoelastic_versus_viscous():
    # The rubbery arm (E_r/3 = 0.5 MPa) is only ~80× stiffer than the capillary stress
    # γ/(2a0) = 6.2 kPa, so the elastic compliance delays healing by ~c/G_r ≈ 1 % relative
    # to a viscous film of the zero-shear viscosity η0 = Σ G_i τ_i (measured +1.002 %).
    s = _plga_50C()
    eta0 = sum(e * t for e, t in zip(s.E, s.tau, strict=True)) / 3
    t_visc = L.healing_times(0.85, H0 / A0)[0] * eta0 * A0 / GAMMA
    t_ve = VE.viscoelastic_healing_times(0.85, s, GAMMA, A0, H0)[0]
    assert 0.005 < t_ve / t_visc - 1 < 0.02
    # the quadrature is converged at the healing time: k_max 1024 → 4096 changes D by < 1e-12
    t = np.array([0.5, 1.0, 2.0]) * t_ve
    np.testing.assert_allclose(VE.viscoelastic_depth_ratio(t, s, GAMMA, A0, H0),
                               VE.viscoelastic_depth_ratio(t, s, GAMMA, A0, H0, k_max=4096),
                               atol=1e-12)


@pytest.mark.slow  # a bisection over E_inf, each step a healing curve (2 s of the fast tier)
def test_largest_E_inf_that_leaves_t85_within_a_tenth_of_a_percent():
    # Dry PLGA, 50 °C, a0 = 2.5 µm, H0 = 16 µm (b0 = 7 µm does not enter linear theory).
    # Reported value: E_inf = 11.44 Pa (G∞ = 3.81 Pa) with the incompressible default; the
    # check is self-consistency (that E_inf delays t85 by 0.1 %, half of it by less) and its
    # order of magnitude, πa0G∞/(2γ) ~ 5e-4 ≪ 0.15 on the plateau.
    s = _plga_50C()
    E_inf = VE.max_long_term_modulus(s, GAMMA, A0, H0)
    assert E_inf == pytest.approx(11.44, rel=2e-3)
    t0 = VE.viscoelastic_healing_times(0.85, s, GAMMA, A0, H0)[0]

    def delay(E):
        t = VE.viscoelastic_healing_times(0.85, dataclasses.replace(s, E_inf=E), GAMMA, A0, H0)
        return t[0] / t0 - 1

    assert delay(E_inf) == pytest.approx(1e-3, rel=1e-6)
    assert delay(0.5 * E_inf) < 1e-3 < delay(2 * E_inf)
