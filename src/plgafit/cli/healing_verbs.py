"""The healing verbs of the ``plgafit`` command line: ``heal``, ``fit-healing``, ``design`` and
``table build``.

Each parses its options, calls :mod:`plgafit.pipeline.prediction` and prints; the physics and
the rules of the healing workflows live there. Every output is checked before any work starts
and written atomically at the end (:mod:`plgafit.atomic`).
"""

from __future__ import annotations

import sys

from plgafit.cli.commands import _write_json
from plgafit.errors import UsageError


def _option_ranges() -> dict:
    """Plausible ranges of the options of ``heal`` (V12, V15), in SI: the material's are the
    flow law's own (:attr:`plgafit.healing.FlowLaw.RANGES`), so the CLI and the API refuse
    alike."""
    from plgafit.healing import FlowLaw

    return {**FlowLaw.RANGES, "eta0": (1e-300, 1e300, "Pa s"), "band": (1.0, 99.9, "%"),
            "time_budget": (1e-3, 1e7, "s")}


#: Options of ``heal`` that contradict each other: each pair is refused by name (V15).
_CONFLICTS = [("card", "gamma"), ("card", "gamma_over_eta"), ("card", "eta0"), ("card", "Q"),
              ("gamma_over_eta", "gamma"), ("gamma_over_eta", "eta0"),
              ("a0", "volume"), ("a0", "aspect"), ("b0", "volume"), ("b0", "aspect"),
              ("history", "temperature")]


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _check_heal_options(args) -> None:
    """Refuse conflicting options by name, and material options outside their plausible range,
    before any work (BAD_INPUTS.md V12, V15)."""
    import math

    def given(name):
        value = getattr(args, name, None)
        return value is not None and value != [] and value != ""

    for first, second in _CONFLICTS:
        if given(first) and given(second):
            raise UsageError(f"{_flag(first)} and {_flag(second)} contradict each other: give "
                             "one of them")
    for name, (lo, hi, unit) in _option_ranges().items():
        values = getattr(args, name, None)
        for value in values if isinstance(values, list) else [values]:
            if value is not None and not (math.isfinite(value) and lo <= value <= hi):
                raise UsageError(f"{_flag(name)} {value!r} is outside the plausible range "
                                 f"{lo:g}-{hi:g} {unit}")


class _ProgressBar:
    """The progress of a long (nonlinear) healing run, drawn on a terminal's stderr."""

    def __init__(self, width: int = 40) -> None:
        self.width = width
        self.shown = False

    def __call__(self, done: float) -> None:
        n = round(self.width * min(max(done, 0.0), 1.0))
        sys.stderr.write(f"\r  healing [{'#' * n}{'.' * (self.width - n)}] {100 * done:5.1f} %")
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\r" + " " * (self.width + 30) + "\r")
            sys.stderr.flush()


def _flow_law(args):
    """The material of ``plgafit heal`` without a card: the shear-viscosity options."""
    from plgafit.healing import FlowLaw

    if args.gamma_over_eta is not None:
        return (FlowLaw.from_rate_prefactor(args.gamma_over_eta, args.Q) if args.Q is not None
                else FlowLaw(gamma_over_eta=args.gamma_over_eta))
    if args.gamma is not None and args.eta0 is not None and args.Q is not None:
        return FlowLaw.from_prefactor(args.gamma, args.eta0, args.Q)
    raise UsageError("give the material: --card, or --gamma with --eta0 and --Q, or "
                     "--gamma-over-eta (with --Q for an Arrhenius law)")


def _geometry(args):
    """The pore of ``heal`` and ``fit-healing``: --a0 --b0 --H0, or --volume --aspect --H0."""
    from plgafit.healing import PoreGeometry
    from plgafit.units import parse_length

    if args.volume is not None:
        if args.aspect is None or args.H0 is None:
            raise UsageError("--volume needs --aspect (a0/b0) and --H0")
        return PoreGeometry.from_volume(parse_length(args.volume, "--volume", 3), args.aspect,
                                        parse_length(args.H0, "--H0"), base=args.base)
    if None not in (args.a0, args.b0, args.H0):
        return PoreGeometry(parse_length(args.a0, "--a0"), parse_length(args.b0, "--b0"),
                            parse_length(args.H0, "--H0"), base=args.base)
    raise UsageError("give the geometry: --a0 --b0 --H0, or --volume --aspect --H0")


def cmd_fit_healing(args) -> int:
    """γ/μ0 (and Q) from a CSV of observed healing times (issue 11 §2)."""
    from plgafit.pipeline.prediction import fit_healing_times

    geometry = _geometry(args)
    if args.plot:
        from plgafit.atomic import check_output

        check_output(args.plot)  # before any work: never over an input
    result = fit_healing_times(args.path, geometry, healed=args.healed, Q=args.Q,
                               level=args.level)
    fit, res = result.fit, result.result
    if args.json:
        _write_json(result.summary())
    else:
        sys.stdout.write(f"healing level {res.level} ({res.reason}); reduced times "
                         + ", ".join(f"xi({f:g}) = {x:.4g} m" for f, x in result.xi.items())
                         + "\n" + fit.report().rstrip("\n") + "\n"
                         + f"stderr (dof {fit.details['dof'] or 'infinite'}): "
                         f"{fit.details['stderr_convention']}\n")
    if args.plot:
        from plgafit.atomic import write_bytes_atomic
        from plgafit.plotting import figure_png, plot_healing_fit

        write_bytes_atomic(args.plot, figure_png(plot_healing_fit(fit)))
    return 0 if fit.success else 1


