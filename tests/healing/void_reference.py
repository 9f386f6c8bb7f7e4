"""Axisymmetric boundary-integral solver for capillary Stokes flow: the internal void.

The validation case of the ``nonlinear`` level (PHYSICS.md §3, issue 4): the free surface of
a Newtonian fluid driven by surface tension, solved by an axisymmetric boundary-integral method
(BIM) in dimensionless form: lengths in units of a0, stresses in γ/a0, velocities in γ/μ and
time as the reduced time ξ/a0 = γt/(η a0), for an internal void in an unbounded body, whose
radius follows paper Eq. 7, da/dξ = −1/2 (:mod:`plgafit.healing.levels.sphere`). It shares the
formulation of the surface-pore solver (:mod:`plgafit.healing.levels.film`) but not its code: its
kernels are integrated over the azimuth by quadrature, which makes it the independent check
of the closed-form kernels of :mod:`plgafit.healing.levels._ring`.

Formulation
-----------
For flow exterior to a void surface D with normal n pointing into the fluid and traction
f = σ·n = γ(∇·n) n (the void pressure is zero), the boundary-integral equation, written with
the singularity subtracted, is

    u(x0) = −1/(8πμ) ∫ G(x, x0)·n(x) γ[κ(x) − κ(x0)] dS + 1/(8π) ∫ [u(x) − u(x0)]·T(x, x0)·n dS

with the free-space Stokeslet G_ij = δ_ij/r + d_i d_j/r³, stresslet T_ijk = −6 d_i d_j d_k/r⁵,
d = x − x0, and the identities ∫ G·n dS = 0 and PV ∫ T·n dS = −4π I. The exterior operator
has a one-dimensional null space (on a sphere: the point-source flow u ∝ n), because the
single layer cannot see a uniform pressure. It is closed by the reciprocal theorem with the
source flow u' = d/|d|³ about a point c inside the void,

    ∫ u·f' dS = ∫ u'·f dS,   f' = 2μ (n/r³ − 3 d (d·n)/r⁵),

and the augmented system is solved by least squares, the constraint row weighted so
that it holds to round-off.

Discretisation (the traps of HEALING_NUMERICS.md): the generating curve is a Fourier
(spectral) curve, x(t) even and σ(t) odd on the doubled interval, so the curvature
κ1 + κ2 is spectrally accurate and there are no panel kinks. The generatrix integral is the
midpoint rule on t ∈ (0, π) (nodes never on the axis), whose integrand after subtraction is
bounded; its value on the node's own ring is zero for the single layer and a closed form for
the double layer. The azimuthal integrals are done by Gauss-Legendre after a sinh map that
resolves the near-singular peak at φ = 0. The scheme is second order in the node spacing
(the ring measure |σ| has a kink at the poles, which limits the midpoint rule to O(h²)).
Nodes move with the normal velocity (Heun steps, dt proportional to the node spacing) and
the curve is re-sampled at uniform arc length every step.
"""

from __future__ import annotations

import numpy as np

__all__ = ["curve_geometry", "ring_moments", "stokes_velocity", "void_radius_history"]

_NPHI = 48
_S, _W = np.polynomial.legendre.leggauss(_NPHI)


