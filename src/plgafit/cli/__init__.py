"""The ``plgafit`` command line: the parser and the dispatch (verbs in :mod:`.commands`).

A user error prints one line on stderr and exits 1 (data), 2 (usage) or 3 (a defect), never a
traceback. This module imports only argparse and the shared vocabulary, and the verbs are
imported when one runs, so that ``plgafit --help`` stays within about 3x a bare interpreter.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from plgafit import __version__
from plgafit.errors import PlgafitError, PlgafitWarning, UsageError
from plgafit.vocabulary import ANNEALING_MODES as ANNEALING
from plgafit.vocabulary import (
    BASES,
    BETWEEN_LAWS,
    DATUMS,
    EXPORT_FORMATS,
    FILE_FORMATS,
    FIT_KINDS,
    HEALING_LEVELS,
    KIND_NAMES,
)

__all__ = ["FIT_KINDS", "build_parser", "main"]


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line and a UsageError."""

    def error(self, message: str):
        prefix = message.split(":", 1)[0]
        if prefix == "unrecognized arguments":
            message += self._suggestion(message.split(":", 1)[1].split())
        raise UsageError(f"{self.prog}: {message}")

    def _suggestion(self, unknown: list[str]) -> str:
        """"; did you mean --temperature?" for a misspelt option, from every subcommand's."""
        import difflib

        known = {o for a in self._actions for o in a.option_strings}
        for action in self._actions:
            for sub in (getattr(action, "choices", None) or {}).values():
                if isinstance(sub, argparse.ArgumentParser):
                    known |= {o for a in sub._actions for o in a.option_strings}
        for token in unknown:
            close = difflib.get_close_matches(token.split("=", 1)[0], sorted(known), n=1)
            if close:
                return f"; did you mean {close[0]}?"
        return "; see plgafit COMMAND --help"


#: The verbs of plgafit.cli.healing_verbs; the rest are in plgafit.cli.commands.
_HEALING_VERBS = frozenset({"heal", "fit_healing", "design", "table"})


def _cluster_options(p) -> None:
    p.add_argument("--workers", type=int, metavar="N",
                   help="run on a local Dask cluster of N worker processes")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on an existing Dask cluster (dask scheduler / dask worker)")


