"""The Arrhenius law as a fit: centred fits of times or rates; the equation: models/arrhenius.

A time such as τ_m (paper Eq. 2, τ = τ_0 exp(Q/RT)) grows on cooling; a rate such as the
solvent-escape constant A(T) (paper Eq. 14) falls. Both are fitted as a straight line in 1/T,

    ln y = ln y_ref + s (Q/R) (1/T − 1/T_ref),    s = +1 for a time, −1 for a rate,

with T_ref inside the measured range (PHYSICS.md §1 "Arrhenius numerics"). The pre-exponential
y_0 = y_ref exp(−s Q/(R T_ref)) is derived, in log space, with its uncertainty carried through the
covariance of (ln y_ref, Q): on its own it is nearly perfectly anti-correlated with Q and
meaningless, so it is always reported beside Q, y_ref and T_ref.
"""

from __future__ import annotations

import functools
import logging
import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from plgafit.errors import (
    CardError,
    ExtrapolationWarning,
    FitError,
    PlgafitWarning,
    UsageError,
)
from plgafit.fitting._result import FitResult, correlated
from plgafit.fitting.linear import lstsq
from plgafit.models.arrhenius import ln_prefactor, ln_tau, ln_tau_jacobian

__all__ = ["ArrheniusLaw", "fit_arrhenius"]

log = logging.getLogger(__name__)

#: The fitted parameters, in the order of the covariance matrix.
NAMES = ("ln_at_T_ref", "Q")

#: Below this every temperature "looks like °C" (BAD_INPUTS.md V5): PLGA is measured at
#: 25-70 °C, i.e. 298-343 K, and nothing plgafit fits is measured below 200 K.
_CELSIUS_SUSPECT_K = 200.0

#: exp() is finite and normal for arguments in this range (float64).
_LN_MIN, _LN_MAX = math.log(np.finfo(float).tiny), math.log(np.finfo(float).max)

#: Relative slack on the fitted temperature range before a value counts as extrapolated, so
#: that a temperature round-tripped through °C (40 + 273.15) is not flagged.
_RANGE_RTOL = 1e-12

_SIGN = {"time": 1.0, "rate": -1.0}
_DEFAULT_UNIT = {"time": "s", "rate": "1/s"}


def _exp_in_range(x: float) -> bool:
    return _LN_MIN < x < _LN_MAX


def _safe_exp(x: float) -> float:
    """exp(x), or 0.0 / inf (without an exception or a warning) outside the float range."""
    if _exp_in_range(x):
        return math.exp(x)
    return 0.0 if x < 0 else math.inf


# Derived parameters as module-level functions (bound with functools.partial) so that a
# FitResult stays picklable. Each takes the dict of correlated uncertainties variables.
def _derived_at_ref(u: dict[str, Any]) -> Any:
    from uncertainties import umath

    return umath.exp(u["ln_at_T_ref"])


def _derived_ln_prefactor(u: dict[str, Any], *, sign: float, T_ref: float) -> Any:
    return ln_prefactor(sign * u["Q"], u["ln_at_T_ref"], T_ref)


def _derived_prefactor(u: dict[str, Any], *, sign: float, T_ref: float) -> Any:
    from uncertainties import umath

    return umath.exp(_derived_ln_prefactor(u, sign=sign, T_ref=T_ref))


def _rows(mask: np.ndarray) -> str:
    idx = np.flatnonzero(mask)
    shown = ", ".join(str(int(i) + 1) for i in idx[:10])
    return shown + (f", ... ({idx.size} in all)" if idx.size > 10 else "")


