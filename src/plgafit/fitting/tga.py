"""The isothermal hold of a TGA run, found and fitted with Eq. 14 (PHYSICS.md §2).

:func:`hold_start` finds where the hold starts from the temperature readings,
:func:`equivalent_time` puts the readings still settling onto the hold's time scale, and
:func:`fit_tga` fits the loss from the start of the hold with
:func:`plgafit.fitting.solvent.fit_solvent_escape` and adds the hold's own record (start,
temperatures, residual solvent, rows used and dropped).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import FitError
from plgafit.fitting._result import FitResult, json_safe
from plgafit.fitting.solvent import fit_solvent_escape
from plgafit.models.solvent import solvent_rate

__all__ = ["HOLD_TOLERANCE", "Q_EQUIVALENT", "equivalent_time", "fit_tga", "hold_start"]

#: The residual-solvent plateau: the last 10 % of the hold.
_PLATEAU_FRACTION = 0.10

#: The hold starts at the first reading within this of the hold temperature, K. At 55 kJ/mol
#: the escape rate A(T) changes by Q ΔT/(R T²) ≈ 3 % per 0.5 K near 55 °C, so from that
#: reading on the hold is isothermal to 3 % in rate.
HOLD_TOLERANCE = 0.5


def hold_start(measurement, *, tolerance: float = HOLD_TOLERANCE,
               at: float | None = None) -> dict:
    """Where the isothermal hold of a TGA run starts, found from its temperature readings.

    Parameters
    ----------
    measurement : TGAIsothermal
        A loaded run with its hold identified.
    tolerance : float, optional
        K: the hold starts at the first reading of the run of readings within ``tolerance``
        (or 4 robust SDs of the hold's temperature noise, if larger) of the hold's median
        temperature that leads into the hold (:data:`HOLD_TOLERANCE`).
    at : float, optional
        Seconds from the start of the run: the hold starts at the first reading at or after
        it instead (``--hold-start``).

    Returns
    -------
    dict
        ``index`` (row of the run), ``time_s`` (s from the start of the run), ``method``,
        ``tolerance_K``, ``loader_start_s`` (where the loader's rate-based segmentation put
        it, about 30 s late: it smooths the rate over a minute), ``setpoint_reached_s`` (the
        crossing of the tolerance band interpolated between readings) and
        ``temperature_K`` (the reading at the start).

    Notes
    -----
    The loss of Eq. 14 is measured from the start of the hold, so C1 is the solvent left at
    that reading: a start taken δ late gives C1 e^{−Aδ} exactly (the exponential is
    memoryless), 1-7 % low at 30 s, with nothing in the fit to show it. The first reading in
    the band is an exact reference (no interpolated mass); it lies within one sampling interval
    of the interpolated crossing, which is reported beside it.
    """
    if measurement.run is None or measurement.isothermal is None or not measurement.segments:
        raise FitError(f"{measurement.meta.source.path}: no isothermal hold to fit")
    seg = measurement.segments[measurement.isothermal]
    t = np.asarray(measurement.run.time, dtype=float)
    T = np.asarray(measurement.run.temperature, dtype=float)
    held = T[seg.start:seg.stop]
    held = held[np.isfinite(held)]
    T_ref = float(np.median(held)) if held.size else float(seg.temperature)
    noise = 1.4826 * float(np.median(np.abs(held - T_ref))) if held.size else 0.0
    tol = max(float(tolerance), 4.0 * noise)
    if at is not None:
        if not (math.isfinite(at) and t[0] <= at <= t[seg.stop - 1]):
            raise FitError(f"{measurement.meta.source.path}: hold start {at:g} s is outside "
                           f"the run up to the end of the hold ({t[0]:g}-{t[seg.stop - 1]:g} s)")
        i = int(np.searchsorted(t, at, side="left"))
        method = f"given: the first reading at or after {at:g} s"
    else:
        i = seg.start
        while i > 0 and abs(T[i - 1] - T_ref) <= tol:
            i -= 1
        method = f"first reading within {tol:.3g} K of the hold temperature"
    cross = float(t[i])
    if i > 0 and abs(T[i - 1] - T_ref) > tol and T[i] != T[i - 1]:
        level = T_ref - tol if T[i - 1] < T_ref else T_ref + tol
        cross = float(t[i - 1] + (t[i] - t[i - 1]) * (level - T[i - 1]) / (T[i] - T[i - 1]))
    return {"index": i, "time_s": float(t[i]), "method": method, "tolerance_K": tol,
            "loader_start_s": float(t[seg.start]), "setpoint_reached_s": cross,
            "temperature_K": float(T[i]), "hold_temperature_K": T_ref}


#: Activation energy used to bring the last degrees of the approach to the hold temperature
#: onto the hold's time scale, J/mol: the paper's 55 kJ/mol for solvent escape (§4). It only
#: weighs readings within the hold tolerance, so a 30 % error in it moves C1 by < 1e-4.
Q_EQUIVALENT = 55e3


def equivalent_time(t, T, T_hold: float, Q: float = Q_EQUIVALENT) -> np.ndarray:
    """Equivalent isothermal time at T_hold: ∫₀ᵗ exp(−(Q/R)(1/T − 1/T_hold)) dt′, s.

    First-order escape at a rate A(T(t)) is Eq. 14 in this time exactly, so readings still
    settling onto the hold temperature (a lagging specimen, controller ripple) enter the fit at
    their own rate. Non-finite temperatures count at T_hold. Trapezoidal rule between readings.
    """
    t = np.asarray(t, dtype=float)
    T = np.where(np.isfinite(T), T, T_hold)
    w = solvent_rate(T, Q, 1.0, T_hold)  # A(T)/A(T_hold), Eq. 14's Arrhenius rate
    return np.concatenate([[0.0], np.cumsum(0.5 * np.diff(t) * (w[1:] + w[:-1]))]) + t[0]


def fit_tga(measurement, *, window: float | None = 3600.0, offset: bool = True,
            hold_start_s: float | None = None) -> FitResult:
    """Fit Eq. 14 to the isothermal hold of a TGA run.

    Parameters
    ----------
    measurement : TGAIsothermal
        A loaded run with its hold identified (``measurement.hold()``).
    window : float or None, optional
        Seconds from the start of the hold to fit (default 3600 s, the paper's first hour;
        None: the whole hold).
    offset : bool, optional
        Fit the additive ``offset`` of :func:`fit_solvent_escape` (default True, see Notes).
    hold_start_s : float, optional
        Seconds from the start of the run at which the hold starts; default: found from the
        temperature readings (:func:`hold_start`).

    Returns
    -------
    FitResult
        As :func:`fit_solvent_escape`, with ``details`` adding the hold start (``hold_start``,
        from :func:`hold_start`), the hold temperature (nominal and mean measured, K), the
        residual solvent (mean and SD of the loss over the last 10 % of the hold), the source
        path and SHA-256, and the rows used and dropped.

    Raises
    ------
    FitError
        As :func:`fit_solvent_escape`, or when the measurement has no hold.

    Notes
    -----
    The loss is relative to the mass at the start of the hold,
    w_loss = 1 − m(t)/m(t₀), with t from the start of the hold t₀ (PHYSICS.md §2), found by
    :func:`hold_start`, as the equivalent isothermal time at the hold temperature
    (:func:`equivalent_time`, which differs from t only while the specimen settles): the
    solvent that leaves during the heating ramp is not in C1, so the
    fitted C1 is the paper's C1 reduced by the ramp's loss. m(t₀) is the reading at t₀; its
    balance noise shifts every loss value by the same amount. With the default ``offset=True``
    the fit absorbs that shift in the nuisance parameter ``offset``: on synthetic holds a
    2-parameter fit was biased by up to ~14 stderr in A, the 3-parameter fit has calibrated
    z-scores. C1 stays relative to the reading m(t₀).

    ``residual_solvent`` is instead relative to the initial mass (1 − m/m_initial over the
    last 10 % of the hold), i.e. all the solvent released by the end of the run;
    ``residual_solvent_hold`` is the same tail relative to m(t₀). Rows whose time or mass
    fraction is not finite are dropped and listed by file line.
    """
    start = hold_start(measurement, at=hold_start_s)
    seg = measurement.segments[measurement.isothermal]
    run = measurement.run
    sl = slice(start["index"], seg.stop)
    hold = dataclasses.replace(
        run, lines=run.lines[sl], time=run.time[sl] - run.time[start["index"]],
        temperature=run.temperature[sl], mass=run.mass[sl], mass_fraction=run.mass_fraction[sl])
    src = measurement.meta.source
    label = f"{src.path} ({seg.nominal - ZERO_CELSIUS:.1f} °C hold)"
    t = np.asarray(hold.time, dtype=float)
    frac = np.asarray(hold.mass_fraction, dtype=float)
    lines = np.asarray(hold.lines)
    n_hold = int(lines.size)
    ok = np.isfinite(t) & np.isfinite(frac)
    dropped = [{"line": int(ln), "reason": "time or mass not finite"} for ln in lines[~ok]]
    if lines.size:
        # rows the loader already dropped inside the hold (O1: every dropped row, by line)
        lo, hi = int(lines.min()), int(lines.max())
        dropped += [{"line": int(d.line), "reason": d.reason} for d in measurement.meta.dropped
                    if lo <= d.line <= hi]
        dropped.sort(key=lambda d: d["line"])
    if not ok.any():
        raise FitError(f"{label}: no finite mass values in the hold")
    t, frac, lines = t[ok], frac[ok], lines[ok]
    ref = float(frac[0])
    loss = 1.0 - frac / ref
    t_eq = equivalent_time(t, np.asarray(hold.temperature, dtype=float)[ok],
                           start["hold_temperature_K"])
    res = fit_solvent_escape(t_eq, loss, window=window, name=label, offset=offset)
    n_tail = max(1, math.ceil(_PLATEAU_FRACTION * t.size))
    tail_total = 1.0 - frac[-n_tail:]
    tail_hold = loss[-n_tail:]
    used = (t_eq <= window) if window is not None else np.ones(t.size, dtype=bool)
    T_meas = np.asarray(hold.temperature, dtype=float)[ok]
    details = dict(res.details)
    details.update({
        "hold_start": start,
        "hold_temperature_nominal_K": float(seg.nominal),
        "hold_temperature_mean_K": float(np.nanmean(T_meas)),
        "hold_temperature_mean_in_window_K": float(np.nanmean(T_meas[used])),
        "hold_duration_s": float(t[-1]),
        "hold_segment": int(measurement.isothermal),
        "reference_mass_fraction": ref,
        "residual_solvent": float(np.mean(tail_total)),
        "residual_solvent_sd": float(np.std(tail_total, ddof=1)) if n_tail > 1 else None,
        "residual_solvent_hold": float(np.mean(tail_hold)),
        "residual_solvent_hold_sd": float(np.std(tail_hold, ddof=1)) if n_tail > 1 else None,
        "residual_solvent_points": n_tail,
        "residual_solvent_t_range_s": [float(t[-n_tail]), float(t[-1])],
        # Eq. 14 puts 95 % of C1 out by A t = 3: is the tail a plateau by the fitted rate?
        "plateau_reached": bool(res.values["A"] * float(t[-n_tail]) >= 3.0),
        "source_path": src.path,
        "source_sha256": src.sha256,
        "source_format": src.format,
        "rows_hold": n_hold,
        "rows_used": int(used.sum()),
        "rows_used_lines": [int(lines[used][0]), int(lines[used][-1])],
        "rows_dropped": dropped,
    })
    return FitResult(
        model=res.model, values=res.values, stderr=res.stderr, units=res.units,
        names=res.names, covariance=res.covariance, statistics=res.statistics,
        flags=res.flags, success=res.success, message=res.message,
        details=json_safe(details), lmfit_result=res.lmfit_result, derived=res.derived,
    )
