"""The verbs of the ``plgafit`` command line (:mod:`plgafit.cli` parses and dispatches).

Each verb is a thin layer over :mod:`plgafit.pipeline`, :mod:`plgafit.healing` or
:mod:`plgafit.synth`; heavy modules are imported inside the verbs. Every output is checked
before any work starts and written atomically at the end (:mod:`plgafit.atomic`).
"""

from __future__ import annotations

import sys

from plgafit.cli import FIT_KINDS
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import CardFitError, FitError, UsageError
from plgafit.vocabulary import KIND_NAMES


def _log():
    """The CLI's logger (logging is imported when a command runs, not for --help)."""
    import logging

    return logging.getLogger("plgafit")


def _write_json(doc) -> None:
    import json

    sys.stdout.write(json.dumps(doc, indent=2, ensure_ascii=False) + "\n")


def _fmt_temps(temps) -> str:
    shown = [f"{t:g}" for t in temps if t is not None]
    return ", ".join(shown) + " °C" if shown else "none"


def cmd_inspect(args) -> int:
    from plgafit.pipeline import inspect_paths

    entries = inspect_paths(args.paths, kind=args.kind, format=args.format)
    if args.json:
        _write_json(entries)
    else:
        for e in entries:
            lines = [e["path"]]
            if e.get("error"):
                lines.append(f"  error     {e['error']}")
            else:
                lines.append(
                    f"  kind      {e['kind']}  ({e['format']}, {e['encoding']}, delimiter "
                    f"{e['delimiter']!r}, decimal {e['decimal']!r})"
                )
                lines.append(f"  points    {e['n_points']} in {e['n_steps']} step(s)")
                lines.append(f"  nominal T {_fmt_temps(e['temperatures_C'])}")
                cols = "; ".join(f"{c['quantity']} = '{c['name']}' [{c['unit']}]"
                                 for c in e["columns"])
                lines.append(f"  columns   {cols}")
                if e.get("instrument") or e.get("software"):
                    src = f"{e.get('instrument') or '?'}, {e.get('software') or '?'}"
                    lines.append(f"  source    {src} {e.get('software_version') or ''}".rstrip())
                for w in e["warnings"] or ["none"]:
                    lines.append(f"  warning   {w}" if w != "none" else "  warnings  none")
            sys.stdout.write("\n".join(lines) + "\n")
        n_bad = sum(1 for e in entries if e.get("error"))
        sys.stdout.write(f"{len(entries)} file(s), {len(entries) - n_bad} read, {n_bad} failed\n")
    return 1 if any(e.get("error") for e in entries) else 0


def cmd_synth(args) -> int:
    from plgafit.synth import DEFAULT_SEED, Protocol, generate_dataset

    if args.thin_after is not None and args.thin_after <= 0:
        raise UsageError(f"--thin-after must be positive, not {args.thin_after}")
    protocol = Protocol(log_thin_after=args.thin_after)
    seed = DEFAULT_SEED if args.seed is None else args.seed
    manifest = generate_dataset(args.outdir, protocol=protocol, seed=seed)
    for rec in manifest:
        _log().info("wrote %s (%s, %s)", rec.path, rec.kind, rec.format)
    sys.stdout.write(f"wrote {len(manifest)} file(s) to {args.outdir}\n")
    return 0


def _celsius_to_K(text: str | None, option: str) -> float | None:
    """A temperature option in °C, in K, inside the range a card holds (None if not given)."""
    from plgafit.card import TEMPERATURE_RANGE
    from plgafit.units import parse_celsius

    return None if text is None else parse_celsius(text, option, TEMPERATURE_RANGE)


def cmd_card(args) -> int:
    import math
    from pathlib import Path

    from plgafit.atomic import check_output, write_all_atomic
    from plgafit.card import card_text, relate_inputs
    from plgafit.pipeline import card_report, characterize
    from plgafit.pipeline.report import failure_report

    if not (math.isfinite(args.E_inf) and args.E_inf >= 0):
        raise UsageError(f"--E-inf must be a finite modulus >= 0 Pa, not {args.E_inf}")
    if args.batch is not None:
        if args.paths:
            raise UsageError("--batch SAMPLES_DIR takes the place of the PATHs")
        return _card_batch(args)
    if not args.paths:
        raise UsageError("plgafit card: give the PATHs of the files and folders to fit "
                         "(or --batch SAMPLES_DIR)")
    if args.workers is not None or args.scheduler is not None:
        raise UsageError("--workers and --scheduler are for --batch: one card is one process")
    out = Path(args.output)
    report_path = out.with_suffix(".report.txt")
    for path in (out, report_path):
        check_output(path)  # before any work: never over an input (BAD_INPUTS.md O4)
    prony_T = _celsius_to_K(args.prony_temperature, "--prony-temperature")
    annealed = [_anneal(text) for text in args.annealed or ()]
    try:
        card, fits = characterize(args.paths, prony_temperature=prony_T,
                                  E_inf=args.E_inf, kinds=_kinds(args),
                                  hold_starts=_hold_starts(args), annealed=annealed)
    except CardFitError as exc:
        # a failed fit still gives a report, never a partial card (BAD_INPUTS.md O3)
        write_all_atomic([(report_path, failure_report(exc.inputs, str(exc)).encode())])
        raise FitError(f"{exc} (no card written; the failure report is {report_path})") from None
    report = card_report(card, fits)
    outputs = [(out, card_text(relate_inputs(card, out), out).encode()),
               (report_path, report.encode())]
    outputs += _figures(args, fits)
    write_all_atomic(outputs)
    if args.json:
        _write_json(card)
    else:
        sys.stdout.write(report)
        sys.stdout.write(f"wrote {out} and {report_path}\n")
    return 0