def _checked_points(T, y, sigma_ln, where: str):
    """Check the points; return T (K), y and sigma_ln as float arrays, and the temperature count.

    A FitError refuses unequal or non-1-D shapes, non-finite input, T ≤ 0 K (BAD_INPUTS.md V5),
    y ≤ 0, a single temperature (V10) or an invalid ``sigma_ln`` (V11, broadcast to T's shape).
    """
    T = np.asarray(T, dtype=float)
    y = np.asarray(y, dtype=float)
    if T.ndim != 1 or y.shape != T.shape:
        raise FitError(f"{where}: need T and y of equal 1-D shape; got {T.shape} and {y.shape}")
    for label, arr in (("T", T), ("y", y)):
        bad = ~np.isfinite(arr)
        if bad.any():
            raise FitError(f"{where}: {label} is not finite at points {_rows(bad)}")
    if (T <= 0).any():
        raise FitError(f"{where}: T must be > 0 K; found {T[T <= 0][:5].tolist()} K at points "
                       f"{_rows(T <= 0)} (BAD_INPUTS.md V5: give absolute temperatures)")
    if (y <= 0).any():
        raise FitError(f"{where}: y must be > 0 to take its logarithm; found "
                       f"{y[y <= 0][:5].tolist()} at points {_rows(y <= 0)}")
    n_temps = int(np.unique(T).size)
    if n_temps < 2:
        raise FitError(f"{where}: a single temperature ({T[0]:g} K, {T.size} point(s)) cannot "
                       "determine an activation energy; need >= 2 temperatures")
    if sigma_ln is not None:
        sigma_ln = np.broadcast_to(np.asarray(sigma_ln, dtype=float), T.shape).copy()
        bad = ~(np.isfinite(sigma_ln) & (sigma_ln > 0))
        if bad.any():
            raise FitError(f"{where}: sigma_ln must be finite and > 0; found "
                           f"{sigma_ln[bad][:5].tolist()} at points {_rows(bad)}")
    return T, y, sigma_ln, n_temps


def _reference_temperature(T: np.ndarray, T_ref, sigma_ln, where: str) -> tuple[float, str]:
    """The centring temperature T_ref of the fit, and how it was chosen.

    By default 1/T_ref is the mean of 1/T (weighted by 1/σ² when ``sigma_ln`` is given), which
    makes corr(ln y_ref, Q) vanish. A given T_ref must be a positive finite number (else a
    UsageError); one outside the data is logged.
    """
    if T_ref is None:
        wts = np.ones_like(T) if sigma_ln is None else 1.0 / sigma_ln**2
        T_ref = float(1.0 / (np.sum(wts / T) / np.sum(wts)))
        ref_choice = "1/T_ref = mean of 1/T" + ("" if sigma_ln is None else " (weights 1/σ²)")
    else:
        T_ref = float(T_ref)
        if not (math.isfinite(T_ref) and T_ref > 0):
            raise UsageError(f"{where}: T_ref must be a positive number of kelvin, got {T_ref}")
        ref_choice = "given"
        if not T.min() <= T_ref <= T.max():
            log.info("%s: T_ref = %g K lies outside the data (%g-%g K); the estimates will be "
                     "correlated", where, T_ref, T.min(), T.max())
    return T_ref, ref_choice


def _correlation(fit) -> float:
    """corr(ln y_ref, Q) of a linear fit, or NaN when it has no covariance."""
    uc = fit.unscaled_covariance
    # From the design alone ((XᵀWX)⁻¹ needs no s²), so it is defined for an exact fit too;
    # clipped because rounding can push |corr| a hair past 1 far from the centre.
    return (float(np.clip(uc[0, 1] / math.sqrt(uc[0, 0] * uc[1, 1]), -1.0, 1.0))
            if fit.covariance is not None else math.nan)


def _values_and_units(Q: float, ln_ref: float, T_ref: float, sign: float, correlation: float,
                      unit: str) -> tuple[dict[str, float], dict[str, str]]:
    """The reported values of the law, with the prefactor of paper Eq. 2 / Eq. 14, and units."""
    ln_pref = float(ln_prefactor(sign * Q, ln_ref, T_ref))
    values: dict[str, float] = {
        "Q": Q,
        "ln_at_T_ref": ln_ref,
        "at_T_ref": _safe_exp(ln_ref),
        "T_ref": T_ref,
        "ln_prefactor": ln_pref,
        "prefactor": _safe_exp(ln_pref),
        "correlation": correlation,
    }
    units = {"Q": "J/mol", "ln_at_T_ref": "1", "at_T_ref": unit, "T_ref": "K",
             "ln_prefactor": "1", "prefactor": unit, "correlation": "1"}
    return values, units


