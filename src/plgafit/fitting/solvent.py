"""Residual-solvent escape (paper Eq. 14, PHYSICS.md §2) as a fit; the equation: models/solvent.

The weight lost during the hold is fitted with

.. math:: w_\\mathrm{loss}(t) = C_1 \\left(1 - e^{-A t}\\right),

t measured from the start of the hold, by :func:`fit_solvent_escape` (plain arrays);
:func:`plgafit.fitting.tga.fit_tga` finds the hold of a loaded
:class:`~plgafit.types.TGAIsothermal` and calls it. The model is NIST StRD
Misra1a / BoxBOD, whose certified answers the tests reproduce.

Solver
------
lmfit's :class:`lmfit.Minimizer` with ``method='least_squares'``: scipy's trust-region
reflective solver (``trf``) with ``x_scale='jac'`` and the analytic Jacobian. lmfit forwards a
callable ``jac=`` (or ``Dfun=``) keyword to :func:`scipy.optimize.least_squares` through its
``Minimizer._jacobian`` wrapper, which writes the solver's trial values into the Parameters and
calls ``jac(params, *fcn_args)``; it must return the (n_points, n_varying) Jacobian of the
residual. For ``least_squares`` lmfit passes the parameter bounds to scipy unchanged (no
``min``/``max`` transformation), so the analytic Jacobian needs no chain-rule factor. lmfit's
own covariance is ``inv(JᵀJ)·redchi`` from scipy's final Jacobian; plgafit recomputes it from the
analytic Jacobian at the solution by a column-scaled SVD (same value, better rounding, and a
rank test) and that is the covariance in the :class:`FitResult`.

Trust
-----
A solver's "success" is not trusted: :func:`plgafit.fitting.trust.trust_check` judges the end
point from its Jacobian alone; a result it refuses has ``success=False`` and a
``"not trustworthy: ..."`` flag, and the fitter emits a
:class:`~plgafit.errors.ConvergenceWarning`.
"""

from __future__ import annotations

import logging
import math
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from plgafit.errors import ConvergenceWarning, FitError
from plgafit.fitting._result import FitResult, curve, json_safe
from plgafit.fitting.trust import TrustCheck, covariance, trust_check
from plgafit.models.solvent import solvent_loss, solvent_loss_jacobian

__all__ = ["PARAMETERS", "fit_solvent_escape", "guess_start"]

logger = logging.getLogger(__name__)

#: Fitted parameters of Eq. 14, in the order of the covariance.
PARAMETERS = ("C1", "A")
_UNITS = {"C1": "1", "A": "1/s", "offset": "1", "time_constant": "s"}

_EPS = float(np.finfo(float).eps)
#: Solver tolerances: near machine precision, so that the minimum (and the certified NIST
#: values) are reached to the last digits the data allow; trf accepts tolerances ≥ eps.
_TOL = 1e-15
#: An exact fit: residual RMS below this fraction of the data's RMS (rounding level).
_EXACT = 1e3 * _EPS
#: Largest start value of A accepted: lmfit's bound set-up squares the value (overflow
#: above ~1e154), and any A·t beyond 745 is an underflowed exp(−A t) anyway.
_A_START_MAX = 1e150
#: Evaluation budget per parameter (+1): a sound fit of Eq. 14 needs 10-30 evaluations
#: (NIST BoxBOD from start 1: 27); a fit that drifts (A → 0 with C1 → ∞) stops after 600.
_NFEV_PER_PARAMETER = 200


def _check_sigma(sigma, n: int, name: str) -> np.ndarray | None:
    if sigma is None:
        return None
    s = np.asarray(sigma, dtype=float)
    if s.ndim == 0:
        s = np.full(n, float(s))
    if s.shape != (n,):
        raise FitError(f"{name}: sigma has shape {s.shape}, expected a scalar or ({n},)")
    bad = ~(np.isfinite(s) & (s > 0.0))
    if bad.any():
        i = int(np.argmax(bad))
        raise FitError(f"{name}: sigma must be finite and > 0 (a zero sigma would be an "
                       f"infinite weight); found {float(s[i])!r} at index {i} "
                       f"({int(bad.sum())} invalid value(s))")
    return s


