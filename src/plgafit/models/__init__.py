"""Pure physics of the PLGA material model: numpy in, numpy out, SI units, no I/O.

Modules
-------
arrhenius
    Thermally activated relaxation times, evaluated in log space (paper Eqs. 1-2).
viscoelastic
    Standard linear solid, generalized Maxwell (Prony) series, the paper's material model
    (Eq. 13) and the exact response to a finite-rise strain step.
surface_tension
    Berthelot / Girifalco-Good combining rule for the contact angle (Eq. 10).
solvent
    First-order solvent escape measured by isothermal TGA (Eq. 14).

References
----------
Huang, Mazzara, Schwendeman, Thouless, "Self-healing of pores in PLGA films"
(the paper); restated for the code in ``docs/PHYSICS.md``.
"""

from __future__ import annotations

from plgafit.models.arrhenius import ln_prefactor, ln_tau, tau
from plgafit.models.solvent import solvent_loss, solvent_loss_jacobian, solvent_rate
from plgafit.models.surface_tension import berthelot_gamma, berthelot_theta
from plgafit.models.viscoelastic import (
    ln_shear_viscosity,
    ln_sls_loss,
    plga_complex_modulus,
    plga_loss,
    plga_prony,
    plga_relaxation_modulus,
    plga_storage,
    prony_loss,
    prony_relaxation,
    prony_storage,
    ramp_relaxation_stress,
    sls_loss,
    sls_storage,
)

__all__ = [
    "berthelot_gamma",
    "berthelot_theta",
    "ln_prefactor",
    "ln_shear_viscosity",
    "ln_sls_loss",
    "ln_tau",
    "plga_complex_modulus",
    "plga_loss",
    "plga_prony",
    "plga_relaxation_modulus",
    "plga_storage",
    "prony_loss",
    "prony_relaxation",
    "prony_storage",
    "ramp_relaxation_stress",
    "sls_loss",
    "sls_storage",
    "solvent_loss",
    "solvent_loss_jacobian",
    "solvent_rate",
    "tau",
]
