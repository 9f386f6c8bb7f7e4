"""F(kH) checked against direct solutions of the Stokes boundary-value problem of one mode.

PHYSICS.md §3 gives the thickness factor F of the capillary decay rate s = (γk/2η) F(kH) in
closed form. Here it is recomputed two independent ways, without using those formulas:

1. the 4×4 linear system for the coefficients of the general solution of (D² − k²)² W = 0
   (the brief's ψ/velocity form), in a basis that is well conditioned at that kH;
2. a primitive-variable (U, U', W, P) first-order system y' = M y, integrated exactly with
   ``scipy.linalg.expm`` over short segments (multiple shooting), which never uses the
   general solution at all.

Units: k = 1 (z in 1/k), η = 1, γ = 1, surface amplitude ε = 1, so s = −W(H) and F = 2s.
A third test checks that the planar mode solves the *axisymmetric* Stokes equations with
u_r = U(z) J1(kr), w = W(z) J0(kr), p = P(z) J0(kr): the same F holds for J0 pores.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.special import j0, j1

from plgafit.healing.levels.small_slope import BASES, growth_factor

KH = np.geomspace(1e-3, 50.0, 61)


# ----------------------------------------------------------------------------- 4x4 solve
def _basis_hyperbolic(z: float) -> np.ndarray:
    """Rows W, W', W'', W''' of cosh z, sinh z, z sinh z, z cosh z − sinh z (good for small H).

    At small z these behave like 1, z, z², z³/3: independent, unlike sinh z and z cosh z.
    z cosh z − sinh z is summed as its series below z = 1 to avoid cancellation.
    """
    ch, sh = math.cosh(z), math.sinh(z)
    if z < 1.0:
        b4 = sum(z ** (2 * n + 1) * 2 * n / math.factorial(2 * n + 1) for n in range(1, 12))
    else:
        b4 = z * ch - sh
    return np.array([
        [ch, sh, z * sh, b4],
        [sh, ch, sh + z * ch, z * sh],
        [ch, sh, 2 * ch + z * sh, sh + z * ch],
        [sh, ch, 3 * sh + z * ch, 2 * ch + z * sh],
    ])


def _basis_exponential(z: float, H: float) -> np.ndarray:
    """Rows W..W''' of e^{−z}, z e^{−z}, e^{z−H}, (z − H) e^{z−H} (no overflow at large H)."""
    e1, e2, t = math.exp(-z), math.exp(z - H), z - H
    return np.array([
        [e1, z * e1, e2, t * e2],
        [-e1, (1 - z) * e1, e2, (1 + t) * e2],
        [e1, (z - 2) * e1, e2, (2 + t) * e2],
        [-e1, (3 - z) * e1, e2, (3 + t) * e2],
    ])


def f_general_solution(H: float, base: str) -> float:
    """F from the 4×4 system of the general solution W = Σ c_j φ_j(z), k = η = γ = ε = 1.

    Conditions: W(0) = 0; free slip W''(0) = 0 (zero shear −(W'' + W)) or no slip W'(0) = 0
    (U = −W' = 0); at z = H zero shear W'' + W = 0 and the capillary normal stress
    −(W''' − 3W') = −γk²ε, i.e. W''' − 3W' = 1. Then s = −W(H) and F = 2ηs/(γk) = 2s.
    """
    if H <= 1.0:
        B0, BH = _basis_hyperbolic(0.0), _basis_hyperbolic(H)
        # Thin film: W ~ H³ and its derivatives W^(n) ~ H^(3-n). Rounding of O(1) unknowns
        # would swamp W(H) (relative error ~eps/H²), so equilibrate: column j scaled by
        # H^j (the basis ~ z^j) and the row of an n-th derivative condition by H^n.
        cols = H ** np.arange(4.0)
        rows = np.array([1.0, H**2 if base == "free-slip" else H, H**2, H**3])
    else:
        B0, BH = _basis_exponential(0.0, H), _basis_exponential(H, H)
        cols = rows = np.ones(4)
    A = np.array([
        B0[0],
        B0[2] if base == "free-slip" else B0[1],
        BH[2] + BH[0],
        BH[3] - 3.0 * BH[1],
    ])
    rhs = np.array([0.0, 0.0, 0.0, 1.0])
    scaled = np.linalg.solve(rows[:, None] * A / cols[None, :], rows * rhs)
    coef = scaled / cols
    return -2.0 * float(BH[0] @ coef)


# ----------------------------------------------------------------------------- multiple shooting
#: y = (U, U', W, P) for u = U sin kx, w = W cos kx, p = P cos kx (k = η = 1):
#: x-momentum  U'' = U − P;  continuity  W' = −U;  z-momentum  P' = W'' − W = −U' − W.
M = np.array([
    [0.0, 1.0, 0.0, 0.0],
    [1.0, 0.0, 0.0, -1.0],
    [-1.0, 0.0, 0.0, 0.0],
    [0.0, -1.0, -1.0, 0.0],
])


def f_shooting(H: float, base: str, seg: float = 0.5) -> float:
    """F from the primitive-variable system by multiple shooting with exact segment propagators.

    Unknowns: y at m + 1 nodes; equations y_{j+1} − expm(M Δ) y_j = 0, and the four boundary
    conditions W(0) = 0, U'(0) = 0 (free slip: zero shear U' − W) or U(0) = 0 (no slip),
    U'(H) − W(H) = 0 (zero shear) and −P(H) + 2W'(H) = −P(H) − 2U(H) = −1 (normal stress).
    Segments of length ≤ 0.5/k keep every block well conditioned at any kH.
    """
    A, b, top, scale = _shooting_system(H, base, seg)
    y = np.linalg.solve(A, b) * scale
    return -2.0 * float(y[top + 2])


def _shooting_system(H: float, base: str, seg: float = 0.5):
    """The multiple-shooting matrix, right-hand side, index of y(H) and the unknowns' scales.

    A thin film (H < 1, units k = η = γ = ε = 1) on a free-slip base moves as a plug:
    U ~ 1, U' ~ H, W ~ H, P ~ 1; on a no-slip base as a lubrication flow: U ~ H², U' ~ H,
    W ~ H³, P ~ 1. The unknowns are scaled by these magnitudes and each equation by the size of
    its terms, so that the small W(H) is not lost in the rounding of O(1) quantities (without
    it the no-slip F at kH = 1e-3 comes out with a relative error ~eps/(kH)² ≈ 3e-10).
    """
    m = max(1, math.ceil(H / seg))
    E = expm(M * (H / m))
    h = min(H, 1.0)
    if base == "free-slip":
        sy = np.array([1.0, h, h, 1.0])
    else:
        sy = np.array([h * h, h, h**3, 1.0])
    n = 4 * (m + 1)
    A = np.zeros((n, n))
    b = np.zeros(n)
    for j in range(m):
        # y_{j+1} − E y_j = 0, in scaled unknowns and rows divided by the size of y_{j+1}
        A[4 * j:4 * j + 4, 4 * j:4 * j + 4] = -E * sy[None, :] / sy[:, None]
        A[4 * j:4 * j + 4, 4 * j + 4:4 * j + 8] = np.eye(4)
    r = 4 * m
    A[r, 2] = 1.0  # W(0) = 0
    if base == "free-slip":
        A[r + 1, 1] = 1.0  # U'(0) = 0
    else:
        A[r + 1, 0] = 1.0  # U(0) = 0
    top = 4 * m
    # U'(H) − W(H) = 0 (zero shear), divided by the size of U'
    A[r + 2, top + 1], A[r + 2, top + 2] = 1.0, -sy[2] / sy[1]
    # −P(H) − 2U(H) = −1 (capillary normal stress), in units of P
    A[r + 3, top + 3], A[r + 3, top + 0] = -1.0, -2.0 * sy[0] / sy[3]
    b[r + 3] = -1.0
    return A, b, top, np.tile(sy, m + 1)


@pytest.mark.parametrize("base", BASES)
def test_closed_form_matches_4x4_general_solution(base):
    # rtol 1e-12: both sides are accurate to a few ulp (measured ≤ 5e-16 against a 60-digit
    # evaluation of the closed forms); the basis switch at kH = 1 and the thin-film scaling keep
    # the 4×4 system well conditioned over the whole range 1e-3 ≤ kH ≤ 50.
    F = growth_factor(KH, base)
    ref = np.array([f_general_solution(x, base) for x in KH])
    np.testing.assert_allclose(F, ref, rtol=1e-12, atol=0)


@pytest.mark.parametrize("base", BASES)
def test_closed_form_matches_multiple_shooting(base):
    # rtol 1e-12: each block propagates over ≤ 0.5/k and the unknowns are scaled to their
    # thin-film sizes, so the global system is well conditioned; measured ≤ 1e-14.
    F = growth_factor(KH, base)
    ref = np.array([f_shooting(x, base) for x in KH])
    np.testing.assert_allclose(F, ref, rtol=1e-12, atol=0)


def test_two_independent_solves_agree_with_each_other():
    # A direct check of the two reference solvers on their own (same tolerance, same reasons).
    for base in BASES:
        a = np.array([f_general_solution(x, base) for x in KH])
        b = np.array([f_shooting(x, base) for x in KH])
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=0)


@pytest.mark.parametrize("base", BASES)
@pytest.mark.parametrize("H", [0.3, 2.0])
def test_planar_mode_solves_axisymmetric_stokes(base, H):
    """u_r = U J1(r), w = W J0(r), p = P J0(r) with the planar (U, W, P) satisfy cylindrical Stokes.

    Residuals by central differences (step 1e-4, truncation ~1e-8 of O(1) fields), so the
    tolerance is 1e-6. The tractions at z = H are then −(P − 2W')J0 (normal) and
    (U' − W)J1 (shear), the same as in the plane, and the capillary load γ∇²ζ = −γk²ζ holds
    for ζ = J0(kr) as for cos kx: the planar F is the F of a J0 mode.
    """
    # solve the planar problem for (U, U', W, P) at z = 0, then propagate with expm
    A, b, _, scale = _shooting_system(H, base)
    y0 = (np.linalg.solve(A, b) * scale)[:4]

    def state(z):
        return expm(M * z) @ y0

    def fields(rr, z):
        U, _, W, P = state(z)
        return U * j1(rr), W * j0(rr), P * j0(rr)

    d = 1e-4
    for rr, z in [(0.7, 0.4 * H), (2.3, 0.8 * H), (5.1, 0.1 * H)]:
        ur = fields(rr, z)[0]

        def at(dr, dz, rr=rr, z=z):
            return fields(rr + dr, z + dz)

        def lap(i, rr=rr, z=z):
            f0 = fields(rr, z)[i]
            frr = (at(d, 0)[i] - 2 * f0 + at(-d, 0)[i]) / d**2
            fr = (at(d, 0)[i] - at(-d, 0)[i]) / (2 * d)
            fzz = (at(0, d)[i] - 2 * f0 + at(0, -d)[i]) / d**2
            return frr + fr / rr + fzz

        dp_dr = (at(d, 0)[2] - at(-d, 0)[2]) / (2 * d)
        dp_dz = (at(0, d)[2] - at(0, -d)[2]) / (2 * d)
        r_mom = -dp_dr + lap(0) - ur / rr**2
        z_mom = -dp_dz + lap(1)
        dur_dr = (at(d, 0)[0] - at(-d, 0)[0]) / (2 * d)
        dw_dz = (at(0, d)[1] - at(0, -d)[1]) / (2 * d)
        div = dur_dr + ur / rr + dw_dz
        assert abs(r_mom) < 1e-6 and abs(z_mom) < 1e-6 and abs(div) < 1e-6
    # and the surface velocity gives the closed-form F
    assert -2.0 * state(H)[2] == pytest.approx(growth_factor(H, base), rel=1e-12)
