"""Solvent escape during isothermal TGA holds (paper Eq. 14, PHYSICS.md §2).

Synthetic runs from :mod:`plgafit.synth` (MaterialTruth: C1 = 0.017, Q = 55 kJ/mol,
A = 5e-4 1/s at 55 °C), written as plgafit tidy CSV into a temporary folder and read back with
:func:`plgafit.io.load`, so the fitter sees exactly what a user's file gives it.

The exact truth of a hold. The generator integrates dw/dt = A(T)(C1 − w) from the start of the
run, so at run time t ≥ t_ramp the loss relative to the initial mass is
C1 (1 − exp(−I(t))) with I(t) = I_ramp + A_hold (t − t_ramp). The fitter's loss is relative to
the first reading of the hold (run time t_s ≥ t_ramp, mass fraction ref), and its time starts at
t_s, hence

    loss(τ) = offset + C1_hold (1 − exp(−A_hold τ)),   C1_hold = C1 exp(−I(t_s)) / ref,

exactly, with offset = (ref − true fraction at t_s)/ref the balance noise of that first reading.
"""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import pytest

from plgafit import synth
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import ConvergenceWarning, FitError
from plgafit.fitting import FitResult
from plgafit.fitting.solvent import fit_solvent_escape, guess_start
from plgafit.fitting.tga import fit_tga
from plgafit.fitting.trust import trust_check
from plgafit.io import load
from plgafit.models.solvent import solvent_loss, solvent_loss_jacobian

#: One fixed seed per hold temperature; the tests are deterministic.
HOLDS = {50.0: 11, 55.0: 12, 65.0: 13}
#: Balance noise of the generator as a mass fraction: 1 µg on 20 mg.
NOISE = 1e-9 / 20e-6


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """{hold °C: (synthetic data, loaded measurement, file path)}."""
    folder = tmp_path_factory.mktemp("tga")
    out = {}
    for T_c, seed in HOLDS.items():
        data = synth.generate("tga_isothermal", seed=seed, hold_temperature=T_c + ZERO_CELSIUS)
        rec = synth.write(data, folder / f"tga_{T_c:.0f}C.csv", "plgafit_tidy")
        out[T_c] = (data, load(rec.path), rec.path)
    return out


def exact_truth(data, measurement) -> dict[str, float]:
    """C1_hold, A and offset of the hold as the fitter defines them (module docstring).

    The hold starts at the first reading within 0.5 K of the hold temperature (index i):
    C1_hold is the solvent left there, C1 e^{-I(t_i)}, relative to the mass there, with
    I(t) = ∫ A(T(s)) ds of the generator's ramp and hold.
    """
    p = data.steps[0].params
    i = fit_tga(measurement).details["hold_start"]["index"]
    t_i = float(measurement.run.time[i])
    if t_i >= p["ramp_time"]:
        I_i = p["ramp_rate_integral"] + p["solvent_rate"] * (t_i - p["ramp_time"])
    else:  # still on the ramp, within 0.5 K of the end: integrate its own rate there
        I_i = p["ramp_rate_integral"] - p["solvent_rate"] * (p["ramp_time"] - t_i)
    ref = float(measurement.run.mass_fraction[i])
    true_frac = float(data.steps[0].true["mass_fraction"][i])
    return {
        "C1": p["solvent_C1"] * math.exp(-I_i) / ref,
        "A": p["solvent_rate"],
        "offset": (ref - true_frac) / ref,
        "C1_paper_prime": p["solvent_C1"] * math.exp(-p["ramp_rate_integral"]),
    }


