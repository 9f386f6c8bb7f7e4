"""The ``plgafit`` command line.

Each verb is a thin layer over :mod:`plgafit.pipeline` or :mod:`plgafit.synth`. A user error
prints one line on stderr and exits 1 (data) or 2 (usage), never a traceback. Heavy modules are
imported inside the verbs so that ``plgafit --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import logging
import re
import sys
from collections.abc import Sequence

from plgafit import __version__
from plgafit.errors import PlgafitError, UsageError

logger = logging.getLogger("plgafit")


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and a UsageError."""

    def error(self, message: str):
        raise UsageError(f"{self.prog}: {message}")


def _fmt_temps(temps) -> str:
    shown = [f"{t:g}" for t in temps if t is not None]
    return ", ".join(shown) + " °C" if shown else "none"


def _cmd_inspect(args) -> int:
    from plgafit.pipeline import inspect_paths

    entries = inspect_paths(args.paths, kind=args.kind, format=args.format)
    if args.json:
        sys.stdout.write(json.dumps(entries, indent=2, ensure_ascii=False) + "\n")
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


def _cmd_synth(args) -> int:
    from plgafit.synth import DEFAULT_SEED, Protocol, generate_dataset

    if args.thin_after is not None and args.thin_after <= 0:
        raise UsageError(f"--thin-after must be positive, not {args.thin_after}")
    protocol = Protocol(log_thin_after=args.thin_after)
    seed = DEFAULT_SEED if args.seed is None else args.seed
    manifest = generate_dataset(args.outdir, protocol=protocol, seed=seed)
    for rec in manifest:
        logger.info("wrote %s (%s, %s)", rec.path, rec.kind, rec.format)
    sys.stdout.write(f"wrote {len(manifest)} file(s) to {args.outdir}\n")
    return 0


def _celsius_to_K(text: str | None) -> float | None:
    import math

    from plgafit.constants import ZERO_CELSIUS

    if text is None:
        return None
    try:
        T = float(text) + ZERO_CELSIUS
    except ValueError:
        raise UsageError(f"a temperature in °C was expected, not {text!r}") from None
    if not math.isfinite(T) or T <= 0:
        raise UsageError(f"temperature {text} °C is not a finite temperature above 0 K")
    return T


def _cmd_card(args) -> int:
    import math
    from pathlib import Path

    from plgafit.atomic import check_output, write_all_atomic
    from plgafit.card import card_text
    from plgafit.pipeline import card_report, characterize

    if not (math.isfinite(args.E_inf) and args.E_inf >= 0):
        raise UsageError(f"--E-inf must be a finite modulus >= 0 Pa, not {args.E_inf}")
    out = Path(args.output)
    report_path = out.with_suffix(".report.txt")
    for path in (out, report_path):
        check_output(path)  # before any work: never over an input (BAD_INPUTS.md O4)
    card, fits = characterize(args.paths, prony_temperature=_celsius_to_K(args.prony_temperature),
                              E_inf=args.E_inf, kinds=_kinds(args),
                              hold_starts=_hold_starts(args))
    report = card_report(card, fits)
    outputs = [(out, card_text(card, out).encode()), (report_path, report.encode())]
    outputs += _figures(args, fits)
    write_all_atomic(outputs)
    if args.json:
        sys.stdout.write(json.dumps(card, indent=2, ensure_ascii=False) + "\n")
    else:
        sys.stdout.write(report)
        sys.stdout.write(f"wrote {out} and {report_path}\n")
    return 0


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


_FIT_KINDS = {
    "fit-relaxation": ("stress_relaxation",),
    "fit-dma": ("dma_temperature_sweep", "dma_frequency_sweep"),
    "fit-contact-angle": ("contact_angle",),
    "fit-tga": ("tga_isothermal",),
}


def _cmd_fit(args) -> int:
    from plgafit.pipeline import card_report, fragment

    options = {}
    if args.command == "fit-tga":
        options["tga_window"] = _window(args.window)
        options["hold_starts"] = _hold_starts(args)
    frag, fits = fragment(args.paths, _FIT_KINDS[args.command], kinds=_kinds(args), **options)
    figures = _figures(args, fits)
    if figures:
        from plgafit.atomic import write_all_atomic

        write_all_atomic(figures)
    if args.json:
        sys.stdout.write(json.dumps(frag, indent=2, ensure_ascii=False) + "\n")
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