def guess_start(t, loss) -> dict[str, float]:
    """Automatic start values for Eq. 14 from the data alone.

    Parameters
    ----------
    t : array_like
        Time since the start of the hold, s (≥ 0).
    loss : array_like
        Loss fraction.

    Returns
    -------
    dict
        ``{"C1": ..., "A": ...}``, both finite, A > 0.

    Notes
    -----
    Two estimates, of which the one with the smaller sum of squares is returned:

    1. *Plateau and 63 %*: C1 is the median of the last 10 % of the points (the late plateau;
       the median is robust to noise and spikes), and 1/A the time at which a running median
       of the loss first reaches (1 − 1/e) C1.
    2. *Integral linearization*: Eq. 14 solves dw/dt = A (C1 − w) with w(0) = 0, so
       w(t) = (A C1) t − A ∫₀ᵗ w ds exactly. With the integral by the trapezoidal rule (from
       the point (0, 0)), this is linear least squares in (A C1, A); the integral averages
       the noise. It needs no plateau, which the first hour at 50 °C does not reach.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(loss, dtype=float)
    order = np.argsort(t, kind="stable")
    t, y = t[order], y[order]
    n = t.size
    span = float(t[-1]) if n and t[-1] > 0 else 1.0
    candidates = []
    # 1. plateau and 63 % time
    k = max(1, n // 10)
    c1 = float(np.median(y[-k:]))
    if c1 != 0.0 and np.isfinite(c1):
        m = max(1, n // 50) | 1  # odd running-median width, about 2 % of the points
        pad = np.pad(y, m // 2, mode="edge")
        smooth = np.median(np.lib.stride_tricks.sliding_window_view(pad, m), axis=1)
        hit = np.flatnonzero(smooth / c1 >= 1.0 - math.exp(-1.0))
        t63 = float(t[hit[0]]) if hit.size and t[hit[0]] > 0 else span / 2.0
        candidates.append((c1, 1.0 / t63))
    # 2. integral linearization
    tt = np.r_[0.0, t] if t[0] > 0 else t
    yy = np.r_[0.0, y] if t[0] > 0 else y
    integral = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(tt) * (yy[1:] + yy[:-1]))])
    if t[0] > 0:
        integral = integral[1:]
    X = np.column_stack([t, -integral])
    with np.errstate(all="ignore"):
        coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    k_c1, a = float(coef[0]), float(coef[1])
    if np.isfinite(a) and np.isfinite(k_c1) and a > 0.0 and k_c1 != 0.0:
        candidates.append((k_c1 / a, a))
    if not candidates:
        candidates.append((float(np.max(np.abs(y))) or 1.0, 1.0 / span))

    def rss(c):
        return float(np.sum((solvent_loss(t, *c) - y) ** 2))

    best = min(candidates, key=rss)
    return {"C1": best[0], "A": best[1]}


def _start_dict(start, names: tuple[str, ...]) -> dict[str, float]:
    if isinstance(start, Mapping):
        missing = [k for k in PARAMETERS if k not in start]
        if missing:
            raise FitError(f"start values lack {', '.join(missing)}; expected keys C1 and A")
        out = {k: float(start.get(k, 0.0)) for k in names}
    else:
        vals = list(np.ravel(start))
        if len(vals) not in (2, len(names)):
            raise FitError(f"start has {len(vals)} values; expected ({', '.join(names)})")
        out = dict(zip(names, [*map(float, vals), 0.0][: len(names)], strict=True))
    if not all(math.isfinite(v) for v in out.values()):
        raise FitError(f"start values must be finite; got {out}")
    if not 0.0 <= out["A"] <= _A_START_MAX:
        raise FitError(f"start value of A must be a rate between 0 and {_A_START_MAX:g} 1/s; "
                       f"got {out['A']!r}")
    return out


def _checked_series(t, loss, sigma, label: str):
    """Validate the hold's times, losses and sigma and return them as float arrays.

    Raises
    ------
    FitError
        Arrays of unequal length or not 1-D, non-finite values, negative times, or an invalid
        sigma (BAD_INPUTS.md V11).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(loss, dtype=float)
    if t.ndim != 1 or y.shape != t.shape:
        raise FitError(f"{label}: t and loss must be 1-D arrays of equal length; got shapes "
                       f"{t.shape} and {y.shape}")
    for arr, what in ((t, "time"), (y, "loss")):
        bad = ~np.isfinite(arr)
        if bad.any():
            raise FitError(f"{label}: {int(bad.sum())} non-finite {what} value(s), first at "
                           f"index {int(np.argmax(bad))}; drop those rows before fitting")
    if np.any(t < 0):
        i = int(np.argmax(t < 0))
        raise FitError(f"{label}: negative time {float(t[i])!r} at index {i}; expected time "
                       f"since the start of the hold (≥ 0)")
    return t, y, _check_sigma(sigma, t.size, label)


