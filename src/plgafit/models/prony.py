"""A generalized Maxwell (Prony) series at one temperature: the object every FE export writes.

The paper's material model (Eq. 13), a standard linear solid in series with a flow dashpot,

    E(t) = (E_r + E_s e^{−t/τ_s}) e^{−t/τ_m},

expands *exactly* into the two-term Prony series of paper Fig. 8b,

    E(t) = E_s e^{−t/τ_1} + E_r e^{−t/τ_m},   τ_1 = (1/τ_s + 1/τ_m)^{-1},

with zero long-term modulus (PHYSICS.md §1). :meth:`PronySeries.from_plga` builds it. The paper
writes η_1 = (1/η_s + 1/η_m)^{-1} for the first arm, i.e. τ_1 ≈ η_1/E_s
= (1/τ_s + (E_s/E_r)/τ_m)^{-1}, which is the exact τ_1 only while (E_s/E_r) τ_s ≪ τ_m; it is
1.4 % short at 50 °C. This module uses the exact form.

A series is valid at the one temperature it was evaluated at. The two mechanisms have different
activation energies (250 and 206 kJ/mol, Table 1), so dry PLGA is **not thermorheologically
simple**: no single shift function maps the series to another temperature. Anything that uses one
is an approximation and must say so (every exporter in :mod:`plgafit.export` does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from plgafit.models.viscoelastic import plga_prony, prony_loss, prony_relaxation, prony_storage

__all__ = ["PronySeries"]


def _finite(name: str, value: object) -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"PronySeries: {name} must be a real number; got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"PronySeries: {name} must be finite; got {x!r}")
    return x


@dataclass(frozen=True, kw_only=True)
class PronySeries:
    """Generalized Maxwell relaxation modulus E(t) = E_inf + Σ E_i exp(−t/τ_i) at one temperature.

    Parameters
    ----------
    E : tuple of float
        Term moduli E_i, Pa (≥ 0, finite). One or more terms.
    tau : tuple of float
        Relaxation times τ_i, s (> 0, finite), one per term.
    E_inf : float, optional
        Long-term (equilibrium) modulus, Pa (≥ 0). Default 0: the paper's model flows.
    temperature : float
        Absolute temperature, K, at which the series is exact.
    note : str, optional
        Free text carried into every export (provenance, the card it came from).

    Raises
    ------
    ValueError
        If a modulus is negative or not finite, a relaxation time is not positive and finite,
        ``E`` and ``tau`` differ in length or are empty, the instantaneous modulus is zero, or the
        temperature is not positive and finite. The message names the offending field and value.

    Notes
    -----
    All arguments are keyword-only. ``E`` and ``tau`` are stored as tuples of Python floats, so a
    series is hashable and compares by value. The instantaneous modulus is
    E0 = E(0) = E_inf + Σ E_i; the relative moduli ``g`` = E_i/E0 are what ABAQUS and ANSYS read.

    References
    ----------
    Paper Eq. 13 and Fig. 8b; PHYSICS.md §1 "Prony series".
    """

    E: tuple[float, ...]
    tau: tuple[float, ...]
    E_inf: float = 0.0
    temperature: float
    note: str = ""

    def __post_init__(self) -> None:
        E = tuple(_finite(f"E[{i}]", v) for i, v in enumerate(np.atleast_1d(self.E).tolist()))
        tau = tuple(
            _finite(f"tau[{i}]", v) for i, v in enumerate(np.atleast_1d(self.tau).tolist())
        )
        if len(E) == 0:
            raise ValueError("PronySeries: at least one term is needed; got E=()")
        if len(E) != len(tau):
            raise ValueError(
                f"PronySeries: E and tau must have one entry per term; got {len(E)} moduli and "
                f"{len(tau)} relaxation times"
            )
        for i, v in enumerate(E):
            if v < 0.0:
                raise ValueError(f"PronySeries: E[{i}] must be >= 0 Pa; got {v!r}")
        for i, v in enumerate(tau):
            if not v > 0.0:
                raise ValueError(f"PronySeries: tau[{i}] must be > 0 s; got {v!r}")
        E_inf = _finite("E_inf", self.E_inf)
        if E_inf < 0.0:
            raise ValueError(f"PronySeries: E_inf must be >= 0 Pa; got {E_inf!r}")
        T = _finite("temperature", self.temperature)
        if not T > 0.0:
            raise ValueError(f"PronySeries: temperature must be > 0 K; got {T!r}")
        if not E_inf + math.fsum(E) > 0.0:
            raise ValueError("PronySeries: the instantaneous modulus E0 = E_inf + ΣE_i is zero")
        if not isinstance(self.note, str):
            raise ValueError(f"PronySeries: note must be a string; got {self.note!r}")
        object.__setattr__(self, "E", E)
        object.__setattr__(self, "tau", tau)
        object.__setattr__(self, "E_inf", E_inf)
        object.__setattr__(self, "temperature", T)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_plga(
        cls,
        E_s: float,
        E_r: float,
        tau_s: float,
        tau_m: float,
        temperature: float,
        E_inf: float = 0.0,
        note: str = "",
    ) -> PronySeries:
        """The exact Prony series of the paper's model (Eq. 13) at one temperature.

        Parameters
        ----------
        E_s : float
            SLS arm modulus, Pa (1.6 GPa for dry PLGA, Table 1).
        E_r : float
            Partially relaxed modulus E_r = E_m, Pa (1.5 MPa, Table 1).
        tau_s, tau_m : float
            SLS and flow relaxation times at ``temperature``, s.
        temperature : float
            Absolute temperature, K, at which ``tau_s`` and ``tau_m`` were evaluated.
        E_inf : float, optional
            Long-term modulus to add for FE codes that need one, Pa (default 0, the exact model).
        note : str, optional
            Carried into the exports.

        Returns
        -------
        PronySeries
            Terms (E_s, τ_1) and (E_r, τ_m) with τ_1 = τ_s τ_m/(τ_s + τ_m), and ``E_inf``.

        Notes
        -----
        With ``E_inf`` > 0 the long-term modulus is **added** to the two exact terms:

            E(t) = E_inf + E_s e^{−t/τ_1} + E_r e^{−t/τ_m},   E0 = E_s + E_r + E_inf.

        The alternative, keeping E0 fixed by taking E_inf out of E_r, would change the shear
        viscosity μ = (E_s τ_1 + E_r τ_m)/3 that controls healing (PHYSICS.md §5) by about the
        factor 1 − E_inf/E_r and the glassy plateau not at all; adding leaves both relaxation terms,
        and so μ and the whole transient, exactly as measured, and changes E0 only by E_inf/E_s
        (about 1e-8 for E_inf ~ 10 Pa). The only effect is the intended one: a floor E_inf under
        E(t) for t ≫ τ_m, which stops flow once E_inf × strain balances the capillary stress. Keep
        it small: the small-slope theory
        (:func:`plgafit.healing.levels.small_slope.max_long_term_modulus`) finds that for dry PLGA
        at 50 °C (a0 = 2.5 µm, H0 = 16 µm) an E_inf above about 11 Pa already moves the 85 % healing
        time by more than 0.1 %, and 10 kPa would stop the pore near 27 % of its depth.

        References
        ----------
        Paper Eq. 13 and Fig. 8b; PHYSICS.md §1.
        """
        E, tau = plga_prony(E_s, E_r, tau_s, tau_m)
        if E.ndim != 1:
            raise ValueError("PronySeries.from_plga: give scalar parameters (one temperature)")
        return cls(E=tuple(E.tolist()), tau=tuple(tau.tolist()), E_inf=E_inf,
                   temperature=temperature, note=note)

    # ------------------------------------------------------------------ derived values
    @property
    def n_terms(self) -> int:
        """Number of Maxwell terms (not counting ``E_inf``)."""
        return len(self.E)

    @property
    def E0(self) -> float:
        """Instantaneous (glassy) modulus E(0) = E_inf + Σ E_i, Pa."""
        return math.fsum((self.E_inf, *self.E))

    @property
    def g(self) -> tuple[float, ...]:
        """Relative moduli g_i = E_i / E0 (ABAQUS g_i^P, ANSYS α_i); Σ g_i = 1 − E_inf/E0."""
        E0 = self.E0
        return tuple(e / E0 for e in self.E)

    @property
    def shear_viscosity(self) -> float:
        """μ = ∫₀^∞ G(t) dt = Σ E_i τ_i / 3 (G = E/3, ν = 1/2), Pa s; inf when E_inf > 0.

        For the series of Eq. 13 this is (E_s τ_1 + E_r τ_m)/3, the viscosity every healing
        level uses (PHYSICS.md §5).
        """
        if self.E_inf > 0.0:
            return math.inf
        return math.fsum(E * tau for E, tau in zip(self.E, self.tau, strict=True)) / 3.0

    @property
    def g_inf(self) -> float:
        """Relative long-term modulus E_inf / E0."""
        return self.E_inf / self.E0

    # ------------------------------------------------------------------ material functions
    def relaxation(self, t):
        """Relaxation modulus E(t) = E_inf + Σ E_i exp(−t/τ_i), Pa.

        Parameters
        ----------
        t : float or array_like
            Time since an ideal strain step, s.

        Returns
        -------
        float or ndarray
            E(t), Pa, shaped like ``t``.
        """
        return prony_relaxation(t, self.E, self.tau, self.E_inf)

    def storage(self, omega):
        """Storage modulus E'(ω) = E_inf + Σ E_i ω²τ_i²/(1 + ω²τ_i²), Pa (ω in rad/s)."""
        return prony_storage(omega, self.E, self.tau, self.E_inf)

    def loss(self, omega):
        """Loss modulus E''(ω) = Σ E_i ωτ_i/(1 + ω²τ_i²), Pa (ω in rad/s)."""
        return prony_loss(omega, self.E, self.tau)

    def complex_modulus(self, omega):
        """Complex modulus E*(ω) = E'(ω) + i E''(ω), Pa: ε0 sin ωt gives σ = Im(E* ε0 e^{iωt}).

        Parameters
        ----------
        omega : float or array_like
            Angular frequency, rad/s.

        Returns
        -------
        complex or ndarray of complex
            E*(ω) = E_inf + Σ E_i iωτ_i/(1 + iωτ_i) = iω ∫_0^∞ (E(t) − E_inf) e^{−iωt} dt + E_inf.
        """
        return self.storage(omega) + 1j * self.loss(omega)