def _cmd_validate(args) -> int:
    from plgafit.card import load_card

    card = load_card(args.card)
    sys.stdout.write(f"ok: {args.card} is a valid plgafit material card "
                     f"(schema version {card['schema_version']})\n")
    return 0


def _cmd_export(args) -> int:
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
    text = export_prony(card, args.format, temperature=_celsius_to_K(args.temperature),
                        output=args.output, E_inf=args.E_inf, effects=effects)
    if args.output is None:
        sys.stdout.write(text)
    else:
        sys.stdout.write(f"wrote {args.output}\n")
    for effect in effects:
        if effect["t_s"] is not None:
            sys.stderr.write(f"plgafit: {effect['text']}\n")
    return 0


#: Plausible ranges of the healing inputs (V12: refuse the rest before any work): lengths of
#: pores and films in this field run from nanometres (microparticle pores) to millimetres.
_LENGTH_RANGE = {"a0": (1e-9, 1e-3), "b0": (1e-9, 1e-3), "H0": (1e-9, 1e-2)}
_VOLUME_RANGE = (1e-27, 1e-9)      # 1 nm³ to 1 mm³
_ASPECT_RANGE = (1e-3, 1e3)        # a0/b0
_MAX_TEMPERATURES = 10_000
_QUANTITY = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-zµμ]+)?"
                       r"\s*(\^?3|³)?\s*")


def _length(text: str, name: str, power: int = 1) -> float:
    """A length in m (``power=3``: a volume in m³) from a number with its unit: 2.5um, 91.6um3.

    The unit is required (a bare 25 is not 25 m): nm, um (µm), mm, cm or m; a volume takes the
    cube, written um3, um^3 or µm³.
    """
    import math

    from plgafit.units import parse_unit

    what = "volume" if power == 3 else "length"
    example = "91.6um3" if power == 3 else "2.5um"
    m = _QUANTITY.fullmatch(text)
    if not m:
        raise UsageError(f"--{name}: a {what} with its unit such as {example} was expected, "
                         f"not {text!r}")
    if m.group(2) is None:
        raise UsageError(f"--{name} {text}: the {what} has no unit; write it with one, such as "
                         f"{example} (nm, um, mm, cm or m{'³' if power == 3 else ''})")
    if (m.group(3) is not None) != (power == 3):
        raise UsageError(f"--{name} {text}: a {what} was expected, such as {example}")
    try:
        unit = parse_unit(m.group(2), "length")
    except ValueError:
        raise UsageError(f"--{name} {text}: unknown unit {m.group(2)!r}; expected nm, um, mm, "
                         "cm or m" + (" cubed (um3)" if power == 3 else "")) from None
    value = float(m.group(1)) * unit.scale**power
    lo, hi = _VOLUME_RANGE if power == 3 else _LENGTH_RANGE[name]
    if not (math.isfinite(value) and lo <= value <= hi):
        unit_text = "m3" if power == 3 else "m"
        raise UsageError(f"--{name} {text} = {value:.3g} {unit_text} is outside the plausible "
                         f"range {lo:g}-{hi:g} {unit_text} for a pore or film")
    return value


def _aspect(value: float) -> float:
    import math

    lo, hi = _ASPECT_RANGE
    if not (math.isfinite(value) and lo <= value <= hi):
        raise UsageError(f"--aspect {value!r}: the aspect ratio a0/b0 must lie in {lo:g}-{hi:g}")
    return value


def _temperatures(text: str) -> list[float]:
    """°C: one value, a comma list, or start:stop:step (stop included); at most 10,000."""
    import math

    try:
        parts = [float(x) for x in text.split(":" if ":" in text else ",")]
    except ValueError:
        parts = []
    if not parts or (":" in text and not (len(parts) == 3 and parts[2] > 0
                                          and math.isfinite(parts[1] - parts[0])
                                          and parts[1] >= parts[0])):
        raise UsageError(f"--temperature: one value, a list '37,45,53' or 'start:stop:step' in "
                         f"°C was expected, not {text!r}")
    if ":" in text:
        a, b, c = parts
        n = math.floor((b - a) / c + 0.5) + 1
        values = [a + i * c for i in range(n)] if n <= _MAX_TEMPERATURES else []
    else:
        values, n = parts, len(parts)
    if n > _MAX_TEMPERATURES:
        raise UsageError(f"--temperature {text}: {n:.3g} temperatures; at most "
                         f"{_MAX_TEMPERATURES} are computed in one run")
    return [_celsius_to_K(str(v)) for v in values]