@pytest.mark.parametrize("T_c", sorted(HOLDS))
def test_recovers_exact_truth(runs, T_c):
    data, m, _ = runs[T_c]
    res = fit_tga(m)
    truth = exact_truth(data, m)
    assert isinstance(res, FitResult)
    assert res.success, res.message
    assert res.flags == ()
    assert res.names == ("C1", "A", "offset")
    # Within 3 reported stderr: a correct stderr puts a Gaussian estimate this far out with
    # probability 0.27 %. The seeds are fixed (measured here |z| ≤ 1.4); over 40 other seeds
    # per temperature the z-scores had mean |·| ≤ 0.12, SD 0.83-1.17 and |z| ≤ 2.9: the
    # stderr are calibrated.
    for k in ("C1", "A", "offset"):
        z = (res.values[k] - truth[k]) / res.stderr[k]
        assert abs(z) < 3.0, f"{T_c} °C {k}: z = {z:.2f}"
    # The stderr are those of a balance with 5e-5 noise: A to 0.15-0.4 % in the first hour.
    assert 1e-4 < res.stderr["A"] / res.values["A"] < 1e-2
    # The hold starts within one 6 s reading of the set point (the end of the programmed
    # ramp): C1 is the paper's C1·exp(−I_ramp) to A × 6 s ≤ 0.6 % (it was 1-3 % low when the
    # hold started where the loader's 1-minute rate smoothing put it, about 30 s late).
    p = data.steps[0].params
    start = res.details["hold_start"]
    assert -1.0 < start["time_s"] - p["ramp_time"] <= 6.0
    assert start["loader_start_s"] - start["time_s"] > 20.0  # what the loader gives
    assert res.values["C1"] == pytest.approx(truth["C1_paper_prime"], rel=6.0 * p["solvent_rate"])
    # The derived time constant is 1/A with the first-order stderr.
    assert res.values["time_constant"] == 1.0 / res.values["A"]
    assert res.stderr["time_constant"] == pytest.approx(
        res.stderr["A"] / res.values["A"] ** 2, rel=1e-12)
    assert res.uvars["time_constant"].std_dev == pytest.approx(res.stderr["time_constant"],
                                                               rel=1e-9)


def test_arrhenius_ordering(runs):
    # A rises with temperature (55 kJ/mol: 3.7e-4, 5e-4, 9e-4 1/s at 50/55/65 °C).
    A = [fit_tga(runs[T][1]).values["A"] for T in sorted(HOLDS)]
    assert A[0] < A[1] < A[2]


def _hold_time(m, res):
    """Times of the hold from the fit's hold start (the equivalent time differs from them
    only while the specimen settles, by less than a reading here)."""
    i, seg = res.details["hold_start"]["index"], m.segments[m.isothermal]
    return m.run.time[i:seg.stop] - m.run.time[i]


def test_default_window_is_first_hour(runs):
    _, m, _ = runs[55.0]
    res = fit_tga(m)
    time = _hold_time(m, res)
    assert res.details["window_s"] == 3600.0
    assert res.details["t_range_s"][1] <= 3600.0
    # the window is in equivalent time, which may move the reading at 3600 s across it
    assert abs(res.details["rows_used"] - int(np.sum(time <= 3600.0))) <= 1
    assert res.statistics["ndata"] == res.details["rows_used"]
    assert res.details["rows_outside_window"] == time.size - res.details["rows_used"]


def test_window_none_uses_everything(runs):
    data, m, _ = runs[55.0]
    first_hour = fit_tga(m)
    res = fit_tga(m, window=None)
    time = _hold_time(m, res)
    truth = exact_truth(data, m)
    assert res.success
    assert res.details["window_s"] is None
    assert res.statistics["ndata"] == time.size
    assert res.details["rows_outside_window"] == 0
    # equivalent time: the specimen's last readings of the ramp are within 0.5 K, so it
    # lags the clock by under a second over 8 h
    assert res.details["t_range_s"][1] == pytest.approx(time[-1], abs=1.0)
    # 8 h instead of 1 h: a tighter C1 (the plateau is measured), still around the same truth
    # (3 stderr, as above).
    assert res.stderr["C1"] < first_hour.stderr["C1"]
    for k in ("C1", "A"):
        assert abs(res.values[k] - truth[k]) < 3.0 * res.stderr[k]


def test_window_longer_than_data_is_flagged(runs):
    # A window reaching past the end of the hold (8 h) is cut by the data: "window edge".
    res = fit_tga(runs[50.0][1], window=1e5)
    assert res.success
    assert "window edge" in res.flags


