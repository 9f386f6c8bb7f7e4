"""Surface tension of the polymer from the water contact angle (paper Eq. 10)."""

from __future__ import annotations

import numpy as np

from plgafit.constants import GAMMA_WATER

__all__ = ["berthelot_gamma", "berthelot_slope", "berthelot_theta", "owrk_roots"]


def berthelot_gamma(theta_deg, gamma_w=GAMMA_WATER):
    """Solid surface tension from the liquid contact angle, Berthelot combining rule.

    Parameters
    ----------
    theta_deg : float or array_like
        Contact angle of the probe liquid on the solid, degrees, in [0, 180].
    gamma_w : float, optional
        Surface tension of the probe liquid, N/m. Default: water, 72.70 mN/m (paper §3.4.3).

    Returns
    -------
    float or ndarray
        γ = γ_w (1 + cos θ)² / 4, N/m.

    Notes
    -----
    Young's equation with the Berthelot (Girifalco-Good, φ = 1) combining rule. At θ = 71.8°
    it gives 31.3 mN/m (the paper prints 31.0; PHYSICS.md §2 explains the difference).

    References
    ----------
    Paper Eq. 10.
    """
    theta = np.deg2rad(np.asarray(theta_deg, dtype=float))
    return gamma_w * (1.0 + np.cos(theta)) ** 2 / 4.0


def berthelot_slope(theta_deg, gamma_w=GAMMA_WATER):
    """dγ/dθ of :func:`berthelot_gamma`, N/m per degree, for propagating an angle's error.

    Parameters
    ----------
    theta_deg : float or array_like
        Contact angle, degrees.
    gamma_w : float, optional
        Surface tension of the probe liquid, N/m (default water).

    Returns
    -------
    float or ndarray
        −γ_w (1 + cos θ) sin θ / 2 × π/180, N/m per degree (negative: a larger angle, a lower
        surface tension).

    References
    ----------
    Paper Eq. 10.
    """
    theta = np.deg2rad(np.asarray(theta_deg, dtype=float))
    return -gamma_w * (1.0 + np.cos(theta)) * np.sin(theta) / 2.0 * np.pi / 180.0


def berthelot_theta(gamma, gamma_w=GAMMA_WATER):
    """Contact angle that :func:`berthelot_gamma` maps to ``gamma`` (the inverse of Eq. 10).

    Parameters
    ----------
    gamma : float or array_like
        Solid surface tension, N/m, in [0, γ_w].
    gamma_w : float, optional
        Surface tension of the probe liquid, N/m (default water, 72.70 mN/m).

    Returns
    -------
    float or ndarray
        θ = arccos(2 sqrt(γ/γ_w) − 1), degrees, in [0, 180].

    Raises
    ------
    ValueError
        If any γ lies outside [0, γ_w], where Eq. 10 has no real solution.

    References
    ----------
    Paper Eq. 10.
    """
    ratio = np.asarray(gamma, dtype=float) / gamma_w
    if np.any(~np.isfinite(ratio)) or np.any(ratio < 0.0) or np.any(ratio > 1.0):
        raise ValueError(
            f"surface tension must lie in [0, gamma_w = {gamma_w!r} N/m] for Eq. 10; got {gamma!r}"
        )
    return np.rad2deg(np.arccos(2.0 * np.sqrt(ratio) - 1.0))


def owrk_roots(theta_deg, gamma_l, gamma_l_d, gamma_l_p):
    """Square roots of the solid's dispersive and polar surface-tension parts (OWRK).

    Parameters
    ----------
    theta_deg : array_like, shape (2,)
        Contact angles of two probe liquids on the solid, degrees.
    gamma_l, gamma_l_d, gamma_l_p : array_like, shape (2,)
        Total, dispersive and polar surface tensions of the two liquids, N/m.

    Returns
    -------
    ndarray, shape (2,)
        (√γ_s^d, √γ_s^p), √(N/m), the solution of the two Owens-Wendt-Rabel-Kaelble equations
        γ_l (1 + cos θ)/2 = √(γ_s^d γ_l^d) + √(γ_s^p γ_l^p). A negative root means the two
        angles are inconsistent with any solid: the caller must refuse it.

    Notes
    -----
    The generalisation of Eq. 10 to a solid with a polar part; with water alone it reduces to
    Berthelot when γ_s^p is neglected (PHYSICS.md §2).
    """
    theta = np.deg2rad(np.asarray(theta_deg, dtype=float))
    rows = np.column_stack([np.sqrt(gamma_l_d), np.sqrt(gamma_l_p)])
    rhs = np.asarray(gamma_l, dtype=float) * (1.0 + np.cos(theta)) / 2.0
    return np.linalg.solve(rows, rhs)
