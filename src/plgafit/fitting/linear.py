"""Linear least squares by Householder QR on column-scaled, optionally weighted, design matrices.

This is the linear path plgafit uses wherever a model is linear in its parameters, above all the
centred Arrhenius fit ln τ = ln τ_ref + (Q/R)(1/T − 1/T_ref) (paper Eqs. 1-2, PHYSICS.md §1).
It is checked against the NIST StRD linear sets (BAD_INPUTS.md N6): on Filip, a degree-10
polynomial whose normal equations lose every digit, it gives the certified parameters to
≥ 7 significant digits.

Method, and why
---------------
1. Weight the rows by 1/σ (when uncertainties are given).
2. Scale every column to unit 2-norm (equilibration). QR is invariant to column scaling in exact
   arithmetic, but the scaled matrix has the smallest condition number one can get by column
   scaling (to within √p, van der Sluis), it is the one reported, and the rank test on it does
   not depend on the units of the predictors.
3. Householder QR (:func:`numpy.linalg.qr`, LAPACK ``geqrf``), then back-substitution with
   :func:`scipy.linalg.solve_triangular`; undo the scaling.
4. Covariance ``s² (RᵀR)⁻¹ = s² R⁻¹R⁻ᵀ`` from the triangular factor alone (R⁻¹ by LAPACK
   ``trtri``, as ``potri`` does).

The normal equations (XᵀX) b = Xᵀy square the condition number, and ``numpy.linalg.lstsq``
(SVD with a relative cut-off) silently truncates a badly conditioned problem; neither is used.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack, solve_triangular

from plgafit.errors import FitError

__all__ = ["LinearFit", "lstsq", "polynomial_design"]

log = logging.getLogger(__name__)

_EPS = float(np.finfo(float).eps)

#: A fit is "exact" when the residual 2-norm is at most this many units of rounding of the data
#: (times eps·‖y_w‖). Householder QR is backward stable: the computed residual of a consistent
#: system is of order c·n·eps·‖y‖ with a small c, and data made in floating point from an exact
#: law carry a few eps of relative error each. 1000·n leaves ample room for both, yet flags only
#: data whose scatter is below ~1e-13·n relative, which no measurement has.
_EXACT_ULPS = 1000.0

#: Rows of the design reduced at a time. A design with more rows is factorised block by block
#: (:func:`_tsqr`), so a fit of 10^7 points needs the memory of one block (2^16 rows x p), not
#: three copies of the design; with fewer rows, one QR, whose residual is the more accurate.
_CHUNK_ROWS = 1 << 16


@dataclass(frozen=True)
class LinearFit:
    """Result of :func:`lstsq`.

    Attributes
    ----------
    coef : ndarray, shape (p,)
        Fitted coefficients, in the units of the unscaled design.
    covariance : ndarray, shape (p, p), or None
        Covariance of ``coef``. Unweighted: ``s² (XᵀX)⁻¹`` with s² = RSS/dof (None when dof = 0,
        all zeros for an exact fit). Weighted: ``(XᵀWX)⁻¹`` with W = diag(1/σ²), *not* scaled by
        the reduced chi-square (``absolute_sigma`` semantics), so it is defined even at dof = 0.
    stderr : ndarray, shape (p,), or None
        Square roots of the diagonal of ``covariance``.
    residuals : ndarray, shape (n,)
        y − X·coef, in the units of y (not divided by σ).
    rss : float
        Σ (residual/σ)²: the residual sum of squares, or the chi-square when weighted.
    dof : int
        Degrees of freedom n − p.
    residual_sd : float
        √(rss/dof) (the reduced chi-square's square root when weighted); NaN when dof = 0, and
        exactly 0.0 for an exact fit.
    condition_number : float
        2-norm condition number of the weighted, column-scaled design matrix.
    rank : int
        Numerical rank of that matrix (always p: a rank-deficient design raises).
    exact_fit : bool
        True when dof > 0 and the residuals are zero to rounding (BAD_INPUTS.md N8).
    names : tuple of str
        Names of the coefficients (the design columns).
    weighted : bool
        True when per-point uncertainties were given.
    unscaled_covariance : ndarray, shape (p, p)
        ``(XᵀWX)⁻¹`` (W = I unweighted): the covariance up to the factor s². It depends on the
        design only, so correlations can be read from it even for an exact fit or at dof = 0.
    """

    coef: np.ndarray
    covariance: np.ndarray | None
    stderr: np.ndarray | None
    residuals: np.ndarray
    rss: float
    dof: int
    residual_sd: float
    condition_number: float
    rank: int
    exact_fit: bool
    names: tuple[str, ...]
    weighted: bool
    unscaled_covariance: np.ndarray

    def __post_init__(self) -> None:
        for name in ("coef", "covariance", "stderr", "residuals", "unscaled_covariance"):
            value = getattr(self, name)
            if value is not None:
                # An array lstsq has already frozen is kept as it is (a copy of the residuals
                # would double a large fit's memory); anything else is copied.
                frozen = (isinstance(value, np.ndarray) and value.dtype == float
                          and not value.flags.writeable and value.base is None)
                arr = value if frozen else np.array(value, dtype=float)
                arr.setflags(write=False)
                object.__setattr__(self, name, arr)


def polynomial_design(x, degree: int, intercept: bool = True) -> np.ndarray:
    """Design matrix of a polynomial in ``x``.

    Parameters
    ----------
    x : array_like, shape (n,)
        Predictor values.
    degree : int
        Highest power, ≥ 1 (≥ 0 with an intercept).
    intercept : bool
        Include the column x⁰ = 1.

    Returns
    -------
    ndarray, shape (n, degree + intercept)
        Columns x⁰ (if ``intercept``), x¹, …, x^degree, in increasing powers (the NIST order
        B0, B1, …). Powers are formed by repeated multiplication, which for integer-valued x
        (Wampler) stays exact.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise FitError(f"polynomial_design: x must be one-dimensional, got shape {x.shape}")
    degree = int(degree)
    first = 0 if intercept else 1
    if degree < first:
        raise FitError(f"polynomial_design: degree {degree} gives no columns")
    cols = []
    power = np.ones_like(x)
    for k in range(degree + 1):
        if k >= first:
            cols.append(power.copy())
        power = power * x
    return np.column_stack(cols)


def _as_data(X, y, sigma, names) -> tuple[np.ndarray, np.ndarray, np.ndarray | None,
                                           tuple[str, ...]]:
    X = np.asarray(X, dtype=float)
    if X.ndim == 1:
        X = X[:, None]
    y = np.asarray(y, dtype=float)
    if X.ndim != 2 or y.ndim != 1 or X.shape[0] != y.shape[0]:
        raise FitError(f"lstsq: need X of shape (n, p) and y of shape (n,); got {X.shape} "
                       f"and {y.shape}")
    n, p = X.shape
    if names is None:
        names = tuple(f"c{j}" for j in range(p))
    names = tuple(str(s) for s in names)
    if len(names) != p:
        raise FitError(f"lstsq: {len(names)} names for {p} columns")
    if p == 0:
        raise FitError("lstsq: the design has no columns")
    if n < p:
        raise FitError(f"lstsq: need >= {p} points for a {p}-parameter fit; got {n}")
    bad = np.flatnonzero(~np.isfinite(y))
    if bad.size:
        raise FitError(f"lstsq: y is not finite at rows {_rows(bad)}")
    for j in range(p):
        bad = np.flatnonzero(~np.isfinite(X[:, j]))
        if bad.size:
            raise FitError(f"lstsq: column '{names[j]}' (#{j + 1}) is not finite at rows "
                           f"{_rows(bad)}")
    if sigma is not None:
        sigma = np.broadcast_to(np.asarray(sigma, dtype=float), y.shape)
        bad = np.flatnonzero(~(np.isfinite(sigma) & (sigma > 0)))
        if bad.size:
            # BAD_INPUTS.md V11: a zero sigma must never become an infinite weight.
            raise FitError(
                f"lstsq: uncertainties must be finite and > 0; found {sigma[bad[:5]].tolist()} "
                f"at rows {_rows(bad)}")
    return X, y, sigma, names


def _rows(idx: np.ndarray, limit: int = 10) -> str:
    """1-based row numbers, abbreviated."""
    shown = ", ".join(str(int(i) + 1) for i in idx[:limit])
    return shown + (f", ... ({idx.size} in all)" if idx.size > limit else "")


def lstsq(X, y, sigma=None, *, names: Sequence[str] | None = None) -> LinearFit:
    """Weighted linear least squares by Householder QR of the column-scaled design.

    Parameters
    ----------
    X : array_like, shape (n, p)
        Design matrix (one column per coefficient; a 1-D array is one column).
    y : array_like, shape (n,)
        Observations.
    sigma : array_like or float, optional
        Absolute standard uncertainty of each observation (same units as y). Rows are weighted
        by 1/σ and the covariance is *not* rescaled by the reduced chi-square: it is the
        covariance implied by the stated σ (``absolute_sigma=True`` in
        :func:`scipy.optimize.curve_fit` terms). Without ``sigma`` the covariance is
        ``s² (XᵀX)⁻¹`` with s² = RSS/(n − p).
    names : sequence of str, optional
        Column names, used in messages and :attr:`LinearFit.names`.

    Returns
    -------
    LinearFit

    Raises
    ------
    FitError
        Fewer rows than columns; non-finite data; σ that is not finite and > 0
        (BAD_INPUTS.md V11); a rank-deficient design, e.g. a constant or all-zero predictor or
        all x identical in a polynomial ("model not identifiable", BAD_INPUTS.md V9), naming the
        first dependent column.

    Notes
    -----
    With Xw = W^½X = Q_s R D (D = diag of the column norms, Q_s R the reduced QR of the scaled
    matrix), the coefficients are b = D⁻¹ R⁻¹ Q_sᵀ y_w and (XᵀWX)⁻¹ = D⁻¹ R⁻¹ R⁻ᵀ D⁻¹. The
    residual is computed as y_w − Q_s Q_sᵀ y_w, which is accurate to ~eps·‖y_w‖ even when
    X·b involves heavy cancellation (Filip). An exact fit (residual norm at rounding level,
    see ``_EXACT_ULPS``) reports residual_sd = 0 and, unweighted, a zero covariance: stderr 0
    is then exact, not a 0/0.

    Constant y is *not* an error here: the coefficients of a linear model are identifiable (a
    slope is then exactly 0, an exact fit). Fitters for which a constant response means "no
    information" (BAD_INPUTS.md V9) check it themselves.

    References
    ----------
    Golub & Van Loan, *Matrix Computations*, §5.3 (QR least squares) and §5.3.8 (scaling);
    NIST StRD linear regression sets; PHYSICS.md §1 "Arrhenius numerics".
    """
    X, y, sigma, names = _as_data(X, y, sigma, names)
    n, p = X.shape
    weighted = sigma is not None
    scale = _column_norms(X, sigma)
    zero = np.flatnonzero(scale == 0.0)
    if zero.size:
        j = int(zero[0])
        raise FitError(f"model not identifiable: column '{names[j]}' (#{j + 1}) is all zero")
    if not np.all(np.isfinite(scale)):
        j = int(np.flatnonzero(~np.isfinite(scale))[0])
        raise FitError(f"lstsq: column '{names[j]}' (#{j + 1}) overflows (norm is inf)")
    if n <= _CHUNK_ROWS:
        R, qty, rw, yw_norm = _qr_solve(X, y, sigma, scale)
    else:
        R, qty = _tsqr(X, y, sigma, scale)
    sv = np.linalg.svd(R, compute_uv=False)
    tol = max(n, p) * _EPS * sv[0]  # numpy.linalg.matrix_rank's default tolerance
    rank = int(np.count_nonzero(sv > tol))
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    if rank < p:
        raise FitError(_not_identifiable(R, names, rank, cond, tol))
    coef_scaled = solve_triangular(R, qty, lower=False)
    coef = coef_scaled / scale
    if n > _CHUNK_ROWS:
        rw, yw_norm = _weighted_residuals(X, y, sigma, coef)
    rss = float(rw @ rw)
    dof = n - p
    # With dof = 0 the residuals vanish whatever the data: that says nothing, so it is not an
    # "exact fit" (and, unweighted, there is then no stderr at all).
    exact = dof > 0 and bool(math.sqrt(rss) <= _EXACT_ULPS * n * _EPS * yw_norm)
    if exact:
        rw[:] = 0.0
        rss = 0.0
    residuals = rw if sigma is None else np.multiply(rw, sigma, out=rw)
    residuals.setflags(write=False)

    # R⁻¹ by LAPACK trtri (as dpotri does for (RᵀR)⁻¹): same accuracy as solving R X = I, but
    # without a multi-right-hand-side BLAS call whose threads cost ~1 ms on a busy machine.
    Rinv, info = lapack.dtrtri(R, lower=0)
    if info != 0:  # pragma: no cover - excluded by the rank test above
        raise FitError(f"model not identifiable: R is singular at column #{info}")
    # A·Aᵀ formed this way is exactly symmetric with a non-negative diagonal, so the covariance
    # can never show the tiny negative variances of BAD_INPUTS.md N9.
    unscaled = (Rinv @ Rinv.T) / np.outer(scale, scale)

    if exact:
        residual_sd = 0.0
    elif dof > 0:
        residual_sd = math.sqrt(rss / dof)
    else:
        residual_sd = math.nan

    if weighted:
        covariance = unscaled
    elif exact:
        covariance = np.zeros((p, p))
    elif dof > 0:
        covariance = unscaled * (rss / dof)
    else:
        covariance = None
    stderr = None if covariance is None else np.sqrt(np.diag(covariance))

    log.debug("lstsq: n=%d p=%d weighted=%s cond=%.3g rss=%.6g exact=%s", n, p, weighted, cond,
              rss, exact)
    return LinearFit(
        coef=coef, covariance=covariance, stderr=stderr, residuals=residuals,
        rss=rss, dof=dof,
        residual_sd=residual_sd, condition_number=cond, rank=rank, exact_fit=exact,
        names=names, weighted=weighted, unscaled_covariance=unscaled,
    )


def _chunks(n: int):
    """Row slices of at most :data:`_CHUNK_ROWS` rows covering ``range(n)``."""
    return (slice(i, min(n, i + _CHUNK_ROWS)) for i in range(0, n, _CHUNK_ROWS))


def _weighted(a: np.ndarray, sigma, rows: slice) -> np.ndarray:
    """Rows ``rows`` of W^½a (a new array), for the design (2-D) or the observations (1-D)."""
    if sigma is None:
        return np.array(a[rows], dtype=float)
    w = 1.0 / sigma[rows]
    return a[rows] * (w[:, None] if a.ndim == 2 else w)


def _column_norms(X, sigma) -> np.ndarray:
    """2-norms of the columns of W^½X, a block of rows at a time (no copy of the design)."""
    squares = np.zeros(X.shape[1])
    for rows in _chunks(X.shape[0]):
        Xw = _weighted(X, sigma, rows)
        squares += np.einsum("ij,ij->j", Xw, Xw)  # a strided sum over axis 0 is 4x slower
    return np.sqrt(squares)


def _qr_solve(X, y, sigma, scale) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """R and Q_sᵀy_w of the scaled design in one QR, with the residual y_w − Q_s Q_sᵀ y_w.

    The residual from Q rather than from y_w − X_w b is accurate to ~eps·‖y_w‖ even when X·b
    cancels heavily (Filip).
    """
    Xw, yw = _weighted(X, sigma, slice(None)), _weighted(y, sigma, slice(None))
    Xw /= scale
    Q, R = np.linalg.qr(Xw, mode="reduced")
    del Xw
    qty = Q.T @ yw
    rw = Q @ qty
    np.subtract(yw, rw, out=rw)
    return R, qty, rw, float(np.linalg.norm(yw))


def _tsqr(X, y, sigma, scale) -> tuple[np.ndarray, np.ndarray]:
    """R and Q_sᵀy_w of the scaled design, by QR of one block of rows at a time.

    Each block is stacked under the triangular factor so far and reduced by Householder QR
    (a "tall-skinny QR"): the same R, up to the signs of its rows, as one QR of all rows, in
    memory of one block instead of three copies of the design (BAD_INPUTS.md F10).
    """
    p = X.shape[1]
    R = np.zeros((0, p))
    qty = np.zeros(0)
    for rows in _chunks(X.shape[0]):
        Xw = _weighted(X, sigma, rows)
        Xw /= scale
        Q, R = np.linalg.qr(np.vstack([R, Xw]), mode="reduced")
        qty = Q.T @ np.concatenate([qty, _weighted(y, sigma, rows)])
    return R, qty


def _weighted_residuals(X, y, sigma, coef) -> tuple[np.ndarray, float]:
    """y_w − X_w b and ‖y_w‖, a block of rows at a time."""
    rw = np.empty(X.shape[0])
    norms = []
    for rows in _chunks(X.shape[0]):
        yw = _weighted(y, sigma, rows)
        norms.append(float(np.linalg.norm(yw)))
        rw[rows] = yw - _weighted(X, sigma, rows) @ coef
    return rw, float(np.linalg.norm(norms))


def _not_identifiable(R: np.ndarray, names: tuple[str, ...], rank: int, cond: float,
                      tol: float) -> str:
    """Message naming the first column that depends on the ones before it."""
    diag = np.abs(np.diag(R))
    # Without pivoting, |R_jj| is the distance of scaled column j from the span of columns < j:
    # the first tiny one is the first dependent column. Otherwise name the column that weighs
    # most in the null vector.
    small = np.flatnonzero(diag <= tol)
    if small.size:
        j = int(small[0])
    else:
        _, _, vt = np.linalg.svd(R)
        j = int(np.argmax(np.abs(vt[-1])))
    return (f"model not identifiable: column '{names[j]}' (#{j + 1}) is a linear combination "
            f"of the other columns (rank {rank} of {len(names)}, scaled condition number "
            f"{cond:.3g}); e.g. all x identical, or a constant predictor beside an intercept")
