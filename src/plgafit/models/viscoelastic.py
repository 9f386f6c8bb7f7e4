"""Linear viscoelasticity of PLGA: SLS, generalized Maxwell (Prony) series, the paper's model.

Conventions
-----------
Moduli in Pa, times in s, angular frequency ω in rad/s. A Prony series is given by its term
moduli ``E`` and relaxation times ``tau``, whose **last axis indexes the terms**; they broadcast
against ``t[..., None]`` or ``omega[..., None]``. So ``E`` and ``tau`` of shape ``(k,)`` give one
material at every time, and ``tau`` of shape ``(n, k)`` gives a different set of times per point
(a temperature ramp).

The paper's material model, Eq. 13, a standard linear solid in series with a dashpot,

    E(t) = (E_r + E_s exp(−t/τ_s)) exp(−t/τ_m),

is exactly the two-term Prony series

    E(t) = E_s exp(−t/τ_1) + E_r exp(−t/τ_2),   τ_1 = (1/τ_s + 1/τ_m)^-1,   τ_2 = τ_m,

with zero long-term modulus (PHYSICS.md §1, paper Fig. 8b). :func:`plga_prony` returns it.

Viscosities. The paper's η_m = E_m τ_m (Eq. 2) is the viscosity of a *uniaxial* dashpot, what a
tension test measures (a Trouton viscosity). Pores heal by shear flow: the flow rule (Eq. 5,
ε̇/σ̃ = 1/(3η)) and the sphere law (Eq. 7) take the shear (Stokes) viscosity. For an
incompressible solid (ν = 1/2) G(t) = E(t)/3, so the shear viscosity of Eq. 13 is

    μ = ∫₀^∞ G(t) dt = (E_s τ_1 + E_r τ_m) / 3 ≈ η_m / 3,

which is what an FE code computes from the exported Prony series with ν → 1/2.
:func:`ln_shear_viscosity` evaluates it in log space.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "ln_shear_viscosity",
    "ln_shear_viscosity_jacobian",
    "ln_sls_loss",
    "plga_complex_modulus",
    "plga_loss",
    "plga_prony",
    "plga_relaxation_modulus",
    "plga_storage",
    "prony_loss",
    "prony_relaxation",
    "prony_relaxation_slope",
    "prony_slopes",
    "prony_storage",
    "ramp_relaxation_stress",
    "sls_loss",
    "sls_storage",
    "viscous_weight",
]


def _terms(E, tau):
    E = np.asarray(E, dtype=float)
    tau = np.asarray(tau, dtype=float)
    if np.any(~(tau > 0.0)):
        raise ValueError(f"relaxation times must be positive and finite; got {tau!r}")
    return E, tau


def prony_relaxation(t, E, tau, E_inf=0.0):
    """Relaxation modulus of a generalized Maxwell material.

    Parameters
    ----------
    t : float or array_like
        Time since an ideal strain step, s.
    E : array_like
        Term moduli E_i, Pa; last axis indexes the terms.
    tau : array_like
        Term relaxation times τ_i, s (> 0); last axis indexes the terms.
    E_inf : float, optional
        Long-term (equilibrium) modulus, Pa.

    Returns
    -------
    float or ndarray
        E(t) = E_inf + Σ E_i exp(−t/τ_i), Pa, with the shape of ``t`` (broadcast with the
        leading axes of ``E`` and ``tau``).

    References
    ----------
    Paper Eqs. 3, 11 and 13 are special cases; paper Fig. 8b.
    """
    E, tau = _terms(E, tau)
    t = np.asarray(t, dtype=float)
    return E_inf + np.sum(E * np.exp(-t[..., None] / tau), axis=-1)


def prony_storage(omega, E, tau, E_inf=0.0):
    """Storage modulus E'(ω) of a generalized Maxwell material.

    Parameters
    ----------
    omega : float or array_like
        Angular frequency, rad/s.
    E, tau : array_like
        Term moduli (Pa) and relaxation times (s); last axis indexes the terms.
    E_inf : float, optional
        Long-term modulus, Pa.

    Returns
    -------
    float or ndarray
        E'(ω) = E_inf + Σ E_i ω²τ_i² / (1 + ω²τ_i²), Pa.

    References
    ----------
    Paper Eq. 12a is the one-term case.
    """
    E, tau = _terms(E, tau)
    x = np.asarray(omega, dtype=float)[..., None] * tau
    return E_inf + np.sum(E * x * x / (1.0 + x * x), axis=-1)


def prony_loss(omega, E, tau):
    """Loss modulus E''(ω) of a generalized Maxwell material.

    Parameters
    ----------
    omega : float or array_like
        Angular frequency, rad/s.
    E, tau : array_like
        Term moduli (Pa) and relaxation times (s); last axis indexes the terms.

    Returns
    -------
    float or ndarray
        E''(ω) = Σ E_i ωτ_i / (1 + ω²τ_i²), Pa.

    References
    ----------
    Paper Eq. 12b is the one-term case.
    """
    E, tau = _terms(E, tau)
    x = np.asarray(omega, dtype=float)[..., None] * tau
    return np.sum(E * x / (1.0 + x * x), axis=-1)


def prony_slopes(omega, E, tau):
    """The slopes of E'(ω) and E''(ω) of a generalized Maxwell material in ln ω.

    Parameters
    ----------
    omega : float or array_like
        Angular frequency, rad/s.
    E, tau : array_like
        Term moduli (Pa) and relaxation times (s); last axis indexes the terms.

    Returns
    -------
    tuple of float or ndarray
        dE'/d ln ω = Σ E_i 2u²/(1 + u²)² and dE''/d ln ω = Σ E_i u (1 − u²)/(1 + u²)², u = ωτ_i,
        Pa.
    """
    E, tau = _terms(E, tau)
    x = np.asarray(omega, dtype=float)[..., None] * tau
    den = (1.0 + x * x) ** 2
    return (np.sum(E * 2.0 * x * x / den, axis=-1),
            np.sum(E * x * (1.0 - x * x) / den, axis=-1))


def prony_relaxation_slope(t, E, tau):
    """dE/d ln t of a generalized Maxwell material: −Σ E_i (t/τ_i) exp(−t/τ_i), Pa."""
    E, tau = _terms(E, tau)
    u = np.asarray(t, dtype=float)[..., None] / tau
    return -np.sum(E * u * np.exp(-u), axis=-1)


def sls_storage(omega, E_s, E_r, tau_s):
    """Storage modulus of a standard linear solid.

    Parameters
    ----------
    omega : float or array_like
        Angular frequency, rad/s.
    E_s : float or array_like
        Modulus of the relaxing (Maxwell) arm, Pa.
    E_r : float or array_like
        Fully relaxed modulus E(∞), Pa.
    tau_s : float or array_like
        Relaxation time η_s/E_s, s.

    Returns
    -------
    float or ndarray
        E'(ω) = E_r + E_s ω²τ_s² / (1 + ω²τ_s²), Pa.

    References
    ----------
    Paper Eq. 12a.
    """
    x = np.asarray(omega, dtype=float) * tau_s
    return E_r + E_s * x * x / (1.0 + x * x)


def sls_loss(omega, E_s, tau_s):
    """Loss modulus of a standard linear solid.

    Parameters
    ----------
    omega : float or array_like
        Angular frequency, rad/s.
    E_s : float or array_like
        Modulus of the relaxing arm, Pa.
    tau_s : float or array_like
        Relaxation time, s.

    Returns
    -------
    float or ndarray
        E''(ω) = E_s ωτ_s / (1 + ω²τ_s²), Pa. It peaks at ω = 1/τ_s with height E_s/2,
        and there E' − E'' = E_r.

    References
    ----------
    Paper Eq. 12b.
    """
    x = np.asarray(omega, dtype=float) * tau_s
    return E_s * x / (1.0 + x * x)


def ln_sls_loss(ln_omega, ln_E_s, ln_tau_s, *, jacobian: bool = False):
    """ln E″(ω) of a standard linear solid, in log space, for fitting a loss peak.

    Parameters
    ----------
    ln_omega : array_like
        ln of the angular frequency, ω in rad/s.
    ln_E_s : float
        ln of the relaxing arm's modulus, E_s in Pa.
    ln_tau_s : float
        ln of its relaxation time, τ_s in s.
    jacobian : bool
        Also return the Jacobian with respect to (ln E_s, ln τ_s).

    Returns
    -------
    ndarray or (ndarray, ndarray)
        ln E″ = ln E_s + u − ln(1 + e^{2u}), u = ln ωτ_s (:func:`sls_loss` in log form,
        finite for any u), and with ``jacobian`` the (n, 2) columns 1 and 1 − 2/(1 + e^{−2u}).

    References
    ----------
    Paper Eq. 12b.
    """
    u = np.asarray(ln_omega, dtype=float) + ln_tau_s
    value = ln_E_s + u - np.logaddexp(0.0, 2.0 * u)
    if not jacobian:
        return value
    return value, np.column_stack([np.ones_like(u), 1.0 - 2.0 / (1.0 + np.exp(-2.0 * u))])


def plga_complex_modulus(omega, E_s, E_r, tau_s, tau_m, *, jacobian: bool = False):
    """Complex modulus E*(ω) = E′ + iE″ of the paper's material model (Eq. 13).

    Parameters
    ----------
    omega : array_like
        Angular frequency, rad/s, shape (n,).
    E_s, E_r, tau_s, tau_m : float
        Model parameters (see :func:`plga_prony`).
    jacobian : bool
        Also return dE*/d(ln E_s, ln E_r, ln τ_s, ln τ_m), for a fit in log parameters.

    Returns
    -------
    ndarray or (ndarray, ndarray)
        E*(ω), complex, Pa; with ``jacobian`` also the complex (n, 4) Jacobian.

    Notes
    -----
    E* = E_s g(ωτ_1) + E_r g(ωτ_m) with g(x) = ix/(1 + ix), the two Prony terms of
    :func:`plga_prony`; dg/d ln x = ix/(1 + ix)² and d ln τ_1/d ln τ_s = τ_1/τ_s,
    d ln τ_1/d ln τ_m = τ_1/τ_m. Its real and imaginary parts are :func:`plga_storage` and
    :func:`plga_loss`.

    References
    ----------
    Paper Eqs. 12-13; PHYSICS.md §1 "Prony series".
    """
    (_, _), (t_1, _) = plga_prony(E_s, E_r, tau_s, tau_m)
    w = np.asarray(omega, dtype=float)
    x1, xm = 1j * w * t_1, 1j * w * tau_m
    g1, gm = x1 / (1.0 + x1), xm / (1.0 + xm)
    E = E_s * g1 + E_r * gm
    if not jacobian:
        return E
    h1, hm = x1 / (1.0 + x1) ** 2, xm / (1.0 + xm) ** 2
    J = np.column_stack([E_s * g1, E_r * gm, E_s * h1 * t_1 / tau_s,
                         E_s * h1 * t_1 / tau_m + E_r * hm])
    return E, J


def plga_prony(E_s, E_r, tau_s, tau_m):
    """The exact two-term Prony series of the paper's material model (Eq. 13).

    Parameters
    ----------
    E_s : float or array_like
        SLS arm modulus, Pa (1.6 GPa for dry PLGA, Table 1).
    E_r : float or array_like
        Partially relaxed modulus E_r = E_m, Pa (1.5 MPa, Table 1).
    tau_s : float or array_like
        SLS relaxation time, s.
    tau_m : float or array_like
        Maxwell (flow) relaxation time, s.

    Returns
    -------
    E : ndarray
        Term moduli ``[E_s, E_r]`` on the last axis, Pa.
    tau : ndarray
        Term times ``[τ_1, τ_m]`` on the last axis, s, with τ_1 = (1/τ_s + 1/τ_m)^-1.

    Notes
    -----
    Expanding Eq. 13 gives E_s exp(−t(1/τ_s + 1/τ_m)) + E_r exp(−t/τ_m) identically, with zero
    long-term modulus. The paper's η_1 = (1/η_s + 1/η_m)^-1 (Fig. 8b) equals this τ_1 only
    while τ_s ≪ τ_m; this function returns the exact form. τ_1 is computed as
    τ_s τ_m / (τ_s + τ_m), which does not overflow for very long times.

    References
    ----------
    Paper Eq. 13 and Fig. 8; PHYSICS.md §1 "Prony series".
    """
    E_s, E_r, tau_s, tau_m = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (E_s, E_r, tau_s, tau_m))
    )
    tau_1 = tau_s * tau_m / (tau_s + tau_m)
    return np.stack([E_s, E_r], axis=-1), np.stack([tau_1, tau_m], axis=-1)


def viscous_weight(E_s, E_r, ln_tau_s, ln_tau_m, *, exp=None):
    """3 μ/τ_m = E_r + E_s τ_1/τ_m of Eq. 13: the modulus that, times τ_m/3, is the viscosity.

    Parameters
    ----------
    E_s : float or array_like
        SLS arm modulus, Pa.
    E_r : float or array_like
        Partially relaxed modulus E_r = E_m, Pa.
    ln_tau_s : float, array_like or None
        ln τ_s (s); None leaves the arm out (the weight is E_r).
    ln_tau_m : float or array_like
        ln τ_m (s).
    exp : callable, optional
        The exponential to use (default :func:`numpy.exp`); ``uncertainties.umath.exp``
        propagates correlated errors through the same arithmetic.

    Returns
    -------
    float or ndarray
        E_r + E_s/(1 + e^{ln τ_m − ln τ_s}), Pa, since τ_1/τ_m = τ_s/(τ_s + τ_m): no τ near
        e^{±70} is formed, and a vanishing arm (τ_s ≪ τ_m) underflows to E_r.
    """
    if ln_tau_s is None:
        return E_r
    if exp is None:
        with np.errstate(over="ignore"):
            return E_r + E_s / (1.0 + np.exp(np.subtract(ln_tau_m, ln_tau_s)))
    return E_r + E_s / (1.0 + exp(ln_tau_m - ln_tau_s))


def ln_shear_viscosity(E_s, E_r, ln_tau_s, ln_tau_m, *, exp=None, log=None):
    """ln of the shear viscosity μ = (E_s τ_1 + E_r τ_m)/3 of Eq. 13, in log space.

    Parameters
    ----------
    E_s : float or array_like
        SLS arm modulus, Pa.
    E_r : float or array_like
        Partially relaxed modulus E_r = E_m, Pa.
    ln_tau_s : float, array_like or None
        ln τ_s (s), e.g. from :func:`plgafit.models.arrhenius.ln_tau`; None leaves the arm out
        (μ = E_r τ_m/3 = η_m/3).
    ln_tau_m : float or array_like
        ln τ_m (s).
    exp, log : callable, optional
        The functions to use (default numpy's); ``uncertainties.umath``'s propagate correlated
        errors through the same arithmetic.

    Returns
    -------
    float or ndarray
        ln μ, μ in Pa s.

    Notes
    -----
    μ = ∫₀^∞ G(t) dt with G = E/3 (incompressible, ν = 1/2): ∫ E_s e^{−t/τ_1} + E_r e^{−t/τ_m} dt
    = E_s τ_1 + E_r τ_m (module docstring). Written as ln μ = ln τ_m − ln 3 + ln w with the
    weight w of :func:`viscous_weight`, so nothing overflows.
    For dry PLGA (Table 1) the SLS arm adds 1.4-3 % to μ between 37 and 50 °C.

    References
    ----------
    Paper Eqs. 2, 5, 7, 13; PHYSICS.md §1 and §5 (the viscosity convention).
    """
    log = np.log if log is None else log
    return ln_tau_m - math.log(3.0) + log(viscous_weight(E_s, E_r, ln_tau_s, ln_tau_m, exp=exp))


def ln_shear_viscosity_jacobian(E_s, E_r, ln_tau_s, ln_tau_m) -> np.ndarray:
    """Partial derivatives of :func:`ln_shear_viscosity`, analytic.

    Parameters
    ----------
    E_s, E_r : float
        Moduli, Pa.
    ln_tau_s : array_like or None
        ln τ_s (s); None without the SLS arm (its columns are then 0).
    ln_tau_m : array_like
        ln τ_m (s), shape (n,).

    Returns
    -------
    ndarray, shape (n, 4)
        ∂ ln μ/∂(E_s, E_r, ln τ_s, ln τ_m). With s = τ_1/τ_m = 1/(1 + e^{ln τ_m − ln τ_s}) and
        w = E_r + E_s s (:func:`viscous_weight`): 1/w·(s, 1), E_s s(1 − s)/w, and
        1 − E_s s(1 − s)/w.
    """
    ln_m = np.atleast_1d(np.asarray(ln_tau_m, dtype=float))
    out = np.zeros((ln_m.size, 4))
    if ln_tau_s is None:
        out[:, 1] = 1.0 / E_r
        out[:, 3] = 1.0
        return out
    with np.errstate(over="ignore"):
        s = 1.0 / (1.0 + np.exp(ln_m - np.asarray(ln_tau_s, dtype=float)))
    w = E_r + E_s * s
    share = E_s * s * (1.0 - s) / w
    out[:, 0] = s / w
    out[:, 1] = 1.0 / w
    out[:, 2] = share
    out[:, 3] = 1.0 - share
    return out


def plga_relaxation_modulus(t, E_s, E_r, tau_s, tau_m):
    """E(t) of the paper's material model after an ideal strain step.

    Parameters
    ----------
    t : float or array_like
        Time since the step, s.
    E_s, E_r, tau_s, tau_m : float
        Model parameters (see :func:`plga_prony`).

    Returns
    -------
    float or ndarray
        E(t) = (E_r + E_s e^{−t/τ_s}) e^{−t/τ_m}, Pa, evaluated as its exact Prony series.

    References
    ----------
    Paper Eq. 13.
    """
    E, tau = plga_prony(E_s, E_r, tau_s, tau_m)
    return prony_relaxation(t, E, tau)


def plga_storage(omega, E_s, E_r, tau_s, tau_m):
    """Storage modulus of the paper's model: the SLS of Eq. 12a in series with the flow dashpot.

    Parameters
    ----------
    omega : float or array_like
        Angular frequency, rad/s.
    E_s, E_r, tau_s, tau_m : float or array_like
        Model parameters (see :func:`plga_prony`); arrays broadcast against ``omega``.

    Returns
    -------
    float or ndarray
        E'(ω), Pa. Tends to Eq. 12a where ωτ_m ≫ 1 and to zero as ω → 0.

    References
    ----------
    Paper Eqs. 12a and 13; PHYSICS.md §2 (the dashpot adds loss near ω ~ 1/τ_m).
    """
    E, tau = plga_prony(E_s, E_r, tau_s, tau_m)
    return prony_storage(omega, E, tau)


def plga_loss(omega, E_s, E_r, tau_s, tau_m):
    """Loss modulus of the paper's model (SLS of Eq. 12b plus the flow dashpot).

    Parameters
    ----------
    omega : float or array_like
        Angular frequency, rad/s.
    E_s, E_r, tau_s, tau_m : float or array_like
        Model parameters (see :func:`plga_prony`).

    Returns
    -------
    float or ndarray
        E''(ω), Pa.

    References
    ----------
    Paper Eqs. 12b and 13.
    """
    E, tau = plga_prony(E_s, E_r, tau_s, tau_m)
    return prony_loss(omega, E, tau)


def ramp_relaxation_stress(t, strain, rise_time, E, tau, E_inf=0.0):
    """Exact stress of a generalized Maxwell material under a ramp-and-hold strain.

    The strain rises linearly from 0 at t = 0 to ``strain`` at ``t = rise_time`` and is then
    held, as in a real stress-relaxation test (3 % in 5 ms, paper §2.3.1).

    Parameters
    ----------
    t : float or array_like
        Time since the start of the rise, s. Stress is zero for t < 0.
    strain : float
        Final (held) strain, 1.
    rise_time : float
        Duration of the linear rise, s (≥ 0; 0 gives the ideal step).
    E, tau : array_like
        Term moduli (Pa) and relaxation times (s); last axis indexes the terms.
    E_inf : float, optional
        Long-term modulus, Pa.

    Returns
    -------
    float or ndarray
        σ(t), Pa.

    Notes
    -----
    Boltzmann superposition of E(t) with the strain rate ε/t_r over [0, t_r] gives, term by term,

    * during the rise (0 ≤ t ≤ t_r): σ = (ε/t_r) [Σ E_i τ_i (1 − e^{−t/τ_i}) + E_inf t],
    * after it (t ≥ t_r): σ = (ε/t_r) Σ E_i τ_i [e^{−(t−t_r)/τ_i} − e^{−t/τ_i}] + E_inf ε.

    The second line is evaluated as ε Σ E_i φ(t_r/τ_i) e^{−(t−t_r)/τ_i} with
    φ(x) = (1 − e^{−x})/x = −expm1(−x)/x, which keeps full precision when τ_i ≫ t_r (the
    Maxwell term) instead of subtracting two nearly equal exponentials. For t ≫ t_r each term
    is the ideal step response multiplied by (e^{x} − 1)/x ≈ 1 + x/2, x = t_r/τ_i.

    References
    ----------
    Paper Eq. 13 (the material) and §2.3.1 (the test); Boltzmann superposition.
    """
    E, tau = _terms(E, tau)
    if not rise_time >= 0.0:
        raise ValueError(f"rise_time must be >= 0 s; got {rise_time!r}")
    t = np.asarray(t, dtype=float)
    tt = t[..., None]
    if rise_time == 0.0:
        step = strain * prony_relaxation(np.maximum(t, 0.0), E, tau, E_inf)
        return np.where(t >= 0.0, step, 0.0)
    x_r = rise_time / tau
    phi = -np.expm1(-x_r) / x_r
    after = E * phi * np.exp(-np.maximum(tt - rise_time, 0.0) / tau)
    during = E * (tau / rise_time) * -np.expm1(-np.clip(tt, 0.0, rise_time) / tau)
    terms = np.where(tt >= rise_time, after, np.where(tt >= 0.0, during, 0.0))
    ramp = np.clip(t / rise_time, 0.0, 1.0)
    return strain * (np.sum(terms, axis=-1) + E_inf * ramp)
