"""Physics plus seeded noise: one synthetic measurement as SI arrays per step.

:func:`generate` runs one kind of test on the synthetic material and returns a :class:`SynthData`
whose steps carry the measured arrays (what a file holds, in SI), their noise-free counterparts
and the per-step parameters actually used (after specimen scatter and temperature offset).
Nothing here touches a file; :mod:`plgafit.synth.writers` does that.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.models.solvent import solvent_loss
from plgafit.models.surface_tension import berthelot_gamma
from plgafit.models.viscoelastic import (
    plga_loss,
    plga_prony,
    plga_storage,
    ramp_relaxation_stress,
)
from plgafit.synth.params import MaterialTruth, NoiseModel, Protocol

__all__ = ["KINDS", "SynthData", "SynthStep", "generate"]

#: The measurement kinds the generator produces (the same names as ``plgafit.types.KINDS``).
KINDS = (
    "stress_relaxation",
    "dma_temperature_sweep",
    "dma_frequency_sweep",
    "contact_angle",
    "tga_isothermal",
)

# Gauss-Legendre rule for the solvent-rate integral over the TGA heating ramp. The integrand
# exp(-Q/RT) is smooth and changes by a factor < 20 over the ramp, so 16 nodes are exact to
# rounding.
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(16)


def _freeze(arrays: Mapping[str, np.ndarray]) -> Mapping[str, np.ndarray]:
    out = {}
    for key, value in arrays.items():
        a = np.array(value, copy=True)
        a.setflags(write=False)
        out[key] = a
    return MappingProxyType(out)


@dataclass(frozen=True, eq=False)
class SynthStep:
    """One step of a synthetic measurement.

    Attributes
    ----------
    name : str
        Step name as the files spell it, e.g. ``Stress relaxation (40.0 °C)``.
    nominal_temperature : float
        Set-point temperature, K; NaN for a temperature ramp.
    arrays : Mapping[str, ndarray]
        Measured columns in SI (read-only). Keys by kind: stress_relaxation ``time`` [s],
        ``stress`` [Pa], ``strain`` [1], ``modulus`` [Pa], ``temperature`` [K];
        dma_temperature_sweep ``time``, ``temperature``, ``frequency`` [Hz], ``storage``,
        ``loss`` [Pa], ``tan_delta`` [1]; dma_frequency_sweep the same plus ``run_time`` [s] and
        ``strain`` (amplitude) [1]; contact_angle ``sample``, ``position``, ``liquid`` (str) and
        ``angle_left``, ``angle_right``, ``angle`` [deg]; tga_isothermal ``time`` [s from the
        start of the run], ``temperature``, ``mass`` [kg], ``mass_fraction`` [1].
    true : Mapping[str, ndarray]
        Noise-free counterparts of the noisy columns (same keys where they apply).
    params : Mapping[str, float]
        The parameters the physics used for this step (specimen moduli after scatter, true
        temperature, relaxation times, ...).

    Steps hold arrays and are compared by identity.
    """

    name: str
    nominal_temperature: float
    arrays: Mapping[str, np.ndarray]
    true: Mapping[str, np.ndarray]
    params: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "arrays", _freeze(self.arrays))
        object.__setattr__(self, "true", _freeze(self.true))
        params = {k: float(v) for k, v in self.params.items()}
        object.__setattr__(self, "params", MappingProxyType(params))

    @property
    def n_points(self) -> int:
        """Number of rows."""
        return len(next(iter(self.arrays.values())))


@dataclass(frozen=True, eq=False)
class SynthData:
    """A synthetic measurement: its kind, specimen label, steps and everything that made it.

    Compared by identity (the steps hold arrays).
    """

    kind: str
    sample: str
    steps: tuple[SynthStep, ...]
    truth: MaterialTruth
    protocol: Protocol
    noise: NoiseModel
    seed: int | tuple[int, ...]


def _celsius_label(T: float) -> str:
    return f"{T - ZERO_CELSIUS:.1f} °C"


def _specimen_moduli(truth: MaterialTruth, noise: NoiseModel, rng: np.random.Generator):
    f_s, f_r = np.exp(rng.normal(0.0, noise.sample_modulus_sd, 2))
    return truth.E_s * f_s, truth.E_r * f_r


def _stress_relaxation(truth, protocol, noise, rng):
    steps = []
    strain_set = protocol.relaxation_strain
    rise = protocol.relaxation_rise_time if noise.finite_rise else 0.0
    for T_nom in protocol.relaxation_temperatures:
        E_s, E_r = _specimen_moduli(truth, noise, rng)
        dT = rng.normal(0.0, noise.temperature_offset_sd)
        T = T_nom + dT
        tau_s, tau_m = float(truth.tau_s(T)), float(truth.tau_m(T))
        E, tau = plga_prony(E_s, E_r, tau_s, tau_m)
        t = protocol.relaxation_times(T_nom, truth)
        n = t.size
        stress_true = ramp_relaxation_stress(t, strain_set, rise, E, tau)
        strain_true = strain_set * (np.clip(t / rise, 0.0, 1.0) if rise > 0.0 else np.ones(n))
        stress = stress_true + rng.standard_normal(n) * noise.stress_sd(stress_true)
        strain = strain_true + rng.normal(0.0, noise.strain_abs, n)
        temperature = T + rng.normal(0.0, noise.temperature_noise_sd, n)
        steps.append(
            SynthStep(
                name=f"Stress relaxation ({_celsius_label(T_nom)})",
                nominal_temperature=T_nom,
                arrays={
                    "time": t,
                    "stress": stress,
                    "strain": strain,
                    "modulus": stress / strain,
                    "temperature": temperature,
                },
                true={
                    "time": t,
                    "stress": stress_true,
                    "strain": strain_true,
                    "modulus": stress_true / strain_true,
                    "temperature": np.full(n, T),
                },
                params={
                    "E_s": E_s,
                    "E_r": E_r,
                    "tau_s": tau_s,
                    "tau_m": tau_m,
                    "tau_1": float(tau[0]),
                    "temperature": T,
                    "temperature_offset": dT,
                    "strain": strain_set,
                    "rise_time": rise,
                },
            )
        )
    return tuple(steps)


def _noisy_moduli(storage_true, loss_true, noise, rng):
    n = storage_true.size
    storage = storage_true + rng.standard_normal(n) * noise.modulus_sd(storage_true)
    loss = loss_true + rng.standard_normal(n) * noise.modulus_sd(loss_true)
    return storage, loss


def _dma_temperature_sweep(truth, protocol, noise, rng):
    E_s, E_r = _specimen_moduli(truth, noise, rng)
    dT = rng.normal(0.0, noise.temperature_offset_sd)
    T_prog = protocol.dma_temperatures()
    T = T_prog + dT
    n = T.size
    f = protocol.dma_frequency
    omega = 2.0 * math.pi * f
    tau_s, tau_m = truth.tau_s(T), truth.tau_m(T)
    storage_true = plga_storage(omega, E_s, E_r, tau_s, tau_m)
    loss_true = plga_loss(omega, E_s, E_r, tau_s, tau_m)
    storage, loss = _noisy_moduli(storage_true, loss_true, noise, rng)
    temperature = T + rng.normal(0.0, noise.temperature_noise_sd, n)
    time = (T_prog - protocol.dma_T_start) / protocol.dma_rate
    step = SynthStep(
        name=f"Temperature ramp ({f:.1f} Hz)",
        nominal_temperature=math.nan,
        arrays={
            "time": time,
            "temperature": temperature,
            "frequency": np.full(n, f),
            "storage": storage,
            "loss": loss,
            "tan_delta": loss / storage,
        },
        true={
            "time": time,
            "temperature": T,
            "frequency": np.full(n, f),
            "storage": storage_true,
            "loss": loss_true,
            "tan_delta": loss_true / storage_true,
        },
        params={"E_s": E_s, "E_r": E_r, "temperature_offset": dT, "frequency": f},
    )
    return (step,)


def _dma_frequency_sweep(truth, protocol, noise, rng):
    E_s, E_r = _specimen_moduli(truth, noise, rng)
    f = protocol.sweep_frequencies()
    n = f.size
    omega = 2.0 * math.pi * f
    step_time = np.cumsum(np.maximum(protocol.sweep_cycles / f, protocol.sweep_min_point_time))
    clock = 0.0
    steps = []
    for T_nom in protocol.sweep_temperatures:
        dT = rng.normal(0.0, noise.temperature_offset_sd)
        T = T_nom + dT
        tau_s, tau_m = float(truth.tau_s(T)), float(truth.tau_m(T))
        storage_true = plga_storage(omega, E_s, E_r, tau_s, tau_m)
        loss_true = plga_loss(omega, E_s, E_r, tau_s, tau_m)
        storage, loss = _noisy_moduli(storage_true, loss_true, noise, rng)
        strain = protocol.dma_amplitude + rng.normal(0.0, noise.strain_abs, n)
        temperature = T + rng.normal(0.0, noise.temperature_noise_sd, n)
        clock += protocol.sweep_soak
        run_time = clock + step_time
        clock = float(run_time[-1])
        steps.append(
            SynthStep(
                name=f"Frequency sweep ({_celsius_label(T_nom)})",
                nominal_temperature=T_nom,
                arrays={
                    "run_time": run_time,
                    "time": step_time,
                    "temperature": temperature,
                    "frequency": f,
                    "strain": strain,
                    "storage": storage,
                    "loss": loss,
                    "tan_delta": loss / storage,
                },
                true={
                    "temperature": np.full(n, T),
                    "strain": np.full(n, protocol.dma_amplitude),
                    "storage": storage_true,
                    "loss": loss_true,
                    "tan_delta": loss_true / storage_true,
                },
                params={
                    "E_s": E_s,
                    "E_r": E_r,
                    "tau_s": tau_s,
                    "tau_m": tau_m,
                    "temperature": T,
                    "temperature_offset": dT,
                },
            )
        )
    return tuple(steps)


def _contact_angle(truth, protocol, noise, rng, sample):
    n_s, n_p = protocol.contact_samples, protocol.contact_spots
    offsets = rng.normal(0.0, noise.sample_angle_sd, n_s)
    spread = rng.normal(0.0, truth.contact_angle_sd, (n_s, n_p))
    drop = truth.contact_angle + offsets[:, None] + spread
    sides = drop[..., None] + rng.normal(0.0, noise.angle_reading_sd, (n_s, n_p, 2))
    left, right = sides[..., 0].ravel(), sides[..., 1].ravel()
    labels = [f"{sample}-{i + 1}" for i in range(n_s)]
    theta = drop.ravel()
    params = {"contact_angle": truth.contact_angle, "gamma": truth.gamma}
    params.update({f"offset {label}": off for label, off in zip(labels, offsets, strict=True)})
    step = SynthStep(
        name=f"Contact angle ({protocol.contact_liquid})",
        nominal_temperature=protocol.contact_temperature,
        arrays={
            "sample": np.repeat(labels, n_p),
            "position": np.tile([str(j + 1) for j in range(n_p)], n_s),
            "liquid": np.full(n_s * n_p, protocol.contact_liquid),
            "angle_left": left,
            "angle_right": right,
            "angle": 0.5 * (left + right),
        },
        true={
            "angle_left": theta,
            "angle_right": theta,
            "angle": theta,
            "gamma": berthelot_gamma(theta, truth.gamma_w),
        },
        params=params,
    )
    return (step,)


def _ramp_rate_integral(t, truth, protocol, dT):
    """∫_0^t A(T(s)) ds over the linear heating ramp, by Gauss-Legendre quadrature."""
    s = 0.5 * t[:, None] * (_GL_NODES + 1.0)
    A = truth.solvent_rate(protocol.tga_T_start + protocol.tga_rate * s + dT)
    return 0.5 * t * (A @ _GL_WEIGHTS)


def _lagged_rate_integral(t, truth, protocol, T_hold, dT):
    """∫_0^t A(T(s)) ds for a specimen that lags the programme (Protocol.tga_lag > 0).

    16-point Gauss-Legendre on every sampling interval (T is smooth within one), summed.
    """
    edges = np.concatenate([[0.0], t])
    half = 0.5 * np.diff(edges)
    nodes = (edges[:-1] + half)[:, None] + half[:, None] * _GL_NODES[None, :]
    A = truth.solvent_rate(protocol.tga_temperature(nodes, T_hold) + dT)
    return np.cumsum(half * (A @ _GL_WEIGHTS))


def _tga_isothermal(truth, protocol, noise, rng, T_hold):
    m0 = protocol.tga_mass * (1.0 + rng.normal(0.0, noise.sample_mass_rel))
    dT = rng.normal(0.0, noise.temperature_offset_sd)
    t_ramp = (T_hold - protocol.tga_T_start) / protocol.tga_rate
    t_end = t_ramp + protocol.tga_hold
    n = math.floor((t_end - protocol.tga_first_sample) / protocol.tga_dt) + 1
    t = protocol.tga_first_sample + protocol.tga_dt * np.arange(n)
    T = protocol.tga_temperature(t, T_hold) + dT
    A_hold = float(truth.solvent_rate(T_hold + dT))
    I_ramp = float(_ramp_rate_integral(np.array([t_ramp]), truth, protocol, dT)[0])
    if protocol.tga_lag > 0.0:
        integral = _lagged_rate_integral(t, truth, protocol, T_hold, dT)
    else:
        on_ramp = t < t_ramp
        integral = np.where(on_ramp, 0.0, I_ramp + A_hold * (t - t_ramp))
        integral[on_ramp] = _ramp_rate_integral(t[on_ramp], truth, protocol, dT)
    loss = solvent_loss(integral, truth.solvent_C1, 1.0)  # Eq. 14 with A t → ∫ A dt
    mass_true = m0 * (1.0 - loss)
    mass = mass_true + rng.normal(0.0, noise.mass_abs, n)
    temperature = T + rng.normal(0.0, noise.temperature_noise_sd, n)
    step = SynthStep(
        name=f"Isothermal ({_celsius_label(T_hold)})",
        nominal_temperature=T_hold,
        arrays={"time": t, "temperature": temperature, "mass": mass, "mass_fraction": mass / m0},
        true={"time": t, "temperature": T, "mass": mass_true, "mass_fraction": 1.0 - loss},
        params={
            "initial_mass": m0,
            "solvent_C1": truth.solvent_C1,
            "solvent_rate": A_hold,
            "temperature": T_hold + dT,
            "temperature_offset": dT,
            "ramp_time": t_ramp,
            "ramp_rate_integral": I_ramp,
        },
    )
    return (step,)


def generate(
    kind: str,
    *,
    truth: MaterialTruth | None = None,
    protocol: Protocol | None = None,
    noise: NoiseModel | None = None,
    seed: int | Sequence[int] = 0,
    sample: str = "PLGA-dry",
    hold_temperature: float | None = None,
) -> SynthData:
    """Run one synthetic test and return its steps as SI arrays.

    Parameters
    ----------
    kind : str
        One of :data:`KINDS`.
    truth, protocol, noise : optional
        The material, test programme and noise model (defaults: the paper's dry PLGA, the
        paper's protocol, the default :class:`NoiseModel`).
    seed : int or sequence of int
        Seed of ``numpy.random.default_rng``; the same seed gives the same arrays.
    sample : str, optional
        Specimen label written to the file (contact angles: the prefix of the film labels).
    hold_temperature : float, optional
        tga_isothermal only: the hold temperature, K (default the first of
        ``protocol.tga_temperatures``).

    Returns
    -------
    SynthData

    Notes
    -----
    * stress_relaxation: one step per ``protocol.relaxation_temperatures``, each a fresh
      specimen; stress from :func:`~plgafit.models.viscoelastic.ramp_relaxation_stress` with
      the exact Prony form of Eq. 13.
    * dma_temperature_sweep: one ramp (one specimen) at ``protocol.dma_frequency``; E', E''
      of Eq. 13 evaluated at each point's temperature.
    * dma_frequency_sweep: one step per sweep temperature, one specimen; E', E'' of Eq. 13
      (the SLS of Eq. 12 plus the loss of the flow dashpot near ω ~ 1/τ_m).
    * contact_angle: ``contact_samples`` films × ``contact_spots`` drops.
    * tga_isothermal: one run, heating at ``tga_rate`` then holding; the solvent follows
      dw/dt = A(T(t)) (C1 − w), so the hold follows Eq. 14 with C1 reduced by the loss during
      the ramp, exp(−``ramp_rate_integral``).

    Raises
    ------
    ValueError
        For an unknown kind.
    """
    truth = MaterialTruth() if truth is None else truth
    protocol = Protocol() if protocol is None else protocol
    noise = NoiseModel() if noise is None else noise
    rng = np.random.default_rng(seed)
    if kind == "stress_relaxation":
        steps = _stress_relaxation(truth, protocol, noise, rng)
    elif kind == "dma_temperature_sweep":
        steps = _dma_temperature_sweep(truth, protocol, noise, rng)
    elif kind == "dma_frequency_sweep":
        steps = _dma_frequency_sweep(truth, protocol, noise, rng)
    elif kind == "contact_angle":
        steps = _contact_angle(truth, protocol, noise, rng, sample)
    elif kind == "tga_isothermal":
        T_hold = protocol.tga_temperatures[0] if hold_temperature is None else hold_temperature
        steps = _tga_isothermal(truth, protocol, noise, rng, T_hold)
    else:
        raise ValueError(f"unknown measurement kind {kind!r}; expected one of {', '.join(KINDS)}")
    seed_record = int(seed) if np.ndim(seed) == 0 else tuple(int(s) for s in seed)
    return SynthData(kind, sample, steps, truth, protocol, noise, seed_record)
