"""Stress relaxation: the long-time Maxwell mechanism (paper §3.4.1, Eqs. 2-3 and 13).

After the fast drop of the standard linear solid, E(t) decays log-linearly with slope −1/τ_m
(PHYSICS.md §2), until the signal sinks into the transducer noise. For each temperature the fitter
finds that window itself and fits

    ln E(t) = ln E_m,0 − t/τ_m

in it, by weighted linear least squares.

Weighting
    The noise of E is modelled as σ_E² = a² + (b E)² (an absolute transducer floor a and a
    relative part b), both estimated from the scatter of E about a running median, so that
    σ(ln E) = √(a²/E² + b²), evaluated on the model (never on each noisy reading, which would
    weight the readings that came out high); the weights are 1/σ(ln E), ln E is corrected
    for the σ²/2 by which the log of a noisy reading is low, and because a and b are
    estimates the covariance is scaled by the reduced chi-square.

Window
    * End: the last point before the smoothed E falls below 10 a (a signal-to-noise of 10).
    * Start: a line is fitted to the second half of [0, end]; the start is the first point from
      which five points in a row lie within 3σ of it, σ including the line's own prediction
      uncertainty there (before it lies the SLS drop, far above the line). The fit is repeated
      on the new window until the start no longer moves. Then the first tenth of the window
      is dropped while it lies above the line as a whole (mean z > 3): the tail of the SLS,
      each reading within 3σ but all on one side.

E_m: the window's line extrapolated to t = 0, E_m = exp(intercept). For Eq. 13 this is exactly
E_r = E_m, whatever the window start; the modulus at the window start (the issue's wording, and
the paper's "the constant slope starts when E is 1.5 ± 0.5 MPa") is reported beside it and equals
E_m e^{−t_start/τ_m}, which is lower when the window starts late compared with τ_m.

Diagnostics of straightness: the reduced chi-square, the weighted R², and the z-score of a
quadratic term fitted over the same window (|z| ≲ 3 for a straight log plot).

Across temperatures: Arrhenius on τ_m (centred; unweighted, so that its uncertainty comes from
the scatter between specimens) gives Q_m and τ_m0; E_m is the mean ± SD over the temperatures;
η_m = E_m τ_m (Eq. 2), whose ln at T_ref carries the variance of both.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from plgafit.errors import FitError
from plgafit.fitting._result import FitResult, curve, require_setpoints
from plgafit.fitting.linear import lstsq
from plgafit.types import RelaxationStep, StressRelaxation

__all__ = ["fit_relaxation", "fit_relaxation_step", "relaxation_window"]

_MIN_POINTS = 8
_RUN = 5  # consecutive consistent points that open the window


def _running_median(y: np.ndarray, half: int, chunk: int = 1 << 16) -> np.ndarray:
    """Median of each window of 2 half + 1 readings (edges padded), in chunks of ``chunk``.

    The median of a window view copies it, 2 half + 1 values per reading: chunks bound that
    copy (7 × 64 Ki × 8 bytes = 3.5 MiB) instead of letting it grow with the file.
    """
    windows = sliding_window_view(np.pad(y, half, mode="edge"), 2 * half + 1)
    out = np.empty(y.size)
    for i in range(0, y.size, chunk):
        out[i:i + chunk] = np.median(windows[i:i + chunk], axis=1)
    return out


def noise_model(E: np.ndarray, block: int = 25) -> tuple[float, float]:
    """Estimate (a, b) of σ_E² = a² + (b E)² from the scatter of E.

    Second differences E[i-1] − 2E[i] + E[i+1] remove a local linear trend and have variance
    6σ² for white noise; their robust variance, (1.4826 MAD)²/6, is taken in blocks of
    ``block`` points. Blocks where E changes by more than a factor 3 (the fast drop) are left out,
    and the rest are fitted by non-negative least squares in relative terms.
    """
    from scipy.optimize import nnls

    d2 = E[:-2] - 2.0 * E[1:-1] + E[2:]
    Em = E[1:-1]
    nb = d2.size // block
    if nb < 1:
        s = 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0)
        return max(s, float(np.finfo(float).tiny)), 0.0
    d2b = d2[: nb * block].reshape(nb, block)
    Eb = Em[: nb * block].reshape(nb, block)
    var = (1.4826 * np.median(np.abs(d2b - np.median(d2b, axis=1, keepdims=True)), axis=1)) ** 2
    var /= 6.0
    head, tail = np.abs(Eb[:, :5].mean(axis=1)), np.abs(Eb[:, -5:].mean(axis=1))
    # Second differences follow a smooth decay; only the fast drop (orders of magnitude within
    # a block) would inflate them.
    steady = (np.maximum(head, tail) <= 3.0 * np.minimum(head, tail)) & (var > 0)
    if steady.sum() < 2:
        steady = var > 0
    if not steady.any():
        return float(np.finfo(float).tiny), 0.0
    e2 = np.mean(Eb[steady], axis=1) ** 2
    v = var[steady]
    # Relative least squares against the *model* m = a² + b²E², iterated: dividing by the
    # noisy block variances themselves (25 points each, relative SD ~0.5) favours the blocks
    # that came out low, and under-estimated a and b by 27 % (so the window ran to a
    # signal-to-noise of 7 instead of 10 and τ_m was weighted wrongly, +0.02 % at 1 % strain,
    # 10 stderr at 0.01 s sampling).
    X = np.column_stack([np.ones_like(e2), e2])
    m = v.copy()
    for _ in range(8):
        A = X / m[:, None]
        scale = A.max(axis=0)
        coef, _ = nnls(A / scale, v / m)
        coef = coef / scale
        new = X @ coef
        if not np.all(new > 0):
            break
        if np.allclose(new, m, rtol=1e-6):
            break
        m = new
    a, b = math.sqrt(max(coef[0], 0.0)), math.sqrt(max(coef[1], 0.0))
    if a == 0.0:
        # no block at the noise floor: bound the floor by the quietest block
        a = math.sqrt(float(v.min())) * 1e-3
    return a, b


def _sigma_ln(E, a: float, b: float) -> np.ndarray:
    """σ(ln E) = √(a²/E² + b²) of the noise model, at the modulus E (Pa)."""
    return np.sqrt((a / E) ** 2 + b**2)


def _debiased(ln_E: np.ndarray, s: np.ndarray) -> np.ndarray:
    """ln E + σ²/2: the log of the readings with the bias of the log of a noisy reading
    (E[ln(E + ε)] = ln E − σ_ln²/2 + ...) added back; one new array."""
    y = np.multiply(s, s)
    y *= 0.5
    y += ln_E
    return y


def _weighted_line(t, y, s):
    X = np.empty((t.size, 2))
    X[:, 0] = 1.0
    X[:, 1] = t
    fit = lstsq(X, y, sigma=s, names=("ln_E0", "slope"))
    redchi = fit.rss / fit.dof if fit.dof > 0 else float("nan")
    cov = fit.covariance * (redchi if np.isfinite(redchi) and redchi > 0 else 1.0)
    return fit, cov, redchi


def _valid(mask: np.ndarray, *arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """The ``mask`` rows of each array; the arrays themselves, not copies, when all are kept."""
    if mask.all():
        return arrays
    return tuple(a[mask] for a in arrays)


def relaxation_window(t: np.ndarray, E: np.ndarray) -> dict:
    """Find the log-linear window of one relaxation curve (module docstring).

    Returns a dict with ``start``/``stop`` (indices into the valid points), ``mask`` of the
    valid points, the noise model ``a`` and ``b`` and the iterations used.
    """
    valid = np.isfinite(t) & np.isfinite(E) & (E > 0) & (t > 0)
    tv, Ev = _valid(valid, t, E)
    if tv.size and np.ptp(Ev) == 0:
        raise FitError(f"stress relaxation: model not identifiable: E(t) is constant "
                       f"({Ev[0]:g} Pa) on all {tv.size} points")
    if tv.size < _MIN_POINTS:
        raise FitError(f"stress relaxation: {tv.size} positive points; need at least "
                       f"{_MIN_POINTS} for a window and a 2-parameter fit")
    a, b = noise_model(Ev)
    smooth = _running_median(Ev, 3)
    below = np.flatnonzero(smooth < 10.0 * a)
    stop = int(below[0]) if below.size else tv.size
    if stop < _MIN_POINTS:
        raise FitError("stress relaxation: the signal is in the noise from the start "
                       f"(noise floor {a:.3g} Pa)")
    y = np.log(Ev)
    # σ(ln E) from the smoothed signal, never from each noisy reading: a reading that came out
    # high would get a smaller a/E, a larger weight, and pull the tail up (τ_m +0.02 %)
    s = _sigma_ln(np.maximum(smooth, 1e-300), a, b)
    half_t = 0.5 * tv[stop - 1]
    start = int(np.searchsorted(tv, half_t))
    start = min(start, stop - _MIN_POINTS)
    iterations = 0
    converged = False
    while iterations < 8:
        iterations += 1
        fit, cov, _ = _weighted_line(tv[start:stop], y[start:stop], s[start:stop])
        # a point is judged against the line's prediction there, whose own uncertainty grows
        # as the line is extrapolated back from a window that starts late: without it a late
        # start condemns the good early points and never moves (τ_m 2 % off at 1 % strain)
        # (written in place: two work arrays however long the file, BAD_INPUTS.md F10)
        tt = tv[:stop]
        z = np.multiply(tt, fit.coef[1])
        z += fit.coef[0]
        np.subtract(y[:stop], z, out=z)                   # residual from the line
        var = np.multiply(tt, cov[1, 1])
        var += 2.0 * cov[0, 1]
        var *= tt
        var += cov[0, 0]                                  # the prediction's own variance
        var += s[:stop] ** 2
        np.sqrt(var, out=var)
        z /= var
        # The first point from which _RUN points in a row lie within 3σ of the line.
        ok = sliding_window_view(np.abs(z, out=z) <= 3.0, _RUN).all(axis=1)
        del z, var
        new = int(np.argmax(ok)) if ok.any() else start
        new = min(new, stop - _MIN_POINTS)
        if new == start:
            converged = True
            break
        start = new
    head_moves = 0
    while converged and stop - start > 2 * _MIN_POINTS:
        # The SLS tail: the start rule admits readings up to 3σ above the line one by one,
        # and together they bias the slope (τ_m 2-5 % low, 3-5 stderr, when E_s/E_r ≈ 1000 and
        # τ_s is a tenth of the window start). The first tenth of the window must not sit
        # above the line as a whole: while it does (mean z > 3), it is dropped.
        fit, _, _ = _weighted_line(tv[start:stop], y[start:stop], s[start:stop])
        m = max(_RUN, (stop - start) // 10)
        r = (y[start:start + m] - (fit.coef[0] + fit.coef[1] * tv[start:start + m]))
        if float(np.mean(r / s[start:start + m])) * math.sqrt(m) <= 3.0:
            break
        start += m
        head_moves += 1
    return {"mask": valid, "start": start, "stop": stop, "a": a, "b": b, "smooth": smooth,
            "head_moves": head_moves,
            "iterations": iterations, "converged": converged,
            "dropped_nonpositive": int((~valid).sum())}


def fit_relaxation_step(step: RelaxationStep) -> dict:
    """Fit τ_m and E_m for one temperature; see :func:`relaxation_window`.

    Returns a JSON-safe dict: ``T`` (K), ``tau_m`` (s), ``ln_tau_m_stderr``, ``E_m`` (Pa),
    ``E_m_stderr``, ``window_s`` [t_start, t_end], ``n_points``, ``noise`` {a (Pa), b},
    ``redchi``, ``r_squared``, ``curvature_z``, ``flags``.
    """
    w = relaxation_window(step.time, step.modulus)
    tv, Ev, lines = _valid(w["mask"], step.time, step.modulus, step.lines)
    a, b, i0, i1 = w["a"], w["b"], w["start"], w["stop"]
    t, ln_E = tv[i0:i1], np.log(Ev[i0:i1])
    # weights from the model, not the readings: first the smoothed signal, then the line
    # The log of a noisy reading is biased low by σ²/2 (E[ln(E + ε)] = ln E − σ_ln²/2 + ...,
    # 0.005 at the window's end, a signal-to-noise of 10): added back, or the tail bends the
    # line down (τ_m −0.01 %, 1-2 stderr at 1 % strain)
    s = _sigma_ln(np.maximum(w.pop("smooth")[i0:i1], 1e-300), a, b)
    y = _debiased(ln_E, s)
    fit, cov, redchi = _weighted_line(t, y, s)
    for _ in range(2):
        s = _sigma_ln(np.exp(fit.coef[0] + fit.coef[1] * t), a, b)
        y = _debiased(ln_E, s)
        fit, cov, redchi = _weighted_line(t, y, s)
    del ln_E
    c0, slope = fit.coef
    if not slope < 0:
        raise FitError(f"stress relaxation at {step.name}: E(t) does not decay in the window "
                       f"{t[0]:.4g}-{t[-1]:.4g} s (slope {slope:.3g} 1/s)")
    tau = -1.0 / slope
    se_slope = math.sqrt(max(cov[1, 1], 0.0))
    # E_m = exp(c0 + slope t0): var(ln E_m) = var(c0) + t0² var(slope) + 2 t0 cov(c0, slope).
    t0 = float(t[0])
    var_ln_start = cov[0, 0] + t0**2 * cov[1, 1] + 2.0 * t0 * cov[0, 1]
    E_start = math.exp(c0 + slope * t0)
    E_m = math.exp(c0)
    # weighted R² = 1 − χ²/Σ w (y − ȳ_w)², w = 1/s²: χ² is the line's own rss
    wts = np.reciprocal(s)
    wts *= wts
    ybar = float(wts @ y) / float(wts.sum())
    dev = y - ybar
    dev /= s
    r2 = 1.0 - fit.rss / float(dev @ dev)
    del wts, dev
    X = np.empty((t.size, 3))
    X[:, 0] = 1.0
    np.subtract(t, t.mean(), out=X[:, 1])
    np.multiply(X[:, 1], X[:, 1], out=X[:, 2])
    q = lstsq(X, y, sigma=s)
    del X
    q_cov = q.covariance * (q.rss / q.dof if q.dof > 0 else 1.0)
    curvature_z = float(q.coef[2] / math.sqrt(q_cov[2, 2])) if q_cov[2, 2] > 0 else 0.0
    flags = []
    if i1 == tv.size:
        flags.append("window edge")
    if not w["converged"]:
        flags.append("window not converged")  # the start still moved after 8 refits
    if abs(curvature_z) > 3.0:
        flags.append("curved window")
    # the noise model is estimated from the same data: a reduced chi-square far above 1
    # means the line does not describe the window (an SLS that has not relaxed, say)
    if redchi > 3.0:
        flags.append("poor fit")
    if t[-1] - t0 < tau:
        flags.append("short window")
    return {
        "name": step.name,
        "T": step.nominal_temperature,
        "T_measured": float(np.mean(step.temperature)),
        "tau_m": tau,
        "ln_tau_m_stderr": se_slope / abs(slope),
        "E_m": E_m,
        "E_m_stderr": E_m * math.sqrt(max(cov[0, 0], 0.0)),
        "E_window_start": E_start,
        "E_window_start_stderr": E_start * math.sqrt(max(var_ln_start, 0.0)),
        "window_s": [t0, float(t[-1])],
        "window_lines": [int(lines[i0]), int(lines[i1 - 1])],
        "n_points": int(t.size),
        "noise": {"a_Pa": a, "b": b},
        "weighting": "1/sigma(ln E), sigma_E^2 = a^2 + (b E)^2 estimated from the data",
        "redchi": redchi,
        "r_squared": r2,
        "curvature_z": curvature_z,
        "iterations": w["iterations"],
        "head_dropped": w["head_moves"],
        "points_dropped": w["dropped_nonpositive"],
        "points_dropped_reason": "E <= 0, t <= 0 or not finite (no logarithm)",
        "flags": sorted(set(flags)),
        "curve": curve(t, y, c0 + slope * t),
    }


def fit_relaxation(measurements: StressRelaxation | Sequence[StressRelaxation], *,
                   T_ref: float | None = None) -> FitResult:
    """τ_m(T) per temperature, then Arrhenius (Q_m, τ_m0), E_m and η_m = E_m τ_m.

    Parameters
    ----------
    measurements
        One or more stress-relaxation files; every step is one temperature.
    T_ref
        Reference temperature of the Arrhenius fit, K (default: 1/T_ref = mean of 1/T).

    Returns
    -------
    FitResult
        ``values`` of the Arrhenius fit of τ_m (``Q``, ``at_T_ref``, ``T_ref``, ``prefactor``,
        ...) plus ``E_m`` (mean of the temperatures, with its SD/√n as stderr);
        ``details["steps"]`` holds every per-temperature fit. η_m = E_m τ_m is formed from these
        correlated variables by the pipeline.
    """
    from plgafit.fitting.arrhenius import fit_arrhenius

    if isinstance(measurements, StressRelaxation):
        measurements = [measurements]
    steps, sources = [], []
    for m in measurements:
        sources.append({"path": m.meta.source.path, "sha256": m.meta.source.sha256})
        for step in m.relaxations:
            try:
                res = fit_relaxation_step(step)
            except FitError as exc:
                raise FitError(f"{m.meta.source.path}: step '{step.name}': {exc}") from None
            res["path"] = m.meta.source.path
            steps.append(res)
    if not steps:
        raise FitError("no relaxation steps given")
    require_setpoints([s["T"] for s in steps], "stress relaxation")
    # The measured mean temperature of each test, not its set point: a specimen that runs 0.1 K
    # off its set point has a τ_m 2 % off, and the reading knows it.
    T = np.array([s["T_measured"] for s in steps])
    tau = np.array([s["tau_m"] for s in steps])
    # Unweighted, with the covariance from the residual scatter: the per-temperature stderr of
    # ln τ_m (~2e-4) describes the noise within one test only, not the specimen-to-specimen
    # scatter about the law, which only the residuals measure.
    arr = fit_arrhenius(T, tau, T_ref=T_ref, name="tau_m")
    Em = np.array([s["E_m"] for s in steps])
    n = Em.size
    E_m = float(Em.mean())
    E_m_sd = float(Em.std(ddof=1)) if n > 1 else float("nan")
    E_m_se = E_m_sd / math.sqrt(n) if n > 1 else None
    values = dict(arr.values, E_m=E_m)
    stderr = dict(arr.stderr, E_m=E_m_se)
    units = dict(arr.units, E_m="Pa")
    flags = tuple(dict.fromkeys([*arr.flags, *(f for s in steps for f in s["flags"])]))
    return FitResult(
        model="stress_relaxation",
        values=values, stderr=stderr, units=units, names=arr.names,
        covariance=arr.covariance, statistics=dict(arr.statistics, n_temperatures=n),
        flags=flags, success=arr.success, message=arr.message,
        details={"steps": steps, "E_m_sd": E_m_sd, "inputs": sources,
                 "T_range": arr.details["T_range"], "arrhenius": arr.summary()},
        derived=dict(arr.derived),
    )