def _window_mask(t: np.ndarray, window, label: str) -> tuple[float | None, np.ndarray]:
    """The checked window (s, or None) and the mask of the points ``t ≤ window`` it keeps."""
    if window is not None:
        window = float(window)
        if not (math.isfinite(window) and window > 0):
            raise FitError(f"{label}: window must be a positive number of seconds or None; "
                           f"got {window!r}")
        keep = t <= window
    else:
        keep = np.ones(t.size, dtype=bool)
    return window, keep


def _check_identifiable(tw: np.ndarray, yw: np.ndarray, npar: int, window, label: str) -> None:
    """Refuse windowed data that cannot determine the parameters of Eq. 14.

    Raises
    ------
    FitError
        Fewer than ``npar + 1`` points (dof ≥ 1, BAD_INPUTS.md F1), a constant loss or
        identical times ("model not identifiable", V9).
    """
    n = tw.size
    if n < npar + 1:
        where = f" within the window t ≤ {window:g} s" if window is not None else ""
        raise FitError(f"{label}: need ≥ {npar + 1} points for a {npar}-parameter fit "
                       f"(dof ≥ 1); got {n}{where}")
    if np.ptp(yw) <= 4 * _EPS * float(np.max(np.abs(yw))):
        raise FitError(f"{label}: model not identifiable: the loss is constant "
                       f"({float(yw[0]):.6g} at all {n} points), so C1 and A have no effect")
    if np.ptp(tw) == 0.0:
        raise FitError(f"{label}: model not identifiable: all {n} times are identical "
                       f"({float(tw[0]):.6g} s)")


def _start_values(start, names: tuple[str, ...], tw: np.ndarray, yw: np.ndarray,
                  offset: bool) -> tuple[dict[str, float], str]:
    """The start values (the user's, or :func:`guess_start`'s) and how they were chosen."""
    start_method = "user" if start is not None else "automatic"
    if start is not None:
        p0 = _start_dict(start, names)
    else:
        p0 = guess_start(tw, yw)
        if offset:
            p0["offset"] = 0.0
    return p0, start_method


def _objective(w: np.ndarray | None, offset: bool):
    """The weighted residual of Eq. 14 and its analytic Jacobian, as lmfit callables."""

    def residual(pars, tt, yy):
        r = solvent_loss(tt, pars["C1"].value, pars["A"].value) - yy
        if offset:
            r = r + pars["offset"].value
        return r if w is None else r * w

    def jacobian(pars, tt, yy):
        J = solvent_loss_jacobian(tt, pars["C1"].value, pars["A"].value)
        if offset:
            J = np.column_stack([J, np.ones(tt.size)])
        return J if w is None else J * w[:, None]

    return residual, jacobian