def _read_history(path: str):
    """A CSV of ``time [s|min|h]`` and ``temperature [°C|K]``, one row per breakpoint."""
    import numpy as np

    from plgafit.errors import LoaderError
    from plgafit.healing import TemperatureHistory
    from plgafit.io.table import split_name_unit
    from plgafit.units import parse_unit

    try:
        lines = [ln for ln in open(path, encoding="utf-8-sig").read().splitlines()
                 if ln.strip() and not ln.lstrip().startswith("#")]
    except OSError as exc:
        raise LoaderError(path, f"cannot read the history: {exc.strerror or exc}") from None
    if len(lines) < 2:
        raise LoaderError(path, "no data rows", expected="a header and at least one row")
    header = [split_name_unit(c) for c in lines[0].split(",")]
    if len(header) != 2:
        raise LoaderError(path, "a history has two columns", line=1, found=lines[0],
                          expected="time [s],temperature [°C]")
    try:
        ut = parse_unit(header[0][1], "time")
        uT = parse_unit(header[1][1], "temperature")
    except ValueError as exc:
        raise LoaderError(path, str(exc), line=1) from None
    rows = []
    for i, ln in enumerate(lines[1:], start=2):
        try:
            t, T = (float(x) for x in ln.split(","))
        except ValueError:
            raise LoaderError(path, "not two numbers", line=i, found=ln,
                              expected="time,temperature") from None
        rows.append((t, T))
    arr = np.array(rows)
    try:
        return TemperatureHistory(tuple(ut.to_si(arr[:, 0])), tuple(uT.to_si(arr[:, 1])))
    except UsageError as exc:
        raise LoaderError(path, str(exc)) from None


class _ProgressBar:
    """A one-line progress bar on stderr, for long nonlinear runs on a terminal."""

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
    """The material of ``plgafit heal``: a card, or the shear-viscosity options."""
    from plgafit.healing import FlowLaw

    if args.card:
        from plgafit.card import load_card

        return FlowLaw.from_card(load_card(args.card))
    if args.gamma_over_eta is not None:
        return (FlowLaw.from_rate_prefactor(args.gamma_over_eta, args.Q) if args.Q is not None
                else FlowLaw(gamma_over_eta=args.gamma_over_eta))
    if args.gamma is not None and args.eta0 is not None and args.Q is not None:
        return FlowLaw.from_prefactor(args.gamma, args.eta0, args.Q)
    raise UsageError("give the material: --card, or --gamma with --eta0 and --Q, or "
                     "--gamma-over-eta (with --Q for an Arrhenius law)")


def _check_temperatures(law, temperatures, allow: bool) -> None:
    """Refuse temperatures outside the material's plausible range unless ``--extrapolate``."""
    span = law.plausible_range()
    if span is None:
        return
    lo, hi = span
    bad = [T for T in temperatures if not lo <= T <= hi]
    if bad and not allow:
        raise UsageError(f"temperature {bad[0] - 273.15:.6g} °C is outside the plausible range "
                         f"{lo - 273.15:.4g}-{hi - 273.15:.4g} °C of this material "
                         f"({law.plausible_range_text()}); give the temperature in °C, or pass "
                         "--extrapolate to compute it anyway")


