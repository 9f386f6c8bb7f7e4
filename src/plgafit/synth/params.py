"""What the synthetic generator is told: the material, the test protocol and the instrument noise.

All three are frozen dataclasses in SI units (temperatures in K, times in s, masses in kg,
moduli in Pa; contact angles in degrees, the unit of the material card). Their defaults are
the paper's dry PLGA 50:50 and the paper's protocol (PHYSICS.md §1-2, paper Table 1 and §2.3).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from datetime import datetime

import numpy as np

from plgafit.constants import GAMMA_WATER, ZERO_CELSIUS
from plgafit.models.arrhenius import tau
from plgafit.models.solvent import solvent_rate
from plgafit.models.surface_tension import berthelot_gamma

__all__ = ["MaterialTruth", "NoiseModel", "Protocol"]


def _celsius(*values: float) -> tuple[float, ...]:
    return tuple(round(v + ZERO_CELSIUS, 10) for v in values)


@dataclass(frozen=True)
class MaterialTruth:
    """The material the synthetic instrument measures: the paper's unannealed dry PLGA.

    Attributes
    ----------
    E_s : float
        SLS arm modulus, Pa. Table 1: (1.6 ± 0.3) × 10³ MPa.
    E_r : float
        Partially relaxed modulus E_r = E_m, Pa. Table 1: 1.5 ± 0.5 MPa.
    Q_s : float
        Activation energy of τ_s, J/mol. Table 1: 250 ± 29 kJ/mol.
    tau_s0 : float
        Pre-exponential of τ_s, s. Paper §3.4.2: (6.6 ± 0.8) × 10⁻⁴⁴ s.
    Q_m : float
        Activation energy of τ_m, J/mol. Table 1: 206 ± 6 kJ/mol.
    tau_m0 : float
        Pre-exponential of τ_m, s. Paper §3.4.1: (6.4 ± 0.2) × 10⁻³² s.
    contact_angle : float
        Mean water contact angle, degrees. Paper §3.4.3: 71.8 ± 1.4°.
    contact_angle_sd : float
        Drop-to-drop (spot-to-spot) standard deviation of the contact angle, degrees.
    gamma_w : float
        Surface tension of water, N/m (72.70 mN/m, paper §3.4.3).
    solvent_C1 : float
        Residual solvent weight fraction, 1 (about 1.7 %, paper §4).
    solvent_Q : float
        Activation energy of solvent escape, J/mol (55 ± 1.3 kJ/mol, paper §4).
    solvent_A_ref : float
        Rate constant A of Eq. 14 at ``solvent_T_ref``, 1/s. 5.0e-4 1/s at 55 °C is a choice of
        this project (the paper gives only the activation energy); it gives about 3.7e-4 1/s
        at 50 °C and 9e-4 1/s at 65 °C, so that most solvent leaves within 2 h as in Fig. S1.
    solvent_T_ref : float
        Reference temperature of ``solvent_A_ref``, K.
    """

    E_s: float = 1.6e9
    E_r: float = 1.5e6
    Q_s: float = 250e3
    tau_s0: float = 6.6e-44
    Q_m: float = 206e3
    tau_m0: float = 6.4e-32
    contact_angle: float = 71.8
    contact_angle_sd: float = 1.4
    gamma_w: float = GAMMA_WATER
    solvent_C1: float = 0.017
    solvent_Q: float = 55e3
    solvent_A_ref: float = 5.0e-4
    solvent_T_ref: float = 55.0 + ZERO_CELSIUS

    def tau_s(self, T):
        """SLS relaxation time τ_s(T), s (paper §3.4.2, Arrhenius in log space)."""
        return tau(T, self.Q_s, self.tau_s0)

    def tau_m(self, T):
        """Flow relaxation time τ_m(T), s (paper Eq. 2)."""
        return tau(T, self.Q_m, self.tau_m0)

    def solvent_rate(self, T):
        """Rate constant A(T) of Eq. 14, 1/s."""
        return solvent_rate(T, self.solvent_Q, self.solvent_A_ref, self.solvent_T_ref)

    @property
    def gamma(self) -> float:
        """Surface tension of the film by Eq. 10 at the mean contact angle, N/m."""
        return float(berthelot_gamma(self.contact_angle, self.gamma_w))

    def to_dict(self) -> dict[str, float]:
        """The fields as a JSON-safe dict (SI units, contact angles in degrees)."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Protocol:
    """The test programme of paper §2.3, as the synthetic instruments run it.

    Attributes
    ----------
    relaxation_temperatures : tuple of float
        Stress-relaxation temperatures, K (40, 45, …, 65 °C).
    relaxation_strain : float
        Held strain, 1 (3 %).
    relaxation_rise_time : float
        Time over which the strain is applied, s (5 ms).
    relaxation_dt : float
        Sampling interval, s (0.01 s).
    relaxation_tau_multiple : float
        Each test lasts this many τ_m(T) ...
    relaxation_max_duration : float
        ... but no longer than this, s.
    log_thin_after : float or None
        If set, keep every sample up to this time (s) and then only about
        ``log_points_per_decade`` samples per decade of time. ``None`` keeps every sample.
    log_points_per_decade : int
        Density of the thinned tail.
    dma_frequency : float
        Frequency of the DMA temperature ramp, Hz (1 Hz).
    dma_amplitude : float
        Strain amplitude of all oscillatory tests, 1 (0.1 %).
    dma_T_start, dma_T_end : float
        Temperature range of the ramp, K (25-70 °C).
    dma_rate : float
        Heating rate, K/s (3 °C/min).
    dma_T_step : float
        Temperature interval between stored ramp points, K (0.25 K).
    dma_samples : int
        Number of specimens ramped (3), one file each.
    sweep_f_min, sweep_f_max : float
        Frequency range of the sweeps, Hz (0.001-99 Hz).
    sweep_points_per_decade : int
        Log spacing of the sweep (5 per decade, ascending).
    sweep_temperatures : tuple of float
        Sweep temperatures, K (25, 30, …, 65 °C).
    sweep_cycles, sweep_min_point_time : float
        Each sweep point takes max(cycles/f, min_point_time) seconds; this sets the time columns.
    sweep_soak : float
        Soak before each sweep temperature, s (adds to the run time).
    contact_samples, contact_spots : int
        Films and drops per film (2 × 4).
    contact_liquid : str
        Probe liquid label.
    contact_temperature : float
        Laboratory temperature of the contact-angle measurement, K (not written to the file).
    tga_mass : float
        Nominal specimen mass, kg (about 20 mg).
    tga_T_start : float
        Start temperature of the TGA run, K (25 °C).
    tga_rate : float
        Heating rate to the hold, K/s (50 °C/min).
    tga_temperatures : tuple of float
        Hold temperatures, K (50, 55, 65 °C), one run each.
    tga_hold : float
        Hold duration, s (8 h).
    tga_dt : float
        Storage interval, s (6 s).
    tga_first_sample : float
        Time of the first stored point after the start of the run, s (0.04 s, as in the real
        Q500 export, whose first time is 6.66667E-4 min).
    tga_lag : float
        Thermal lag of the specimen behind the programmed temperature, s (default 0: the
        specimen follows the programme exactly). A real furnace heating at 50 °C/min brings
        the pan to the set point over tens of seconds: with a lag τ the specimen obeys
        dT/dt = (T_programme − T)/τ and approaches the hold exponentially.
    run_date : datetime
        Date and time written into the file headers.
    """

    relaxation_temperatures: tuple[float, ...] = _celsius(40, 45, 50, 55, 60, 65)
    relaxation_strain: float = 0.03
    relaxation_rise_time: float = 5e-3
    relaxation_dt: float = 0.01
    relaxation_tau_multiple: float = 6.0
    relaxation_max_duration: float = 3600.0
    log_thin_after: float | None = None
    log_points_per_decade: int = 200
    dma_frequency: float = 1.0
    dma_amplitude: float = 1e-3
    dma_T_start: float = 25.0 + ZERO_CELSIUS
    dma_T_end: float = 70.0 + ZERO_CELSIUS
    dma_rate: float = 3.0 / 60.0
    dma_T_step: float = 0.25
    dma_samples: int = 3
    sweep_f_min: float = 1e-3
    sweep_f_max: float = 99.0
    sweep_points_per_decade: int = 5
    sweep_temperatures: tuple[float, ...] = _celsius(25, 30, 35, 40, 45, 50, 55, 60, 65)
    sweep_cycles: float = 3.0
    sweep_min_point_time: float = 5.0
    sweep_soak: float = 300.0
    contact_samples: int = 2
    contact_spots: int = 4
    contact_liquid: str = "water"
    contact_temperature: float = 23.0 + ZERO_CELSIUS
    tga_mass: float = 20e-6
    tga_T_start: float = 25.0 + ZERO_CELSIUS
    tga_rate: float = 50.0 / 60.0
    tga_temperatures: tuple[float, ...] = _celsius(50, 55, 65)
    tga_hold: float = 8 * 3600.0
    tga_dt: float = 6.0
    tga_first_sample: float = 0.04
    tga_lag: float = 0.0
    run_date: datetime = datetime(2023, 6, 26, 13, 34, 19)

    def relaxation_duration(self, T: float, truth: MaterialTruth) -> float:
        """Length of the relaxation test at nominal temperature ``T``, s."""
        duration = self.relaxation_tau_multiple * float(truth.tau_m(T))
        return min(duration, self.relaxation_max_duration)

    def relaxation_times(self, T: float, truth: MaterialTruth) -> np.ndarray:
        """Sample times of the relaxation test at ``T``, s from the start of the strain rise.

        Samples fall on the grid k·dt, k = 1, 2, …, so the first is one interval after the start
        of the rise; with ``log_thin_after`` set, the tail keeps the grid points nearest to a
        geometric sequence of about ``log_points_per_decade`` per decade, and the last point.
        """
        dt = self.relaxation_dt
        n = max(1, round(self.relaxation_duration(T, truth) / dt))
        k = np.arange(1, n + 1)
        t_thin = self.log_thin_after
        if t_thin is not None and n * dt > t_thin:
            dense = k[k * dt <= t_thin]
            decades = math.log10(n * dt / t_thin)
            m = int(decades * self.log_points_per_decade) + 1
            targets = t_thin * np.logspace(0.0, decades, m)
            tail = np.clip(np.round(targets / dt).astype(np.int64), 1, n)
            k = np.unique(np.concatenate([dense, tail, [n]]))
        return k * dt

    def tga_temperature(self, t, T_hold: float) -> np.ndarray:
        """Specimen temperature of the TGA run at times ``t`` (s), K, before any offset.

        The programme heats at ``tga_rate`` from ``tga_T_start`` to ``T_hold`` and holds; with
        ``tga_lag`` = τ > 0 the specimen follows it through a first-order lag, in closed form:
        T0 + r(t − τ(1 − e^{−t/τ})) on the ramp, T_hold − rτ(1 − e^{−t_r/τ}) e^{−(t − t_r)/τ}
        after it (t_r the end of the programmed ramp).
        """
        t = np.asarray(t, dtype=float)
        r, T0 = self.tga_rate, self.tga_T_start
        t_r = (T_hold - T0) / r
        tau = self.tga_lag
        if tau <= 0.0:
            return np.minimum(T0 + r * t, T_hold)
        ramp = T0 + r * (t + tau * np.expm1(-t / tau))
        after = T_hold + r * tau * np.expm1(-t_r / tau) * np.exp(-np.maximum(t - t_r, 0.0) / tau)
        return np.where(t <= t_r, ramp, after)

    def sweep_frequencies(self) -> np.ndarray:
        """Sweep frequencies, Hz, ascending, as TRIOS steps a logarithmic sweep.

        f_min·10^(k/n) for every k below f_max, then f_max itself (so the last interval is
        shorter): 0.001, 0.00158, …, 39.8, 63.1, 99 Hz. The real ARES-G2 export in
        ``realdata/hermes-rheo-trios`` (0.1-20 Hz, 7 per decade) is stepped the same way.
        """
        n = self.sweep_points_per_decade
        k_max = math.ceil(n * math.log10(self.sweep_f_max / self.sweep_f_min) - 1e-9)
        f = self.sweep_f_min * 10.0 ** (np.arange(k_max) / n)
        return np.append(f, self.sweep_f_max)

    def dma_temperatures(self) -> np.ndarray:
        """Programmed temperatures of the stored ramp points, K."""
        n = round((self.dma_T_end - self.dma_T_start) / self.dma_T_step) + 1
        return self.dma_T_start + self.dma_T_step * np.arange(n)

    def to_dict(self) -> dict[str, object]:
        """The fields as a JSON-safe dict (tuples as lists, the date in ISO format)."""
        d = dataclasses.asdict(self)
        d["run_date"] = self.run_date.isoformat()
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


