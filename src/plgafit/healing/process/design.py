"""Process design: the hold temperature and time that seal a population with a stated
confidence (issue 12 §2).

The question a formulation scientist asks: at which temperature, and for how long, must the
batch be held so that at least a share ``seal`` of its pores is sealed (healed by the healing
fraction, 85 % by default), with probability at least ``confidence``? Two uncertainties enter:

* the material: the card's correlated uncertainties (:mod:`plgafit.healing.uncertainty.bands`): its
  γ, E_r, E_s and Arrhenius groups (``--annealing none``), the last annealed state's (``full``), or
  every state's and the solvent kinetics' (``coupled``);
* the population: measured pores are a sample, resampled by the bootstrap (each draw a
  multinomial of the pore count); a parametric population is taken as exactly known.

Each Monte Carlo draw pairs one material with one resample. For a draw, the share sealed by
time t at temperature T is S_d(T, t) = W_d(ξ ≤ ξ_d(T, t)), with W_d the draw's cumulative
weight of the pores by their reduced time ξ_f (computed once, :func:`reduced_times`) and
ξ_d(T, t) the reduced time the draw's material reaches by t. The draw's sealing time is the
first t with S_d ≥ seal; the design time at T is the ``confidence`` quantile of those times,
stated as an upper bound on that quantile with 90 % confidence from the finite number of draws
(:data:`BOUND`), and the lowest temperature is the lowest of the grid whose design time fits
``within``. Pores no level covers count as never sealed (:mod:`plgafit.healing.process.population`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import ExtrapolationWarning, UsageError
from plgafit.healing.process.population import PorePopulation, reduced_times
from plgafit.healing.uncertainty.bands import check_exact, exact_note

__all__ = ["ProcessDesign", "design_process"]

#: Reduced-time grid (points) on which each draw's time to reach ξ is tabulated.
_XI_POINTS = 96


@dataclass
class ProcessDesign:
    """The answer of :func:`design_process`, with its process window.

    ``time_s[k]`` is the hold at ``temperatures_K[k]`` after which a share ``seal`` of the
    pores is sealed with probability ``confidence`` (inf where the draws never get there);
    ``median_s[k]`` is the median draw's. ``window_probability[k, j]`` is the probability that
    at least ``seal`` is sealed after ``window_times_s[j]``, and ``window_sealed[k, j]`` the
    median share sealed.
    """

    seal: float
    confidence: float
    fraction: float
    mode: str
    draws: int
    bootstrap: bool
    temperatures_K: np.ndarray
    time_s: np.ndarray
    median_s: np.ndarray
    window_times_s: np.ndarray
    window_probability: np.ndarray
    window_sealed: np.ndarray
    lowest: dict | None
    within_s: float | None
    undetermined: dict
    notes: list = field(default_factory=list)

    def summary(self) -> dict:
        """The JSON of ``plgafit design`` (times in s, temperatures in °C)."""
        return {
            "seal": self.seal, "confidence": self.confidence, "healed_fraction": self.fraction,
            "annealing": self.mode, "draws": self.draws, "bootstrap": self.bootstrap,
            "within_s": self.within_s, "lowest": self.lowest,
            "undetermined_share": self.undetermined,
            "by_temperature": [
                {"temperature_C": float(T - ZERO_CELSIUS),
                 "time_s": None if not math.isfinite(t) else float(t),
                 "median_s": None if not math.isfinite(m) else float(m)}
                for T, t, m in zip(self.temperatures_K, self.time_s, self.median_s,
                                   strict=True)],
            "notes": list(self.notes),
        }

    def window_rows(self) -> list[dict]:
        """The process window as rows (T °C, t s, probability, median share sealed)."""
        return [{"temperature_C": float(T - ZERO_CELSIUS), "time_s": float(t),
                 "probability": float(p), "sealed_median": float(s)}
                for k, T in enumerate(self.temperatures_K)
                for t, p, s in zip(self.window_times_s, self.window_probability[k],
                                   self.window_sealed[k], strict=True)]


#: Most classes of ξ a design resamples and tabulates: its arrays are (draws, classes), so
#: 2000 draws of 4096 classes take 66 MB each, whatever the number of pores.
MAX_CLASSES = 4096


def _classes(xi: np.ndarray, weight: np.ndarray) -> tuple[np.ndarray, np.ndarray, str | None]:
    """The sorted ξ of the covered pores and their weights, in at most :data:`MAX_CLASSES`
    classes, and a note when pores were grouped.

    Up to that many pores each is its own class (exact). Beyond it the pores are grouped into
    classes of equal width in ln ξ, each at the largest ξ it holds: a class seals when its
    slowest pore does, so a time is late by at most the width, never early. A bootstrap over
    the classes is the bootstrap over the pores summed by class, the same distribution of
    the class counts.
    """
    if xi.size <= MAX_CLASSES:
        return xi, weight, None
    lo, hi = math.log(xi[0]), math.log(xi[-1])
    edges = np.linspace(lo, hi, MAX_CLASSES + 1)
    k = np.clip(np.searchsorted(edges, np.log(xi), side="left") - 1, 0, MAX_CLASSES - 1)
    w = np.bincount(k, weights=weight, minlength=MAX_CLASSES)
    top = np.full(MAX_CLASSES, -np.inf)
    np.maximum.at(top, k, xi)
    keep = w > 0
    width = (hi - lo) / MAX_CLASSES
    return top[keep], w[keep], (
        f"the {xi.size:,} pores the levels cover were grouped into {int(keep.sum()):,} "
        f"classes of reduced time (each at its slowest pore): the times are late by at most "
        f"{100 * math.expm1(width):.2g} %, never early")


def _bootstrap(counts: np.ndarray, n: int, rng) -> np.ndarray:
    """Resampled weights (draws, categories): a multinomial of the pore count over them."""
    total = round(float(counts.sum()))
    if total < 2:
        raise UsageError("a measured population needs at least two pores to resample")
    return rng.multinomial(total, counts / counts.sum(), size=n).astype(float)


def _material(card: dict, mode: str | None):
    """(kind, model) of the draws: a rescaling of time by one material state, or the coupled
    integration (the mode as :func:`plgafit.healing.material.annealing.annealing_mode` resolves
    it)."""
    from plgafit.healing.material.annealing import annealing_mode
    from plgafit.healing.uncertainty.inputs import CoupledUncertainty, material_uncertainty

    mode, annealed = annealing_mode(card, mode)
    if mode == "coupled":
        return "coupled", CoupledUncertainty.from_card(card)
    state = annealed.fully_annealed(card) if mode == "full" else card
    return "rescale", material_uncertainty(state)


def design_process(card: dict, population: PorePopulation, *, temperatures, seal: float = 0.95,
                   confidence: float = 0.95, within: float | None = None, mode: str = "none",
                   fraction: float = 0.85, draws: int = 2000, seed: int | None = 0,
                   rtol: float = 0.01, window_points: int = 80, nonlinear: bool = False,
                   client=None) -> ProcessDesign:
    """The time at each hold temperature that seals ``seal`` of the pores with probability
    ``confidence``, the lowest temperature that does it within ``within`` s, and the window.

    Parameters
    ----------
    card
        The material card (with annealed states for ``mode`` ``full`` or ``coupled``).
    population
        The pores (:class:`~plgafit.healing.process.population.PorePopulation`); measured ones (read
        from a file) are bootstrapped.
    temperatures
        Hold temperatures, K.
    seal, confidence
        The share of pores to seal and the probability to do so, each in (0, 1).
    within
        The longest hold acceptable, s (None: no limit; ``lowest`` is then the lowest grid
        temperature at which the draws get there at all).
    draws
        Monte Carlo draws of the material (and resamples of the pores); in the coupled mode
        each also draws the law between the measured states (μ^p linear in X, p uniform in
        [−1, 1]), as the coupled bands do.
    nonlinear, client
        Run the nonlinear level for the pores no cheaper level covers, on the Dask cluster of
        ``client`` when given (:func:`plgafit.healing.process.population.reduced_times`).
    """
    from plgafit.healing import FlowLaw, TemperatureHistory

    if not (0 < seal < 1 and 0 < confidence < 1):
        raise UsageError("--seal and --confidence are shares in (0, 1)")
    if not (isinstance(draws, int) and 100 <= draws <= 100_000):
        raise UsageError(f"draws must be a number from 100 to 100,000, not {draws!r}")
    if not (isinstance(rtol, int | float) and 0.0 < rtol < 1.0):
        raise UsageError(f"--rtol is a relative error in (0, 1), not {rtol!r}")
    if within is not None and not (math.isfinite(within) and within > 0):
        raise UsageError(f"the longest hold must be a time > 0 s, not {within!r}")
    T = np.atleast_1d(np.asarray(temperatures, dtype=float))
    rng = np.random.default_rng(seed)
    rt = reduced_times(population, fraction, rtol, nonlinear=nonlinear, client=client)
    covered = 1.0 - rt.undetermined["number"]
    if covered < seal:
        raise UsageError(f"{100 * (1 - covered):.3g} % of the pores lie outside every healing "
                         f"level ({'; '.join(rt.reasons)}): at most {100 * covered:.3g} % can "
                         f"be shown sealed, less than the {100 * seal:g} % asked")
    order = rt.order
    xi_sorted, weight, class_note = _classes(rt.xi[order], population.weight[order])
    boot = population.measured
    # the pores no level covers count as not sealed: one more category of the resample
    rest = max(float(population.weight.sum()) - float(weight.sum()), 0.0)
    if boot:
        w = _bootstrap(np.r_[weight, rest], draws, rng)[:, :-1]
    else:
        w = np.broadcast_to(weight, (draws, weight.size))
    # a resample keeps the pore count, so every draw's shares are of the same total
    total = float(round(population.weight.sum())) if boot else float(population.weight.sum())
    cum = np.cumsum(w, axis=1) / total                             # (d, classes)
    # each draw's reduced time to seal: its seal-quantile of ξ
    k = np.sum(cum < seal * (1 - 1e-12), axis=1)      # each row's first index reaching it
    xi_seal = xi_sorted[np.minimum(k, xi_sorted.size - 1)]
    kind, model = _material(card, mode)
    law = FlowLaw.from_card(card)
    exact = check_exact(model.states if kind == "coupled" else [model], T)
    notes = [n for n in [exact_note(exact), class_note] if n]
    lo_hi = law.T_range
    if lo_hi is not None:
        out = [f"{t - ZERO_CELSIUS:g}" for t in T if t < lo_hi[0] - 0.5 or t > lo_hi[1] + 0.5]
        if out:
            notes.append(f"at {', '.join(out)} °C the card's laws are extrapolated (fitted "
                         f"{lo_hi[0] - ZERO_CELSIUS:.1f}-{lo_hi[1] - ZERO_CELSIUS:.1f} °C)")
    if mode == "coupled":
        from plgafit.healing.material.annealing import AnnealedMaterial

        notes += AnnealedMaterial.from_card(card).check(TemperatureHistory.isothermal(T.min()))
    params = model.draws(draws, rng)
    if kind == "rescale":
        params = params[model.physical(params)]
    n = params.shape[0]            # draws with a non-physical γ or modulus are left out
    # coupled: the law between the measured states drawn with the parameters, as in the
    # bands (μ^p linear in X, p uniform in [−1, 1]; PHYSICS.md §4)
    exponent = rng.uniform(-1.0, 1.0, n) if kind == "coupled" else None
    xi_seal, cum = xi_seal[:n], cum[:n]
    grid = np.geomspace(xi_sorted[0], xi_sorted[-1] * (1 + 1e-9), _XI_POINTS) \
        if xi_sorted[-1] > xi_sorted[0] else np.array([xi_sorted[0]])
    t_seal = np.empty((n, T.size))
    t_grid = np.empty((n, T.size, grid.size))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)   # stated in the notes
        for j, temp in enumerate(T):
            if kind == "rescale":
                scale = np.exp(model.ln_t_shift(params, [temp])[:, 0])   # μ/γ of each draw
                t_grid[:, j] = grid[None, :] * scale[:, None]
                t_seal[:, j] = xi_seal * scale
            else:
                hold = TemperatureHistory.isothermal(temp)
                t_grid[:, j] = model.times(params, grid, hold, exponent)
                t_seal[:, j] = _interp_rows(xi_seal, grid, t_grid[:, j])
    time_s = _upper_quantile(t_seal, confidence)
    median_s = np.median(t_seal, axis=0)
    finite = t_seal[np.isfinite(t_seal)]
    t_lo = max(float(np.min(finite)) / 3.0, 1.0) if finite.size else 1.0
    t_hi = float(np.max(finite)) * 3.0 if finite.size else 1e7
    times = np.geomspace(t_lo, t_hi, window_points)
    prob = np.mean(t_seal[:, :, None] <= times[None, None, :], axis=0)
    sealed = np.empty((T.size, times.size))
    for j in range(T.size):
        # each draw's ξ reached by each time, then its share of pores at or below it
        xi_t = np.array([np.interp(np.log(times), np.log(t_grid[d, j]), np.log(grid),
                                   left=-np.inf, right=np.log(grid[-1]) + 50)
                         for d in range(n)])
        share = np.array([np.interp(xi_t[d], np.log(xi_sorted), cum[d], left=0.0,
                                    right=cum[d, -1]) for d in range(n)])
        sealed[j] = np.median(share, axis=0)
    lowest = None
    ok = np.flatnonzero(np.isfinite(time_s) & (time_s <= (within if within else np.inf)))
    if ok.size:
        j = int(ok[np.argmin(T[ok])])
        lowest = {"temperature_C": float(T[j] - ZERO_CELSIUS), "time_s": float(time_s[j]),
                  "median_s": float(median_s[j])}
    elif within is not None:
        notes.append(f"no temperature of the grid seals {100 * seal:g} % of the pores with "
                     f"{100 * confidence:g} % confidence within {within:g} s")
    return ProcessDesign(seal, confidence, fraction, mode, n, boot, T, time_s, median_s, times,
                         prob, sealed, lowest, within, rt.undetermined, notes)


#: One-sided confidence with which the design time bounds the ``confidence`` quantile from
#: above, from the finite number of draws (a distribution-free order statistic).
BOUND = 0.9


def _upper_quantile(t: np.ndarray, q: float) -> np.ndarray:
    """Per column, the order statistic that exceeds the q quantile of the draws' distribution
    with probability :data:`BOUND`: the k-th smallest of n with k the BOUND quantile of a
    binomial(n, q) (so that a fresh forward run at that time seals in at least q of its
    draws, not in q less the sampling error of n draws)."""
    from scipy.stats import binom

    n = t.shape[0]
    k = int(min(n - 1, binom.ppf(BOUND, n, q)))
    return np.sort(t, axis=0)[k]


def _interp_rows(x: np.ndarray, grid: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Each row's time at its own ξ (log-log interpolation on the grid)."""
    lg = np.log(grid)
    return np.exp(np.array([np.interp(math.log(v), lg, np.log(r)) for v, r in zip(x, rows,
                                                                                    strict=True)]))