def _cmd_heal(args) -> int:
    from plgafit.healing import PoreGeometry, TemperatureHistory, heal

    law = _flow_law(args)
    if args.volume is not None:
        if args.aspect is None or args.H0 is None:
            raise UsageError("--volume needs --aspect (a0/b0) and --H0")
        geometry = PoreGeometry.from_volume(_length(args.volume, "volume", 3),
                                            _aspect(args.aspect), _length(args.H0, "H0"),
                                            base=args.base)
    elif None not in (args.a0, args.b0, args.H0):
        geometry = PoreGeometry(_length(args.a0, "a0"), _length(args.b0, "b0"),
                                _length(args.H0, "H0"), base=args.base)
    else:
        raise UsageError("give the geometry: --a0 --b0 --H0, or --volume --aspect --H0")
    try:
        fractions = [float(x) for x in args.healed.split(",")]
    except ValueError:
        raise UsageError(f"--healed takes fractions such as 0.5,0.85, not {args.healed!r}") \
            from None
    runs = []
    if args.history:
        history = _read_history(args.history)
        _check_temperatures(law, history.temperatures, args.extrapolate)
        runs.append((None, history))
    elif args.temperature:
        temperatures = _temperatures(args.temperature)
        _check_temperatures(law, temperatures, args.extrapolate)
        runs += [(T, TemperatureHistory.isothermal(T)) for T in temperatures]
    else:
        raise UsageError("give --temperature (°C) or --history FILE")
    profile_times = []
    if args.profile_times:
        try:
            profile_times = [float(x) for x in args.profile_times.split(",")]
        except ValueError:
            raise UsageError(f"--profile-times takes times in s such as 60,600, not "
                             f"{args.profile_times!r}") from None
    figure = None
    out = []
    bar = _ProgressBar() if sys.stderr.isatty() else None
    for T, history in runs:
        res = heal(geometry, law, history, fractions=fractions, level=args.level,
                   rtol=args.rtol, profiles=profile_times, progress=bar, datum=args.datum,
                   time_budget=args.time_budget)
        entry = {"temperature_C": None if T is None else round(T - 273.15, 6), **res.summary()}
        if T is not None and law.viscosity is not None:
            import math

            entry["material"] = dict(entry["material"],
                                     viscosity_Pa_s=math.exp(float(law.ln_viscosity(T))))
        out.append(entry)
    if bar is not None:
        bar.close()
    if args.plot:
        from plgafit.atomic import check_output
        from plgafit.plotting import healing_figure_png

        check_output(args.plot)
        figure = healing_figure_png(out)
    if args.json:
        sys.stdout.write(json.dumps(out, indent=2) + "\n")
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
             f"viscosity: {material.get('definition', material.get('viscosity'))}",
             "  T [°C]  " + "  ".join(f"{'t(' + format(f, 'g') + ')':>22}" for f in fractions)]
    for e in out:
        T = "history" if e["temperature_C"] is None else f"{e['temperature_C']:7.2f}"
        times = "  ".join(f"{h['t_s']:10.4g} s ({readable_duration(h['t_s']):>9})"
                          for h in e["healing"])
        lines.append(f"  {T}  {times}")
    return "\n".join(lines) + "\n"