def _population(args):
    """The pores of ``design``: a measured CSV or a log-normal sample."""
    from plgafit.pipeline.prediction import PorePopulation
    from plgafit.units import parse_length

    H0 = None if args.H0 is None else parse_length(args.H0, "--H0")
    R = None if args.radius is None else parse_length(args.radius, "--radius")
    if (args.population is None) == (args.lognormal is None):
        raise UsageError("give the pores: --population FILE or --lognormal MEDIAN_A0,GSD")
    if args.population is not None:
        return PorePopulation.read(args.population, H0=H0, radius=R)
    try:
        median, gsd = args.lognormal.split(",")
        median_a0, gsd = parse_length(median, "--lognormal"), float(gsd)
    except ValueError:
        raise UsageError(f"--lognormal takes MEDIAN_A0,GSD such as 2.5um,1.3, not "
                         f"{args.lognormal!r}") from None
    if args.aspect is None or (H0 is None) == (R is None):
        raise UsageError("--lognormal needs --aspect (a0/b0) and one of --H0 or --radius")
    return PorePopulation.lognormal(median_a0, gsd, aspect=args.aspect,
                                    aspect_gsd=args.aspect_gsd, H0=H0 if R is None else R,
                                    n=args.pores, seed=None, particle=R is not None)


def cmd_design(args) -> int:
    from plgafit.parallel import cluster
    from plgafit.pipeline.prediction import check_design_output, design, material_card
    from plgafit.units import parse_duration, parse_temperatures, readable_duration

    card = material_card(args.card, dict(args.assume_stderr or []))
    within = None if args.within is None else parse_duration(args.within, "--within")
    temps = parse_temperatures(args.temperature)   # K
    if args.output is not None:
        check_design_output(args.output)  # before any work: never over an input
    population = _population(args)
    with cluster(args.workers, args.scheduler) as client:
        result = design(card, population, temperatures=temps, extrapolate=args.extrapolate,
                        mode=args.annealing, output=args.output, client=client, seal=args.seal,
                        confidence=args.confidence, within=within, fraction=args.healed,
                        draws=args.draws, seed=args.seed, rtol=args.rtol,
                        nonlinear=args.nonlinear)
    summary = result.summary()
    if args.json:
        _write_json(summary)
        return 0
    lines = [f"seal {100 * args.seal:g} % of the pores (healed {100 * args.healed:g} %) with "
             f"{100 * args.confidence:g} % confidence; annealing {result.mode}; "
             f"{result.draws} draws" + (", pores resampled" if result.bootstrap else ""),
             f"pores outside every level: {100 * result.undetermined['number']:.3g} % "
             "(counted as not sealed)",
             "  T [°C]   hold needed        median"]
    for r in summary["by_temperature"]:
        t, m = r["time_s"], r["median_s"]
        lines.append(f"  {r['temperature_C']:6.1f}   "
                     f"{'never' if t is None else readable_duration(t):>12}  "
                     f"{'never' if m is None else readable_duration(m):>12}")
    low = summary["lowest"]
    lines.append("lowest temperature" + (f" within {readable_duration(within)}" if within
                                          else "") + ": " + (
        "none on the grid" if low is None else
        f"{low['temperature_C']:g} °C for {readable_duration(low['time_s'])}"))
    sys.stdout.write("\n".join(lines) + "\n")
    for note in summary["notes"]:   # extrapolated laws, states below their Tg
        sys.stderr.write(f"plgafit: warning: {note}\n")
    return 0


def cmd_table(args) -> int:
    import logging

    from plgafit.parallel import cluster
    from plgafit.pipeline.prediction import build_table

    # a build takes minutes to hours: its progress lines show without -v
    logging.getLogger("plgafit.healing.levels.table_build").setLevel(logging.INFO)
    with cluster(args.workers, args.scheduler) as client:
        grid, data = build_table(args.grid, args.out, client=client)
    sys.stdout.write(f"wrote {args.out}: {len(grid.aspect)} x {len(grid.thickness)} runs, "
                     f"stated error {data['interpolation_error']:.3g} over "
                     f"{len(data['checks'])} off-grid checks\n")
    return 0