@pytest.mark.parametrize("T_c", sorted(HOLDS))
def test_residual_solvent_plateau(runs, T_c):
    data, m, _ = runs[T_c]
    res = fit_tga(m)
    d = res.details
    seg = m.segments[m.isothermal]
    n = d["residual_solvent_points"]
    true_frac = np.asarray(data.steps[0].true["mass_fraction"][seg.start:seg.stop])
    truth = float(np.mean(1.0 - true_frac[-n:]))
    # The mean of n = 480 readings with 5e-5 noise: 4 standard errors (~1e-5) is a
    # 6e-5 chance for a correct estimate.
    assert d["residual_solvent"] == pytest.approx(truth, abs=4.0 * NOISE / math.sqrt(n))
    # The SD of the tail is the balance noise (a plateau: the model changes < 1e-6 there).
    assert d["residual_solvent_sd"] == pytest.approx(NOISE, rel=0.15)
    # ... and after 8 h the plateau is the material's C1 = 0.017 (paper: ~1.7 %), to 0.1 %.
    assert d["residual_solvent"] == pytest.approx(data.truth.solvent_C1, rel=1e-3)
    assert d["plateau_reached"] is True


def test_details_record_the_hold_and_source(runs):
    data, m, path = runs[65.0]
    res = fit_tga(m)
    d = res.details
    seg = m.segments[m.isothermal]
    # The nominal temperature is the loader's: without a programmed set point in the file
    # (tidy CSV has none) the median rounded to 0.5 K; this run's specimen is 0.31 K cool,
    # so 64.5 °C. Within 0.5 K of the programme either way.
    assert d["hold_temperature_nominal_K"] == seg.nominal
    assert abs(d["hold_temperature_nominal_K"] - (65.0 + ZERO_CELSIUS)) <= 0.5
    # The measured mean includes the generator's per-run offset (SD 0.1 K) and 0.02 K noise.
    assert d["hold_temperature_mean_K"] == pytest.approx(
        data.steps[0].params["temperature"], abs=0.01)
    assert d["source_path"] == str(path)
    assert d["source_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    i = d["hold_start"]["index"]
    assert d["rows_hold"] == seg.stop - i
    assert d["rows_dropped"] == []
    first, last = d["rows_used_lines"]
    assert first == int(m.run.lines[i])
    assert last - first + 1 == d["rows_used"]  # consecutive file lines in tidy CSV
    assert d["reference_mass_fraction"] == float(m.run.mass_fraction[i])
    json.dumps(res.summary())  # JSON-safe throughout (O1)
    assert "solvent_escape" in res.report()


def test_reproducible_bit_for_bit(runs, tmp_path):
    # N14: the same input twice, and the same seed regenerated and re-read, give identical
    # numbers (==, not approx).
    _, m, _ = runs[50.0]
    a, b = fit_tga(m), fit_tga(m)
    again = synth.generate("tga_isothermal", seed=HOLDS[50.0],
                           hold_temperature=50.0 + ZERO_CELSIUS)
    c = fit_tga(load(synth.write(again, tmp_path / "again.csv", "plgafit_tidy").path))
    for other in (b, c):
        assert dict(other.values) == dict(a.values)
        assert dict(other.stderr) == dict(a.stderr)
        assert np.array_equal(other.covariance, a.covariance)
        assert other.statistics["nfev"] == a.statistics["nfev"]


def test_plain_arrays_two_parameter_fit():
    # fit_solvent_escape on noisy arrays with the loss truly 0 at t = 0 (no offset needed):
    # the 2-parameter Eq. 14 recovers the truth within 3 stderr (as above).
    rng = np.random.default_rng(5)
    t = np.arange(0.0, 3600.0 + 1, 6.0)
    y = solvent_loss(t, 0.017, 5e-4) + rng.normal(0.0, NOISE, t.size)
    res = fit_solvent_escape(t, y, name="plain")
    assert res.success and res.flags == ()
    assert res.names == ("C1", "A")
    assert dict(res.units) == {"C1": "1", "A": "1/s", "time_constant": "s"}
    assert abs(res.values["C1"] - 0.017) < 3 * res.stderr["C1"]
    assert abs(res.values["A"] - 5e-4) < 3 * res.stderr["A"]
    # Weights: a constant sigma changes nothing but the scale of chi-square (relative
    # weights, covariance scaled by RSS/dof); absolute sigma = the noise gives stderr within
    # the sampling scatter of the residual SD (redchi ≈ 1 ± 0.06 for 600 points).
    wres = fit_solvent_escape(t, y, sigma=NOISE)
    assert wres.values["A"] == pytest.approx(res.values["A"], rel=1e-9)
    assert wres.stderr["A"] == pytest.approx(res.stderr["A"], rel=1e-7)
    ares = fit_solvent_escape(t, y, sigma=NOISE, absolute_sigma=True)
    assert ares.stderr["A"] == pytest.approx(res.stderr["A"], rel=0.1)
    assert ares.details["covariance_scaling"].startswith("none")


def test_exact_fit():
    # N8: noise-free data: "exact fit", stderr zero to rounding, no NaN, and the correlated
    # variables still build (no 0/0).
    t = np.linspace(0.0, 3600.0, 61)
    res = fit_solvent_escape(t, solvent_loss(t, 0.017, 5e-4))
    assert res.success
    assert "exact fit" in res.flags
    assert "parameter not significant" not in res.flags
    assert res.values["A"] == pytest.approx(5e-4, rel=1e-12)  # rounding level
    for k in ("C1", "A"):
        assert math.isfinite(res.stderr[k]) and res.stderr[k] <= 1e-12 * res.values[k]
    assert np.all(np.isfinite(res.correlation))
    assert res.uvars["A"].nominal_value == res.values["A"]


# ---- errors (BAD_INPUTS.md F1, V9, V11) -----------------------------------------------------


def test_two_points_is_an_error():
    with pytest.raises(FitError, match=r"need ≥ 3 points for a 2-parameter fit \(dof ≥ 1\); got 2"):
        fit_solvent_escape([0.0, 60.0], [0.0, 0.001])


def test_window_leaving_too_few_points_is_an_error():
    t = np.array([0.0, 600.0, 4000.0, 5000.0])
    with pytest.raises(FitError, match=r"got 2 within the window t ≤ 3600 s"):
        fit_solvent_escape(t, [0.0, 0.001, 0.002, 0.003])


@pytest.mark.parametrize("value", [0.0, 0.01])
def test_constant_signal_is_not_identifiable(value):
    t = np.linspace(0.0, 3600.0, 61)
    with pytest.raises(FitError, match="model not identifiable: the loss is constant"):
        fit_solvent_escape(t, np.full(t.size, value), name="flat run")


def test_identical_times_are_not_identifiable():
    with pytest.raises(FitError, match="model not identifiable: all 5 times are identical"):
        fit_solvent_escape(np.full(5, 60.0), [0.0, 0.1, 0.2, 0.3, 0.4])


@pytest.mark.parametrize("sigma", [0.0, -1e-5, math.nan, math.inf])
def test_bad_scalar_sigma(sigma):
    t = np.linspace(0.0, 3600.0, 61)
    with pytest.raises(FitError, match="sigma must be finite and > 0"):
        fit_solvent_escape(t, solvent_loss(t, 0.017, 5e-4), sigma=sigma)


def test_bad_sigma_in_an_array_names_the_index():
    t = np.linspace(0.0, 3600.0, 61)
    sigma = np.full(t.size, 5e-5)
    sigma[7] = 0.0
    with pytest.raises(FitError, match=r"found 0\.0 at index 7 \(1 invalid value\(s\)\)"):
        fit_solvent_escape(t, solvent_loss(t, 0.017, 5e-4), sigma=sigma)


@pytest.mark.parametrize(
    ("t", "loss", "match"),
    [
        ([0.0, 1.0, math.nan], [0.0, 0.1, 0.2], "non-finite time"),
        ([0.0, 1.0, 2.0], [0.0, math.inf, 0.2], "non-finite loss"),
        ([-1.0, 1.0, 2.0], [0.0, 0.1, 0.2], "negative time"),
        ([0.0, 1.0, 2.0], [0.0, 0.1], "equal length"),
    ],
)
def test_bad_arrays(t, loss, match):
    with pytest.raises(FitError, match=match):
        fit_solvent_escape(t, loss)


@pytest.mark.parametrize("start", [{"C1": 0.017, "A": -1.0}, {"C1": math.nan, "A": 1e-4},
                                   {"C1": 0.017}, (0.017,)])
def test_bad_start(start):
    t = np.linspace(0.0, 3600.0, 61)
    with pytest.raises(FitError, match="start"):
        fit_solvent_escape(t, solvent_loss(t, 0.017, 5e-4), start=start)


# ---- overflow / underflow (V3) and refusals (N2, N10) ---------------------------------------


def test_model_never_overflows():
    # exp(−A t) with A t = −1e6 (a negative trial rate) or 1e6: finite, no warning (the pytest
    # configuration turns warnings into errors).
    t = np.array([0.0, 1e3, 1e6])
    assert np.all(np.isfinite(solvent_loss(t, 0.017, -1.0)))
    assert np.all(np.isfinite(solvent_loss_jacobian(t, 0.017, -1.0)))
    assert solvent_loss(t, 0.017, 1.0)[-1] == 0.017
    assert solvent_loss_jacobian(t, 0.017, 1.0)[-1, 1] == 0.0  # underflowed, exactly 0


def _assert_refused(res: FitResult):
    assert not res.success
    assert "not trustworthy: singular jacobian" in res.flags
    assert "covariance undefined" in res.flags
    assert res.covariance is None
    assert all(v is None for v in res.stderr.values())
    assert all(not math.isnan(v) for v in res.values.values())
    assert res.message.startswith("not trustworthy")
    json.dumps(res.summary())  # a refused fit still reports (O3)


def test_escape_faster_than_sampling_is_refused():
    # A t = 60 000 at the first sample after t = 0: the data are a step, exp(−A t) underflows
    # to 0 at every t > 0, A has no effect at all → refused, never a NaN "success".
    t = np.linspace(0.0, 3600.0, 61)
    with pytest.warns(ConvergenceWarning, match="A has no effect"):
        res = fit_solvent_escape(t, solvent_loss(t, 0.017, 1e3))
    _assert_refused(res)
    assert res.details["no_effect"] == ["A"]


def test_start_with_underflowing_exponential_is_refused():
    # Start A = 1e6 1/s: exp(−A t) = 0 at every t > 0, so ∂/∂A = 0 and the solver cannot move
    # A; the result is refused and A flagged "at start" (N10).
    rng = np.random.default_rng(2)
    t = np.linspace(0.0, 3600.0, 61)
    y = solvent_loss(t, 0.017, 5e-4) + rng.normal(0.0, NOISE, t.size)
    with pytest.warns(ConvergenceWarning):
        res = fit_solvent_escape(t, y, start={"C1": 0.017, "A": 1e6})
    _assert_refused(res)
    assert "at start" in res.flags
    assert res.values["A"] == 1e6


def test_rate_too_slow_to_separate_is_refused():
    # A straight line (A t ≪ 1 throughout): only C1·A is determined and Eq. 14 has no finite
    # least-squares minimum (the line is its limit A → 0, C1 → ∞). The fit drifts along that
    # valley until its evaluation budget runs out and is refused, not reported.
    t = np.linspace(0.0, 3600.0, 61)
    with pytest.warns(ConvergenceWarning, match="not converged|tolerances"):
        res = fit_solvent_escape(t, 1e-6 * t)
    assert not res.success
    assert "not trustworthy: not converged" in res.flags
    assert res.covariance is None
    assert all(v is None for v in res.stderr.values())


def test_rate_barely_separable_is_not_significant():
    # The same line with noise whose curvature happens to be concave (seed 3): a finite
    # minimum exists, far outside the data (C1 ≈ 1.3, A ≈ 8e-7 1/s), with stderr > value.
    # That is a fit, but flagged "parameter not significant" (measured: C1 = 1.31 ± 1.63).
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 3600.0, 61)
    y = 1e-6 * t + rng.normal(0.0, 5e-6, t.size)
    res = fit_solvent_escape(t, y)
    assert res.success
    assert "parameter not significant" in res.flags
    assert res.stderr["C1"] > res.values["C1"]


