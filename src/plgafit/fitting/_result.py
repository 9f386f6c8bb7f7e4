"""The result object every fitter returns.

A :class:`FitResult` holds SI values, standard errors and the full covariance of the fitted
parameters, correlated :mod:`uncertainties` variables built from that covariance (never from
stderrs combined by hand), fit statistics, flags, the lmfit result where lmfit was used, and a
JSON-safe summary. Fitters return one; they never print.

Flags are short fixed strings (see :data:`FLAGS`) so that a card, a report and a test can all
check for them; a flag whose text starts with ``"not trustworthy"`` means the numbers must not be
used, and :attr:`FitResult.success` is then False.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from types import MappingProxyType
from typing import Any

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import FitError

__all__ = ["FLAGS", "FitResult", "correlated", "curve", "json_safe", "require_setpoints"]

#: The flags a fitter may raise, and what each means.
FLAGS = {
    "exact fit": "residuals are zero to rounding: stderr 0 is exact, not estimated",
    "no stderr (0 dof)": "as many parameters as points: no uncertainty can be estimated",
    "parameter not significant": "a parameter's stderr exceeds its value",
    "covariance undefined": "the covariance matrix is singular or not positive semi-definite",
    "at bound": "a parameter ended at a bound; its stderr is not estimated",
    "at start": "a parameter ended at its start value; it may have had no effect",
    "not trustworthy: singular jacobian": "a parameter has no effect on the model at the end",
    "not trustworthy: not converged": "the solver stopped without meeting its tolerances",
    "not trustworthy: non-finite residual": "the model gives NaN or inf at the result",
    "extrapolated": "a value was evaluated outside the range of the data it was fitted to",
    "window edge": "a fitted window touches the edge of the data",
    "window not converged": "the search for a fitted window still moved at its last iteration",
    "curved window": "the log-linear window is not straight (|curvature z| > 3): another "
                     "mechanism overlaps it, and the slope is biased",
    "poor fit": "the reduced chi-square exceeds 3: the model does not describe the data",
    "short window": "the fitted window spans less than one e-fold of the decay",
    "no peak in range": "the peak lies at or beyond the edge of the measured window",
    "suspect unit": "the input looks like it is in another unit (e.g. °C given as K)",
}


def json_safe(value: Any) -> Any:
    """Plain Python types for JSON: floats (NaN/inf become None), lists, dicts, strings."""
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return [json_safe(v) for v in value.tolist()]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        v = float(value)
        return v if math.isfinite(v) else None
    return value


def curve(x, y, fit, max_points: int = 400) -> dict[str, list[float]]:
    """Data, model and residual of a fit, evenly subsampled to at most ``max_points``, for
    figures and reports (``details["curve"]``)."""
    x, y, fit = (np.asarray(a, dtype=float) for a in (x, y, fit))
    step = max(1, x.size // max_points)
    sl = slice(None, None, step)
    return {"x": x[sl].tolist(), "y": y[sl].tolist(), "fit": fit[sl].tolist(),
            "residual": (y[sl] - fit[sl]).tolist()}


def require_setpoints(nominal_K, what: str, minimum: int = 2) -> None:
    """Raise FitError unless ``nominal_K`` holds at least ``minimum`` distinct set points.

    Arrhenius fits use each test's measured temperature, which differs between replicates at one
    set point; counting distinct measured values would let three specimens at 50 °C pass as a
    temperature series (BAD_INPUTS.md V10). Set points closer than 0.5 K count as one.
    """
    from plgafit.errors import FitError

    points = sorted(float(t) for t in nominal_K if math.isfinite(float(t)))
    distinct = [p for i, p in enumerate(points) if i == 0 or p - points[i - 1] >= 0.5]
    if len(distinct) < minimum:
        shown = ", ".join(f"{p - ZERO_CELSIUS:.1f} °C" for p in distinct) or "none"
        raise FitError(f"{what}: an Arrhenius law needs at least {minimum} set-point "
                       f"temperatures; found {shown}")


def correlated(values: Mapping[str, float], covariance: np.ndarray | None,
               names: tuple[str, ...]) -> dict[str, Any]:
    """:mod:`uncertainties` variables for ``names`` with the given covariance.

    A covariance that is not symmetric positive semi-definite is rejected with a
    :class:`~plgafit.errors.FitError` (BAD_INPUTS.md N13); without a covariance the variables
    have NaN uncertainty.
    """
    from uncertainties import correlated_values, ufloat

    vals = [float(values[n]) for n in names]
    if covariance is None:
        # No covariance means no uncertainty estimate: NaN, never a made-up zero.
        return {n: ufloat(v, float("nan")) for n, v in zip(names, vals, strict=True)}
    cov = np.asarray(covariance, dtype=float)
    if cov.shape != (len(names), len(names)) or not np.allclose(cov, cov.T, rtol=1e-10,
                                                                atol=0.0):
        raise FitError("covariance is not a symmetric matrix of the fitted parameters")
    w = np.linalg.eigvalsh(cov)
    if w.min() < -1e-12 * max(w.max(), 0.0):
        raise FitError(f"covariance is not positive semi-definite (eigenvalue {w.min():.3g})")
    return dict(zip(names, correlated_values(vals, cov), strict=True))


@dataclass(frozen=True)
class FitResult:
    """What a fitter returns.

    Attributes
    ----------
    model
        Name of the fitted model, e.g. ``"arrhenius"``, ``"solvent_escape"``.
    values, stderr
        SI values and standard errors by parameter name, fitted and derived. A stderr is None
        where it cannot be estimated (0 dof, a parameter at a bound).
    units
        SI unit of each parameter (``"1"`` for dimensionless).
    names
        The fitted parameters, in the order of :attr:`covariance`.
    covariance
        Covariance of the fitted parameters (scaled by the reduced chi-square unless the fit was
        weighted with absolute uncertainties), or None.
    statistics
        ``ndata``, ``nfree`` (degrees of freedom), ``chisqr``, ``redchi``, ``residual_sd``,
        ``nfev``, ``condition_number`` and the like.
    flags
        Keys of :data:`FLAGS` that apply.
    success
        False when the result must not be used as a fit (a ``not trustworthy`` flag).
    message
        The solver's or fitter's own words.
    details
        Fitter-specific, JSON-safe extras (per-temperature points, windows, curves).
    lmfit_result
        The lmfit ``MinimizerResult``/``ModelResult`` where lmfit did the fit.
    derived
        Functions of the fitted uncertainties variables giving derived parameters (such as an
        Arrhenius prefactor), so that their uncertainty keeps every correlation.
    """

    model: str
    values: Mapping[str, float]
    stderr: Mapping[str, float | None]
    units: Mapping[str, str]
    names: tuple[str, ...]
    covariance: np.ndarray | None
    statistics: Mapping[str, Any] = field(default_factory=dict)
    flags: tuple[str, ...] = ()
    success: bool = True
    message: str = ""
    details: Mapping[str, Any] = field(default_factory=dict)
    lmfit_result: Any = None
    derived: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("values", "stderr", "units", "statistics", "details", "derived"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))
        unknown = set(self.flags) - set(FLAGS)
        if unknown:
            raise ValueError(f"unknown flags {sorted(unknown)}")
        if self.covariance is not None:
            cov = np.array(self.covariance, dtype=float)
            cov.setflags(write=False)
            object.__setattr__(self, "covariance", cov)

    @property
    def correlation(self) -> np.ndarray | None:
        """Correlation matrix of the fitted parameters (None without a covariance)."""
        if self.covariance is None:
            return None
        sd = np.sqrt(np.diag(self.covariance))
        with np.errstate(divide="ignore", invalid="ignore"):
            c = self.covariance / np.outer(sd, sd)
        c[~np.isfinite(c)] = 0.0
        np.fill_diagonal(c, 1.0)
        return c

    @cached_property
    def uvars(self) -> dict[str, Any]:
        """Correlated :mod:`uncertainties` variables, fitted and derived.

        Built once per result, so that every lookup shares the same correlated variables.
        """
        base = correlated(self.values, self.covariance, self.names)
        out = dict(base)
        for name, fn in self.derived.items():
            out[name] = fn(base)
        return out

    def summary(self) -> dict[str, Any]:
        """A JSON-safe description: values, stderr, units, correlation, statistics, flags."""
        corr = self.correlation
        return json_safe({
            "model": self.model,
            "success": self.success,
            "message": self.message,
            "values": dict(self.values),
            "stderr": dict(self.stderr),
            "units": dict(self.units),
            "parameters": list(self.names),
            "correlation": None if corr is None else corr.tolist(),
            "statistics": dict(self.statistics),
            "flags": list(self.flags),
            "details": dict(self.details),
        })

    def report(self) -> str:
        """A plain-text report in the style of lmfit's ``fit_report``."""
        lines = [f"[[Fit: {self.model}]]", f"    success            = {self.success}"]
        if self.message:
            lines.append(f"    message            = {self.message}")
        lines.append("[[Fit Statistics]]")
        for k, v in self.statistics.items():
            lines.append(f"    {k:<19}= {v:.6g}" if isinstance(v, float) else f"    {k:<19}= {v}")
        lines.append("[[Variables]]")
        for name in self.values:
            v, e, u = self.values[name], self.stderr.get(name), self.units.get(name, "")
            tag = "" if name in self.names else "  (derived)"
            if e is None:
                err = "(stderr not estimated)"
            elif v != 0 and math.isfinite(v):
                err = f"+/- {e:.6g} ({100 * abs(e / v):.2f}%)"
            else:
                err = f"+/- {e:.6g}"
            lines.append(f"    {name:<12} {v: .10g} {err} {u}{tag}")
        corr = self.correlation
        if corr is not None and len(self.names) > 1:
            lines.append("[[Correlations]]")
            pairs = [(abs(corr[i, j]), self.names[i], self.names[j], corr[i, j])
                     for i in range(len(self.names)) for j in range(i + 1, len(self.names))]
            for _, a, b, c in sorted(pairs, reverse=True):
                lines.append(f"    C({a}, {b}) = {c:+.4f}")
        if self.flags:
            lines.append("[[Flags]]")
            lines += [f"    {f}: {FLAGS[f]}" for f in self.flags]
        return "\n".join(lines)