def _minimize(residual, jacobian, p0: dict[str, float], tw: np.ndarray, yw: np.ndarray,
              offset: bool, npar: int):
    """Run lmfit ``least_squares`` (scipy ``trf``, ``x_scale='jac'``) with A ≥ 0.

    Returns
    -------
    out : lmfit.minimizer.MinimizerResult
    solver : dict
        The solver settings, for ``details``.
    """
    import lmfit

    params = lmfit.Parameters()
    params.add("C1", value=p0["C1"])
    params.add("A", value=p0["A"], min=0.0)
    if offset:
        params.add("offset", value=p0["offset"])
    solver = {"method": "least_squares", "algorithm": "trf", "x_scale": "jac",
              "jacobian": "analytic", "ftol": _TOL, "xtol": _TOL, "gtol": _TOL}
    mini = lmfit.Minimizer(residual, params, fcn_args=(tw, yw), nan_policy="propagate")
    max_nfev = _NFEV_PER_PARAMETER * (npar + 1)
    solver["max_nfev"] = max_nfev
    with np.errstate(all="ignore"):
        out = mini.minimize(method="least_squares", jac=jacobian, x_scale="jac",
                            ftol=_TOL, xtol=_TOL, gtol=_TOL, max_nfev=max_nfev)
    return out, solver


def _covariance_and_stderr(J: np.ndarray, scale: float, check: TrustCheck, vals: dict[str, float],
                           names: tuple[str, ...], flags: list[str], reasons: list[str]):
    """The covariance and stderr of the fitted parameters, None where undefined.

    The covariance is scale · (JᵀJ)⁻¹ of a trustworthy result; flags ``"covariance
    undefined"`` and ``"at bound"`` (A = 0) are appended to ``flags`` with their reasons.
    """
    cov = covariance(J, scale) if check.trustworthy else None
    if cov is not None and not np.all(np.isfinite(cov)):
        cov = None
    if cov is None:
        flags.append("covariance undefined")
        reasons.append("no covariance: the Jacobian is singular or the result is refused")
        stderr: dict[str, float | None] = {k: None for k in names}
    else:
        stderr = {k: float(math.sqrt(cov[i, i])) for i, k in enumerate(names)}
    if vals["A"] == 0.0:
        flags.append("at bound")
        reasons.append("A ended at its bound 0: the data show no escape")
        stderr["A"] = None
    return cov, stderr


def _quality_flags(*, rss: float, yw: np.ndarray, w: np.ndarray | None, cov, stderr,
                   vals: dict[str, float], t: np.ndarray, window, flags: list[str],
                   reasons: list[str]) -> None:
    """Append the flags ``"exact fit"``, ``"parameter not significant"`` and ``"window edge"``.

    Each flag that applies goes to ``flags``, its reason in words to ``reasons``.
    """
    yscale = float(np.sqrt(np.mean((yw if w is None else yw * w) ** 2)))
    exact = math.isfinite(rss) and math.sqrt(rss / yw.size) <= _EXACT * yscale
    if exact:
        flags.append("exact fit")
        reasons.append("residuals are zero to rounding")
    elif cov is not None:
        weak = [k for k in PARAMETERS if stderr[k] is not None and stderr[k] > abs(vals[k])]
        if weak:
            flags.append("parameter not significant")
            reasons.append(f"stderr > |value| for {', '.join(weak)}")
    t_end = float(np.max(t))
    if window is not None and t_end < window:
        flags.append("window edge")
        reasons.append(f"the data end at {t_end:g} s, before the {window:g} s window")


def _statistics(out, *, n: int, npar: int, rss: float, redchi: float, status: int,
                check: TrustCheck) -> dict[str, Any]:
    """The goodness-of-fit and solver statistics of the result."""
    return {
        "ndata": n,
        "nvarys": npar,
        "nfree": n - npar,
        "chisqr": rss,
        "redchi": redchi,
        "residual_sd": math.sqrt(redchi) if math.isfinite(redchi) else float("nan"),
        "nfev": int(getattr(out, "nfev", 0)),
        "njev": int(getattr(out, "njev", 0) or 0),
        "status": status,
        "optimality": float(getattr(out, "optimality", float("nan"))),
        "condition_number": check.condition_number,
        "rank": check.rank,
    }