def _card_batch(args) -> int:
    """``plgafit card --batch SAMPLES_DIR -o OUTDIR``: a card per sample and a summary."""
    import csv
    import io
    from pathlib import Path

    from plgafit.atomic import check_output, write_all_atomic
    from plgafit.card import card_text, relate_inputs
    from plgafit.parallel import cluster, run_tasks
    from plgafit.pipeline.batch import (
        SUMMARY_COLUMNS,
        characterize_sample,
        samples_of,
        summary_row,
    )

    out = Path(args.output)
    samples = samples_of(args.batch)
    out.mkdir(parents=True, exist_ok=True)
    check_output(out / "summary.csv")
    rows = []

    def record(folder, result):
        path = out / f"{result['sample']}.card.json"
        if "card" in result:
            write_all_atomic([(path, card_text(relate_inputs(result["card"], path),
                                               path).encode()),
                              (path.with_suffix(".report.txt"), result["report"].encode())])
        rows.append(summary_row(result, path if "card" in result else None))
        _log().info("%d/%d %s: %s", len(rows), len(samples), result["sample"],
                    rows[-1]["status"])

    with cluster(args.workers, args.scheduler) as client:
        run_tasks(characterize_sample, [str(s) for s in samples], client=client,
                  on_result=record)
    rows.sort(key=lambda r: r["sample"])
    buf = io.StringIO()
    buf.write(f"# batch of {args.batch}: {len(rows)} samples; written by plgafit\n")
    writer = csv.DictWriter(buf, fieldnames=SUMMARY_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_all_atomic([(out / "summary.csv", buf.getvalue().encode())])
    bad = [r for r in rows if r["status"] != "ok"]
    sys.stdout.write(f"{len(rows) - len(bad)} of {len(rows)} samples made a card; wrote "
                     f"{out / 'summary.csv'}\n" + "".join(f"  {r['sample']}: {r['error']}\n"
                                                         for r in bad))
    return 1 if bad else 0


def _anneal(text: str):
    """``0.5h@65C=DIR`` (also ``30min``, ``338.15K``) as a :class:`plgafit.pipeline.Anneal`."""
    import re

    from plgafit.pipeline import Anneal

    m = re.fullmatch(r"\s*([0-9.]+)\s*(h|min)\s*@\s*(-?[0-9.]+)\s*(C|°C|K)\s*=(.+)", text)
    if m is None:
        raise UsageError(f"--annealed takes HOURS@TEMPERATURE=DIR such as 0.5h@65C=annealed/30min, "
                         f"not {text!r}")
    try:
        amount, T = float(m.group(1)), float(m.group(3))
    except ValueError:
        raise UsageError(f"--annealed {text!r}: the time and the temperature must be "
                         "numbers") from None
    hours = amount / 60.0 if m.group(2) == "min" else amount
    kelvin = T if m.group(4) == "K" else T + ZERO_CELSIUS
    return Anneal(hours, kelvin, (m.group(5),))


def _figures(args, fits) -> list[tuple]:
    """``(path, PNG bytes)`` of the fit figures for ``--plot DIR`` (the folder is created)."""
    if not getattr(args, "plot", None):
        return []
    from pathlib import Path

    from plgafit.plotting import fit_figures

    figures = fit_figures(fits)
    folder = Path(args.plot)
    folder.mkdir(parents=True, exist_ok=True)
    return [(folder / name, png) for name, png in figures]


def cmd_fit(args) -> int:
    from plgafit.pipeline import card_report, fragment

    options = {}
    if args.command == "fit-tga":
        options["tga_window"] = _window(args.window)
        options["hold_starts"] = _hold_starts(args)
    frag, fits = fragment(args.paths, FIT_KINDS[args.command], kinds=_kinds(args), **options)
    figures = _figures(args, fits)
    if figures:
        from plgafit.atomic import write_all_atomic

        write_all_atomic(figures)
    if args.json:
        _write_json(frag)
    else:
        sys.stdout.write(card_report(frag, fits))
    return 0 if all(getattr(f, "success", True) for f in _flat(fits)) else 1


def _flat(fits: dict):
    for f in fits.values():
        yield from f if isinstance(f, list) else [f]


def _window(text: str) -> float | None:
    if text == "all":
        return None
    try:
        value = float(text)
    except ValueError:
        raise UsageError(f"--window takes seconds or 'all', not {text!r}") from None
    if not value > 0:
        raise UsageError(f"--window must be positive, not {text!r}")
    return value


def cmd_validate(args) -> int:
    from plgafit.card import load_card

    card = load_card(args.card)
    sys.stdout.write(f"ok: {args.card} is a valid plgafit material card "
                     f"(schema version {card['schema_version']})\n")
    return 0


def cmd_export(args) -> int:
    import math

    from plgafit.card import load_card
    from plgafit.pipeline import export_prony

    if args.E_inf is not None and not (math.isfinite(args.E_inf) and args.E_inf >= 0):
        raise UsageError(f"--E-inf must be a finite modulus >= 0 Pa, not {args.E_inf}")
    if args.output is not None:
        from plgafit.atomic import check_output

        check_output(args.output)  # before any work
    card = load_card(args.card)
    effects: list = []
    temperature = _celsius_to_K(args.temperature, "--temperature")
    if temperature is not None:
        from plgafit.healing import FlowLaw
        from plgafit.pipeline.prediction import check_temperatures

        # one rule with heal: a temperature outside the card's laws needs --extrapolate (V15;
        # 323.15 meant as K gave a series for 596 K)
        check_temperatures(FlowLaw.from_card(card), [temperature], args.extrapolate)
    text = export_prony(card, args.format, temperature=temperature, output=args.output,
                        E_inf=args.E_inf, effects=effects)
    if args.output is None:
        sys.stdout.write(text)
    else:
        sys.stdout.write(f"wrote {args.output}\n")
    for effect in effects:
        if effect["t_s"] is not None:
            sys.stderr.write(f"plgafit: {effect['text']}\n")
    return 0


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
    logging.getLogger("plgafit.healing.tablebuild").setLevel(logging.INFO)
    with cluster(args.workers, args.scheduler) as client:
        grid, data = build_table(args.grid, args.out, client=client)
    sys.stdout.write(f"wrote {args.out}: {len(grid.aspect)} x {len(grid.thickness)} runs, "
                     f"stated error {data['interpolation_error']:.3g} over "
                     f"{len(data['checks'])} off-grid checks\n")
    return 0


def cmd_report(args) -> int:
    from plgafit.pipeline.prediction import material_card
    from plgafit.report import write_report

    card = material_card(args.card, dict(args.assume_stderr or []))
    written = write_report(card, args.card, args.output, tables=args.tables,
                           data_root=args.data, seed=args.seed)
    sys.stdout.write("wrote " + ", ".join(map(str, written)) + "\n")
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
                          for h in e["healing"])
        lines.append(f"  {T}  {times}")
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
    if any("band" in e for e in out):
        b = out[0]["band"]
        how = (f"Monte Carlo, {b['draws']} draws" if b["method"] == "mc"
               else "first-order propagation")
        lines.append(f"bands: central intervals of the healing time from the card's "
                     f"uncertainties ({how})")
        lines += [f"  note: {n}" for n in dict.fromkeys(
            n for e in out for n in e.get("band", {}).get("notes", []))]
    return "\n".join(lines) + "\n"