def test_trust_check_flags_at_start_and_non_finite():
    t = np.linspace(0.0, 3600.0, 61)
    J = solvent_loss_jacobian(t, 0.017, 5e-4)
    ok = trust_check(J, {"C1": 0.017, "A": 5e-4}, start={"C1": 0.01, "A": 5e-4})
    assert ok.trustworthy and ok.flags == ("at start",)
    bad = trust_check(J, [0.017, 5e-4], residual=np.r_[np.nan, np.zeros(60)])
    assert not bad.trustworthy
    assert bad.flags == ("not trustworthy: non-finite residual",)
    stuck = trust_check(J, [0.017, 5e-4], converged=False)
    assert stuck.flags == ("not trustworthy: not converged",)


def test_tga_drops_non_finite_rows_and_lists_them(runs):
    # A NaN mass reading inside the hold is dropped, listed by its file line, and the fit
    # goes on (O1). The hold is rebuilt with one NaN in the mass fraction column.
    import dataclasses

    _, m, _ = runs[55.0]
    seg = m.segments[m.isothermal]
    frac = np.array(m.run.mass_fraction)
    k = seg.start + 100
    frac[k] = np.nan
    run = dataclasses.replace(m.run, mass_fraction=frac)
    broken = dataclasses.replace(m, run=run)
    res = fit_tga(broken)
    assert res.success
    assert res.details["rows_dropped"] == [
        {"line": int(m.run.lines[k]), "reason": "time or mass not finite"}]
    assert res.details["rows_hold"] == seg.stop - res.details["hold_start"]["index"]
    assert res.details["rows_used"] == fit_tga(m).details["rows_used"] - 1


