"""Surface tension from sessile-drop contact angles (paper §2.3.3, Eq. 10).

With water alone, Berthelot's combining rule (Girifalco-Good with φ = 1) gives

    γ = γ_w (1 + cos θ)² / 4,

a *water-only* estimate: it assumes the solid's surface energy interacts with water as a single
component. With a second probe liquid the Owens-Wendt-Rabel-Kaelble (OWRK) split into dispersive
and polar parts is also given.

Uncertainty: ``stderr`` of the contact angle is the standard error of the pooled mean. With two or
more films it comes from the scatter of the film means (drops on one film share its offset, so
SD/√n over all drops would be too small), with k − 1 degrees of freedom; with one film it is
SD/√n of the drops. γ's stderr is that propagated through Eq. 10. The drop-to-drop spread that
the paper quotes (71.8 ± 1.4° → 31.3 ± 1.1 mN/m, PHYSICS.md §2) is reported beside it as ``spread``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from plgafit.constants import GAMMA_WATER
from plgafit.errors import FitError
from plgafit.fitting._result import FitResult
from plgafit.models.surface_tension import berthelot_gamma, berthelot_slope, owrk_roots
from plgafit.types import ContactAngle

__all__ = ["PROBE_LIQUIDS", "fit_contact_angle", "fit_contact_angles"]

#: Total, dispersive and polar surface tension of common probe liquids at 20 °C, N/m
#: (Ström, Fredriksson and Stenius, J. Colloid Interface Sci. 119 (1987) 352, the values tabulated
#: by most goniometer software). Water's total is the paper's 72.70 mN/m.
PROBE_LIQUIDS = {
    "water": (72.70e-3, 21.8e-3, 50.9e-3),
    "diiodomethane": (50.8e-3, 50.8e-3, 0.0),
    "ethylene glycol": (48.0e-3, 29.0e-3, 19.0e-3),
    "formamide": (58.0e-3, 39.0e-3, 19.0e-3),
    "glycerol": (64.0e-3, 34.0e-3, 30.0e-3),
}


def _stats(theta: np.ndarray) -> tuple[float, float, int]:
    n = theta.size
    return float(theta.mean()), float(theta.std(ddof=1)) if n > 1 else float("nan"), n


def fit_contact_angle(theta_deg, *, samples: Sequence[str] | None = None,
                      gamma_w: float = GAMMA_WATER, name: str = "water") -> FitResult:
    """Berthelot surface tension from water contact angles given as plain arrays.

    Parameters
    ----------
    theta_deg
        Contact angle of each drop or spot, degrees.
    samples
        The sample (film) of each drop, for the per-sample statistics.
    gamma_w
        Surface tension of water, N/m (default 72.70 mN/m, the paper's value).

    Returns
    -------
    FitResult
        ``values``: ``contact_angle`` (deg, pooled mean), ``gamma`` (N/m). ``details``:
        per-sample mean, SD and n, the pooled SD, and the spread of γ from the drop SD.

    Raises
    ------
    FitError
        Fewer than two drops, angles outside [0, 180]°, or a non-positive γ_w.

    Notes
    -----
    Angles that are all at most π are flagged "suspect unit": radians given as degrees
    (BAD_INPUTS.md V6). With two or more films the pooled angle is the mean of the film means.

    References
    ----------
    Paper Eq. 10; PHYSICS.md §2 (31.3 ± 1.1 mN/m at 71.8 ± 1.4°).
    """
    theta = np.asarray(theta_deg, dtype=float)
    if theta.ndim != 1 or theta.size < 2:
        raise FitError(f"contact angle ({name}): need at least 2 drops for a mean and an "
                       f"uncertainty, got {theta.size}")
    if not np.isfinite(theta).all() or np.any((theta < 0) | (theta > 180)):
        raise FitError(f"contact angle ({name}): angles must be finite and in [0, 180]°")
    if not (gamma_w > 0 and math.isfinite(gamma_w)):
        raise FitError(f"gamma_w must be a positive surface tension in N/m, not {gamma_w!r}")
    mean, sd, n = _stats(theta)
    se, dof = sd / math.sqrt(n), n - 1
    flags = ["suspect unit"] if np.all(theta <= math.pi) else []
    gamma = float(berthelot_gamma(mean, gamma_w))
    dgamma = float(berthelot_slope(mean, gamma_w))
    per_sample = {}
    if samples is not None:
        labels = np.asarray(list(samples), dtype=object)
        if labels.size != theta.size:
            raise FitError("samples must give one label per drop")
        for lab in dict.fromkeys(labels.tolist()):
            m, s, k = _stats(theta[labels == lab])
            per_sample[str(lab) or "(unnamed)"] = {
                "mean_deg": m, "sd_deg": s, "n": k,
                "angles_deg": [float(x) for x in theta[labels == lab]]}
        means = np.array([p["mean_deg"] for p in per_sample.values()])
        if means.size >= 2:
            # Drops of one film share its offset: the pooled mean's standard error comes from
            # the scatter of the film means (one-way random effects; balanced designs give
            # exactly MS_between / n), with k - 1 degrees of freedom.
            se, dof = float(means.std(ddof=1)) / math.sqrt(means.size), means.size - 1
            mean = float(means.mean())  # the estimate whose stderr this is
    return FitResult(
        model="berthelot",
        values={"contact_angle": mean, "gamma": gamma},
        stderr={"contact_angle": se, "gamma": abs(dgamma) * se},
        units={"contact_angle": "deg", "gamma": "N/m"},
        names=("contact_angle",),
        covariance=np.array([[se * se]]),
        statistics={"ndata": n, "nfree": dof, "sd_deg": sd, "n_samples": len(per_sample)},
        flags=tuple(flags),
        message="water-only Berthelot estimate (paper Eq. 10, phi = 1)",
        details={
            "method": "Berthelot (Girifalco-Good, phi = 1), water only",
            "liquid": name,
            "gamma_w": gamma_w,
            "per_sample": per_sample,
            "pooled": {"mean_deg": mean, "sd_deg": sd, "n": n},
            "spread": {"contact_angle": sd, "gamma": abs(dgamma) * sd},
        },
        derived={"gamma": lambda u, gw=gamma_w: _gamma_u(u["contact_angle"], gw)},
    )


def _gamma_u(theta, gamma_w):
    """Eq. 10 of an :mod:`uncertainties` angle, with the analytic slope."""
    from uncertainties import wrap

    return wrap(lambda th: float(berthelot_gamma(th, gamma_w)),
                [lambda th: float(berthelot_slope(th, gamma_w))])(theta)


def fit_contact_angles(measurements: Sequence[ContactAngle], *,
                       gamma_w: float = GAMMA_WATER) -> FitResult:
    """Pool the drops of one or more goniometer files: Berthelot on water, OWRK when possible.

    Drops are grouped by liquid (case-insensitive). Water gives the Berthelot result; if one
    other probe liquid of :data:`PROBE_LIQUIDS` is present, the OWRK dispersive and polar parts
    are added to ``values`` (``gamma_d``, ``gamma_p``, ``gamma_owrk``).
    """
    if not measurements:
        raise FitError("no contact-angle measurements given")
    angles, samples, liquids, sources = [], [], [], []
    for m in measurements:
        d = m.drops
        angles.append(d.angle)
        samples += list(d.sample)
        liquids += [lq.strip().lower() or "water" for lq in d.liquid]
        sources.append({"path": m.meta.source.path, "sha256": m.meta.source.sha256})
    theta = np.concatenate(angles)
    liquids_arr = np.asarray(liquids, dtype=object)
    water = liquids_arr == "water"
    if not water.any():
        raise FitError("no water drops: the Berthelot estimate needs water contact angles")
    res = fit_contact_angle(theta[water], samples=np.asarray(samples, dtype=object)[water],
                            gamma_w=gamma_w)
    values, stderr, units = dict(res.values), dict(res.stderr), dict(res.units)
    details = dict(res.details, inputs=sources)
    others = sorted(set(liquids) - {"water"})
    if len(others) == 1 and others[0] in PROBE_LIQUIDS:
        probe = others[0]
        theta_p = float(theta[liquids_arr == probe].mean())
        gd, gp = _owrk(values["contact_angle"], theta_p, probe)
        values.update(gamma_d=gd, gamma_p=gp, gamma_owrk=gd + gp)
        stderr.update(gamma_d=None, gamma_p=None, gamma_owrk=None)
        units.update(gamma_d="N/m", gamma_p="N/m", gamma_owrk="N/m")
        details["owrk"] = {"probe": probe, "probe_contact_angle_deg": theta_p}
    elif others:
        details["other_liquids"] = others
    return FitResult(
        model=res.model, values=values, stderr=stderr, units=units, names=res.names,
        covariance=res.covariance, statistics=res.statistics, flags=res.flags,
        message=res.message, details=details, derived=res.derived,
    )


def _owrk(theta_w: float, theta_p: float, probe: str) -> tuple[float, float]:
    """γ_s^d and γ_s^p from water and a probe liquid (OWRK, :func:`owrk_roots`)."""
    gl, gd, gp = zip(PROBE_LIQUIDS["water"], PROBE_LIQUIDS[probe], strict=True)
    x = owrk_roots([theta_w, theta_p], gl, gd, gp)
    if np.any(x < 0):
        raise FitError(f"OWRK with water and {probe}: no real solution (√γ_s parts "
                       f"{x[0]:.3g}, {x[1]:.3g}); the two liquids' angles are inconsistent")
    return float(x[0] ** 2), float(x[1] ** 2)
