"""Figures of the fits, each with a residual panel where there is a model. All matplotlib is here.

Only the CLI and notebooks import this package; compute modules never do. Each function takes a
:class:`~plgafit.fitting._result.FitResult` and returns a :class:`matplotlib.figure.Figure`
(no pyplot state, no GUI backend needed); :func:`save_fit_figures` writes them as PNG files.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from plgafit.constants import ZERO_CELSIUS
from plgafit.models.arrhenius import ln_tau

__all__ = ["HEALING_BANDS_CAPTION", "figure_png", "fit_figures", "healing_figure_png",
           "plot_arrhenius", "plot_contact_angle", "plot_fit", "plot_healing_bands",
           "plot_loss_peaks", "plot_process_window", "plot_relaxation", "plot_solvent",
           "plot_temperature_sweep",
           "report_figures", "save_fit_figures"]


def figure_png(fig) -> bytes:
    """The figure as PNG bytes, marked as a plgafit output (:data:`plgafit.atomic.MARKER`)."""
    import io

    from plgafit import __version__
    from plgafit.atomic import MARKER

    buf = io.BytesIO()
    # the marker in the PNG text chunk lets a re-run recognise its own figures
    fig.savefig(buf, format="png", dpi=120, metadata={"Software": f"{MARKER} {__version__}"})
    return buf.getvalue()


def _figure(residuals: bool = True):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 5.2), layout="constrained")
    if not residuals:
        return fig, fig.subplots(), None
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1])
    bottom.axhline(0.0, color="0.5", lw=0.8)
    return fig, top, bottom


def _celsius_axis(ax) -> None:
    """A top axis in °C over an axis of 1000/T [1/K]."""
    top = ax.secondary_xaxis("top", functions=(lambda u: 1e3 / np.asarray(u) - ZERO_CELSIUS,
                                               lambda c: 1e3 / (np.asarray(c) + ZERO_CELSIUS)))
    top.set_xlabel("T [°C]")


def plot_arrhenius(fit, *, title: str | None = None):
    """ln y against 1000/T with the centred fit; residuals of ln y below."""
    pts = fit.details["points"]
    T = np.array(pts["T"], dtype=float)
    y = np.array(pts["y"], dtype=float)
    sign = fit.details.get("sign", 1)
    fig, ax, rax = _figure()
    ln_ref, Q, T_ref = fit.values["ln_at_T_ref"], fit.values["Q"], fit.values["T_ref"]
    x = 1e3 / T
    xs = np.linspace(x.min(), x.max(), 100)
    # each point's σ of ln y: as stated to the fit, or the scatter about the law (√(χ²/ν))
    sigma, how = pts.get("sigma_ln"), "σ stated"
    stats = getattr(fit, "statistics", None) or {}
    nfree = stats.get("nfree") or 0
    if sigma is None and nfree > 0 and stats.get("chisqr") is not None:
        sigma = np.full(T.size, math.sqrt(stats["chisqr"] / nfree))
        how = "σ from the scatter"
    elif sigma is None and nfree > 0:       # a card's fit: its residuals give the scatter
        res = np.asarray(pts.get("residual_ln_y", []), dtype=float)
        if res.size == T.size:
            sigma = np.full(T.size, math.sqrt(float(res @ res) / nfree))
            how = "σ from the scatter"
    name = _greek(fit.details.get("name", "y"))
    ax.errorbar(x, np.log(y), yerr=sigma, fmt="o", capsize=3,
                label="data" + ("" if sigma is None else f" ± 1 {how}"))
    ax.plot(xs, ln_tau(1e3 / xs, sign * Q, ln_ref, T_ref), "-",
            label=f"Q = {Q / 1e3:.4g} kJ/mol")
    ax.set_ylabel(f"ln {name} [ln {fit.details.get('unit', '')}]")
    ax.legend(fontsize="small")
    # the figure's title: the top axis in °C takes the axes' own title place
    fig.suptitle(_greek(title or f"Arrhenius: {fit.details.get('name', '')}"),
                 fontsize="medium")
    _celsius_axis(ax)
    rax.errorbar(x, np.log(y) - ln_tau(T, sign * Q, ln_ref, T_ref), yerr=sigma, fmt="o",
                 capsize=3)
    rax.axhline(0.0, color="0.6", lw=0.8)
    rax.set_xlabel("1000/T [1/K]")
    rax.set_ylabel(f"residual of ln {name} [1]")
    return fig


#: Names the figures write as Greek letters (matplotlib's mathtext), not spelt out.
_GREEK = (("tan_delta", "tan δ"), ("tan delta", "tan δ"), ("gamma_over_mu", "γ/μ"),
          ("tau_m", r"$\tau_m$"), ("tau_s", r"$\tau_s$"), ("tau_1", r"$\tau_1$"),
          ("omega", "ω"), ("gamma", "γ"), ("eta", "η"), ("mu", "μ"))


def _greek(text: str) -> str:
    """``text`` with the spelt-out names of :data:`_GREEK` as their letters."""
    import re

    for word, letter in _GREEK:
        text = re.sub(rf"(?<![A-Za-z]){re.escape(word)}(?![A-Za-z])", lambda _m, s=letter: s,
                      text)
    return text


def plot_healing_fit(fit):
    """The inverse fit of healing times (:func:`plgafit.fitting.healing.fit_healing`): the
    healing rate ξ/t = γ/μ(T) against 1000/T, each observation with its stated σ, the fitted
    law and its ± 2 stderr band (first-order, with the fit's covariance); residuals below."""
    from plgafit.models.arrhenius import ln_tau_from_prefactor, ln_tau_jacobian

    pts = fit.details["points"]
    T = np.array([p["T"] for p in pts])
    ln_y = np.log([p["rate_m_per_s"] for p in pts])
    v, Q = fit.values, fit.values["Q"]
    fig, ax, rax = _figure()
    x = 1e3 / T
    xs = np.linspace(x.min() - 0.02, x.max() + 0.02, 200)
    Ts = 1e3 / xs
    if fit.details["Q"] == "fitted":
        line = ln_tau(Ts, -Q, v["ln_gamma_over_mu_at_T_ref"], v["T_ref"])
        at = ln_tau(T, -Q, v["ln_gamma_over_mu_at_T_ref"], v["T_ref"])
        J = ln_tau_jacobian(Ts, v["T_ref"], sign=-1)
    else:
        # ln y = ln(γ/μ0) − Q/(RT): Eq. 2's prefactor form for a rate, read backwards
        line = -ln_tau_from_prefactor(Ts, Q, -v["ln_gamma_over_mu0"])
        at = -ln_tau_from_prefactor(T, Q, -v["ln_gamma_over_mu0"])
        J = np.ones((Ts.size, 1))
    yerr = None
    if fit.details.get("weighted"):
        yerr = [p.get("sigma_ln") for p in pts] if all("sigma_ln" in p for p in pts) else None
    ax.errorbar(x, ln_y, yerr=yerr, fmt="o", label="observed: ln(ξ/t)")
    label = (f"Q = {Q / 1e3:.4g} kJ/mol" + (" (held)" if fit.details["Q"] == "fixed" else "")
             + f", γ/μ0 = {v['gamma_over_mu0']:.3g} m/s")
    ax.plot(xs, line, "-", label=label)
    if fit.covariance is not None:
        # the card's convention (fit.details["coverage_factor"] = t(ν)/z): a 95.4 % band
        sd = np.sqrt(np.einsum("ti,ij,tj->t", J, np.asarray(fit.covariance), J)) \
            * fit.details.get("coverage_factor", 1.0)
        ax.fill_between(xs, line - 2 * sd, line + 2 * sd, alpha=0.25,
                        label="95.4 % band of the fitted law (± 2 stderr)")
    ax.set_ylabel("ln(γ/μ) [ln m/s]")
    fig.suptitle("Healing rate against temperature (fit-healing)", fontsize="medium")
    ax.legend(fontsize="small")
    _celsius_axis(ax)
    rax.plot(x, ln_y - at, "o")
    rax.axhline(0.0, color="0.6", lw=0.8)
    rax.set_xlabel("1000/T [1/K]")
    rax.set_ylabel("residual of ln(γ/μ) [1]")
    return fig


def plot_relaxation(fit):
    """ln E against t/τ_m in each fitted window (straight lines of slope −1, Eq. 3); residuals
    below."""
    fig, ax, rax = _figure()
    for s in fit.details["steps"]:
        c = s["curve"]
        x = np.asarray(c["x"]) / s["tau_m"]
        (line,) = ax.plot(x, c["y"], ".", ms=2)
        ax.plot(x, c["fit"], "-", color=line.get_color(),
                label=f"{s['T'] - ZERO_CELSIUS:.0f} °C: $\\tau_m$ = {s['tau_m']:.4g} s")
        rax.plot(x, c["residual"], ".", ms=2, color=line.get_color())
    ax.set_ylabel("ln E [Pa]")
    ax.legend(fontsize="small")
    ax.set_title("Stress relaxation: log-linear windows (Eq. 3)")
    rax.set_ylabel("residual of ln E [1]")
    rax.set_xlabel(r"t / $\tau_m$")
    return fig


def plot_contact_angle(fit):
    """Every drop, each film's mean ± SD, and the pooled mean with its 95.4 % interval: ± 2 of
    the card's stderr (the standard error scaled by t(ν)/z for its dof, CARD.md)."""
    fig, ax, _ = _figure(residuals=False)
    per = fit.details["per_sample"]
    for i, s in enumerate(per.values()):
        drops = s.get("angles_deg", [])
        jitter = np.linspace(-0.12, 0.12, len(drops)) if len(drops) > 1 else np.zeros(len(drops))
        ax.plot(i + jitter, drops, ".", color="0.45", ms=5,
                label="drops (one per spot)" if i == 0 else None)
        ax.errorbar([i + 0.25], [s["mean_deg"]], yerr=[s["sd_deg"] if s["n"] > 1 else 0],
                    fmt="o", capsize=4, color="C0",
                    label="film mean ± SD of its drops" if i == 0 else None)
    from plgafit.card import coverage_factor

    m, se = fit.values["contact_angle"], fit.stderr["contact_angle"]
    ax.axhline(m, color="k", lw=0.8, label=f"pooled mean {m:.2f}°")
    if se is not None:
        # the card's stderr, scaled by t(ν)/z: ± 2 of it is a 95.4 % interval at any dof
        se *= coverage_factor(fit.statistics.get("nfree"))
        ax.axhspan(m - 2 * se, m + 2 * se, color="0.88", zorder=0,
                   label=f"95.4 % interval of the pooled mean (± {2 * se:.2f}°)")
    ax.set_xticks(range(len(per)), [f"{k} (n = {v['n']})" for k, v in per.items()])
    ax.set_xlim(-0.6, len(per) - 0.4)
    ax.set_ylabel("water contact angle [deg]")
    ax.set_title(f"Water contact angle: γ = {1e3 * fit.values['gamma']:.3g} mN/m "
                 "(Berthelot, Eq. 10)")
    # below the axes: the drops spread over the whole height of the panel
    ax.legend(fontsize="small", loc="upper center", bbox_to_anchor=(0.5, -0.1), ncols=2)
    return fig


def plot_loss_peaks(peaks: list[dict]):
    """ln E″ against ln ω near each loss peak with the fitted SLS peak (Eq. 12b)."""
    fig, ax, rax = _figure()
    for p in peaks:
        if not p.get("in_range"):
            continue
        c = p["curve"]
        (line,) = ax.plot(c["x"], c["y"], "o", ms=3)
        ax.plot(c["x"], c["fit"], "-", color=line.get_color(),
                label=f"{p['T'] - ZERO_CELSIUS:.0f} °C: $\\tau_s$ = {p['tau_s']:.3g} s")
        rax.plot(c["x"], c["residual"], "o", ms=3, color=line.get_color())
    ax.set_ylabel("ln E'' [Pa]")
    # outside the axes: the peaks run across the whole frequency window
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    missing = [f"{p['T'] - ZERO_CELSIUS:.0f}" for p in peaks if not p.get("in_range")]
    ax.set_title("Loss peaks of the frequency sweeps (Eq. 12b)" + (
        f"\nno peak in the window at {', '.join(missing)} °C" if missing else ""),
        fontsize="medium")
    rax.set_xlabel("ln ω [ln rad/s]")
    rax.set_ylabel("residual of ln E'' [1]")
    return fig


def plot_temperature_sweep(fit):
    """E′ and E″ of each specimen (top) and tan δ (below) against T, with the three Tg and the
    onset tangents of log E′ marked."""
    fig, ax, rax = _figure()
    for spec in fit.details["specimens"]:
        d = spec["data"]
        T = np.asarray(d["T"]) - ZERO_CELSIUS
        (line,) = ax.plot(T, d["storage"], "-", lw=1)
        ax.plot(T, d["loss"], "--", lw=1, color=line.get_color())
        rax.plot(T, d["tan_delta"], "-", lw=1, color=line.get_color())
        for slope, icpt in (spec["onset_tangents"]["plateau"],
                            spec["onset_tangents"]["inflection"]):
            Tk = np.asarray(d["T"])
            ax.plot(T, 10 ** (slope * Tk + icpt), ":", lw=0.6, color="0.4")
    ax.set_ylim(min(min(s["data"]["loss"]) for s in fit.details["specimens"]) / 2,
                2 * fit.values["E0"])
    rax.set_ylabel("tan δ [1]")
    markers = {"Tg_storage_onset": ":", "Tg_loss_modulus_peak": "--", "Tg_tan_delta_peak": "-."}
    for key, style in markers.items():
        ax.axvline(fit.values[key] - ZERO_CELSIUS, color="k", ls=style, lw=0.8,
                   label=f"{_TG_LABELS[key]} = {fit.values[key] - ZERO_CELSIUS:.2f} °C")
    ax.axhline(fit.values["E0"], color="0.5", lw=0.8, label=f"E(0) = {fit.values['E0']:.4g} Pa")
    ax.set_yscale("log")
    rax.set_xlabel("T [°C]")
    ax.set_ylabel("E' (solid), E'' (dashed) [Pa]")
    # beside the axes: inside, the legend sat on the glassy plateau and the Tg lines
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title(f"DMA temperature sweep at {fit.details['specimens'][0]['frequency_Hz']:g} Hz: "
                 "Tg by ASTM E1640", fontsize="medium")
    return fig


_TG_LABELS = {"Tg_storage_onset": "Tg, E' onset", "Tg_loss_modulus_peak": "Tg, E'' peak",
              "Tg_tan_delta_peak": "Tg, tan δ peak"}


def plot_solvent(fit):
    """Mass-loss fraction against time in the fitted window, with Eq. 14; residuals below."""
    c = fit.details["curve"]
    fig, ax, rax = _figure()
    t = np.asarray(c["x"]) / 60.0
    ax.plot(t, 100 * np.asarray(c["y"]), ".", ms=2, label="data")
    ax.plot(t, 100 * np.asarray(c["fit"]), "-",
            label=f"C1 = {100 * fit.values['C1']:.3g} %, A = {fit.values['A']:.3g} 1/s")
    ax.set_ylabel("mass loss [%]")
    ax.legend()
    start = fit.details.get("hold_start", {})
    T = fit.details.get("hold_temperature_nominal_K")
    where = Path(fit.details.get("source_path") or "").name
    ax.set_title("Solvent escape (Eq. 14)" + (f", {T - ZERO_CELSIUS:.1f} °C hold" if T else "")
                 + (f": {where}" if where else "") + (
                     f"\nt from the hold start at {start['time_s']:.4g} s" if start else ""),
                 fontsize="medium")
    rax.plot(t, 100 * np.asarray(c["residual"]), ".", ms=2)
    rax.set_xlabel("t [min]")
    rax.set_ylabel("residual [%]")
    return fig


#: Titles of the Arrhenius figures, by the name of the fit in the card.
_ARRHENIUS_TITLES = {
    "dma_frequency_sweep": "tau_s from the loss peaks (Arrhenius)",
    "tga_arrhenius": "solvent escape rate A (Arrhenius, Eq. 14)",
}


def plot_fit(name: str, fit):
    """The figure for a fit, by its model, or None when there is nothing to draw."""
    model = getattr(fit, "model", None)
    if model == "arrhenius" and "points" in fit.details:
        return plot_arrhenius(fit, title=_ARRHENIUS_TITLES.get(name, f"Arrhenius: {name}"))
    if model == "stress_relaxation":
        return plot_relaxation(fit)
    if model == "dma_temperature_sweep":
        return plot_temperature_sweep(fit)
    if model == "solvent_escape" and "curve" in fit.details:
        return plot_solvent(fit)
    if model == "berthelot" and fit.details.get("per_sample"):
        return plot_contact_angle(fit)
    return None


def healing_figure_png(entries: list[dict]) -> bytes:
    """:func:`_healing_figure` as PNG bytes."""
    return figure_png(_healing_figure(entries))


def _band_bars(ax, entry: dict, color) -> None:
    """The bands of an entry's healing times (``heal --band``) as horizontal bars at the depth
    of each healing fraction, the widest band thinnest; the median as a dot."""
    band = entry.get("band")
    if not band:
        return
    for j, h in enumerate(entry["healing"]):
        y = 1.0 - h["fraction"]
        med = band["median_s"][j]
        for k, b in enumerate(sorted(band["bands_percent"], reverse=True)):
            key = format(b, "g")
            lo, hi = band["low_s"][key][j], band["high_s"][key][j]
            # above the curves and the dotted lines, wide enough to see on a log axis; the
            # widest band the thinnest bar, with end caps so that a narrow one still shows
            ax.errorbar([med], [y], xerr=[[med - lo], [hi - med]], fmt="none", ecolor=color,
                        elinewidth=_BAR_WIDTHS[k % len(_BAR_WIDTHS)], capsize=4 + 2 * k,
                        alpha=0.75, zorder=4)
        ax.plot([med], [y], "o", color=color, ms=4, zorder=5)


#: Line widths of the band bars of a healing figure, widest band first.
_BAR_WIDTHS = (2.0, 5.0, 8.0)


def _healing_figure(entries: list[dict]):
    """Depth ratio against time (log axis) for each history of a ``plgafit heal`` run.

    With surface profiles in the entries (``--profile-times``), a second panel draws them
    (the paper's Fig. 4b). The time axis is logarithmic, so that curves at 37 and 65 °C, two
    and a half decades apart, are both readable.
    """
    from matplotlib.figure import Figure

    profiles = [(e, p) for e in entries for p in e.get("profiles", [])]
    fig = Figure(figsize=(8.4, 7.8 if profiles else 5.2), layout="constrained")
    axes = fig.subplots(2 if profiles else 1, 1, squeeze=False)[:, 0]
    ax = axes[0]
    for e in entries:
        c = e["curve"]
        t = np.asarray(c["t_s"])
        keep = t > 0
        label = "history" if e["temperature_C"] is None else f"{e['temperature_C']:.1f} °C"
        (line,) = ax.plot(t[keep], np.asarray(c["depth_ratio"])[keep], "-", label=label)
        _band_bars(ax, e, line.get_color())
    for h in entries[0]["healing"]:
        ax.axhline(1.0 - h["fraction"], color="0.6", lw=0.8, ls=":")
    ax.set_xscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("depth / b0 (on the axis)")
    datum = entries[0]["datum"]
    ax.set_title(f"Pore healing, {entries[0]['level']} level\n{datum[:1].upper()}{datum[1:]}",
                 fontsize="small")
    bands = entries[0].get("band", {}).get("bands_percent", [])
    from matplotlib.lines import Line2D

    handles, labels = ax.get_legend_handles_labels()
    if bands:
        for k, b in enumerate(sorted(bands, reverse=True)):
            handles.append(Line2D([], [], color="0.35", lw=_BAR_WIDTHS[k % len(_BAR_WIDTHS)],
                                  alpha=0.75))
            labels.append(f"{format(b, 'g')} % band of each time")
        handles.append(Line2D([], [], color="0.35", marker="o", ls="none", ms=4))
        labels.append("median (card's uncertainties)")
    handles.append(Line2D([], [], color="0.6", lw=0.8, ls=":"))
    labels.append("healing fractions asked")
    # beside the axes: inside, the legend covered the curves' late, deep part
    ax.legend(handles, labels, fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if profiles:
        for e, p in profiles:
            r, z = np.asarray(p["r_m"]) * 1e6, np.asarray(p["z_m"]) * 1e6
            where = "" if e["temperature_C"] is None else f"{e['temperature_C']:.1f} °C, "
            axes[1].plot(np.concatenate([-r[::-1], r]), np.concatenate([z[::-1], z]), "-",
                         lw=1.0, label=f"{where}t = {p['t_s']:.4g} s")
        axes[1].set_xlabel("r [µm]")
        axes[1].set_ylabel("z [µm]")
        axes[1].set_aspect("equal", adjustable="datalim")
        axes[1].legend(fontsize="x-small")
    return fig


def _fit_plots(fits: dict):
    """(file stem, kind, fit, figure or None) of every fit, and of the loss peaks a sweep fit
    holds, one figure at a time."""
    from plgafit.plotting import general_model

    for name, fit in fits.items():
        items = fit if isinstance(fit, list) else [fit]
        for i, f in enumerate(items):
            if getattr(f, "model", None) == "master_curve":   # the general model: three
                for key, draw in (("master_curve", general_model.plot_master_curve),
                                  ("shift_factors", general_model.plot_shift_factors),
                                  ("spectrum", general_model.plot_spectrum)):
                    yield key, key, f, draw(f)
                continue
            yield (f"{name}_{i}" if len(items) > 1 else name), name, f, plot_fit(name, f)
            peaks = getattr(f, "details", {}).get("loss_peaks")
            if peaks:
                yield "loss_peaks", "loss_peaks", f, plot_loss_peaks(peaks)


def fit_figures(fits: dict) -> list[tuple[str, bytes]]:
    """``(file name, PNG bytes)`` of every drawable fit."""
    return [(f"{stem}.png", figure_png(fig)) for stem, _, _, fig in _fit_plots(fits)
            if fig is not None]


def save_fit_figures(fits: dict, folder: str | Path) -> list[Path]:
    """Write a PNG per drawable fit into ``folder`` (created); returns the paths written."""
    from plgafit.atomic import write_all_atomic

    figures = fit_figures(fits)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return write_all_atomic((folder / name, png) for name, png in figures)


def plot_process_window(design):
    """The process window of ``plgafit design``: hold time (log) against temperature, the
    median share sealed as filled contours, the design time of each temperature (the share
    asked, with the confidence asked), and the design point."""
    fig, ax, _ = _figure(residuals=False)
    T = design.temperatures_K - ZERO_CELSIUS
    t = design.window_times_s / 3600.0
    levels = [0.0, 0.5, 0.8, 0.9, 0.95, 0.99, 1.0]
    filled = ax.contourf(T, t, design.window_sealed.T, levels=levels, cmap="Blues")
    fig.colorbar(filled, ax=ax, label="median share of pores sealed")
    finite = np.isfinite(design.time_s)
    # the design time of each temperature: above this line the share asked is sealed with
    # the confidence asked (a contour of the probability map would step between temperatures)
    ax.plot(T[finite], design.time_s[finite] / 3600.0, ".-", color="C3", lw=2, ms=5,
            label=f"{100 * design.seal:g} % sealed with {100 * design.confidence:g} % "
                  "confidence")
    if design.lowest:
        ax.plot([design.lowest["temperature_C"]], [design.lowest["time_s"] / 3600.0], "k*",
                ms=12, label="lowest temperature" + (" within the limit" if design.within_s
                                                     else ""))
    if design.within_s:
        ax.axhline(design.within_s / 3600.0, color="0.3", ls="--", lw=1,
                   label="longest hold allowed")
    ax.set_yscale("log")
    ax.set_xlabel("hold temperature [°C]")
    ax.set_ylabel("hold time [h]")
    ax.set_title(f"Process window: sealing {100 * design.seal:g} % of the pores "
                 f"(annealing {design.mode})", fontsize="medium")
    ax.legend(fontsize="small", loc="upper center", bbox_to_anchor=(0.5, -0.12), ncols=2)
    return fig


#: What the healing figure of the report shows, for its caption.
HEALING_BANDS_CAPTION = (
    "The time for the pore of the paper's Fig. 9 to heal 85 % (its depth down to 0.15 b0), "
    "against the hold temperature, on a log axis. Lines: the card's own values; dark bands: "
    "the central 68 % of the Monte Carlo draws of the card's correlated uncertainties; light "
    "bands: the central 95 %. With annealed states: 'none' is the film as made, 'full' the "
    "longest anneal's state held throughout, 'coupled' the state following the solvent lost "
    "along the hold (Eq. 14).")

_MODE_LABELS = {"none": "as made (no annealing)", "full": "fully annealed",
                "coupled": "coupled: annealing during the hold"}


def plot_healing_bands(table, crossing: dict | None = None):
    """t85 against T (°C) with the 68 % and 95 % bands, one colour per annealing mode
    (a table of :func:`plgafit.report.healing_table`): the paper's Fig. 10 with its
    uncertainty. ``crossing`` (:func:`plgafit.healing.uncertainty.crossing.extremes_crossing`)
    marks where the none and full extremes cross, with its 95 % interval, or says in the
    legend that they do not."""
    fig, ax, _ = _figure(residuals=False)
    if crossing is not None:
        if crossing["interval_95_C"] is not None:
            lo, hi = crossing["interval_95_C"]
            ax.axvspan(lo, hi, color="0.5", alpha=0.15, lw=0)
            ax.axvline(crossing["median_C"], color="0.3", ls=":", lw=1,
                       label=f"extremes cross: {crossing['median_C']:.1f} °C "
                             f"(95 %: {lo:.1f}-{hi:.1f})")
        else:
            a, b = crossing["range_C"]
            ax.plot([], [], " ", label=f"extremes do not cross {a:g}-{b:g} °C "
                                       f"({100 * crossing['share']:.2g} % of draws do)")
    for i, (mode, rows) in enumerate(table.groupby("annealing", sort=False)):
        T = rows["T [°C]"].to_numpy()
        color = f"C{i}"
        ax.fill_between(T, rows["95 % band from [h]"], rows["95 % band to [h]"], color=color,
                        alpha=0.15, lw=0)
        ax.fill_between(T, rows["68 % band from [h]"], rows["68 % band to [h]"], color=color,
                        alpha=0.35, lw=0)
        ax.plot(T, rows["t85, card values [h]"], "o-", color=color, ms=4,
                label=_MODE_LABELS.get(mode, mode))
    ax.fill_between([], [], [], color="0.4", alpha=0.35, lw=0, label="68 % band")
    ax.fill_between([], [], [], color="0.4", alpha=0.15, lw=0, label="95 % band")
    ax.set_yscale("log")
    ax.set_xlabel("hold temperature [°C]")
    ax.set_ylabel("time to 85 % healing [h]")
    ax.set_title("Time to heal the Fig. 9 pore 85 %, with its uncertainty")
    ax.grid(True, which="both", lw=0.3, color="0.85")
    ax.legend(fontsize="small")
    return fig


#: Captions of the report's fit figures, by the name of the fit in the card.
_CAPTIONS = {
    "stress_relaxation": (
        "Stress relaxation, each temperature's fitted window after the SLS drop: ln E against "
        "t/τ_m, where Eq. 3 is a straight line of slope −1 (points: data; lines: the fit). "
        "Below: the residuals of ln E."),
    "stress_relaxation_arrhenius": (
        "τ_m of each temperature (points) and the Arrhenius law fitted to them (line, Eq. 2), "
        "against 1000/T with °C on the top axis. Below: the residuals of ln τ_m."),
    "dma_temperature_sweep": (
        "DMA temperature sweeps: E′ (solid) and E″ (dashed) of each specimen, and tan δ below; "
        "the vertical lines are the three Tg of ASTM E1640 (dotted lines: the onset tangents)."),
    "dma_frequency_sweep": (
        "τ_s from the loss peaks (points) and its Arrhenius law (line), against 1000/T with °C "
        "on the top axis. Below: the residuals of ln τ_s."),
    "loss_peaks": (
        "The loss modulus near each frequency sweep's peak (points) and the SLS peak fitted to "
        "it (lines, Eq. 12b). Below: the residuals of ln E″."),
    "contact_angle": (
        "Every water drop (grey), each film's mean ± the SD of its drops, and the pooled mean "
        "with its ± 2 stderr band, from which γ follows by Berthelot (Eq. 10)."),
    "tga": (
        "Isothermal TGA hold: the mass lost (points) in the fitted first hour and Eq. 14 "
        "(line). Below: the residuals."),
    "tga_arrhenius": (
        "The solvent escape rate A of each hold (points) and its Arrhenius law (line), against "
        "1000/T with °C on the top axis. Below: the residuals of ln A."),
    "master_curve": (
        "The master curve at T_ref: every point shifted by its temperature's a_T (colour: "
        "temperature; E′ filled, E″ open) and the fitted Prony series (lines). Below: the "
        "residuals of ln modulus, the test of superposition at each temperature."),
    "shift_factors": (
        "ln a_T of each temperature, found from the data with no law assumed (± 2 stderr; open: "
        "does not superpose), each shift law fitted to them, and the chosen law's 95 % band. "
        "Below: the shift factors less the chosen law."),
    "spectrum": (
        "The discrete relaxation spectrum (E_i at τ_i, ± 2 stderr) and the continuous H(τ) by "
        "Tikhonov regularization, its weight by generalized cross-validation, per step of "
        "ln τ so that the two compare."),
}
_TITLES = {"stress_relaxation": "Stress relaxation windows",
           "stress_relaxation_arrhenius": "Arrhenius law of τ_m",
           "dma_temperature_sweep": "DMA temperature sweeps and Tg",
           "dma_frequency_sweep": "Arrhenius law of τ_s", "loss_peaks": "Loss peaks",
           "contact_angle": "Water contact angles", "tga": "Solvent escape",
           "tga_arrhenius": "Arrhenius law of the solvent escape rate",
           "master_curve": "Master curve (time-temperature superposition)",
           "shift_factors": "Shift factors and shift laws",
           "spectrum": "Relaxation spectrum"}


def report_figures(fits: dict) -> list[tuple[str, str, bytes]]:
    """(title, caption, PNG) of every fit's figure, for the report: :func:`fit_figures`'s, and
    the Arrhenius law of τ_m, which lives inside the relaxation fit."""
    from types import SimpleNamespace

    out = []
    for _, kind, f, fig in _fit_plots(fits):
        figs = [(kind, fig)]
        if kind == "stress_relaxation":
            arr = f.details["arrhenius"]
            figs.append(("stress_relaxation_arrhenius", plot_arrhenius(
                SimpleNamespace(values=arr["values"], details=arr["details"],
                                statistics=arr.get("statistics", {})),
                title="tau_m of the stress relaxation (Arrhenius, Eq. 2)")))
        for key, shown in figs:
            if shown is None:
                continue
            title = _TITLES.get(key, key)
            if key == "tga":
                where = Path(f.details.get("source_path") or "").name
                title += f": {where}" if where else ""
            out.append((title, _CAPTIONS.get(key, ""), figure_png(shown)))
    return out
