"""Shift laws of time-temperature superposition (PHYSICS.md §6): ln a_T and its Jacobian.

``WLF`` (Williams, Landel and Ferry) at a reference temperature T_ref,

    log10 a_T = −C1 (T − T_ref)/(C2 + T − T_ref),

and ``WLF-Arrhenius``: WLF at and above a glass transition Tg, the Arrhenius law of Eq. 2
below it, continuous at Tg. The Arrhenius shift alone is Eq. 2 centred at T_ref
(:func:`plgafit.models.arrhenius.ln_tau` with ln τ_ref = 0).
"""

from __future__ import annotations

import math

import numpy as np

from plgafit.models.arrhenius import ln_tau, ln_tau_jacobian

__all__ = ["ln_aT_arrhenius", "ln_aT_wlf", "ln_aT_wlf_arrhenius"]

_LN10 = math.log(10.0)


def ln_aT_wlf(T, C1: float, C2: float, T_ref: float):
    """ln a_T of WLF and its Jacobian with respect to (C1, C2), shape (n, 2)."""
    T = np.asarray(T, dtype=float)
    den = C2 + (T - T_ref)
    d = T - T_ref
    return -_LN10 * C1 * d / den, np.column_stack([-_LN10 * d / den, _LN10 * C1 * d / den**2])


def ln_aT_arrhenius(T, Q: float, T_ref: float):
    """ln a_T = (Q/R)(1/T − 1/T_ref) (Eq. 2 centred at T_ref) and its Jacobian in Q, (n, 1)."""
    T = np.asarray(T, dtype=float)
    return ln_tau(T, Q, 0.0, T_ref), ln_tau_jacobian(T, T_ref)[:, 1:2]


def ln_aT_wlf_arrhenius(T, C1: float, C2: float, Q: float, T_ref: float, Tg: float):
    """WLF at and above ``Tg``, Eq. 2 from Tg below it (continuous at Tg), and the Jacobian
    with respect to (C1, C2, Q), shape (n, 3)."""
    T = np.asarray(T, dtype=float)
    wlf, J_w = ln_aT_wlf(T, C1, C2, T_ref)
    at_g, J_g = ln_aT_wlf(np.array([Tg]), C1, C2, T_ref)
    arr, J_a = ln_aT_arrhenius(T, Q, Tg)
    above = T >= Tg
    f = np.where(above, wlf, at_g[0] + arr)
    J = np.column_stack([np.where(above[:, None], J_w, J_g), np.where(above, 0.0, J_a[:, 0])])
    return f, J