def _derived_functions(values: dict[str, float], sign: float, T_ref: float, where: str,
                       messages: list[str]) -> dict[str, Any]:
    """The derived parameters as functions of the correlated fitted variables.

    ``at_T_ref`` and ``prefactor`` are left out when their exp() is outside the float range;
    that is logged and appended to ``messages``.
    """
    derived: dict[str, Any] = {
        "ln_prefactor": functools.partial(_derived_ln_prefactor, sign=sign, T_ref=T_ref)}
    for key, fn, ln_value in (
            ("at_T_ref", _derived_at_ref, values["ln_at_T_ref"]),
            ("prefactor", functools.partial(_derived_prefactor, sign=sign, T_ref=T_ref),
             values["ln_prefactor"])):
        if _exp_in_range(ln_value):
            derived[key] = fn
        else:
            text = (f"{where}: {key} = exp({ln_value:.6g}) is outside the float range; use "
                    f"ln_{key}")
            log.warning(text)
            messages.append(text)
    return derived


def _standard_errors(values: dict[str, float], fit, derived: dict[str, Any]
                     ) -> dict[str, float | None]:
    """Standard errors of the values: None without a covariance, 0 for the exact T_ref.

    Those of the derived values are propagated through the covariance of (ln y_ref, Q).
    """
    stderr: dict[str, float | None] = dict.fromkeys(values)
    stderr["T_ref"] = 0.0
    if fit.covariance is not None:
        stderr["ln_at_T_ref"], stderr["Q"] = (float(s) for s in fit.stderr)
        base = correlated(values, fit.covariance, NAMES)
        for key, fn in derived.items():
            stderr[key] = float(fn(base).std_dev)
    return stderr


def _statistics(fit, ndata: int, n_temps: int) -> dict[str, Any]:
    """The goodness-of-fit statistics of a linear Arrhenius fit in ln y."""
    dof = fit.dof
    if fit.exact_fit:
        residual_sd = 0.0
    elif dof > 0:
        residual_sd = math.sqrt(float(np.sum(fit.residuals**2)) / dof)
    else:
        residual_sd = math.nan
    return {
        "ndata": ndata,
        "nfree": int(dof),
        "n_temperatures": n_temps,
        "chisqr": fit.rss,
        "redchi": fit.rss / dof if dof > 0 else math.nan,
        "residual_sd": residual_sd,
        "condition_number": fit.condition_number,
        "rank": fit.rank,
        "weighted": fit.weighted,
    }


def _details(*, kind: str, sign: float, name: str, unit: str, T: np.ndarray, y: np.ndarray,
             ln_y: np.ndarray, sigma_ln, fit, ref_choice: str, correlation: float,
             messages: list[str]) -> dict[str, Any]:
    """The ``details`` of the result: the convention, the points and their residuals."""
    return {
        "kind": kind,
        "sign": sign,
        "name": name,
        "unit": unit,
        "T_range": [float(T.min()), float(T.max())],
        "T_ref_choice": ref_choice,
        "correlation": correlation,
        "method": "centred linear least squares, Householder QR of the column-scaled design",
        "points": {"T": T.tolist(), "y": y.tolist(), "ln_y": ln_y.tolist(),
                   "residual_ln_y": fit.residuals.tolist(),
                   **({} if sigma_ln is None else {"sigma_ln": sigma_ln.tolist()})},
        "warnings": messages,
    }


