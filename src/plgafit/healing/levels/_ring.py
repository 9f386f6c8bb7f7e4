"""Axisymmetric Stokes ring kernels in closed form (complete elliptic integrals).

The velocity of a ring of point forces, and the double-layer (stresslet) kernel of a ring,
integrated over the azimuth φ, for every target/source pair at once. They are the kernels of
the boundary-integral solver of :mod:`plgafit.healing.levels.film`; the slow but independent
azimuthal quadrature of :func:`tests.healing.void_reference.ring_moments` checks them.

With x the axial and σ the radial coordinate, d = x − x0 the separation of a source point on
the ring (x, σ, φ) from the target (x0, σ0, 0), s = 1 − cos φ and

    r² = d² + b s,   d² = (x − x0)² + (σ − σ0)²,   b = 2 σ σ0,

every kernel is a polynomial in s over a power of r, so it reduces to

    J_{m,n} = ∫₀^{2π} sⁿ r^(−m) dφ.

With P = (x − x0)² + (σ + σ0)², k² = 2b/P and k'² = d²/P (formed without cancellation),
J_{−1,0} = 4√P E, J_{1,0} = 4K/√P, J_{3,0} = 4E/(d²√P) and
J_{5,0} = 8/(3 d²√P) [(2E − K)/(2P) + E/d²], and s = (r² − d²)/b gives the recurrence
J_{m,n+1} = (J_{m−2,n} − d² J_{m,n})/b. The recurrence divides by b, so it is used only for
k² ≥ 0.05, where each step amplifies rounding by at most d²/b < 39 (so J_{5,3} keeps 11
digits). Farther pairs take the midpoint rule in φ: the integrand is periodic and analytic in
|Im φ| < arccosh(a/b) > 4.3 (a/b > 39), so 6 midpoints on (0, π), the trapezoidal rule with
12 points on the period, leave an error of order e^(−12·4.3) < 1e-20.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ellipe, ellipkm1

__all__ = ["ring_kernels"]

_NPHI = 6
_PHI = (np.arange(_NPHI) + 0.5) * (np.pi / _NPHI)  # midpoints on (0, π); integrands are even
_S_PHI = 1.0 - np.cos(_PHI)
_K2_SPLIT = 0.05
#: The midpoint rule's weight times s^n at each φ, n = 0..3: (φ, n)
_S_POWERS = (2.0 * np.pi / _NPHI) * _S_PHI[:, None] ** np.arange(4)[None, :]


def _j_integrals(d2: np.ndarray, b: np.ndarray, P: np.ndarray) -> dict:
    """J_{m,n} for (m, n) in {(1,0), (1,1), (3,0..2), (5,0..3)}, arrays of the pair shape."""
    out = {key: np.empty_like(d2) for key in ((1, 0), (1, 1), (3, 0), (3, 1), (3, 2),
                                               (5, 0), (5, 1), (5, 2), (5, 3))}
    k2 = 2.0 * b / P
    near = k2 >= _K2_SPLIT
    if np.any(near):
        dn, bn, Pn = d2[near], b[near], P[near]
        p = dn / Pn
        K = ellipkm1(p)
        E = ellipe(1.0 - p)
        sP = np.sqrt(Pn)
        jm1 = 4.0 * sP * E
        j10 = 4.0 * K / sP
        j30 = 4.0 * E / (dn * sP)
        j50 = 8.0 / (3.0 * dn * sP) * ((2.0 * E - K) / (2.0 * Pn) + E / dn)
        j11 = (jm1 - dn * j10) / bn
        j31 = (j10 - dn * j30) / bn
        j32 = (j11 - dn * j31) / bn
        j51 = (j30 - dn * j50) / bn
        j52 = (j31 - dn * j51) / bn
        j53 = (j32 - dn * j52) / bn
        for key, val in (((1, 0), j10), ((1, 1), j11), ((3, 0), j30), ((3, 1), j31),
                         ((3, 2), j32), ((5, 0), j50), ((5, 1), j51), ((5, 2), j52),
                         ((5, 3), j53)):
            out[key][near] = val
    far = ~near
    if np.any(far):
        df, bf = d2[far][:, None], b[far][:, None]
        r2 = df + bf * _S_PHI
        ir1 = 1.0 / np.sqrt(r2)
        ir3 = ir1 / r2
        ir5 = ir3 / r2
        # the midpoint sums of r^-m s^n, n = 0..3, as one product with the weighted powers
        # (einsum's own loop: single-threaded, where BLAS would spin threads on 6-point sums)
        sums = np.einsum("mpk,kn->mpn", np.stack([ir1, ir3, ir5]), _S_POWERS)
        for key in out:
            out[key][far] = sums[key[0] // 2, :, key[1]]
    return out


def ring_kernels(x0, s0, x, s, nx, ns, *, double_layer: bool = True,
                 constant_density: bool = False):
    """Ring-integrated Stokeslet and stresslet between targets and source points.

    Parameters
    ----------
    x0, s0 : ndarray
        Target axial and radial coordinates (broadcast against the sources).
    x, s, nx, ns : ndarray
        Source axial and radial coordinates and the source unit normal (n_x, n_σ).
    double_layer : bool
        Also return the stresslet kernel.

    Returns
    -------
    M : ndarray, shape (2, 2, ...)
        ∫₀^{2π} G dφ, rows in target axes (x, e_σ0), columns in source axes (x, e_σ(φ)): a ring
        force density f makes the velocity (1/8πμ) M f σ ds at the target.
    T : ndarray, shape (2, 2, ...), only with ``double_layer``
        ∫₀^{2π} T_ijk n_k dφ, T_ijk = −6 d_i d_j d_k / r⁵, in the same axes.
    T0 : ndarray, shape (2, 2, ...), only with ``constant_density``
        The same for a density that is a constant vector given in target axes (columns in
        target axes): the kernel of the rigid-motion identity ∮ T·n dS = 8π c.

    Notes
    -----
    The pairs must not coincide (d > 0); the callers' quadratures never place a source point
    on a target.
    """
    x0, s0, x, s, nx, ns = np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                                 for v in (x0, s0, x, s, nx, ns)))
    dx = x - x0
    dl = s - s0
    d2 = dx * dx + dl * dl
    b = 2.0 * s * s0
    P = dx * dx + (s + s0) ** 2
    J = _j_integrals(d2.ravel(), b.ravel(), P.ravel())
    J = {key: v.reshape(d2.shape) for key, v in J.items()}
    M = np.empty((2, 2, *d2.shape))
    M[0, 0] = J[1, 0] + dx * dx * J[3, 0]
    M[0, 1] = dx * (dl * J[3, 0] + s0 * J[3, 1])
    M[1, 0] = dx * (dl * J[3, 0] - s * J[3, 1])
    M[1, 1] = J[1, 0] - J[1, 1] + dl * dl * (J[3, 0] - J[3, 1]) - s * s0 * J[3, 2]
    if not double_layer:
        return M
    # fold d·n = (dx n_x + dl n_σ) + σ0 n_σ s into Y_n = ∫ sⁿ (d·n)/r⁵ dφ; then the stresslet
    # has the structure of the Stokeslet's d_i d_j/r³ part with J_{3,n} replaced by Y_n
    a0 = dx * nx + dl * ns
    a1 = s0 * ns
    y0 = a0 * J[5, 0] + a1 * J[5, 1]
    y1 = a0 * J[5, 1] + a1 * J[5, 2]
    y2 = a0 * J[5, 2] + a1 * J[5, 3]
    T = np.empty_like(M)
    T[0, 0] = -6.0 * dx * dx * y0
    T[0, 1] = -6.0 * dx * (dl * y0 + s0 * y1)
    T[1, 0] = -6.0 * dx * (dl * y0 - s * y1)
    T[1, 1] = -6.0 * (dl * dl * (y0 - y1) - s * s0 * y2)
    if not constant_density:
        return M, T
    T0 = np.empty_like(M)
    T0[0, 0] = T[0, 0]
    T0[0, 1] = T0[1, 0] = -6.0 * dx * (dl * y0 - s * y1)
    T0[1, 1] = -6.0 * (dl * dl * y0 - 2.0 * dl * s * y1 + s * s * y2)
    return M, T, T0