@pytest.mark.parametrize("t_max", [3600.0, 8 * 3600.0])
def test_automatic_start_is_robust(t_max):
    # Ten times the synthetic balance noise (3 % of C1) plus one 0.05 spike: the automatic
    # start stays within 20 % of the truth (measured over 5 seeds: ≤ 13 % on the first hour,
    # which does not reach the plateau; ≤ 1 % on 8 h), and the fit from it succeeds.
    rng = np.random.default_rng(4)
    t = np.arange(0.0, t_max + 1.0, 6.0)
    y = solvent_loss(t, 0.017, 3.7e-4) + rng.normal(0.0, 10 * NOISE, t.size)
    y[50] += 0.05
    g = guess_start(t, y)
    assert g["C1"] == pytest.approx(0.017, rel=0.2)
    assert g["A"] == pytest.approx(3.7e-4, rel=0.2)
    res = fit_solvent_escape(t, y, window=None)
    assert res.success
    assert res.details["start_method"] == "automatic"


def test_hold_start_is_found_from_the_readings_and_can_be_given(runs):
    data, m, _ = runs[65.0]
    auto = fit_tga(m).details["hold_start"]
    # the first reading within 0.5 K of the hold, which the generator's ideal ramp reaches
    # at the end of the programmed ramp (48 s at 50 °C/min from 25 °C)
    i = auto["index"]
    assert abs(m.run.temperature[i] - auto["hold_temperature_K"]) <= 0.5
    assert abs(m.run.temperature[i - 1] - auto["hold_temperature_K"]) > 0.5
    assert auto["setpoint_reached_s"] <= auto["time_s"]
    given = fit_tga(m, hold_start_s=auto["loader_start_s"])
    assert given.details["hold_start"]["method"].startswith("given")
    assert given.details["hold_start"]["index"] == m.segments[m.isothermal].start
    # starting δ late gives C1 e^{-Aδ} exactly (memoryless): the loader's start, about 30 s
    # late, is 2.7 % low at 65 °C; within the two fits' stderr of that
    A = data.steps[0].params["solvent_rate"]
    delta = auto["loader_start_s"] - auto["time_s"]
    ref = fit_tga(m)
    expected = ref.values["C1"] * math.exp(-A * delta)
    assert given.values["C1"] == pytest.approx(expected, abs=4 * ref.stderr["C1"])
    with pytest.raises(FitError, match="outside the run"):
        fit_tga(m, hold_start_s=1e9)