def _spectral_derivs(f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and second t-derivatives of a periodic sample on a uniform 2N grid."""
    n = f.size
    k = np.fft.fftfreq(n, d=1.0 / n)
    fh = np.fft.fft(f)
    k1 = 1j * k
    k1[n // 2] = 0.0
    d1 = np.real(np.fft.ifft(k1 * fh))
    d2 = np.real(np.fft.ifft(-(k**2) * fh))
    return d1, d2


def curve_geometry(x: np.ndarray, sig: np.ndarray) -> dict:
    """Geometry of an axisymmetric closed generating curve sampled at t_j = (j + ½)π/N.

    Parameters
    ----------
    x, sig : ndarray, shape (N,)
        Axial and radial coordinates of the nodes, ordered from the pole at t = 0 to the pole
        at t = π; σ > 0.

    Returns
    -------
    dict
        ``n`` (outward, i.e. into the fluid, unit normal (n_x, n_σ)), ``kappa`` (∇·n =
        κ1 + κ2), ``w`` (midpoint weights times the arc-length Jacobian: ∫ g ds ≈ Σ w g),
        ``volume`` (enclosed volume π ∫ σ² dx) and ``spacing`` (smallest node spacing).
    """
    n_nodes = x.size
    xf = np.concatenate([x, x[::-1]])
    sf = np.concatenate([sig, -sig[::-1]])
    x1, x2 = _spectral_derivs(xf)
    s1, s2 = _spectral_derivs(sf)
    x1, x2, s1, s2 = x1[:n_nodes], x2[:n_nodes], s1[:n_nodes], s2[:n_nodes]
    jac = np.hypot(x1, s1)
    nx, ns = s1 / jac, -x1 / jac
    kappa = (x1 * s2 - s1 * x2) / jac**3 + ns / sig
    h = np.pi / n_nodes
    volume = -np.pi * np.sum(sig**2 * x1) * h
    return {"n": np.stack([nx, ns]), "kappa": kappa, "w": h * jac, "volume": volume,
            "spacing": float(np.min(h * jac))}


def _ring_kernels(x0, s0, x, s):
    """Azimuthal quadrature points for all target/source pairs, and the geometric factors.

    Returns, with a trailing quadrature axis, x − x0, d·e_σ(x0), d·e_σ(φ), cos φ, r, r² (set to
    1 at coincident pairs, whose weight the callers zero), 1/r³ and the weights of
    ∫₀^{2π} dφ (the integrands are even in φ).
    """
    xh = x[None, :] - x0[:, None]
    ss = s[None, :]
    s0 = s0[:, None]
    dist2 = xh**2 + (ss - s0) ** 2
    eps = np.sqrt(np.maximum(dist2, 1e-300) / (ss * s0))
    smax = np.arcsinh(np.pi / eps)
    half = 0.5 * smax
    sq = half[..., None] * (_S + 1.0)
    phi = eps[..., None] * np.sinh(sq)
    wq = half[..., None] * _W * eps[..., None] * np.cosh(sq) * 2.0  # ∫_0^2π = 2 ∫_0^π
    c = np.cos(phi)
    xh = xh[..., None]
    ss = ss[..., None]
    s0 = s0[..., None]
    dsig = ss * c - s0          # d · e_σ(x0)
    dloc = ss - s0 * c          # d · e_σ(φ) (source radial direction)
    r2 = xh**2 + ss**2 + s0**2 - 2.0 * ss * s0 * c
    r2 = np.where(r2 > 0.0, r2, 1.0)  # only at coincident nodes, whose weight is zero
    r = np.sqrt(r2)
    ir3 = 1.0 / (r2 * r)
    return xh, dsig, dloc, c, r, r2, ir3, wq


def ring_moments(x0, s0, x, s, nx, ns):
    """Azimuthally integrated Stokeslet and stresslet between target points and source rings.

    Parameters
    ----------
    x0, s0 : ndarray, shape (P,)
        Target points (axial, radial).
    x, s, nx, ns : ndarray, shape (Q,)
        Source rings and their unit normals (n_x, n_σ).

    Returns
    -------
    M : ndarray, shape (2, 2, P, Q)
        ∫₀^{2π} G dφ projected on target axes (x, e_σ0) and source axes (x, e_σ(φ)): the
        velocity at p of a ring force density f is (1/8πμ) Σ_q M[:, :, p, q] f_q σ_q ds_q.
    T : ndarray, shape (2, 2, P, Q)
        ∫₀^{2π} T_ijk n_k dφ in the same axes (double-layer density in source axes).
    T0 : ndarray, shape (2, 2, P, Q)
        The same with the density a constant vector in target axes (for the subtraction).

    Notes
    -----
    Coincident pairs (zero distance) return zero. Gauss-Legendre in s after φ = ε sinh s,
    ε² = |x − x0|²/(σσ0): the near-singular peak at φ = 0 is resolved to machine precision
    for the distances of neighbouring nodes.
    """
    xh, dsig, dloc, c, r, r2, ir3, wq = _ring_kernels(x0, s0, x, s)
    coinc = (np.abs(xh[..., 0]) + np.abs(s[None, :] - s0[:, None])) == 0.0
    wq = np.where(coinc[..., None], 0.0, wq)
    M = np.empty((2, 2, *coinc.shape))
    M[0, 0] = np.sum((1.0 / r + xh**2 * ir3) * wq, -1)
    M[0, 1] = np.sum(xh * dloc * ir3 * wq, -1)
    M[1, 0] = np.sum(dsig * xh * ir3 * wq, -1)
    M[1, 1] = np.sum((c / r + dsig * dloc * ir3) * wq, -1)
    dn = xh * nx[None, :, None] + dloc * ns[None, :, None]
    t5 = -6.0 * dn * ir3 / r2 * wq
    dj = (xh, dsig)
    di = (xh, dloc)
    T = np.empty_like(M)
    T0 = np.empty_like(M)
    for j in range(2):
        for i in range(2):
            T[j, i] = np.sum(dj[j] * di[i] * t5, -1)
            T0[j, i] = np.sum(dj[j] * dj[i] * t5, -1)
    return M, T, T0


def stokes_velocity(x: np.ndarray, sig: np.ndarray, center: float | None = None):
    """Velocity of the capillary flow around a void whose generating curve is (x, σ).

    Parameters
    ----------
    x, sig : ndarray, shape (N,)
        Node coordinates at t_j = (j + ½)π/N (see :func:`curve_geometry`), in units of a0.
    center : float, optional
        Axial position of the point c inside the void used by the reciprocal-theorem
        constraint; default the centroid.

    Returns
    -------
    u : ndarray, shape (2, N)
        (u_x, u_σ) in units of γ/μ (μ = γ = 1).
    geom : dict
        The output of :func:`curve_geometry`.
    """
    g = curve_geometry(x, sig)
    nvec, kappa, w = g["n"], g["kappa"], g["w"]
    n_nodes = x.size
    M, Q, Q0 = ring_moments(x, sig, x, sig, nvec[0], nvec[1])
    ring = (w * sig)[None, :]                     # σ ds; the self pair is zero in M, Q, Q0
    # single layer with f = (κ − κ0) n, using ∫ G·n dS = 0
    df = (kappa[None, :] - kappa[:, None]) * ring
    fx, fs = df * nvec[0][None, :], df * nvec[1][None, :]
    sl = np.stack([np.sum(M[0, 0] * fx + M[0, 1] * fs, 1),
                   np.sum(M[1, 0] * fx + M[1, 1] * fs, 1)])
    rhs = -sl.ravel() / (8.0 * np.pi)
    Q = Q * ring
    Q0 = np.sum(Q0 * ring, -1)
    A = np.zeros((2 * n_nodes, 2 * n_nodes))
    # rows: u0 − (1/8π) Σ_q Q (u_q − u0) = −SL, u0 = (u0x, u0σ) in target axes
    for j in range(2):
        for i in range(2):
            blk = -Q[j, i] / (8.0 * np.pi)
            blk[np.diag_indices(n_nodes)] += Q0[j, i] / (8.0 * np.pi) + (1.0 if i == j else 0.0)
            A[j * n_nodes:(j + 1) * n_nodes, i * n_nodes:(i + 1) * n_nodes] = blk
    # self ring (t = t0): u − u0 = u0σ (e_σ(φ) − e_σ0) there, and the azimuthal integral of the
    # subtracted stresslet integrand is 12 n_σ/σ0² in closed form (bounded integrand); with the
    # ring measure σ0 w it closes the midpoint rule, which otherwise carries an O(h) error.
    idx = np.arange(n_nodes) + n_nodes
    A[idx, idx] -= 12.0 * nvec[1] * w / sig / (8.0 * np.pi)
    # reciprocal-theorem constraint with the source flow about c
    if center is None:
        center = float(np.sum(w * sig**2 * nvec[1] * x) / np.sum(w * sig**2 * nvec[1]))
    dx = x - center
    rr = np.hypot(dx, sig)
    dn0 = dx * nvec[0] + sig * nvec[1]
    fpx = 2.0 * (nvec[0] / rr**3 - 3.0 * dx * dn0 / rr**5)
    fps = 2.0 * (nvec[1] / rr**3 - 3.0 * sig * dn0 / rr**5)
    area = 2.0 * np.pi * w * sig
    row = np.concatenate([fpx * area, fps * area])
    val = np.sum(area * kappa * dn0 / rr**3)
    scale = 1e4 / np.linalg.norm(row)  # weighted so that the constraint holds to round-off
    A = np.vstack([A, scale * row])
    b = np.concatenate([rhs, [scale * val]])
    u = np.linalg.lstsq(A, b, rcond=None)[0]
    return u.reshape(2, n_nodes), g


def _fourier_eval(f: np.ndarray, t: np.ndarray, deriv: int = 0) -> np.ndarray:
    """Trigonometric interpolant (or its derivative) of a doubled sample f on t_k = (k + ½)π/N."""
    n = f.size
    k = np.fft.fftfreq(n, d=1.0 / n)
    t0 = 0.5 * 2.0 * np.pi / n
    fh = np.fft.fft(f) / n * np.exp(-1j * k * t0)
    fh[n // 2] = 0.5 * fh[n // 2]  # split the Nyquist term symmetrically
    kk = np.concatenate([k, [-k[n // 2]]])
    fh = np.concatenate([fh, [fh[n // 2]]])
    phase = np.exp(1j * np.outer(t, kk))
    return np.real(phase @ (fh * (1j * kk) ** deriv))


def _resample_uniform(x: np.ndarray, sig: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Re-sample the curve at uniform arc length on midpoint nodes (spectral interpolation)."""
    n_nodes = x.size
    xf = np.concatenate([x, x[::-1]])
    sf = np.concatenate([sig, -sig[::-1]])
    m = 8 * n_nodes
    tf = np.linspace(0.0, np.pi, m + 1)
    jac = np.hypot(_fourier_eval(xf, tf, 1), _fourier_eval(sf, tf, 1))
    arc = np.concatenate([[0.0], np.cumsum(0.5 * (jac[1:] + jac[:-1]) * np.diff(tf))])
    target = (np.arange(n_nodes) + 0.5) / n_nodes * arc[-1]
    tn = np.interp(target, arc, tf)
    return _fourier_eval(xf, tn), _fourier_eval(sf, tn)


def void_radius_history(xi_end: float, n_nodes: int = 32, *, aspect: float = 1.0,
                        cfl: float = 0.5, a_min: float = 0.0):
    """Shrinkage of an internal void in an unbounded Newtonian body, by the axisymmetric BIM.

    The dimensionless problem of paper Eq. 7 (PHYSICS.md §3): lengths in units of the initial
    radius a0 and time as the reduced time ξ/a0 = γt/(η a0). For a sphere the exact answer
    is a/a0 = 1 − ξ/(2 a0); the solver does not know that and computes the flow from the
    surface tension at every step (see the module docstring for the formulation).

    Parameters
    ----------
    xi_end : float
        Final reduced time ξ/a0 (the sphere closes at 2).
    n_nodes : int
        Nodes on the generating curve, pole to pole.
    aspect : float
        Initial shape: a spheroid with axial semi-axis ``aspect`` times the equatorial one,
        scaled to the volume of the unit sphere (1 = the sphere of Eq. 7).
    cfl : float
        Time step as a fraction of the smallest node spacing over the speed scale γ/μ. Heun
        (explicit second order) steps: HEALING_NUMERICS.md's explicit-capillary limit
        dt ∼ η h/γ applies, and cfl ≤ 0.5 is stable in the tests.
    a_min : float
        Stop early once the volume-equivalent radius falls to ``a_min`` (in a0).

    Returns
    -------
    xi : ndarray
        Reduced times ξ/a0 of the recorded states, starting at 0.
    a : ndarray
        Volume-equivalent radius (3V/4π)^(1/3) / a0 at those times.

    Notes
    -----
    Nodes move with the normal velocity only and are re-sampled at uniform arc length after
    every step (Stokes flow has no memory, so this transfers no fields: HEALING_NUMERICS.md).
    The axial centre of the reciprocal-theorem constraint follows the centroid.
    """
    if not (n_nodes >= 8 and xi_end >= 0 and aspect > 0 and cfl > 0):
        raise ValueError("need n_nodes >= 8, xi_end >= 0, aspect > 0, cfl > 0")
    t = (np.arange(n_nodes) + 0.5) * np.pi / n_nodes
    scale = aspect ** (-1.0 / 3.0)
    x, sig = aspect * scale * np.cos(t), scale * np.sin(t)

    def radius(geom):
        return (3.0 * geom["volume"] / (4.0 * np.pi)) ** (1.0 / 3.0)

    def normal_velocity(xx, ss):
        u, geom = stokes_velocity(xx, ss)
        un = np.sum(u * geom["n"], axis=0)
        return un * geom["n"], geom

    xi = 0.0
    vel, geom = normal_velocity(x, sig)
    xis, radii = [0.0], [radius(geom)]
    while xi < xi_end - 1e-12 and radii[-1] > a_min:
        dt = min(cfl * geom["spacing"], xi_end - xi)
        x1, s1 = x + dt * vel[0], sig + dt * vel[1]
        vel1, _ = normal_velocity(x1, s1)
        x = x + 0.5 * dt * (vel[0] + vel1[0])
        sig = sig + 0.5 * dt * (vel[1] + vel1[1])
        x, sig = _resample_uniform(x, sig)
        xi += dt
        vel, geom = normal_velocity(x, sig)
        xis.append(xi)
        radii.append(radius(geom))
    return np.asarray(xis), np.asarray(radii)
