"""The fitters under noise from 0 to 20 %, outliers, missing segments and wrong starts (issue 10).

The property for every input: a result whose numbers are finite, or a ``PlgafitError`` (a
``FitError`` saying why) — never another exception, never a NaN that escapes, never a numpy
warning. Where the data obey the model (no outliers, no gaps), the truth also lies within the
stated uncertainty: the relaxation and solvent fitters scale their stderr by the scatter, so
20 % noise must give a wide interval, not a wrong one.

References: the paper's model (Eq. 13 via :mod:`plgafit.models`) with Table 1's parameters,
and Eq. 14 with the paper's dry-film solvent kinetics.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from plgafit.constants import ZERO_CELSIUS, R
from plgafit.errors import PlgafitError, PlgafitWarning
from plgafit.fitting.dma import fit_loss_peak
from plgafit.fitting.relaxation import fit_relaxation_step
from plgafit.fitting.solvent import fit_solvent_escape
from plgafit.models.solvent import solvent_loss
from plgafit.models.viscoelastic import plga_loss, plga_relaxation_modulus, plga_storage
from plgafit.types import FrequencySweepStep, RelaxationStep

E_S, E_R = 1.6e9, 1.5e6  # paper Table 1
NOISE = [0.0, 0.01, 0.05, 0.2]
DAMAGE = ["none", "outliers", "gap"]


def tau_s(T):
    return 6.6e-44 * math.exp(250e3 / (R * T))


def tau_m(T):
    return 6.4e-32 * math.exp(206e3 / (R * T))


def _damaged(values: np.ndarray, damage: str, rng) -> np.ndarray:
    """``values`` with 1 % of them ×10 (spikes), or with a contiguous 20 % set to NaN."""
    out = values.copy()
    if damage == "outliers":
        out[rng.choice(out.size, max(1, out.size // 100), replace=False)] *= 10.0
    elif damage == "gap":
        a = int(rng.integers(0, int(0.8 * out.size)))
        out[a:a + out.size // 5] = np.nan
    return out


def _outcome(fn, *args, **kwargs):
    """The fitter's result, or the PlgafitError it raised; numpy warnings stay errors."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        try:
            return fn(*args, **kwargs)
        except PlgafitError as exc:
            return exc


def _relaxation(T, noise, damage, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(1, int(5 * tau_m(T) / 0.01) + 1) * 0.01
    if t.size > 20000:  # log-thinned tail, as the shipped data
        t = np.unique(np.concatenate([t[t <= 10], np.geomspace(10, t[-1], 600)]))
    E = plga_relaxation_modulus(t, E_S, E_R, tau_s(T), tau_m(T))
    E = E * (1 + noise * rng.standard_normal(t.size)) + 700.0 * rng.standard_normal(t.size)
    E = _damaged(E, damage, rng)
    keep = np.isfinite(E)  # a gap is rows the instrument did not record
    t, E = t[keep], E[keep]
    return RelaxationStep(name=f"{T - ZERO_CELSIUS:.0f} C", nominal_temperature=T,
                          lines=np.arange(t.size) + 2, time=t, stress=E * 0.03,
                          strain=np.full(t.size, 0.03), modulus=E,
                          temperature=np.full(t.size, T), nominal_strain=0.03)


@pytest.mark.parametrize("damage", DAMAGE)
@pytest.mark.parametrize("noise", NOISE)
def test_relaxation_fit_is_finite_or_refused_and_covers_the_truth(noise, damage):
    T = 50.0 + ZERO_CELSIUS
    for seed in range(3):
        out = _outcome(fit_relaxation_step, _relaxation(T, noise, damage, seed))
        if isinstance(out, PlgafitError):
            continue
        assert math.isfinite(out["tau_m"]) and out["tau_m"] > 0
        assert math.isfinite(out["ln_tau_m_stderr"]) and out["ln_tau_m_stderr"] >= 0
        if damage == "none":
            # 5 stderr: a 1-in-1.7-million miss for a calibrated stderr, so a failure here
            # is an uncertainty that is too small, not bad luck
            z = abs(math.log(out["tau_m"] / tau_m(T))) / out["ln_tau_m_stderr"]
            assert z < 5, (noise, seed, z)


def _sweep(T, noise, damage, seed):
    rng = np.random.default_rng(seed)
    f = np.geomspace(0.001, 99.0, 60)
    w = 2 * math.pi * f
    Ep = plga_storage(w, E_S, E_R, tau_s(T), tau_m(T)) * (1 + noise * rng.standard_normal(60))
    Epp = plga_loss(w, E_S, E_R, tau_s(T), tau_m(T)) * (1 + noise * rng.standard_normal(60))
    Epp = _damaged(Epp, damage, rng)
    keep = np.isfinite(Epp)
    return FrequencySweepStep(
        name=f"{T - ZERO_CELSIUS:.0f} C", nominal_temperature=T, lines=np.arange(60)[keep] + 2,
        frequency=f[keep], storage=Ep[keep], loss=Epp[keep], tan_delta=(Epp / Ep)[keep],
        temperature=np.full(int(keep.sum()), T))


@pytest.mark.parametrize("damage", DAMAGE)
@pytest.mark.parametrize("noise", NOISE)
def test_loss_peak_is_finite_out_of_range_or_refused(noise, damage):
    # 45 °C puts the SLS loss peak (ω τ_1 ≈ 1) inside 0.001-99 Hz
    T = 45.0 + ZERO_CELSIUS
    for seed in range(3):
        out = _outcome(fit_loss_peak, _sweep(T, noise, damage, seed))
        if isinstance(out, PlgafitError) or not out["in_range"]:
            continue
        assert math.isfinite(out["tau_s"]) and out["tau_s"] > 0
        assert math.isfinite(out["ln_tau_s_stderr"]) and out["ln_tau_s_stderr"] >= 0


@pytest.mark.parametrize("start", [None, (0.01, 1e-3), (1e3, 1e3), (1e-9, 1e-9)],
                         ids=["guessed", "near", "far-high", "far-low"])
@pytest.mark.parametrize("damage", DAMAGE)
@pytest.mark.parametrize("noise", NOISE)
def test_solvent_fit_from_any_start_is_finite_or_refused(noise, damage, start):
    # Eq. 14 with C1 = 2.2 %, A = 1/(12 min) (the paper's dry film at 55 °C, order of
    # magnitude); noise relative to C1
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 3600.0, 6.0)
    C1, A = 0.022, 1 / 720.0
    loss = solvent_loss(t, C1, A) + noise * C1 * rng.standard_normal(t.size)
    loss = _damaged(loss, damage, rng)
    keep = np.isfinite(loss)
    out = _outcome(fit_solvent_escape, t[keep], loss[keep], start=start)
    if isinstance(out, PlgafitError):
        return
    for k in ("C1", "A"):
        assert math.isfinite(out.values[k]), k
        se = out.stderr[k]
        assert se is None or (math.isfinite(se) and se >= 0), k
    if damage == "none" and out.success and out.stderr["A"] is not None:
        # 5 stderr, as above
        assert abs(out.values["A"] - A) < 5 * out.stderr["A"] + 1e-12