def fit_arrhenius(T, y, *, sigma_ln=None, T_ref: float | None = None, kind: str = "time",
                  name: str = "tau", unit: str | None = None) -> FitResult:
    """Fit an Arrhenius law to values at several temperatures, centred at T_ref.

    Parameters
    ----------
    T : array_like, shape (n,)
        Absolute temperatures, K (replicates at one temperature are allowed).
    y : array_like, shape (n,)
        Relaxation times (``kind="time"``) or rates (``kind="rate"``), > 0, in ``unit``.
    sigma_ln : float or array_like, optional
        Standard uncertainty of ln y at each point (≈ the relative uncertainty of y). The fit is
        then weighted by 1/σ and the covariance is the one implied by these σ, not rescaled by
        the scatter (absolute-sigma semantics, see :func:`plgafit.fitting.linear.lstsq`).
    T_ref : float, optional
        Reference temperature, K. Default: 1/T_ref = mean of 1/T over the points (weighted by
        1/σ² when ``sigma_ln`` is given), which lies inside the data and makes
        corr(ln y_ref, Q) vanish.
    kind : {"time", "rate"}
        ``"time"``: y = y_0 exp(Q/RT) (τ grows on cooling, paper Eq. 2). ``"rate"``:
        y = y_0 exp(−Q/RT) (e.g. the TGA rate constant A of paper Eq. 14). Q > 0 in both cases
        for normal thermal activation.
    name : str
        What is fitted (``"tau_m"``, ``"A_solvent"``, ...), for messages and the law.
    unit : str, optional
        Unit of y and of ``at_T_ref`` / ``prefactor``: default ``"s"`` for a time, ``"1/s"``
        for a rate (``"Pa s"`` for a viscosity fitted the same way).

    Returns
    -------
    FitResult
        ``model="arrhenius"``; fitted ``names = ("ln_at_T_ref", "Q")`` with their covariance.
        ``values``: ``Q`` (J/mol), ``ln_at_T_ref``, ``at_T_ref`` (``unit``), ``T_ref`` (K,
        exact: stderr 0), ``ln_prefactor``, ``prefactor`` (``unit``; derived, its stderr from
        the covariance), ``correlation`` = corr(ln at_T_ref, Q). ``derived`` holds the
        functions giving ``at_T_ref``, ``ln_prefactor`` and ``prefactor`` as correlated
        uncertainties variables. ``statistics``: ``ndata``, ``nfree``, ``n_temperatures``,
        ``chisqr``, ``redchi``, ``residual_sd`` (scatter of ln y), ``condition_number`` (of the
        column-scaled design), ``rank``. ``details``: ``kind``, ``sign``, ``name``, ``unit``,
        ``T_range``, ``correlation``, ``points`` and ``warnings``.

    Raises
    ------
    FitError
        Fewer than two distinct temperatures (BAD_INPUTS.md V10); T ≤ 0 K (V5); y ≤ 0 (no
        logarithm); non-finite input; all y identical ("model not identifiable", V9);
        invalid ``sigma_ln`` (V11).
    UsageError
        ``kind`` not "time" or "rate"; ``T_ref`` not a positive finite number.

    Warns
    -----
    PlgafitWarning
        All T below 200 K: the temperatures look like °C (V5); and 0 degrees of freedom
        without ``sigma_ln`` (two temperatures): values only, no stderr (V10). Both texts are
        also listed in ``details["warnings"]``.

    Notes
    -----
    A linear least-squares problem in (ln y_ref, Q), solved by Householder QR of the
    column-scaled design (:func:`plgafit.fitting.linear.lstsq`), never the normal equations.
    Centring matters numerically and statistically: in the uncentred form ln y = ln y_0 + s Q/RT
    the two columns are nearly parallel over a 10-25 K span (|corr(ln y_0, Q)| > 0.9999,
    BAD_INPUTS.md N7), while at the centred T_ref the estimates are uncorrelated. Nothing is
    exponentiated except finished logarithms, so exp(Q/RT) never overflows.

    Flags: ``"exact fit"`` (unweighted, ln y exactly linear in 1/T to rounding: stderr 0 is
    exact);
    ``"no stderr (0 dof)"`` (two points, unweighted: stderr and covariance None, never
    invented); ``"parameter not significant"`` (stderr of Q above |Q|).

    References
    ----------
    Paper Eqs. 1-2 (τ_s, τ_m) and Eq. 14 (solvent escape); PHYSICS.md §1 "Arrhenius numerics";
    BAD_INPUTS.md V5, V9-V11, N6-N9, N12-N14.
    """
    if kind not in _SIGN:
        raise UsageError(f"fit_arrhenius({name}): kind must be 'time' or 'rate', got {kind!r}")
    sign = _SIGN[kind]
    unit = _DEFAULT_UNIT[kind] if unit is None else str(unit)
    where = f"fit_arrhenius({name})"
    T, y, sigma_ln, n_temps = _checked_points(T, y, sigma_ln, where)

    messages: list[str] = []
    suspect = bool((T < _CELSIUS_SUSPECT_K).all())
    if suspect:
        text = (f"{where}: all temperatures are below {_CELSIUS_SUSPECT_K:g} K "
                f"(max {T.max():g}); they look like °C, but are used as kelvin")
        warnings.warn(PlgafitWarning(text), stacklevel=2)
        messages.append(text)

    ln_y = np.log(y)
    if (ln_y == ln_y[0]).all():
        raise FitError(f"{where}: model not identifiable: all y are identical ({y[0]:g}), "
                       "zero variance; there is no temperature dependence to fit (V9)")

    T_ref, ref_choice = _reference_temperature(T, T_ref, sigma_ln, where)

    # Column 2 is d ln y / dQ, so the second coefficient is Q itself in J/mol; lstsq's column
    # scaling removes the 1e-5 magnitude of (1/T − 1/T_ref)/R.
    X = ln_tau_jacobian(T, T_ref, sign)
    fit = lstsq(X, ln_y, sigma_ln, names=NAMES)
    ln_ref, Q = (float(c) for c in fit.coef)

    flags: list[str] = ["suspect unit"] if suspect else []
    if fit.exact_fit and not fit.weighted:
        flags.append("exact fit")
    elif fit.exact_fit:
        # With stated σ the stderr comes from σ, not from the (zero) scatter: not "exact".
        messages.append(f"{where}: the points lie exactly on the law (zero residuals); the "
                        "stderr is that implied by sigma_ln")
    covariance = fit.covariance
    if covariance is None:
        flags.append("no stderr (0 dof)")
        text = (f"{where}: {T.size} points at {n_temps} temperatures leave 0 degrees of freedom; "
                "values only, no stderr")
        warnings.warn(PlgafitWarning(text), stacklevel=2)
        messages.append(text)

    correlation = _correlation(fit)
    values, units = _values_and_units(Q, ln_ref, T_ref, sign, correlation, unit)
    derived = _derived_functions(values, sign, T_ref, where, messages)
    stderr = _standard_errors(values, fit, derived)
    if covariance is not None and stderr["Q"] > abs(Q):
        flags.append("parameter not significant")

    statistics = _statistics(fit, int(T.size), n_temps)
    details = _details(kind=kind, sign=sign, name=name, unit=unit, T=T, y=y, ln_y=ln_y,
                       sigma_ln=sigma_ln, fit=fit, ref_choice=ref_choice,
                       correlation=correlation, messages=messages)
    log.info("%s: Q = %.6g J/mol, ln %s(T_ref = %.6g K) = %.6g, %d points, %d temperatures, "
             "flags %s", where, Q, name, T_ref, ln_ref, T.size, n_temps, flags)
    return FitResult(
        model="arrhenius", values=values, stderr=stderr, units=units, names=NAMES,
        covariance=covariance, statistics=statistics, flags=tuple(flags),
        message=f"{kind} law fitted at T_ref = {T_ref:.6g} K ({ref_choice})",
        details=details, derived=derived,
    )


