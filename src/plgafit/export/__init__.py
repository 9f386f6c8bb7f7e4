"""Prony-series inputs for FE codes, and the means to check them.

A :class:`~plgafit.models.prony.PronySeries` (one temperature) is written by one module per
format, each with ``write(series, path=None, **options) -> str`` and ``read(text) -> PronySeries``:

=========  ==========================================  =============================
format     module                                      what it writes
=========  ==========================================  =============================
abaqus     :mod:`plgafit.export.abaqus`                ``*ELASTIC`` + ``*VISCOELASTIC, TIME=PRONY``
ansys      :mod:`plgafit.export.ansys`                 ``MP,EX`` ``MP,PRXY`` ``TB,PRONY`` ``TBDATA``
lsdyna     :mod:`plgafit.export.lsdyna`                ``*MAT_GENERAL_VISCOELASTIC`` (MAT_076)
csv        :data:`plgafit.export.table.CSV`            one row per term, header as comments
json       :data:`plgafit.export.table.JSON`           values with units, schema version
=========  ==========================================  =============================

:mod:`plgafit.export.verify` drives the generalized-Maxwell recursive stress update that FE codes
use with a series read back from a file, and compares relaxation and sine responses with the
analytic E(t) and E*(ω).

Conventions shared by every format
----------------------------------
* SI units (Pa, s, K; kg and m for LS-DYNA density). No unit conversion happens on write.
* Every file states the temperature at which the series is exact, and that the material is not
  thermorheologically simple, so that any shift function is an approximation (PHYSICS.md §1).
  No shift function is ever written.
* Numbers are written with 17 significant digits (exact binary round trip), except LS-DYNA
  fixed-width fields (14 digits in long format, about 6 in the standard 10-column format).
* With a ``path`` the text is written atomically: to a temporary file in the same directory,
  then ``os.replace``. An existing file is replaced whole or not at all.

References
----------
Paper Eq. 13 and Fig. 8b; PHYSICS.md §1; CONTRIBUTING.md (layers: export may import models, units,
constants, errors and types).
"""

from __future__ import annotations

import json
import math
import os
import re
import textwrap
from collections.abc import Callable, Iterable, Mapping

from plgafit import __version__
from plgafit.atomic import MARKER, write_text_atomic
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import LoaderError, UsageError
from plgafit.models.prony import PronySeries

__all__ = ["FORMATS", "SUFFIXES", "read", "write"]

#: Relative resolution below which a long-term modulus E_inf = E0 (1 − Σ g_i) recomputed from
#: printed relative moduli is taken as zero: 17 printed digits leave |1 − Σ g_i| ~ 1e-16 for
#: E_inf = 0, far below this; a genuine E_inf of 1e-12 E0 (~2 mPa for PLGA) has no meaning.
E_INF_RESOLUTION = 1e-12


# ---------------------------------------------------------------------------- shared helpers
def _num(x: float) -> str:
    """A float with 17 significant digits (exact round trip), e.g. ``1.6000000000000000e+09``."""
    return f"{float(x):.16e}"


