"""Whether a least-squares end point can be trusted, judged from its Jacobian alone.

A solver's "success" is not trusted: NIST BoxBOD from start 1 with Levenberg-Marquardt stops
with b2 ≈ 88-111 (depending on the Jacobian used), RSS 8.4 × the minimum and a singular
Jacobian, and reports success. :func:`trust_check` judges any solver's end point from the
Jacobian scaled by the parameter sizes (its rank and condition number, the parameters without
effect, a non-finite residual, a stop before convergence, an end at the start), and
:func:`covariance` gives scale · (JᵀJ)⁻¹ by a column-scaled SVD, or None where it is singular.
The fitters of Eq. 14 (:mod:`plgafit.fitting.solvent`) use both; the NIST StRD tests judge
other models with them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["RCOND", "TrustCheck", "covariance", "trust_check"]

_EPS = float(np.finfo(float).eps)
#: Singular-value cut-off of the trust check: beyond a condition number 1/sqrt(eps) ≈ 7e7,
#: JᵀJ is singular in double precision (κ² > 1/eps) and the covariance has no correct digit.
RCOND = math.sqrt(_EPS)


@dataclass(frozen=True)
class TrustCheck:
    """The verdict of :func:`trust_check` on one solver end point.

    Attributes
    ----------
    flags : tuple of str
        Keys of :data:`plgafit.fitting.FLAGS` that apply.
    reasons : tuple of str
        One sentence per flag, in words.
    condition_number : float
        Condition number of the Jacobian with each column scaled by |parameter| (inf when
        singular, NaN when not finite).
    rank : int
        Numerical rank of that scaled Jacobian at the cut-off ``rcond``.
    no_effect : tuple of str
        Parameters whose column is negligible: changing them changes nothing.
    """

    flags: tuple[str, ...]
    reasons: tuple[str, ...]
    condition_number: float
    rank: int
    no_effect: tuple[str, ...]

    @property
    def trustworthy(self) -> bool:
        """False when any flag starts with ``"not trustworthy"``."""
        return not any(f.startswith("not trustworthy") for f in self.flags)


def _as_named(params, names) -> dict[str, float]:
    if isinstance(params, Mapping):
        if hasattr(params, "valuesdict"):  # lmfit.Parameters
            params = params.valuesdict()
        keys = list(params) if names is None else list(names)
        return {k: float(params[k]) for k in keys}
    vals = [float(v) for v in np.ravel(params)]
    keys = [f"p{i}" for i in range(len(vals))] if names is None else list(names)
    if len(keys) != len(vals):
        raise ValueError(f"{len(vals)} parameter values for {len(keys)} names")
    return dict(zip(keys, vals, strict=True))


def trust_check(
    jacobian,
    params,
    *,
    residual=None,
    start=None,
    converged: bool = True,
    names: Sequence[str] | None = None,
    typical: Mapping[str, float] | None = None,
    rcond: float = RCOND,
) -> TrustCheck:
    """Judge a least-squares end point from its Jacobian, whichever solver produced it.

    Parameters
    ----------
    jacobian : array_like, shape (n, p)
        Jacobian of the residuals (or of the model: the same up to sign and weights) at the
        end point, analytic where possible.
    params : mapping or sequence of float
        The end-point values (a dict, :class:`lmfit.Parameters`, or values in column order).
    residual : array_like, optional
        Residuals at the end point; a NaN or inf refuses the result.
    start : mapping or sequence of float, optional
        Start values; a parameter still exactly at its start is flagged ``"at start"``.
    converged : bool, optional
        The solver's own verdict on its tolerances (False refuses the result). Note that
        scipy's ``lm`` reports convergence for the BoxBOD trap; this flag cannot catch that,
        the Jacobian test does.
    names : sequence of str, optional
        Parameter names in column order (default the keys of ``params``, or p0, p1, ...).
    typical : mapping, optional
        A typical magnitude for parameters whose value may legitimately be near 0 (an additive
        offset: the data scale), used instead of |value| to scale their column.
    rcond : float, optional
        Relative singular-value cut-off (default sqrt(eps)).

    Returns
    -------
    TrustCheck

    Notes
    -----
    Column j of J is scaled by |p_j| (by 1 where p_j = 0), so that it is the change of the
    model when p_j changes by its own size: a dimensionless, unit-free sensitivity. The end
    point is refused as ``"not trustworthy: singular jacobian"`` when the smallest singular
    value of the scaled J is ≤ ``rcond`` × the largest (a parameter without effect, such as A
    when exp(−A t) has underflowed or b2 ≈ 88 in BoxBOD, or two parameters that only act in
    one combination, such as C1 and A when A t ≪ 1 throughout). Beyond that cut-off JᵀJ is
    singular in double precision and no covariance can be computed (BAD_INPUTS.md N2).
    """
    p = _as_named(params, names)
    keys = tuple(p)
    flags: list[str] = []
    reasons: list[str] = []
    J = np.asarray(jacobian, dtype=float)
    if J.ndim != 2 or J.shape[1] != len(keys):
        raise ValueError(f"jacobian of shape {J.shape} for {len(keys)} parameters")
    values = np.array([p[k] for k in keys])
    finite = bool(np.all(np.isfinite(J)) and np.all(np.isfinite(values)))
    if residual is not None:
        finite = finite and bool(np.all(np.isfinite(np.asarray(residual, dtype=float))))
    if not finite:
        flags.append("not trustworthy: non-finite residual")
        reasons.append("the residual, the Jacobian or a parameter is NaN or inf at the result")
        return TrustCheck(tuple(flags), tuple(reasons), float("nan"), 0, ())
    scale = np.where(values != 0.0, np.abs(values), 1.0)
    for i, k in enumerate(keys):
        if typical is not None and k in typical:
            scale[i] = abs(float(typical[k])) or 1.0
    Js = J * scale
    col = np.linalg.norm(Js, axis=0)
    s = np.linalg.svd(Js, compute_uv=False) if Js.size else np.zeros(0)
    smax = float(s[0]) if s.size else 0.0
    rank = int(np.sum(s > rcond * smax)) if smax > 0.0 else 0
    cond = float(smax / s[-1]) if s.size and s[-1] > 0.0 else float("inf")
    no_effect = tuple(k for k, c in zip(keys, col, strict=True) if not c > rcond * col.max())
    if rank < len(keys):
        flags.append("not trustworthy: singular jacobian")
        what = (f"{', '.join(no_effect)} {'has' if len(no_effect) == 1 else 'have'} no effect "
                f"on the model" if no_effect else
                "the parameters act only in combination (not separable)")
        reasons.append(f"rank {rank} of {len(keys)} at the result (condition number "
                       f"{cond:.3g}): {what}")
    if not converged:
        flags.append("not trustworthy: not converged")
        reasons.append("the solver stopped without meeting its tolerances")
    if start is not None:
        p0 = _as_named(start, keys)
        same = [k for k in keys if p[k] == p0[k]]
        if same:
            flags.append("at start")
            reasons.append(f"{', '.join(same)} ended exactly at the start value")
    return TrustCheck(tuple(flags), tuple(reasons), cond, rank, no_effect)


def covariance(J: np.ndarray, scale: float) -> np.ndarray | None:
    """scale · (JᵀJ)⁻¹ by SVD of the column-normalized J; None if singular."""
    norms = np.linalg.norm(J, axis=0)
    if not np.all(norms > 0.0):
        return None
    _, s, vt = np.linalg.svd(J / norms, full_matrices=False)
    if s[-1] <= RCOND * s[0]:
        return None
    v = vt.T / s
    cov = (v @ v.T) / np.outer(norms, norms) * scale
    return 0.5 * (cov + cov.T)