@dataclass(frozen=True)
class ArrheniusLaw:
    """A fitted Arrhenius law, evaluated in log space with its correlated uncertainty.

    Parameters
    ----------
    Q : float
        Activation energy, J/mol.
    ln_at_T_ref : float
        ln of the value at ``T_ref`` (value in ``unit``).
    T_ref : float
        Reference temperature, K.
    T_min, T_max : float
        Temperature range of the data fitted, K.
    kind : {"time", "rate"}
        Sign convention: a time grows on cooling, a rate falls.
    unit : str
        Unit of the values.
    name : str
        What the law gives.
    covariance : ndarray, shape (2, 2), or None
        Covariance of (ln_at_T_ref, Q); None when it could not be estimated.
    flags : tuple of str
        Flags of the fit (:data:`plgafit.fitting._result.FLAGS` keys), carried to the card.

    Notes
    -----
    ln y(T) = ln y_ref + s (Q/R)(1/T − 1/T_ref) (paper Eqs. 1-2 in the centred form of
    PHYSICS.md §1), computed by :func:`plgafit.models.arrhenius.ln_tau`; only the finished
    logarithm is exponentiated. Build one with :meth:`from_fit`.
    """

    Q: float
    ln_at_T_ref: float
    T_ref: float
    T_min: float
    T_max: float
    kind: str = "time"
    unit: str = "s"
    name: str = "tau"
    covariance: np.ndarray | None = field(default=None, compare=False)
    flags: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in _SIGN:
            raise UsageError(f"ArrheniusLaw: kind must be 'time' or 'rate', got {self.kind!r}")
        if self.covariance is not None:
            cov = np.array(self.covariance, dtype=float)
            if cov.shape != (2, 2):
                raise UsageError("ArrheniusLaw: covariance must be 2x2 (ln_at_T_ref, Q)")
            cov.setflags(write=False)
            object.__setattr__(self, "covariance", cov)

    @classmethod
    def from_fit(cls, result: FitResult) -> ArrheniusLaw:
        """The law of a :func:`fit_arrhenius` result (keeping its covariance)."""
        if result.model != "arrhenius" or tuple(result.names) != NAMES:
            raise UsageError(f"ArrheniusLaw.from_fit: not an Arrhenius fit ({result.model!r})")
        d = result.details
        T_min, T_max = d["T_range"]
        return cls(Q=float(result.values["Q"]), ln_at_T_ref=float(result.values["ln_at_T_ref"]),
                   T_ref=float(result.values["T_ref"]), T_min=float(T_min), T_max=float(T_max),
                   kind=d["kind"], unit=d["unit"], name=d["name"],
                   covariance=result.covariance, flags=tuple(result.flags))

    @property
    def sign(self) -> float:
        """+1 for a time, −1 for a rate."""
        return _SIGN[self.kind]

    @property
    def T_range(self) -> tuple[float, float]:
        """(T_min, T_max) of the fitted data, K."""
        return (self.T_min, self.T_max)

    @property
    def ln_prefactor(self) -> float:
        """ln y_0 = ln y_ref − s Q/(R T_ref)."""
        return float(ln_prefactor(self.sign * self.Q, self.ln_at_T_ref, self.T_ref))

    @property
    def correlation(self) -> float | None:
        """corr(ln at_T_ref, Q), or None without a covariance (0 for an exact fit)."""
        if self.covariance is None:
            return None
        c = self.covariance
        denom = math.sqrt(c[0, 0] * c[1, 1])
        # Clipped: rounding can push |corr| a hair past 1 when T_ref is far outside the data.
        return float(np.clip(c[0, 1] / denom, -1.0, 1.0)) if denom > 0 else 0.0

    @functools.cached_property
    def _uvars(self) -> dict[str, Any]:
        # Built once, so that values at different T from one law stay mutually correlated.
        from uncertainties import ufloat

        vals = {"ln_at_T_ref": self.ln_at_T_ref, "Q": self.Q}
        if self.covariance is None:
            # Unknown, not zero: NaN makes every derived uncertainty NaN instead of a false 0.
            return {k: ufloat(v, math.nan) for k, v in vals.items()}
        return correlated(vals, self.covariance, NAMES)

    def _check_range(self, T: np.ndarray) -> None:
        lo, hi = self.T_min * (1 - _RANGE_RTOL), self.T_max * (1 + _RANGE_RTOL)
        outside = (T < lo) | (T > hi)
        if outside.any():
            warnings.warn(ExtrapolationWarning(
                f"{self.name}: evaluated at {T[outside][:5].tolist()} K, outside the fitted "
                f"range {self.T_min:g}-{self.T_max:g} K"), stacklevel=3)

    def ln_value(self, T) -> float | np.ndarray:
        """ln y(T), y in :attr:`unit`; warns (ExtrapolationWarning) outside :attr:`T_range`."""
        Ta = np.asarray(T, dtype=float)
        self._check_range(np.atleast_1d(Ta))
        out = ln_tau(Ta, self.sign * self.Q, self.ln_at_T_ref, self.T_ref)
        return float(out) if Ta.ndim == 0 else out

    def value(self, T) -> float | np.ndarray:
        """y(T) = exp(ln y(T)), in :attr:`unit`; inf only if the value itself exceeds 1.8e308."""
        ln = np.asarray(self.ln_value(T))
        with np.errstate(over="ignore"):
            out = np.exp(ln)
        if np.isinf(out).any():
            log.warning("%s: value exceeds the float range at some T; use ln_value", self.name)
        return float(out) if out.ndim == 0 else out

    def uvalue(self, T):
        """y(T) as correlated :mod:`uncertainties` values (an object array for array T).

        The uncertainty keeps the covariance of (ln y_ref, Q): near T_ref it is the small
        centred stderr, not the huge one that independent τ_0 and Q would give. Without a
        covariance the standard deviations are NaN (unknown), never 0.
        """
        from uncertainties import unumpy

        Ta = np.asarray(T, dtype=float)
        self._check_range(np.atleast_1d(Ta))
        u = self._uvars
        Tb = np.atleast_1d(Ta)
        ln = ln_tau(Tb, self.sign * u["Q"], u["ln_at_T_ref"], self.T_ref)
        out = unumpy.exp(np.asarray(ln, dtype=object))
        return out[0] if Ta.ndim == 0 else out.reshape(Ta.shape)

    def scaled(self, factor: float, unit: str) -> ArrheniusLaw:
        """The law times an exact constant ``factor`` (e.g. a modulus to turn τ into η)."""
        factor = float(factor)
        if not (math.isfinite(factor) and factor > 0):
            raise UsageError(f"ArrheniusLaw.scaled: factor must be > 0, got {factor}")
        return ArrheniusLaw(Q=self.Q, ln_at_T_ref=self.ln_at_T_ref + math.log(factor),
                            T_ref=self.T_ref, T_min=self.T_min, T_max=self.T_max,
                            kind=self.kind, unit=str(unit), name=self.name,
                            covariance=self.covariance, flags=self.flags)

    def to_card(self, *, scale: float = 1.0, unit: str | None = None) -> dict[str, Any]:
        """The law as a material-card Arrhenius group (:func:`plgafit.card.arrhenius_group`).

        Parameters
        ----------
        scale : float
            Exact factor applied to ``at_T_ref`` and ``prefactor`` (not to Q); requires
            ``unit``. A factor with its own uncertainty (a fitted modulus) is not exact: combine
            it through the uncertainties of :meth:`uvalue` instead.
        unit : str, optional
            Unit of ``at_T_ref`` and ``prefactor``: default :attr:`unit` (s for a time, 1/s for
            a rate); e.g. ``"Pa s"`` with ``scale`` = a modulus in Pa.

        Returns
        -------
        dict
            Every quantity ``{"value", "unit", "stderr"}`` (stderr None when unknown): ``Q``
            (J/mol), ``T_ref`` (K, exact: stderr 0.0), ``at_T_ref`` and ``prefactor`` (stderr
            first-order from the covariance), plus ``correlation`` = corr(ln at_T_ref, Q) (None
            when unknown), ``ln_at_T_ref_stderr``, ``T_range``, ``sign`` and ``flags``, as the
            card schema defines the group. Plain JSON types.

        Raises
        ------
        CardError
            The prefactor (or the value at T_ref) is outside the float range: a card cannot
            hold it (ln_prefactor is still available from the fit).
        """
        if scale != 1.0 or unit is not None:
            if unit is None:
                raise UsageError("ArrheniusLaw.to_card: a scale needs the new unit")
            return self.scaled(scale, unit).to_card()
        from uncertainties import umath

        from plgafit.card import arrhenius_group  # lazily: fitting works without the card layer

        u = self._uvars
        known = self.covariance is not None
        ln_pref = ln_prefactor(self.sign * u["Q"], u["ln_at_T_ref"], self.T_ref)
        for key, ln in (("at_T_ref", u["ln_at_T_ref"]), ("prefactor", ln_pref)):
            if not _exp_in_range(ln.nominal_value):
                raise CardError(f"<card>: {self.name} {key} = exp({ln.nominal_value:.6g}) is "
                                "outside the float range")
        pref = umath.exp(ln_pref)
        return arrhenius_group(
            Q=self.Q, Q_stderr=u["Q"].std_dev if known else None, T_ref=self.T_ref,
            at_T_ref=math.exp(self.ln_at_T_ref),
            ln_at_T_ref_stderr=u["ln_at_T_ref"].std_dev if known else None,
            prefactor=pref.nominal_value, prefactor_stderr=pref.std_dev if known else None,
            correlation=self.correlation, unit=self.unit, T_range=self.T_range,
            sign=int(self.sign), flags=tuple(self.flags),
        )