def _inputs(args) -> list[str]:
    """The files and folders a command reads: no output may replace one of them."""
    out: list[str] = []
    for name in ("paths", "card", "history"):
        value = getattr(args, name, None)
        if value:
            out += value if isinstance(value, list) else [value]
    return out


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
    from plgafit.types import KINDS

    def kind(text: str) -> str:
        if text not in KINDS:
            raise ValueError(f"unknown kind {text!r}; expected one of {', '.join(KINDS)} "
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


_HOLD_HELP = ("start of the TGA hold, s from the start of the run (SECONDS for every file, "
              "PATH=SECONDS for one; repeatable); default: the first reading within 0.5 K of "
              "the hold temperature, reported in the fit")

#: The export formats (plgafit.export.FORMATS; not imported here, to keep --help light).
_EXPORT_FORMATS = ("abaqus", "ansys", "lsdyna", "csv", "json")

_KIND_HELP = ("the measurement kind of files whose content does not tell it: KIND for every "
              "file, PATH=KIND for one file or folder (repeatable). Files in a folder that "
              "hold no known kind are skipped with a warning")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    from plgafit.io import FORMATS
    from plgafit.types import KINDS

    p = _Parser(prog="plgafit", description="Characterize PLGA films from instrument files and "
                "predict pore healing.")
    p.add_argument("--version", action="version", version=f"plgafit {__version__}")
    p.add_argument("-v", "--verbose", action="count", default=0,
                   help="log progress (-v) or debugging detail (-vv) to stderr")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    sp = sub.add_parser("inspect", help="recognise instrument files and summarise them in SI")
    sp.add_argument("paths", nargs="+", metavar="PATH", help="files or folders")
    sp.add_argument("--json", action="store_true", help="print a JSON list, one object per file")
    sp.add_argument("--kind", choices=sorted(KINDS), help="override the detected kind")
    sp.add_argument("--format", choices=FORMATS, help="override the detected format")
    sp.set_defaults(func=_cmd_inspect)
    sc = sub.add_parser("card", help="run every fitter and write the material card")
    sc.add_argument("paths", nargs="+", metavar="PATH", help="files or folders")
    sc.add_argument("-o", "--output", required=True, metavar="CARD", help="card file to write")
    sc.add_argument("--prony-temperature", metavar="CELSIUS",
                    help="temperature at which the Prony series is exact (default: T_ref of "
                    "tau_m)")
    sc.add_argument("--E-inf", type=float, default=0.0, metavar="PA",
                    help="long-term modulus added to the Prony series (default 0)")
    sc.add_argument("--json", action="store_true", help="print the card instead of the report")
    sc.add_argument("--plot", metavar="DIR", help="write the fit figures into DIR")
    sc.add_argument("--kind", action="append", metavar="[PATH=]KIND", help=_KIND_HELP)
    sc.add_argument("--hold-start", action="append", metavar="[PATH=]SECONDS",
                    help=_HOLD_HELP)
    sc.set_defaults(func=_cmd_card)
    for verb, kinds in _FIT_KINDS.items():
        sf = sub.add_parser(verb, help=f"fit {' and '.join(k.replace('_', ' ') for k in kinds)}"
                            " files; prints a report, or a card fragment with --json")
        sf.add_argument("paths", nargs="+", metavar="PATH", help="files or folders")
        sf.add_argument("--json", action="store_true", help="print a card fragment")
        sf.add_argument("--plot", metavar="DIR", help="write the fit figures into DIR")
        sf.add_argument("--kind", action="append", metavar="[PATH=]KIND", help=_KIND_HELP)
        if verb == "fit-tga":
            sf.add_argument("--hold-start", action="append", metavar="[PATH=]SECONDS",
                            help=_HOLD_HELP)
            sf.add_argument("--window", default="3600", metavar="SECONDS|all",
                            help="fit the first SECONDS of each hold (default 3600, the "
                            "paper's first hour) or 'all'")
        sf.set_defaults(func=_cmd_fit)
    sv = sub.add_parser("validate-card", help="check a material card against its schema")
    sv.add_argument("card", metavar="CARD")
    sv.set_defaults(func=_cmd_validate)
    se = sub.add_parser("export-prony", help="write the card's Prony series for an FE code")
    se.add_argument("card", metavar="CARD")
    se.add_argument("--format", required=True, choices=_EXPORT_FORMATS)
    se.add_argument("--temperature", metavar="CELSIUS",
                    help="temperature at which to evaluate the series (default: the card's)")
    se.add_argument("-o", "--output", metavar="FILE", help="file to write (default: stdout)")
    se.add_argument("--E-inf", type=float, metavar="PA",
                    help="long-term modulus for FE codes that need one (the paper's small E_3); "
                    "its effect on the 85 %% healing time is measured and stated")
    se.set_defaults(func=_cmd_export)
    sh = sub.add_parser("heal", help="predict how fast a surface pore heals")
    mat = sh.add_argument_group(
        "material (every viscosity here is the shear viscosity mu, not the uniaxial eta_m of "
        "the card, which is 3 mu)")
    mat.add_argument("--card", help="material card: gamma, and mu(T) = (E_s tau_1 + E_r tau_m)/3 "
                     "from its E_s, E_r, tau_s and tau_m")
    mat.add_argument("--gamma", type=float, help="surface tension, N/m")
    mat.add_argument("--eta0", type=float,
                     help="shear-viscosity prefactor, Pa s (mu = eta0 e^(Q/RT))")
    mat.add_argument("--Q", type=float, help="activation energy of the viscosity, J/mol")
    mat.add_argument("--gamma-over-eta", type=float, metavar="M_PER_S",
                     help="gamma/mu with mu the shear viscosity, m/s (with --Q: the prefactor "
                     "gamma/mu0, e.g. the paper's wet film 7.9e21)")
    geo = sh.add_argument_group("geometry (every length needs its unit: 2.5um, 25um, 91.6um3)")
    geo.add_argument("--a0", help="pore half-width, e.g. 2.5um")
    geo.add_argument("--b0", help="pore depth, e.g. 7um")
    geo.add_argument("--H0", help="film thickness, e.g. 25um")
    geo.add_argument("--volume", help="pore volume, e.g. 91.6um3")
    geo.add_argument("--aspect", type=float, help="a0/b0")
    geo.add_argument("--base", choices=["free-slip", "no-slip"], default="free-slip")
    sh.add_argument("--temperature", help="°C: one value, a list '37,45', or start:stop:step")
    sh.add_argument("--history", metavar="FILE",
                    help="CSV 'time [s],temperature [°C]' of breakpoints (piecewise linear)")
    sh.add_argument("--extrapolate", action="store_true",
                    help="compute temperatures outside the material's plausible range (its "
                    "fitted range widened by 20 K)")
    sh.add_argument("--level", default="auto", choices=["auto", "sphere", "linear",
                                                        "nonlinear", "table"])
    sh.add_argument("--datum", default="initial", choices=["initial", "wall"],
                    help="depth measured from the initial free surface (default, the closest "
                    "to an unbounded film) or from the surface at the wall S0 (nonlinear)")
    sh.add_argument("--healed", default="0.85", help="healing fractions (default 0.85)")
    sh.add_argument("--rtol", type=float, default=0.01,
                    help="relative error wanted in the healing times (default 0.01): "
                         "--level auto picks the cheapest level that meets it")
    sh.add_argument("--time-budget", type=float, default=600.0, metavar="SECONDS",
                    help="stop a nonlinear run that takes longer (default 600 s)")
    sh.add_argument("--profile-times", metavar="T1,T2",
                    help="times in s at which to output the surface profile (JSON, --plot)")
    sh.add_argument("--json", action="store_true", help="print JSON, one object per history")
    sh.add_argument("--plot", metavar="FILE", help="write the healing curves to FILE (PNG)")
    sh.set_defaults(func=_cmd_heal)
    ss = sub.add_parser("synth", help="write a synthetic dataset of instrument files")
    ss.add_argument("outdir", help="folder to write into (created if missing)")
    ss.add_argument("--seed", type=int, default=None,
                    help="random seed (default: the seed of the shipped data/plga-dry)")
    ss.add_argument("--thin-after", type=float, default=None, metavar="SECONDS",
                    help="keep every 0.01 s relaxation sample up to SECONDS, then about 200 per "
                    "decade (default: keep all, as the paper's RSA3 recorded them)")
    ss.set_defaults(func=_cmd_synth)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 data or fit error, 2 usage error)."""
    import warnings

    def _one_line(message, category, filename, lineno, file=None, line=None):
        sys.stderr.write(f"plgafit: warning: {' '.join(str(message).split())}\n")

    shown, warnings.showwarning = warnings.showwarning, _one_line
    command = "plgafit"
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        command = args.command or command
        logging.basicConfig(
            level=logging.WARNING - 10 * min(args.verbose, 2),
            format="%(levelname)s %(name)s: %(message)s", stream=sys.stderr,
        )
        if args.command is None:
            parser.print_help(sys.stderr)
            return 2
        from plgafit.atomic import protect_inputs

        with protect_inputs(_inputs(args)):
            return args.func(args)
    except PlgafitError as exc:
        sys.stderr.write(f"plgafit: error: {' '.join(str(exc).split())}\n")
        return exc.exit_code
    except BrokenPipeError:
        return 0
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        sys.stderr.write(f"plgafit: error: {where}{exc.strerror or exc}\n")
        return 1
    except KeyboardInterrupt:
        sys.stderr.write("plgafit: interrupted\n")
        return 130
    except SystemExit:
        raise
    except BaseException as exc:  # a native reader's panic derives from BaseException
        # Not a user error: a defect. One line, no traceback; every output is written
        # atomically at the end of a command, so nothing was written.
        text = " ".join(str(exc).split())[:300]
        sys.stderr.write(f"plgafit: internal error in '{command}': {type(exc).__name__}: "
                         f"{text} (nothing was written; please report this)\n")
        logger.debug("internal error", exc_info=True)
        return 3
    finally:
        warnings.showwarning = shown


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