def _details(*, name, window, tw: np.ndarray, yw: np.ndarray, n_all: int,
             w: np.ndarray | None, absolute_sigma: bool, p0: dict[str, float],
             start_method: str, solver: dict[str, Any], reasons: list[str], check: TrustCheck,
             vals: dict[str, float]) -> dict[str, Any]:
    """The ``details`` of the result: the window, weighting, start, solver and fitted curve."""
    import lmfit
    import scipy

    n = tw.size
    return {
        "name": name,
        "window_s": window,
        "t_range_s": [float(tw.min()), float(tw.max())],
        "rows_total": n_all,
        "rows_used": n,
        "rows_outside_window": int(n_all - n),
        "weights": "none" if w is None else ("absolute sigma" if absolute_sigma
                                             else "relative sigma"),
        "covariance_scaling": "none (absolute sigma)" if absolute_sigma and w is not None
        else "RSS/dof",
        "start": p0,
        "start_method": start_method,
        "solver": solver,
        "reasons": reasons,
        "no_effect": list(check.no_effect),
        "versions": {"lmfit": lmfit.__version__, "scipy": scipy.__version__,
                     "numpy": np.__version__},
        "curve": curve(tw, yw, solvent_loss(tw, vals["C1"], vals["A"]) + vals.get("offset", 0.0)),
    }