def _hold_truth(data, protocol, truth, index):
    """C1 at reading ``index`` by independent quadrature of A(T(t)) on the true temperature."""
    from scipy.integrate import quad

    step = data.steps[0]
    p = step.params
    T_hold = step.params["temperature"] - p["temperature_offset"]
    t_i = float(step.true["time"][index])
    rate = lambda s: float(truth.solvent_rate(protocol.tga_temperature(s, T_hold)  # noqa: E731
                                              + p["temperature_offset"]))
    kink = [p["ramp_time"]] if p["ramp_time"] < t_i else None
    integral = quad(rate, 0.0, t_i, points=kink, limit=400)[0]
    return (truth.solvent_C1 * math.exp(-integral) / float(step.true["mass_fraction"][index]),
            p["solvent_rate"])


@pytest.mark.slow
def test_tga_stderr_coverage_on_realistic_heating_ramps(tmp_path):
    """C1 and A lie within 2 stderr of the truth in 90-99 % of 160 holds unlike the example.

    The holds vary the specimen's thermal lag (0-30 s: a real pan settles onto the set point
    over tens of seconds), the heating rate (10-50 °C/min), the hold temperature (45-70 °C),
    the sampling (2-10 s), C1 (0.5-4 %), A (2e-4 to 1.5e-3 1/s at 55 °C) and the balance noise
    (0.3-5 µg). The truth is the solvent left at the reading where the fit starts the hold, by
    quadrature of the generator's A(T(t)). With 160 holds the binomial SD of a 95.4 % rate is
    1.7 %: a calibrated stderr leaves 90-99 % with probability < 1e-3; before the hold start
    was found from the readings C1 was 1-3 % low against stderrs of 0.05-0.2 %.
    """
    from plgafit.synth import MaterialTruth, NoiseModel, Protocol

    rng = np.random.default_rng(2026)
    hits = {"C1": [], "A": []}
    for k in range(160):
        protocol = Protocol(tga_lag=float(rng.choice([0.0, 5.0, 15.0, 30.0])),
                            tga_dt=float(rng.choice([2.0, 6.0, 10.0])),
                            tga_rate=float(rng.uniform(10.0, 50.0)) / 60.0, tga_hold=4 * 3600.0)
        truth = MaterialTruth(solvent_C1=float(rng.uniform(0.005, 0.04)),
                              solvent_A_ref=float(np.exp(rng.uniform(np.log(2e-4),
                                                                     np.log(1.5e-3)))))
        noise = NoiseModel(mass_abs=float(rng.choice([0.3e-9, 1e-9, 5e-9])))
        data = synth.generate("tga_isothermal", truth=truth, protocol=protocol, noise=noise,
                              seed=5000 + k,
                              hold_temperature=float(rng.uniform(45.0, 70.0)) + ZERO_CELSIUS)
        m = load(synth.write(data, tmp_path / f"h{k}.csv", "plgafit_tidy").path)
        res = fit_tga(m)
        C1, A = _hold_truth(data, protocol, truth, res.details["hold_start"]["index"])
        hits["C1"].append(abs(res.values["C1"] - C1) <= 2 * res.stderr["C1"])
        hits["A"].append(abs(res.values["A"] - A) <= 2 * res.stderr["A"])
    rates = {k: float(np.mean(v)) for k, v in hits.items()}
    assert all(0.90 <= r <= 0.99 for r in rates.values()), rates