def _atomic_write(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:mod:`plgafit.atomic`)."""
    write_text_atomic(path, text)


def _finish(text: str, path: str | os.PathLike | None) -> str:
    if path is not None:
        _atomic_write(path, text)
    return text


def _check_poisson(poisson: float) -> float:
    nu = float(poisson)
    if not (math.isfinite(nu) and -1.0 < nu < 0.5):
        raise UsageError(
            f"poisson must satisfy -1 < nu < 0.5 (finite bulk modulus); got {poisson!r}")
    return nu


def _check_bulk(bulk: str) -> str:
    if bulk not in ("same", "elastic"):
        raise UsageError(f"bulk must be 'same' (k_i = g_i) or 'elastic' (k_i = 0); got {bulk!r}")
    return bulk


_KEY_VALUE = re.compile(r"^[A-Za-z_][\w.]* = ")

BULK_TEXT = {
    "same": (
        "Assumption: shear and bulk moduli relax alike (k_i = g_i), so nu is constant and the "
        "uniaxial E(t) = E0 g_R(t) exactly."
    ),
    "elastic": (
        "Assumption: only shear relaxes (k_i = 0, K constant = K0), so the film keeps its "
        "volume; the uniaxial relaxation then departs from E(t) = E0 g_R(t) by at most "
        "(1-2nu)/(2(1+nu)) relative."
    ),
}


def _validity(series: PronySeries) -> list[str]:
    """The statement of where the series is exact, in every export."""
    T = series.temperature
    return [
        f"EXACT ONLY AT T = {T:.2f} K ({T - ZERO_CELSIUS:.2f} degC).",
        "PLGA is NOT thermorheologically simple (tau_s and tau_m have different",
        "activation energies): no shift function is written, and any shift function",
        "(WLF, Arrhenius, TRS) applied to this series is an approximation away from",
        "this temperature.",
    ]


def _wrap(lines: Iterable[str]) -> list[str]:
    """Wrap prose to 76 columns (LS-DYNA reads 80); ``key = value`` lines are kept whole."""
    out: list[str] = []
    for line in lines:
        if _KEY_VALUE.match(line) or len(line) <= 76:
            out.append(line)
        else:
            first = "  " if line.startswith("  ") else ""
            out.extend(textwrap.wrap(line.strip(), 76, initial_indent=first,
                                     subsequent_indent="  "))
    return out


def _header(series: PronySeries, fmt: str, extra: Iterable[str] = (),
            provenance: Mapping[str, object] | None = None) -> list[str]:
    """The header lines every export carries (without the comment prefix)."""
    lines = [
        f"Prony series export ({fmt}), {MARKER} {__version__}",
        "Generalized Maxwell (Prony) series E(t) = E_inf + sum_i E_i exp(-t/tau_i),",
        "  (paper Eq. 13 expanded exactly; Fig. 8b; PHYSICS.md s.1). SI: Pa, s, K.",
        f"temperature_K = {series.temperature!r}",
        *("  " + s for s in _validity(series)),
        f"E0_Pa = {series.E0!r}",
        f"E_inf_Pa = {series.E_inf!r}",
        *([f"shear_viscosity_Pa_s = {series.shear_viscosity!r}",
           "  = integral of G(t) = E(t)/3 dt = sum(E_i tau_i)/3 (nu -> 0.5): the mu of "
           "plgafit's healing levels"] if series.E_inf == 0.0 else
          ["E_inf > 0: a solid, whose healing stops where E_inf balances the capillary "
           "stress"]),
        f"n_terms = {series.n_terms}",
        f"note = {json.dumps(series.note)}",
    ]
    for key, value in (provenance or {}).items():
        if not str(key).isidentifier():
            raise UsageError(f"provenance keys must be identifiers; got {key!r}")
        lines.append(f"provenance.{key} = {json.dumps(str(value))}")
    lines.extend(extra)
    return _wrap(lines)


def _header_values(comment_lines: Iterable[tuple[int, str]]) -> dict[str, tuple[int, str]]:
    """``key = value`` pairs from comment lines (already stripped of their prefix)."""
    out: dict[str, tuple[int, str]] = {}
    for lineno, text in comment_lines:
        key, sep, value = text.partition(" = ")
        key = key.strip()
        if sep and key and " " not in key and key not in out:
            out[key] = (lineno, value.strip())
    return out


def _series_from_header(values: dict[str, tuple[int, str]], path, *, E, tau, E_inf,
                        temperature: float | None) -> PronySeries:
    """Build the series read back, taking temperature and note from the header comments."""
    if temperature is None:
        if "temperature_K" not in values:
            raise LoaderError(path, "no 'temperature_K = ...' header line; the series is exact "
                              "at one temperature only", expected="the header plgafit writes, or "
                              "read(..., temperature=T)")
        lineno, text = values["temperature_K"]
        try:
            temperature = float(text)
        except ValueError:
            raise LoaderError(path, "temperature is not a number", line=lineno, found=text,
                              expected="kelvin") from None
    note = ""
    if "note" in values:
        lineno, text = values["note"]
        try:
            note = json.loads(text)
        except json.JSONDecodeError:
            raise LoaderError(path, "note is not a JSON string", line=lineno, found=text) from None
    try:
        return PronySeries(E=tuple(E), tau=tuple(tau), E_inf=E_inf, temperature=temperature,
                           note=str(note))
    except ValueError as exc:
        raise LoaderError(path, f"the series read back is invalid: {exc}") from None


def _long_term(E0: float, g: list[float], path, line: int | None = None) -> float:
    """E_inf = E0 (1 − Σ g_i), with a residual below the print resolution taken as 0."""
    rest = 1.0 - math.fsum(g)
    if abs(rest) <= E_INF_RESOLUTION * max(1, len(g)):
        return 0.0
    if rest < 0.0:
        raise LoaderError(path, "relative moduli sum to more than 1 (negative long-term "
                          "modulus)", line=line, found=math.fsum(g), expected="sum(g_i) <= 1")
    return E0 * rest


def _float(text: str, path, line: int, what: str) -> float:
    try:
        x = float(text.strip().replace("D", "e").replace("d", "e"))
    except ValueError:
        raise LoaderError(path, f"{what} is not a number", line=line, found=text) from None
    if not math.isfinite(x):
        raise LoaderError(path, f"{what} is not finite", line=line, found=text)
    return x


# ---------------------------------------------------------------------------- registry
from plgafit.export import abaqus, ansys, lsdyna, table  # noqa: E402  (helpers above first)

#: Format name → module (or namespace) with ``write`` and ``read``.
FORMATS: dict[str, object] = {
    "abaqus": abaqus,
    "ansys": ansys,
    "lsdyna": lsdyna,
    "csv": table.CSV,
    "json": table.JSON,
}

#: A conventional file suffix per format (ANSYS reads any name with /INPUT; .mac is usual).
SUFFIXES = {"abaqus": ".inp", "ansys": ".mac", "lsdyna": ".k", "csv": ".csv", "json": ".json"}


def _format(fmt: str):
    try:
        return FORMATS[fmt]
    except KeyError:
        raise UsageError(f"unknown export format {fmt!r}; expected one of "
                         f"{', '.join(FORMATS)}") from None


def write(series: PronySeries, fmt: str, path: str | os.PathLike | None = None,
          **options) -> str:
    """Write ``series`` in format ``fmt`` (see :data:`FORMATS`); return the text.

    Parameters
    ----------
    series : PronySeries
        The series, exact at ``series.temperature``.
    fmt : str
        One of ``abaqus``, ``ansys``, ``lsdyna``, ``csv``, ``json``.
    path : path-like, optional
        Where to write (atomically). Nothing is written without it.
    **options
        Passed to the format's ``write`` (e.g. ``poisson``, ``bulk``).

    Returns
    -------
    str
        The file text.
    """
    writer: Callable[..., str] = _format(fmt).write  # type: ignore[attr-defined]
    return writer(series, path, **options)


def read(text: str, fmt: str, **options) -> PronySeries:
    """Parse text written by :func:`write` in format ``fmt`` back into a :class:`PronySeries`."""
    reader: Callable[..., PronySeries] = _format(fmt).read  # type: ignore[attr-defined]
    return reader(text, **options)