def _per_path(items, option: str, convert) -> dict | None:
    """A repeatable ``[PATH=]VALUE`` option as {path or "*": value} (plgafit.pipeline.per_path).

    ``convert`` turns the text of a value into the value, or raises ValueError.
    """
    if not items:
        return None
    out = {}
    for item in items:
        path, sep, text = item.rpartition("=")
        try:
            out[path if sep else "*"] = convert(text)
        except ValueError as exc:
            raise UsageError(f"{option} {item!r}: {exc}") from None
    return out


def _kinds(args) -> dict[str, str] | None:
    """``--kind`` as {path or "*": kind}: ``KIND`` for every file, ``PATH=KIND`` for one."""
    def kind(text: str) -> str:
        if text not in KIND_NAMES:
            raise ValueError(f"unknown kind {text!r}; expected one of {', '.join(KIND_NAMES)} "
                             "(or PATH=KIND)")
        return text

    return _per_path(getattr(args, "kind", None), "--kind", kind)


def _hold_starts(args) -> dict[str, float] | None:
    """``--hold-start`` as {path or "*": seconds from the start of the TGA run}."""
    import math

    def seconds(text: str) -> float:
        value = float(text)
        if not (math.isfinite(value) and value >= 0):
            raise ValueError("a hold start is seconds >= 0 from the start of the run")
        return value

    return _per_path(getattr(args, "hold_start", None), "--hold-start", seconds)