def test_a_start_at_the_minimum_keeps_its_stderr():
    # BAD_INPUTS N10, the other side of "at start": started exactly at the least-squares
    # minimum, the solver has nowhere to go and ends at its start. The Jacobian there has full
    # rank, so the point is a true minimum and its stderr is the one from any other start
    # (rel 1e-6: the two covariances are evaluated at minima that agree to the solver's 1e-15
    # tolerances, and the stderr is a square root of their curvature)
    rng = np.random.default_rng(5)
    t = np.linspace(0.0, 3600.0, 61)
    y = solvent_loss(t, 0.017, 5e-4) + rng.normal(0.0, NOISE, t.size)
    free = fit_solvent_escape(t, y)
    stuck = fit_solvent_escape(t, y, start={k: free.values[k] for k in ("C1", "A")})
    # "at start" is set when the solver ends bitwise at its start: scipy 1.17 does, scipy
    # 1.11 (CI's lowest) takes one step of rounding size; either way the fit is a success at
    # the same minimum (1e-9: the solvers' 1e-15 tolerances on a 2-parameter problem)
    assert set(stuck.flags) <= {"at start"} and stuck.success
    for k in ("C1", "A"):
        assert stuck.values[k] == pytest.approx(free.values[k], rel=1e-9), k
        assert stuck.stderr[k] == pytest.approx(free.stderr[k], rel=1e-6), k
