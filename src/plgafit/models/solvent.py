"""Residual-solvent escape (paper Eq. 14) as an equation; its fit: fitting/solvent."""

from __future__ import annotations

import numpy as np

from plgafit.models.arrhenius import ln_tau

__all__ = ["EXP_MAX", "fraction_lost", "solvent_loss", "solvent_loss_jacobian", "solvent_rate"]


#: Largest exponent −A·t that :func:`solvent_loss` lets through: exp(700) is finite in float64,
#: so no trial value of a fitter (a negative rate, a huge time) overflows (BAD_INPUTS.md V3).
EXP_MAX = 700.0


def _neg_exponent(A, t):
    """−A·t, bounded above by :data:`EXP_MAX` so that exp() of it stays finite."""
    return np.minimum(-np.multiply(A, t), EXP_MAX)


def solvent_loss(t, C1, A):
    """Fractional weight loss w_loss(t) = C1 (1 − exp(−A t)), safe for any A·t.

    Parameters
    ----------
    t : float or array_like
        Time since the start of the hold, s.
    C1 : float or array_like
        Asymptotic weight fraction of escaped solvent, 1 (about 0.017 for dry PLGA).
    A : float or array_like
        Rate constant, 1/s.

    Returns
    -------
    float or ndarray
        Weight loss as a fraction of the initial mass.

    Notes
    -----
    Written as −C1 expm1(−A t), so that the early-time losses (A t ≪ 1) that the fit of the
    first hour depends on keep full relative precision. The exponent is bounded at
    :data:`EXP_MAX` (exact for A t ≥ −700), so a fitter's trial values never overflow. The same
    model is NIST StRD Misra1a and BoxBOD (PHYSICS.md §2).

    References
    ----------
    Paper Eq. 14.
    """
    t = np.asarray(t, dtype=float)
    return -C1 * np.expm1(_neg_exponent(A, t))


def fraction_lost(exposure):
    """X = 1 − e^(−∫A dt): the share of the escapable solvent lost (Eq. 14 over C1).

    Parameters
    ----------
    exposure : float or array_like
        ∫A dt along the history (A t in a hold), ≥ 0; 1.

    Returns
    -------
    float or ndarray
        X in [0, 1), written −expm1(−S) so that a small exposure keeps its digits.

    References
    ----------
    Paper Eq. 14; PHYSICS.md §4 (the solvent state X of the annealed materials).
    """
    return -np.expm1(np.negative(exposure))


def solvent_loss_jacobian(t, C1, A):
    """Analytic Jacobian of Eq. 14: columns ∂w/∂C1 = 1 − e^{−At} and ∂w/∂A = C1 t e^{−At}.

    Parameters
    ----------
    t : array_like
        Time since the start of the hold, s.
    C1, A : float
        Parameter values (1 and 1/s).

    Returns
    -------
    ndarray, shape (n, 2)
        The columns for (C1, A), with the exponent bounded as in :func:`solvent_loss`.
    """
    t = np.asarray(t, dtype=float)
    z = _neg_exponent(A, t)
    return np.column_stack([-np.expm1(z), C1 * t * np.exp(z)])


def solvent_rate(T, Q, A_ref, T_ref):
    """Arrhenius rate constant A(T) = A_ref exp(−(Q/R)(1/T − 1/T_ref)) of Eq. 14.

    Parameters
    ----------
    T : float or array_like
        Absolute temperature, K.
    Q : float
        Activation energy of solvent escape, J/mol (55 kJ/mol for dry PLGA, paper §4).
    A_ref : float
        Rate at ``T_ref``, 1/s.
    T_ref : float
        Reference temperature, K.

    Returns
    -------
    float or ndarray
        A(T), 1/s.

    Notes
    -----
    A rate is an inverse relaxation time, so this is :func:`plgafit.models.arrhenius.ln_tau`
    with ln τ_ref = −ln A_ref, evaluated in log space.
    """
    return np.exp(-ln_tau(T, Q, -np.log(A_ref), T_ref))
