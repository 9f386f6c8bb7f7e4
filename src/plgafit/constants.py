"""Physical constants and reference values, in SI units, with their sources."""

from __future__ import annotations

#: Molar gas constant, J/(mol K). CODATA 2018 exact value (PHYSICS.md §1).
R = 8.314462618

#: 0 °C in kelvin.
ZERO_CELSIUS = 273.15

#: Surface tension of water against air at about 20 °C, N/m: the paper's value (section 3.4.3).
GAMMA_WATER = 72.70e-3

#: Plausible lengths of a surface pore (a0, b0) and of a film or particle radius (H0), m: from
#: nanometres (microparticle pores) to millimetres. One rule for the library and every command.
PORE_LENGTH_RANGE = (1e-9, 1e-3)
FILM_LENGTH_RANGE = (1e-9, 1e-2)

#: Longest time a history or an observation may hold, s (1e12 s, about 30,000 years).
MAX_TIME = 1e12