def fit_solvent_escape(
    t,
    loss,
    *,
    window: float | None = 3600.0,
    start: Mapping[str, float] | Sequence[float] | None = None,
    sigma=None,
    name: str | None = None,
    absolute_sigma: bool = False,
    offset: bool = False,
) -> FitResult:
    """Fit Eq. 14, w_loss(t) = C1 (1 − exp(−A t)), to the loss during an isothermal hold.

    Parameters
    ----------
    t : array_like
        Time since the start of the hold, s (finite, ≥ 0).
    loss : array_like
        Mass-loss fraction (0..1) relative to the mass at the start of the hold.
    window : float or None, optional
        Fit only ``t ≤ window`` seconds (default 3600 s: the first hour, as the paper did,
        PHYSICS.md §2); None fits every point.
    start : mapping or (C1, A), optional
        Start values; default :func:`guess_start`.
    sigma : float or array_like, optional
        Standard uncertainty of each loss value (finite, > 0); the residuals are divided by it.
    name : str, optional
        What the data are (file, temperature), for messages and ``details``.
    absolute_sigma : bool, optional
        If True, ``sigma`` is absolute and the covariance is not scaled by RSS/dof.
    offset : bool, optional
        Also fit an additive ``offset`` (unit "1"): w_loss = offset + C1 (1 − e^{−At}). It
        absorbs an error in the reference mass (the noise of the first reading of the hold);
        it is a nuisance parameter, not tested for significance. Default False (Eq. 14 as
        printed, and NIST Misra1a/BoxBOD).

    Returns
    -------
    FitResult
        ``model="solvent_escape"``; fitted ``C1`` (unit "1") and ``A`` (1/s), derived
        ``time_constant`` = 1/A (s) with its uncertainty from the covariance. ``lmfit_result``
        is the :class:`lmfit.minimizer.MinimizerResult`.

    Raises
    ------
    FitError
        Fewer than p + 1 points in the window (3 for the 2-parameter fit: dof ≥ 1,
        BAD_INPUTS.md F1);
        a constant signal or identical times ("model not identifiable", V9); a sigma that is
        negative, zero or NaN (V11); non-finite or negative times, non-finite losses; arrays of
        unequal length.

    Warns
    -----
    ConvergenceWarning
        When the result is refused (``success=False``).

    Notes
    -----
    Solved by lmfit ``least_squares`` → scipy ``trf`` with ``x_scale='jac'``, the analytic
    Jacobian (:func:`~plgafit.models.solvent.solvent_loss_jacobian`) and tolerances 1e-15,
    with A ≥ 0 (a rate). The
    covariance is (JᵀJ)⁻¹ · RSS/dof from the analytic, weighted Jacobian at the solution (not
    scaled when ``absolute_sigma``), computed by SVD; it is None, with flag
    ``"covariance undefined"``, when J is singular. Flags: the verdict of :func:`trust_check`
    (singular Jacobian, not converged, non-finite residual, at start), ``"at bound"`` (A = 0),
    ``"exact fit"`` (residuals at rounding level: stderr ≈ 0 is exact), ``"parameter not
    significant"`` (stderr > |value|), ``"window edge"`` (the data end before the window
    does, so the window was shorter than asked). Same input, same output bit for bit.

    References
    ----------
    Paper Eq. 14; PHYSICS.md §2; NIST StRD Misra1a and BoxBOD (same model).
    """
    label = name or "solvent escape data"
    t, y, s_all = _checked_series(t, loss, sigma, label)
    n_all = t.size
    window, keep = _window_mask(t, window, label)
    tw, yw = t[keep], y[keep]
    sw = None if s_all is None else s_all[keep]
    n = tw.size
    names = (*PARAMETERS, "offset") if offset else PARAMETERS
    npar = len(names)
    _check_identifiable(tw, yw, npar, window, label)

    p0, start_method = _start_values(start, names, tw, yw, offset)
    w = None if sw is None else 1.0 / sw
    residual, jacobian = _objective(w, offset)
    out, solver = _minimize(residual, jacobian, p0, tw, yw, offset, npar)
    vals = {k: float(out.params[k].value) for k in names}
    r = residual(out.params, tw, yw)
    J = jacobian(out.params, tw, yw)
    status = int(getattr(out, "status", -1))
    converged = status > 0
    typical = {"offset": float(np.max(np.abs(yw)))} if offset else None
    check = trust_check(J, vals, residual=r, start=p0, converged=converged, names=names,
                        typical=typical)
    flags = list(check.flags)
    reasons = list(check.reasons)

    rss = float(np.sum(r**2)) if np.all(np.isfinite(r)) else float("nan")
    dof = n - npar
    redchi = rss / dof
    scale = 1.0 if (absolute_sigma and w is not None) else redchi
    cov, stderr = _covariance_and_stderr(J, scale, check, vals, names, flags, reasons)
    _quality_flags(rss=rss, yw=yw, w=w, cov=cov, stderr=stderr, vals=vals, t=t, window=window,
                   flags=flags, reasons=reasons)

    values = dict(vals)
    A = vals["A"]
    values["time_constant"] = 1.0 / A if A > 0.0 else float("inf")
    tc_err = None
    if stderr["A"] is not None and A > 0.0:
        tc_err = stderr["A"] / A**2
    stderr["time_constant"] = tc_err
    success = not any(f.startswith("not trustworthy") for f in flags)
    message = str(getattr(out, "message", ""))
    if not success:
        message = "not trustworthy: " + "; ".join(
            x for f, x in zip(flags, reasons, strict=True) if f.startswith("not trustworthy")
        ) + f" (solver: {message})"
        warnings.warn(f"{label}: {message}", ConvergenceWarning, stacklevel=2)
    else:
        logger.info("%s: C1 = %.6g, A = %.6g 1/s (%d points, %s)", label, vals["C1"], A, n,
                    message)
    statistics = _statistics(out, n=n, npar=npar, rss=rss, redchi=redchi, status=status,
                             check=check)
    details = _details(name=name, window=window, tw=tw, yw=yw, n_all=n_all, w=w,
                       absolute_sigma=absolute_sigma, p0=p0, start_method=start_method,
                       solver=solver, reasons=reasons, check=check, vals=vals)
    return FitResult(
        model="solvent_escape",
        values=values,
        stderr=stderr,
        units={k: _UNITS[k] for k in (*names, "time_constant")},
        names=names,
        covariance=cov,
        statistics=statistics,
        flags=tuple(dict.fromkeys(flags)),
        success=success,
        message=message,
        details=json_safe(details),
        lmfit_result=out,
        derived={"time_constant": _time_constant},
    )


def _time_constant(u: Mapping[str, Any]):
    """Derived time constant 1/A, s, from the correlated variables (inf when A = 0)."""
    if u["A"].nominal_value == 0.0:
        return float("inf")
    return 1.0 / u["A"]