@dataclass(frozen=True)
class NoiseModel:
    """How the synthetic instruments deviate from the truth. Every random draw is seeded.

    Transducer noise is Gaussian and independent from point to point. Where it has an absolute
    and a relative part, the two add in quadrature: SD = sqrt(abs² + (rel·|y|)²), evaluated on
    the true value y (see :meth:`stress_sd`, :meth:`modulus_sd`, :meth:`mass_sd`).

    Attributes
    ----------
    stress_abs : float
        Absolute stress noise of the relaxation test, Pa (20 Pa).
    stress_rel : float
        Relative stress noise, 1 (0.2 %).
    strain_abs : float
        Noise of the measured strain columns (relaxation strain, oscillation amplitude), 1
        (1e-6, i.e. 1e-4 %). The modulus column is the measured stress divided by the measured
        strain, as the instrument software computes it.
    dma_modulus_abs : float
        Absolute noise of E' and E'', Pa (10 Pa).
    dma_modulus_rel : float
        Relative noise of E' and E'', drawn independently for each, 1 (0.5 %). The tan δ
        column is the ratio of the noisy E'' and E'.
    mass_abs : float
        TGA balance noise, kg (1 µg).
    angle_reading_sd : float
        Noise of each side (left, right) of a drop's fitted contact angle, degrees (0.3°).
    sample_modulus_sd : float
        Specimen-to-specimen scatter: each specimen multiplies E_s and E_r by independent
        log-normal factors exp(N(0, sd²)) (0.05, about 5 %). Every relaxation temperature and
        every DMA ramp is a fresh specimen; one specimen runs all frequency sweeps.
    sample_angle_sd : float
        Film-to-film offset of the contact angle, degrees (0.5°), on top of the drop-to-drop
        scatter ``MaterialTruth.contact_angle_sd``.
    sample_mass_rel : float
        Relative scatter of the TGA specimen mass about ``Protocol.tga_mass`` (2 %).
    temperature_offset_sd : float
        Per-run (per-step) offset of the true specimen temperature from the set point, K (0.1 K).
        The physics is evaluated at the offset temperature.
    temperature_noise_sd : float
        Point-to-point noise of the measured temperature column about the true specimen
        temperature, K (0.02 K).
    finite_rise : bool
        Model the finite strain rise of the relaxation test (``Protocol.relaxation_rise_time``)
        with :func:`plgafit.models.viscoelastic.ramp_relaxation_stress`. When False the strain
        is an ideal step at t = 0. In both cases t = 0 is the start of the strain change.
    """

    stress_abs: float = 20.0
    stress_rel: float = 2e-3
    strain_abs: float = 1e-6
    dma_modulus_abs: float = 10.0
    dma_modulus_rel: float = 5e-3
    mass_abs: float = 1e-9
    angle_reading_sd: float = 0.3
    sample_modulus_sd: float = 0.05
    sample_angle_sd: float = 0.5
    sample_mass_rel: float = 0.02
    temperature_offset_sd: float = 0.1
    temperature_noise_sd: float = 0.02
    finite_rise: bool = True

    @classmethod
    def none(cls, finite_rise: bool = True) -> NoiseModel:
        """A noise model with every random term zero (no scatter, jitter or transducer noise).

        Parameters
        ----------
        finite_rise : bool, optional
            Keep the deterministic finite strain rise (default) or use an ideal step.
        """
        zeros = {f.name: 0.0 for f in dataclasses.fields(cls) if f.name != "finite_rise"}
        return cls(**zeros, finite_rise=finite_rise)

    def stress_sd(self, stress):
        """Declared SD of the measured stress about the true stress ``stress`` (Pa), Pa."""
        return np.hypot(self.stress_abs, self.stress_rel * np.abs(stress))

    def modulus_sd(self, modulus):
        """Declared SD of a measured dynamic modulus (E' or E'') about its true value, Pa."""
        return np.hypot(self.dma_modulus_abs, self.dma_modulus_rel * np.abs(modulus))

    def mass_sd(self, mass):
        """Declared SD of the measured TGA mass, kg (absolute only)."""
        return np.full_like(np.asarray(mass, dtype=float), self.mass_abs)

    def to_dict(self) -> dict[str, float | bool]:
        """The fields as a JSON-safe dict."""
        return dataclasses.asdict(self)
