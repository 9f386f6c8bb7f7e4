"""Relaxation window, DMA Tg and loss peaks, Berthelot: checked against the model itself.

Noise-free data are built here from the paper's model (Eqs. 12-13) and the exact values are
computed independently (a dense evaluation or a closed form), so each fitter is held to what the
physics says, not to its own earlier output.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from plgafit.constants import GAMMA_WATER, ZERO_CELSIUS, R
from plgafit.errors import FitError
from plgafit.fitting.contact_angle import fit_contact_angle
from plgafit.fitting.dma import fit_loss_peak, tg_from_ramp
from plgafit.fitting.relaxation import fit_relaxation_step
from plgafit.models.viscoelastic import plga_loss, plga_relaxation_modulus, plga_storage
from plgafit.types import FrequencySweepStep, RelaxationStep

E_S, E_R = 1.6e9, 1.5e6  # paper Table 1


def tau_s(T):
    return 6.6e-44 * math.exp(250e3 / (R * T))


def tau_m(T):
    return 6.4e-32 * math.exp(206e3 / (R * T))


def _relaxation_step(T, noise_rel=0.0, noise_abs=0.0, seed=0, duration=None):
    tm = tau_m(T)
    t = np.arange(1, int((duration or 5 * tm) / 0.01) + 1) * 0.01
    if t.size > 20000:  # log-thin the tail as the shipped data do
        t = np.unique(np.concatenate([t[t <= 10], np.geomspace(10, t[-1], 600)]))
    E = plga_relaxation_modulus(t, E_S, E_R, tau_s(T), tm)
    rng = np.random.default_rng(seed)
    E = E * (1 + noise_rel * rng.standard_normal(t.size)) + noise_abs * rng.standard_normal(t.size)
    return RelaxationStep(name=f"{T - ZERO_CELSIUS:.0f} C", nominal_temperature=T,
                          lines=np.arange(t.size) + 2, time=t, stress=E * 0.03,
                          strain=np.full(t.size, 0.03), modulus=E,
                          temperature=np.full(t.size, T), nominal_strain=0.03)


@pytest.mark.parametrize("celsius", [40.0, 50.0, 65.0])
def test_relaxation_window_recovers_tau_m_and_E_r_from_the_model(celsius):
    T = celsius + ZERO_CELSIUS
    # Realistic noise (0.2 % relative, 700 Pa absolute, the synthetic dataset's levels) so that
    # the noise model and the window have something to estimate.
    res = fit_relaxation_step(_relaxation_step(T, 2e-3, 700.0, seed=int(celsius)))
    # The window must lie after the SLS drop: at its start the SLS term E_s e^{-t/τ1} is
    # within 3σ of the noise there, σ_E = √(700² + (0.002 E_r)²) Pa.
    t0 = res["window_s"][0]
    sigma = math.hypot(700.0, 2e-3 * E_R)
    assert E_S * math.exp(-t0 / tau_s(T)) < 3 * sigma
    # τ_m within 4 reported stderr (the stderr is scaled by the reduced chi-square).
    z = math.log(res["tau_m"] / tau_m(T)) / res["ln_tau_m_stderr"]
    assert abs(z) < 4.0, z
    assert res["E_m"] == pytest.approx(E_R, rel=5 * res["E_m_stderr"] / res["E_m"])
    assert abs(res["curvature_z"]) < 4.0  # a straight log plot


def test_relaxation_window_ends_before_the_noise_floor():
    T = 55.0 + ZERO_CELSIUS
    res = fit_relaxation_step(_relaxation_step(T, 2e-3, 700.0, seed=3, duration=10 * tau_m(T)))
    t1 = res["window_s"][1]
    # The end: where E falls to about 10x the 700 Pa floor (E_r e^{-t/τ_m} = 7 kPa).
    t_expected = tau_m(T) * math.log(E_R / 7e3)
    assert t1 == pytest.approx(t_expected, rel=0.15)  # the floor is estimated from the data


def test_relaxation_needs_points():
    step = _relaxation_step(65 + ZERO_CELSIUS)
    short = RelaxationStep(name="x", nominal_temperature=step.nominal_temperature,
                           lines=step.lines[:5], time=step.time[:5], stress=step.stress[:5],
                           strain=step.strain[:5], modulus=step.modulus[:5],
                           temperature=step.temperature[:5], nominal_strain=0.03)
    with pytest.raises(FitError, match="need at least"):
        fit_relaxation_step(short)


def _ramp(omega=2 * math.pi, T0=298.15, T1=343.15, n=181):
    T = np.linspace(T0, T1, n)
    ts = np.array([tau_s(x) for x in T])
    tm = np.array([tau_m(x) for x in T])
    Ep = plga_storage(omega, E_S, E_R, ts, tm)
    Epp = plga_loss(omega, E_S, E_R, ts, tm)
    return T, Ep, Epp, Epp / Ep


def _model_peak(fn, lo, hi):
    res = minimize_scalar(lambda T: -fn(T), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-6})
    return res.x


def test_tg_peaks_match_a_dense_evaluation_of_the_model():
    T, Ep, Epp, tan = _ramp()
    out = tg_from_ramp(T, Ep, Epp, tan)
    w = 2 * math.pi
    loss_peak = _model_peak(lambda x: plga_loss(w, E_S, E_R, tau_s(x), tau_m(x)), 300, 320)
    tan_peak = _model_peak(lambda x: plga_loss(w, E_S, E_R, tau_s(x), tau_m(x))
                           / plga_storage(w, E_S, E_R, tau_s(x), tau_m(x)), 310, 330)
    # A parabola through ±1.5 K of a 0.25 K grid: the peaks are not quadratic over 3 K, so
    # 0.1 K (well below the grid spacing) is the accuracy to expect.
    assert out["Tg_loss_modulus_peak"] == pytest.approx(loss_peak, abs=0.1)
    assert out["Tg_tan_delta_peak"] == pytest.approx(tan_peak, abs=0.1)
    # The onset lies before the E'' peak (the E' drop starts first) but within a few K.
    assert loss_peak - 4 < out["Tg_storage_onset"] < loss_peak + 1
    # The glassy plateau: E(0) = E_s + E_r, less the relaxation already under way at 25 °C
    # (E_s/(ωτ_s)² ≈ 0.15 %), so 0.5 %.
    assert out["E0"] == pytest.approx(E_S + E_R, rel=5e-3)
    assert len(out["tan_delta_peaks"]) == 1  # the Table 1 model has a single peak


def test_a_second_mechanism_is_reported_as_a_double_tan_delta_peak():
    T, Ep, Epp, tan = _ramp()
    # Add a second loss mechanism as a Gaussian tan delta peak at 336 K (63 °C), where the main
    # peak has fallen to about 0.3; its height 3 is above the 10 % prominence threshold (1.6).
    bump = 3.0 * np.exp(-0.5 * ((T - 336.0) / 1.5) ** 2)
    out = tg_from_ramp(T, Ep, Epp, tan + bump)
    assert len(out["tan_delta_peaks"]) == 2
    assert out["tan_delta_peaks"][1] == pytest.approx(336.0, abs=0.5)


@pytest.mark.parametrize("seed", range(40))
def test_prominent_maxima_match_scipy_signal_find_peaks(seed):
    # scipy.signal.find_peaks(prominence=...) is the independent reference of the definition;
    # rounded noise makes flat tops and ties, the cases where the two could differ.
    from scipy.signal import find_peaks

    from plgafit.fitting.dma import _prominent_maxima

    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 400))
    x = np.linspace(290.0, 340.0, n)
    y = np.round(np.sin(x / rng.uniform(1, 8)) + rng.normal(0, 0.3, n), int(rng.integers(0, 3)))
    y += 3.0  # positive, as tan delta is: the threshold is a fraction of max(y)
    fraction = float(rng.uniform(0.0, 0.3))
    idx, _ = find_peaks(y, prominence=fraction * float(np.max(y)))
    assert _prominent_maxima(x, y, fraction) == [float(x[i]) for i in idx]


def _sweep(T, n_per_decade=5, f_min=1e-3, f_max=99.0):
    f = np.geomspace(f_min, f_max, int(n_per_decade * math.log10(f_max / f_min)) + 1)
    w = 2 * math.pi * f
    Ep = plga_storage(w, E_S, E_R, tau_s(T), tau_m(T))
    Epp = plga_loss(w, E_S, E_R, tau_s(T), tau_m(T))
    return FrequencySweepStep(name="s", nominal_temperature=T, lines=np.arange(f.size) + 2,
                              frequency=f, storage=Ep, loss=Epp, tan_delta=Epp / Ep,
                              temperature=np.full(f.size, T))


@pytest.mark.parametrize("celsius", [25.0, 35.0, 45.0])
def test_loss_peak_gives_tau_s_of_the_model(celsius):
    T = celsius + ZERO_CELSIUS
    p = fit_loss_peak(_sweep(T))
    assert p["in_range"]
    # Eq. 12b is fitted exactly; the flow dashpot adds E_r/(ωτ_m) ≤ 1e-5 of the peak within a
    # decade of it, which moves the peak by far less than 1e-4.
    assert p["tau_s"] == pytest.approx(tau_s(T), rel=1e-4)
    assert p["E_s"] == pytest.approx(E_S, rel=1e-4)


@pytest.mark.parametrize("celsius", [50.0, 55.0, 65.0])
def test_peak_beyond_the_window_is_no_peak_in_range(celsius):
    # PHYSICS.md §1: the loss peak is at 94 Hz at 50 °C and 390 Hz at 55 °C, beyond 99 Hz's
    # sampling resolution; no τ_s may be invented.
    p = fit_loss_peak(_sweep(celsius + ZERO_CELSIUS))
    assert not p["in_range"] and "tau_s" not in p


def test_berthelot_at_the_papers_angle():
    res = fit_contact_angle([71.8 - 1.4, 71.8, 71.8 + 1.4])
    # Eq. 10 by hand: 72.70 (1 + cos 71.8°)² / 4 = 31.30 mN/m (PHYSICS.md §2).
    assert res.values["gamma"] == pytest.approx(GAMMA_WATER * (1 + math.cos(math.radians(
        71.8))) ** 2 / 4, rel=1e-12)
    assert round(res.values["gamma"] * 1e3, 1) == 31.3
    # Linear propagation: dγ/dθ at 71.8° times the standard error of the mean (1.4/√3).
    h = 1e-6
    g = [GAMMA_WATER * (1 + math.cos(math.radians(71.8 + s))) ** 2 / 4 for s in (-h, h)]
    slope = (g[1] - g[0]) / (2 * h)
    assert res.stderr["gamma"] == pytest.approx(abs(slope) * 1.4 / math.sqrt(3), rel=1e-6)
    # The paper's spread: 1.4° → 1.1 mN/m.
    assert res.details["spread"]["gamma"] * 1e3 == pytest.approx(1.1, abs=0.05)


@pytest.mark.parametrize("angles", [[71.8], [200.0, 70.0], [float("nan"), 70.0]])
def test_berthelot_refuses_bad_angles(angles):
    with pytest.raises(FitError):
        fit_contact_angle(angles)


def test_film_level_uncertainty_with_several_films():
    # Two films whose means differ by 4°, four drops each with 0.1° scatter: the standard error
    # must come from the two film means (2°/√2·√2 ...), not from the tight drops.
    theta = [70.0, 70.1, 69.9, 70.0, 74.0, 74.1, 73.9, 74.0]
    films = ["a"] * 4 + ["b"] * 4
    res = fit_contact_angle(theta, samples=films)
    means = np.array([70.0, 74.0])
    assert res.stderr["contact_angle"] == pytest.approx(means.std(ddof=1) / math.sqrt(2))
    assert res.statistics["nfree"] == 1


@pytest.mark.parametrize("celsius", [25.0, 45.0, 50.0, 65.0])
def test_complex_modulus_fit_recovers_the_model_exactly(celsius):
    from plgafit.fitting.dma import fit_complex_modulus

    T = celsius + ZERO_CELSIUS
    res = fit_complex_modulus(_sweep(T))
    # Noise-free data of the fitted model itself: every parameter to 1e-7 relative (the
    # solver's tolerances are 1e-14 in ln space; 1e-7 leaves room for the conditioning).
    assert res.values["tau_s"] == pytest.approx(tau_s(T), rel=1e-7)
    assert res.values["E_s"] == pytest.approx(E_S, rel=1e-7)
    assert res.values["E_r"] == pytest.approx(E_R, rel=1e-7)
    assert res.values["tau_m"] == pytest.approx(tau_m(T), rel=1e-6)
    # τ_m beyond 10/ω_min (at 25 °C, 8e4 s against 160 s) is flagged as unresolved.
    w_min, w_max = 2 * math.pi * 1e-3, 2 * math.pi * 99.0
    assert ("window edge" in res.flags) == (tau_m(T) * w_min > 10)
    # Noise-free data pin τ_s even from the tails, but beyond the window (50 and 65 °C) the
    # result is flagged: a real sweep's noise would leave it unconstrained.
    assert ("no peak in range" in res.flags) == (not w_min <= 1 / tau_s(T) <= w_max)


def test_complex_modulus_fit_needs_points():
    from plgafit.fitting.dma import fit_complex_modulus

    with pytest.raises(FitError, match="need at least 5"):
        fit_complex_modulus(_sweep(45 + ZERO_CELSIUS), f_min=10.0, f_max=30.0)


@pytest.mark.slow
def test_relaxation_tau_m_coverage_on_strains_and_materials_unlike_the_example(tmp_path):
    """Per-temperature τ_m lies within 2 stderr of the truth in 90-99 % of 300 tests.

    50 datasets of 6 temperatures vary the strain (0.5-5 %), E_r (0.7-4 MPa), τ_m0 and τ_s0
    (×0.3-3 and ×0.1-100 of Table 1: τ_s stays below τ_m/100, the regime of a log-linear
    window), the transducer noise (10-100 Pa plus 0.1-0.5 %) and the specimen scatter. The
    truth is the generator's τ_m at each specimen's true temperature. With 300 tests the
    binomial SD of a 95.4 % rate is 1.2 %, so a calibrated stderr leaves 90-99 % with
    probability < 1e-5. Measured: 95.0 % (z mean +0.01, SD 1.01); before the fixes of issue 8
    (window start judged without the line's own uncertainty, weights from the noisy readings,
    no σ²/2 log correction, the SLS tail kept at the window start) 92.7 % here (z mean +0.13)
    and 35 % at the paper's full 0.01 s sampling (z mean +4.7; now 93 %).

    Q_m, across the 50 datasets, within 2 stderr scaled to its 4 dof as the card does
    (t(4)/z): 50 trials give a binomial SD of 3 %, so 86 % is 3 SD below 95.4 %.
    """
    import math

    from plgafit import synth
    from plgafit.card import coverage_factor
    from plgafit.fitting.relaxation import fit_relaxation
    from plgafit.io import load
    from plgafit.synth import MaterialTruth, NoiseModel, Protocol

    rng = np.random.default_rng(808)
    hits, hits_Q = [], []
    for k in range(50):
        truth = MaterialTruth(E_r=float(rng.uniform(0.7e6, 4e6)),
                              tau_m0=6.4e-32 * float(np.exp(rng.uniform(-1.2, 1.1))),
                              tau_s0=6.6e-44 * float(np.exp(rng.uniform(-2.3, 4.6))))
        noise = NoiseModel(stress_abs=float(rng.uniform(10.0, 100.0)),
                           stress_rel=float(rng.uniform(1e-3, 5e-3)))
        protocol = Protocol(relaxation_strain=float(rng.uniform(0.005, 0.05)),
                            log_thin_after=10.0)
        data = synth.generate("stress_relaxation", truth=truth, protocol=protocol, noise=noise,
                              seed=9000 + k)
        m = load(synth.write(data, tmp_path / f"r{k}.txt", "trios_text").path)
        res = fit_relaxation(m)
        for step, fit in zip(data.steps, res.details["steps"], strict=True):
            hits.append(abs(math.log(fit["tau_m"] / step.params["tau_m"]))
                        <= 2 * fit["ln_tau_m_stderr"])
        k_t = coverage_factor(res.statistics["nfree"])
        hits_Q.append(abs(res.values["Q"] - truth.Q_m) <= 2 * k_t * res.stderr["Q"])
    rate = float(np.mean(hits))
    assert 0.90 <= rate <= 0.99, rate
    assert np.mean(hits_Q) >= 0.86, np.mean(hits_Q)


def test_relaxation_window_starts_after_the_sls_not_where_a_late_line_stalls(tmp_path):
    """At 1 % strain (seed 0) the 45 °C window once started at 892 s: a line fitted to the
    late half, extrapolated back without its own uncertainty, condemned every early reading;
    τ_m came out 2.3 % high at 4 stderr. The SLS is gone after ~13 τ_s = 0.1 s there."""
    import math

    from plgafit import synth
    from plgafit.fitting.relaxation import fit_relaxation
    from plgafit.io import load
    from plgafit.synth import Protocol

    data = synth.generate("stress_relaxation", seed=0,
                          protocol=Protocol(relaxation_strain=0.01, log_thin_after=10.0))
    m = load(synth.write(data, tmp_path / "r.txt", "trios_text").path)
    steps = fit_relaxation(m).details["steps"]
    step, fit = data.steps[1], steps[1]
    assert fit["window_s"][0] < 1.0
    z = math.log(fit["tau_m"] / step.params["tau_m"]) / fit["ln_tau_m_stderr"]
    assert abs(z) < 3.0  # a calibrated stderr: |z| > 3 with probability 0.3 %


def test_a_window_the_sls_never_leaves_is_flagged(tmp_path):
    """τ_s × 1e5 of Table 1 (longer than τ_m from 45 °C up): there is no log-linear window, and
    each such temperature must say so instead of reporting a τ_m 30-60 % low as clean. (At
    40 °C τ_s = 2.2 τ_m and the curve is one exponential of τ_1 = 0.7 τ_m and E ≈ E_s: no
    shape test can tell it from a Maxwell mode.)"""
    from plgafit import synth
    from plgafit.fitting.relaxation import fit_relaxation
    from plgafit.io import load
    from plgafit.synth import MaterialTruth, Protocol

    data = synth.generate("stress_relaxation", seed=0, truth=MaterialTruth(tau_s0=6.6e-39),
                          protocol=Protocol(log_thin_after=10.0))
    m = load(synth.write(data, tmp_path / "r.txt", "trios_text").path)
    steps = fit_relaxation(m).details["steps"]
    bad = {"curved window", "poor fit", "short window"}
    assert all(bad & set(s["flags"]) for s in steps[1:]), [s["flags"] for s in steps]
