"""Issue 3's refusal list: each case ends in a clear error or a flagged result, never a silent
number. One test per case and fitter, through the public API."""

from __future__ import annotations

import math

import numpy as np
import pytest

from plgafit import fit_arrhenius, fit_contact_angle, fit_solvent_escape
from plgafit.constants import ZERO_CELSIUS, R
from plgafit.errors import FitError, PlgafitWarning
from plgafit.fitting.dma import fit_loss_peak
from plgafit.models.viscoelastic import plga_loss, plga_storage
from plgafit.types import FrequencySweepStep


def test_fewer_points_than_parameters():
    with pytest.raises(FitError, match="temperature"):
        fit_arrhenius([323.15], [127.0])  # 1 point, 2 parameters
    with pytest.raises(FitError):
        fit_solvent_escape([0.0, 60.0], [0.0, 0.001])  # 2 points, 2 parameters, 0 dof
    with pytest.raises(FitError):
        fit_contact_angle([71.8])


def test_constant_signal():
    with pytest.raises(FitError, match="not identifiable"):
        fit_arrhenius([313.15, 323.15, 333.15], [5.0, 5.0, 5.0])
    with pytest.raises(FitError, match="not identifiable"):
        fit_solvent_escape(np.linspace(0, 3600, 50), np.full(50, 0.01))


def test_temperature_in_the_wrong_unit_is_flagged():
    T_C = np.array([40.0, 50.0, 65.0])  # °C given where K is expected
    tau = 6.4e-32 * np.exp(206e3 / (R * (T_C + ZERO_CELSIUS)))
    with pytest.warns(PlgafitWarning, match="look like °C"):
        res = fit_arrhenius(T_C, tau)
    assert "suspect unit" in res.flags
    with pytest.raises(FitError):
        fit_arrhenius(T_C - 100.0, tau)  # T <= 0 K is an error


def test_frequency_sweep_with_no_peak_in_range():
    # Dry PLGA at 55 °C: the loss peak is near 390 Hz (PHYSICS.md §1), beyond a 99 Hz sweep.
    T = 55.0 + ZERO_CELSIUS
    tau_s = 6.6e-44 * math.exp(250e3 / (R * T))
    tau_m = 6.4e-32 * math.exp(206e3 / (R * T))
    f = np.geomspace(1e-3, 99.0, 26)
    w = 2 * math.pi * f
    Ep, Epp = plga_storage(w, 1.6e9, 1.5e6, tau_s, tau_m), plga_loss(w, 1.6e9, 1.5e6, tau_s,
                                                                      tau_m)
    step = FrequencySweepStep(name="55 C", nominal_temperature=T, lines=np.arange(26) + 2,
                              frequency=f, storage=Ep, loss=Epp, tan_delta=Epp / Ep,
                              temperature=np.full(26, T))
    p = fit_loss_peak(step)
    assert p["in_range"] is False and "edge" in p["reason"]
    assert "tau_s" not in p  # nothing invented


@pytest.mark.parametrize(("cov", "message"), [
    # eigenvalues 3 and −1: not a covariance (uncertainties #101 would accept it)
    (np.array([[1.0, 2.0], [2.0, 1.0]]), "not positive semi-definite"),
    (np.array([[1.0, 0.5], [0.0, 1.0]]), "not a symmetric matrix"),
])
def test_a_covariance_that_is_not_one_is_a_fit_error(cov, message):
    # BAD_INPUTS N13: a PlgafitError, so the CLI reports it in one line (exit 1, not 3)
    from plgafit.errors import PlgafitError
    from plgafit.fitting._result import correlated

    with pytest.raises(FitError, match=message) as caught:
        correlated({"a": 1.0, "b": 2.0}, cov, ("a", "b"))
    assert isinstance(caught.value, PlgafitError)