def _fractions(text: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise UsageError(f"--healed takes fractions such as 0.5,0.85, not {text!r}") from None


def _profile_times(text: str | None) -> list[float]:
    if not text:
        return []
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise UsageError(f"--profile-times takes times in s such as 60,600, not "
                         f"{text!r}") from None


def cmd_heal(args) -> int:
    from plgafit.healing import TemperatureHistory
    from plgafit.pipeline.prediction import predict
    from plgafit.units import parse_temperatures

    _check_heal_options(args)
    card = None
    if args.card:
        from plgafit.card import load_card

        card = load_card(args.card)
    law = None if card is not None else _flow_law(args)
    geometry = _geometry(args)
    fractions = _fractions(args.healed)
    if not (args.history or args.temperature):
        raise UsageError("give --temperature (°C) or --history FILE")
    history = TemperatureHistory.read(args.history) if args.history else None
    temperatures = None if history is not None else parse_temperatures(args.temperature)
    if args.plot:
        from plgafit.atomic import check_output

        check_output(args.plot)
    bar = _ProgressBar() if sys.stderr.isatty() else None
    try:
        prediction = predict(geometry, card=card, law=law, temperatures=temperatures,
                             history=history, fractions=fractions, mode=args.annealing,
                             level=args.level, rtol=args.rtol,
                             profiles=_profile_times(args.profile_times), datum=args.datum,
                             time_budget=args.time_budget, table=args.table,
                             bands=args.band or (), band_method=args.band_method,
                             draws=args.draws, seed=args.seed,
                             assume=dict(args.assume_stderr or []),
                             between=args.between, monotone=args.monotone,
                             extrapolate=args.extrapolate, progress=bar)
    finally:
        if bar is not None:
            bar.close()
    out = prediction.summary()
    figure = None
    if args.plot:
        from plgafit.plotting import healing_figure_png

        figure = healing_figure_png(out)
    if args.json:
        _write_json(out)
    else:
        sys.stdout.write(_heal_table(geometry, fractions, out))
    if figure is not None:
        from plgafit.atomic import write_bytes_atomic

        write_bytes_atomic(args.plot, figure)
    return 0


def _heal_table(geometry, fractions, out) -> str:
    """The text output of ``plgafit heal``: times in s with a readable unit beside them."""
    from plgafit.units import readable_duration

    first = out[0]
    material = first["material"]
    lines = [f"pore a0 = {geometry.a0 * 1e6:.4g} um, b0 = {geometry.b0 * 1e6:.4g} um, H0 = "
             f"{geometry.H0 * 1e6:.4g} um, {geometry.base} base",
             f"level {first['level']} ({first['reason']})",
             f"depth datum: {first['datum']}",
             *([f"annealing: {first['annealing']['mode']} (states: "
                f"{', '.join(first['annealing']['states'])})"] if "annealing" in first else []),
             f"viscosity: {material.get('definition', material.get('viscosity'))}",
             "  T [°C]  " + "  ".join(f"{'t(' + format(f, 'g') + ')':>22}" for f in fractions)]
    for e in out:
        T = "history" if e["temperature_C"] is None else f"{e['temperature_C']:7.2f}"
        T += " *" if e.get("extrapolated") else ""
        times = "  ".join(f"{h['t_s']:10.4g} s ({readable_duration(h['t_s']):>9})"
                          if h["t_s"] is not None else f"{'never':>22}" for h in e["healing"])
        lines.append(f"  {T}  {times}")
        if "final_depth" in e:   # a solid: healing stops short
            lines.append(f"  {'':7}  {e['notes'][0]}")
        if e.get("annealing", {}).get("sls_share"):
            lines.append(f"  {'':7}  SLS arm's share of mu: " + ", ".join(
                f"{lab} {100 * v:.2g} %" for lab, v in e["annealing"]["sls_share"].items()))
        if e.get("annealing", {}).get("outside_extremes"):
            lines.append(f"  {'':7}  {e['annealing']['notes'][-1]}")
        band = e.get("band")
        for b in (band or {}).get("bands_percent", []):
            key = format(b, "g")
            spans = "  ".join(f"{readable_duration(lo) + ' - ' + readable_duration(hi):>22}"
                              for lo, hi in zip(band["low_s"][key], band["high_s"][key],
                                                strict=True))
            lines.append(f"  {key + ' %':>7}  {spans}")
    marked = [e for e in out if e.get("extrapolated")]
    if marked:
        lo, hi = marked[0]["fitted_range_C"]
        lines.append(f"* extrapolated: outside the viscosity law's fitted range {lo:.2f}-"
                     f"{hi:.2f} °C")
    lines += [f"annealing: {n}" for n in dict.fromkeys(
        n for e in out for n in e.get("annealing", {}).get("notes", [])
        if not e["annealing"].get("outside_extremes") or n != e["annealing"]["notes"][-1])]
    if any("band" in e for e in out):
        b = out[0]["band"]
        how = (f"Monte Carlo, {b['draws']} draws" if b["method"] == "mc"
               else "first-order propagation")
        lines.append(f"bands: central intervals of the healing time from the card's "
                     f"uncertainties ({how})")
        lines += [f"  note: {n}" for n in dict.fromkeys(
            n for e in out for n in e.get("band", {}).get("notes", []))]
    return "\n".join(lines) + "\n"