def _seed(text: str) -> int:
    """A Monte Carlo seed: an integer 0 to 2**63 - 1 (numpy refuses the rest)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"an integer seed was expected, not {text!r}") from None
    if not 0 <= value < 2**63:
        raise argparse.ArgumentTypeError(f"a seed is an integer from 0 to 2**63 - 1, not {value}")
    return value


def _assumed_stderr(text: str) -> tuple[str, float]:
    """``POINTER=REL``: a relative standard error for a card quantity stated without one."""
    pointer, eq, rel = text.partition("=")
    if not (eq and pointer.startswith("/")):
        raise argparse.ArgumentTypeError(
            f"POINTER=REL was expected (e.g. /viscoelastic/E_s=0.1), not {text!r}")
    try:
        value = float(rel)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a relative standard error was expected after '=', "
                                         f"not {rel!r}") from None
    # its range: plgafit.healing.uncertainty.bands.assume_stderrs
    return pointer.rstrip("/"), value


def _assume_option(parser) -> None:
    parser.add_argument("--assume-stderr", type=_assumed_stderr, action="append",
                        metavar="POINTER=REL",
                        help="a relative standard error for a card quantity that has none "
                        "(e.g. /viscoelastic/E_s=0.1 from one DMA ramp; repeatable)")


def _inputs(args) -> list[str]:
    """The files and folders a command reads: no output may replace one of them."""
    out: list[str] = []
    for name in ("paths", "path", "card", "history", "data", "population", "batch", "grid",
                 "table"):
        value = getattr(args, name, None)
        if value:
            out += value if isinstance(value, list) else [value]
    # card --annealed HOURS@TEMP=DIR: each state's folder
    out += [text.split("=", 1)[1] for text in getattr(args, "annealed", None) or ()
            if "=" in text]
    return out


_HOLD_HELP = ("start of the TGA hold, s from the start of the run (SECONDS for every file, "
              "PATH=SECONDS for one; repeatable); default: the first reading within 0.5 K of "
              "the hold temperature, reported in the fit")

_KIND_HELP = ("the measurement kind of files whose content does not tell it: KIND for every "
              "file, PATH=KIND for one file or folder (repeatable). Files in a folder that "
              "hold no known kind are skipped with a warning")


class _Unbuilt:
    """Stands for the arguments of a command this run does not parse: every call is a no-op.

    argparse builds a formatter and looks up translations for every argument, about 0.3 ms
    each; ``plgafit --help`` and a single verb need only their own.
    """

    def __getattr__(self, name):
        return lambda *args, **kwargs: self


def _command(sub, only: str | None, name: str, **kwargs):
    """The subparser of ``name``, or an :class:`_Unbuilt` when only ``only`` is parsed.

    With ``only=""`` (no command on the line: the top-level help) no subparser is built at
    all: the command is listed in the help by the same pseudo-action argparse itself uses.
    """
    if only == "":
        sub._choices_actions.append(sub._ChoicesPseudoAction(name, (), kwargs.get("help")))
        sub.choices[name] = None
        return _Unbuilt()
    parser = sub.add_parser(name, **kwargs)
    return parser if only is None or only == name else _Unbuilt()


def _geometry_options(parser) -> None:
    """The pore geometry options of ``heal`` and ``fit-healing``."""
    geo = parser.add_argument_group(
        "geometry (every length needs its unit: 2.5um, 25um, 91.6um3)")
    geo.add_argument("--a0", help="pore half-width, e.g. 2.5um")
    geo.add_argument("--b0", help="pore depth, e.g. 7um")
    geo.add_argument("--H0", help="film thickness, e.g. 25um")
    geo.add_argument("--volume", help="pore volume, e.g. 91.6um3")
    geo.add_argument("--aspect", type=float, help="a0/b0")
    geo.add_argument("--base", choices=BASES, default="free-slip")


def _inspect_parser(sub, only: str | None) -> None:
    """The options of ``inspect``: what each file holds."""
    sp = _command(sub, only, "inspect",
                  help="recognise instrument files and summarise them in SI")
    sp.add_argument("paths", nargs="+", metavar="PATH", help="files or folders")
    sp.add_argument("--json", action="store_true", help="print a JSON list, one object per file")
    sp.add_argument("--kind", choices=sorted(KIND_NAMES), help="override the detected kind")
    sp.add_argument("--format", choices=FILE_FORMATS, help="override the detected format")
    _units_option(sp)
    sp.set_defaults(func="inspect")


def _units_option(parser) -> None:
    """``--units``: the units of columns that a file states none for."""
    parser.add_argument("--units", metavar="NAME=UNIT[,NAME=UNIT...]",
                        help="units of columns the files state none for, by column name as "
                        "in the file, e.g. t=s,E_relax=MPa,T=C (given to every file; a unit "
                        "the file states must agree)")


def _card_parser(sub, only: str | None) -> None:
    """The options of ``card``: every fitter, the material card."""
    sc = _command(sub, only, "card", help="run every fitter and write the material card")
    sc.add_argument("paths", nargs="*", metavar="PATH", help="files or folders")
    sc.add_argument("-o", "--output", required=True, metavar="CARD",
                    help="card file to write (with --batch: the folder of the cards)")
    sc.add_argument("--batch", metavar="SAMPLES_DIR",
                    help="one card per sub-folder of SAMPLES_DIR, into the folder -o, with a "
                    "summary.csv; a bad sample gets its error there and never stops the others")
    _cluster_options(sc)
    sc.add_argument("--prony-temperature", metavar="CELSIUS",
                    help="temperature at which the Prony series is exact (default: T_ref of "
                    "tau_m)")
    sc.add_argument("--E-inf", type=float, default=0.0, metavar="PA",
                    help="long-term modulus added to the Prony series (default 0)")
    sc.add_argument("--json", action="store_true", help="print the card instead of the report")
    sc.add_argument("--plot", metavar="DIR", help="write the fit figures into DIR")
    sc.add_argument("--kind", action="append", metavar="[PATH=]KIND", help=_KIND_HELP)
    _units_option(sc)
    _model_options(sc)
    sc.add_argument("--hold-start", action="append", metavar="[PATH=]SECONDS",
                    help=_HOLD_HELP)
    sc.add_argument("--annealed", action="append", metavar="HOURS@TEMP=DIR",
                    help="an annealed state measured by the files under DIR, e.g. "
                    "0.5h@65C=films/annealed-30min (time in h or min, temperature in C or K; "
                    "repeatable)")
    sc.set_defaults(func="card")


def _model_options(parser) -> None:
    """``--model`` and ``--terms``: the viscoelastic model of the card (issue 20)."""
    parser.add_argument("--model", choices=("auto", "sls", "spectrum"), default="auto",
                        help="viscoelastic model: the paper's SLS plus dashpot, or a Prony "
                        "series on a master curve (spectrum); auto takes SLS where loss peaks "
                        "are in range at 3 or more sweep temperatures (default auto)")
    parser.add_argument("--terms", type=int, metavar="N",
                        help="fix the number of Prony terms of the spectrum model (default: "
                        "chosen by AICc)")


def _fit_parsers(sub, only: str | None) -> None:
    """The options of the ``fit-*`` verbs: one kind of measurement each."""
    for verb, kinds in FIT_KINDS.items():
        what = " and ".join(k.replace("_", " ") for k in kinds)
        sf = _command(sub, only, verb, help=f"fit {what} files; prints a report, or a card "
                      "fragment with --json")
        sf.add_argument("paths", nargs="+", metavar="PATH", help="files or folders")
        sf.add_argument("--json", action="store_true", help="print a card fragment")
        sf.add_argument("--plot", metavar="DIR", help="write the fit figures into DIR")
        sf.add_argument("--kind", action="append", metavar="[PATH=]KIND", help=_KIND_HELP)
        if verb in ("fit-dma", "fit-relaxation"):
            _model_options(sf)
        if verb == "fit-tga":
            sf.add_argument("--hold-start", action="append", metavar="[PATH=]SECONDS",
                            help=_HOLD_HELP)
            sf.add_argument("--window", default="3600", metavar="SECONDS|all",
                            help="fit the first SECONDS of each hold (default 3600, the "
                            "paper's first hour) or 'all'")
        sf.set_defaults(func="fit")


def _fit_healing_parser(sub, only: str | None) -> None:
    """The options of ``fit-healing``: γ/μ0 and Q from observed healing times."""
    fh = _command(sub, only, "fit-healing",
                  help="fit gamma/mu0 (and Q) to observed healing times of one pore geometry")
    fh.add_argument("path", metavar="FILE",
                    help="CSV: temperature [°C], time [s], optional stderr [s] and healed "
                    "(fraction, default --healed)")
    _geometry_options(fh)
    fh.add_argument("--Q", type=float, help="hold the activation energy fixed, J/mol")
    fh.add_argument("--healed", type=float, default=0.85,
                    help="healed fraction of rows without a 'healed' column (default 0.85)")
    fh.add_argument("--level", default="auto", choices=HEALING_LEVELS)
    fh.add_argument("--json", action="store_true", help="print the fit as JSON")
    fh.add_argument("--plot", metavar="FILE",
                    help="write the data, the fitted law and its band on an Arrhenius axis "
                    "(PNG)")
    fh.set_defaults(func="fit_healing")


def _validate_parser(sub, only: str | None) -> None:
    """The options of ``validate-card``."""
    sv = _command(sub, only, "validate-card", help="check a material card against its schema")
    sv.add_argument("card", metavar="CARD")
    sv.set_defaults(func="validate")


def _report_parser(sub, only: str | None) -> None:
    """The options of ``report``: the lab report of a card."""
    sr = _command(sub, only, "report", help="write the lab report of a card: one self-contained "
                  "HTML page (and its tables as CSV and Excel)")
    sr.add_argument("card", metavar="CARD")
    sr.add_argument("-o", "--output", required=True, metavar="FILE",
                    help="the HTML page to write")
    sr.add_argument("--tables", metavar="DIR",
                    help="also write every table as CSV and all of them in DIR/tables.xlsx")
    sr.add_argument("--data", metavar="DIR",
                    help="where to look for the card's input files when they are not where the "
                    "card recorded them, nor beside it (their sha256 must match the card's)")
    sr.add_argument("--seed", type=_seed, default=0, help="Monte Carlo seed of the bands (0)")
    _assume_option(sr)
    sr.set_defaults(func="report")


def _export_parser(sub, only: str | None) -> None:
    """The options of ``export-prony``: the Prony series for an FE code."""
    se = _command(sub, only, "export-prony", help="write the card's Prony series for an FE code")
    se.add_argument("card", metavar="CARD")
    se.add_argument("--format", required=True, choices=EXPORT_FORMATS)
    se.add_argument("--temperature", metavar="CELSIUS",
                    help="temperature at which to evaluate the series (default: the card's)")
    se.add_argument("-o", "--output", metavar="FILE", help="file to write (default: stdout)")
    se.add_argument("--extrapolate", action="store_true",
                    help="export at a temperature outside the material's plausible range (as "
                    "heal: its fitted range widened by 20 K)")
    se.add_argument("--E-inf", type=float, metavar="PA",
                    help="long-term modulus for FE codes that need one (the paper's small E_3); "
                    "its effect on the 85 %% healing time is measured and stated")
    se.set_defaults(func="export")


def _heal_parser(sub, only: str | None) -> None:
    """The options of ``heal``: the healing times of one pore."""
    sh = _command(sub, only, "heal", help="predict how fast a surface pore heals")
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
    _geometry_options(sh)
    sh.add_argument("--temperature", help="°C: one value, a list '37,45', or start:stop:step")
    sh.add_argument("--history", metavar="FILE",
                    help="CSV 'time [s],temperature [°C]' of breakpoints (piecewise linear)")
    sh.add_argument("--extrapolate", action="store_true",
                    help="compute temperatures outside the material's plausible range (its "
                    "fitted range widened by 20 K)")
    sh.add_argument("--annealing", choices=ANNEALING, default=None,
                    help="with a card that holds annealed states: the card as measured "
                    "(none), the last state (full), or the properties following the solvent "
                    "lost along the history (coupled, the default for such a card)")
    sh.add_argument("--between", default="spread", choices=BETWEEN_LAWS,
                    help="coupled: the law of mu between two measured states, mu^p linear in "
                    "the solvent lost (ln_mu p = 0, mu p = 1, inverse_mu p = -1); spread (the "
                    "default) gives the time with ln_mu and draws p in [-1, 1] in the bands")
    sh.add_argument("--monotone", action="store_true",
                    help="coupled: replace the states by their weighted fit that rises with "
                    "the solvent lost, instead of taking them as measured")
    sh.add_argument("--level", default="auto", choices=HEALING_LEVELS)
    sh.add_argument("--table", metavar="FILE",
                    help="master curves for the table level, from plgafit table build "
                    "(default: the shipped ones)")
    sh.add_argument("--datum", default="initial", choices=DATUMS,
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
    band = sh.add_argument_group("uncertainty bands (with --card and --temperature)")
    band.add_argument("--band", type=float, action="append", metavar="PERCENT",
                      help="a central band of the healing times from the card's correlated "
                           "uncertainties, e.g. 95 (repeatable: --band 68 --band 95)")
    band.add_argument("--band-method", choices=("mc", "linear"), default="mc",
                      help="Monte Carlo (default) or first-order propagation")
    band.add_argument("--draws", type=int, default=10_000, help="Monte Carlo draws (10000)")
    band.add_argument("--seed", type=_seed, default=0, help="Monte Carlo seed (0)")
    _assume_option(band)
    sh.add_argument("--json", action="store_true", help="print JSON, one object per history")
    sh.add_argument("--plot", metavar="FILE", help="write the healing curves to FILE (PNG)")
    sh.set_defaults(func="heal")


def _table_parser(sub, only: str | None) -> None:
    """The options of ``table build``: master curves of the nonlinear level."""
    st = _command(sub, only, "table", help="build master curves of the nonlinear level for "
                  "the table level (plgafit table build)")
    st.add_argument("action", choices=("build",))
    st.add_argument("--grid", required=True, metavar="GRID",
                    help="JSON of the grid: aspect (a0/b0) and thickness (H0/b0) lists, "
                    "optional fractions and resolution {n, rtol}")
    st.add_argument("--out", required=True, metavar="FILE",
                    help="the table to write (resumes from FILE.partial.jsonl when present)")
    _cluster_options(st)
    st.set_defaults(func="table")


def _design_parser(sub, only: str | None) -> None:
    """The options of ``design``: the hold that seals a pore population."""
    sd = _command(sub, only, "design", help="the hold temperature and time that seal a pore "
                  "population with a stated confidence")
    sd.add_argument("--card", required=True, metavar="CARD")
    pop = sd.add_argument_group("the pores (one of --population or --lognormal)")
    pop.add_argument("--population", metavar="FILE",
                     help="CSV of measured pores: a0 [um],b0 [um] or volume [um3],aspect; "
                     "optional count, H0 [um] or radius [um], void (resampled by bootstrap)")
    pop.add_argument("--lognormal", metavar="MEDIAN_A0,GSD",
                     help="log-normal a0, e.g. 2.5um,1.3 (with --aspect and --H0 or --radius)")
    pop.add_argument("--aspect", type=float, help="a0/b0 of the log-normal pores (median)")
    pop.add_argument("--aspect-gsd", type=float, default=1.0,
                     help="geometric SD of a0/b0 (default 1: one shape)")
    pop.add_argument("--pores", type=int, default=2000,
                     help="pores sampled from the log-normal (default 2000, at its quantiles)")
    pop.add_argument("--H0", help="film thickness, e.g. 25um (for pores without their own)")
    pop.add_argument("--radius", help="microparticle radius, e.g. 50um (surface pores heal as "
                     "in a flat film while a0 <= 0.05 R)")
    sd.add_argument("--seal", type=float, default=0.95,
                    help="share of the pores to seal (default 0.95)")
    sd.add_argument("--confidence", type=float, default=0.95,
                    help="probability of sealing that share (default 0.95)")
    sd.add_argument("--within", metavar="DURATION",
                    help="longest acceptable hold, e.g. 24h, 90min, 3600s, 2d")
    sd.add_argument("--temperature", default="40:70:2",
                    help="hold temperatures to consider, °C (default 40:70:2)")
    sd.add_argument("--annealing", choices=ANNEALING, default=None,
                    help="material: as measured (none), the last annealed state (full) or "
                    "following the solvent lost (coupled; the default for a card with states)")
    sd.add_argument("--extrapolate", action="store_true",
                    help="allow hold temperatures far outside the card's fitted laws")
    sd.add_argument("--healed", type=float, default=0.85,
                    help="the healing fraction at which a pore counts as sealed (0.85)")
    sd.add_argument("--draws", type=int, default=2000, help="Monte Carlo draws (2000)")
    sd.add_argument("--seed", type=_seed, default=0, help="Monte Carlo seed (0)")
    _assume_option(sd)
    sd.add_argument("--rtol", type=float, default=0.01,
                    help="largest error of a healing level a pore may use (0.01)")
    sd.add_argument("--nonlinear", action="store_true",
                    help="run the nonlinear level for the pores no cheaper level covers (once "
                    "per distinct shape; seconds to minutes each: see --workers)")
    _cluster_options(sd)
    sd.add_argument("-o", "--output", metavar="DIR",
                    help="write design.json, window.csv and window.png into DIR")
    sd.add_argument("--json", action="store_true", help="print the design as JSON")
    sd.set_defaults(func="design")


def _synth_parser(sub, only: str | None) -> None:
    """The options of ``synth``: a synthetic dataset."""
    ss = _command(sub, only, "synth", help="write a synthetic dataset of instrument files")
    ss.add_argument("outdir", help="folder to write into (created if missing)")
    ss.add_argument("--seed", type=_seed, default=None,
                    help="random seed (default: the seed of the shipped data/plga-dry)")
    ss.add_argument("--thin-after", type=float, default=None, metavar="SECONDS",
                    help="keep every 0.01 s relaxation sample up to SECONDS, then about 200 per "
                    "decade (default: keep all, as the paper's RSA3 recorded them)")
    ss.set_defaults(func="synth")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests).

    ``only`` names the one command whose arguments are built (every command is listed either
    way); "" builds none (the top-level help); None builds them all.
    """
    p = _Parser(prog="plgafit", description="Characterize PLGA films from instrument files and "
                "predict pore healing.")
    p.add_argument("--version", action="version", version=f"plgafit {__version__}")
    p.add_argument("-v", "--verbose", action="count", default=0,
                   help="log progress (-v) or debugging detail (-vv) to stderr")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    _inspect_parser(sub, only)
    _card_parser(sub, only)
    _fit_parsers(sub, only)
    _fit_healing_parser(sub, only)
    _validate_parser(sub, only)
    _report_parser(sub, only)
    _export_parser(sub, only)
    _heal_parser(sub, only)
    _table_parser(sub, only)
    _design_parser(sub, only)
    _synth_parser(sub, only)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 data or fit error, 2 usage error)."""
    import warnings

    def _one_line(message, category, filename, lineno, file=None, line=None):
        if not issubclass(category, PlgafitWarning):
            # numpy's "overflow encountered" and the like come from numerics plgafit guards
            # itself (no NaN escapes silently, BAD_INPUTS.md V3): for -vv, not for the user
            import logging

            logging.getLogger("plgafit").debug("%s:%s: %s: %s", filename, lineno,
                                               category.__name__, message)
            return
        sys.stderr.write(f"plgafit: warning: {' '.join(str(message).split())}\n")

    shown, warnings.showwarning = warnings.showwarning, _one_line
    command = "plgafit"
    try:
        argv = list(sys.argv[1:] if argv is None else argv)
        chosen = next((a for a in argv if not a.startswith("-")), None)
        parser = build_parser(only=chosen or "")
        args = parser.parse_args(argv)
        command = args.command or command
        import logging

        logging.basicConfig(
            level=logging.WARNING - 10 * min(args.verbose, 2),
            format="%(levelname)s %(name)s: %(message)s", stream=sys.stderr,
        )
        if args.command is None:
            parser.print_help(sys.stderr)
            return 2
        from plgafit.atomic import protect_inputs
        if args.func in _HEALING_VERBS:
            from plgafit.cli import healing_verbs as verbs
        else:
            from plgafit.cli import commands as verbs

        with protect_inputs(_inputs(args)):
            return getattr(verbs, f"cmd_{args.func}")(args)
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
        import logging

        logging.getLogger("plgafit").debug("internal error", exc_info=True)
        return 3
    finally:
        warnings.showwarning = shown


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
