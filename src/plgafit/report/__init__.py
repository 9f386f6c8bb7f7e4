"""The report a lab hands on (issue 11 §5): one self-contained HTML page of a material card.

:func:`build_report` gathers, from a card:

* every card quantity with its stderr and dof (:func:`quantity_table`);
* every fit's figure with residuals, re-made from the card's own input files (the card keeps no
  curves): each input is found where the card recorded it, beside the card, or under a folder
  given, and must have the sha256 the card recorded; the re-fit must give the card's values;
* the per-temperature tables of the fits, which come from the card itself;
* t85(T) of the paper's Fig. 9 pore with its 68 % and 95 % bands
  (:mod:`plgafit.healing.uncertainty.bands`), and, where the card holds annealed states, the three
  annealing modes;
* the provenance: each input with its sha256, how it was parsed, and the versions.

:func:`write_report` writes the page, with every figure a PNG inside it (``data:`` URIs) and a
Content-Security-Policy that lets the page load nothing else, and the same tables as CSV files
and one Excel workbook. The page opens offline; ``tests/test_html_report.py`` renders it in
headless Chromium and checks that every figure loads and nothing external is requested.

The jobs have a module each: :mod:`.tables` (the tables and their CSV and Excel files),
:mod:`.refit` (the fits re-made from the card's inputs, for the figures) and :mod:`.html` (the
page); this module gathers them into a :class:`Report` and writes it.
"""

from __future__ import annotations

import contextlib
import logging
from dataclasses import dataclass, field
from pathlib import Path

from plgafit.card.reader import read
from plgafit.report.html import render_html
from plgafit.report.refit import REFIT_RTOL, _candidates, refit
from plgafit.report.tables import (
    DRAWS,
    HEALING_TEMPERATURES_C,
    excel_format,
    fit_tables,
    healing_table,
    quantity_table,
    rounded_table,
    summary_table,
    table_files,
)

logger = logging.getLogger(__name__)

__all__ = ["DRAWS", "HEALING_TEMPERATURES_C", "REFIT_RTOL", "Report", "build_report",
           "excel_format", "fit_tables", "healing_table", "quantity_table", "refit",
           "render_html", "rounded_table", "summary_table", "table_files", "write_report"]


@dataclass
class Report:
    """What the page holds: named tables (title → DataFrame), figures, notes and provenance."""

    title: str
    card: dict
    source: str = ""                               # the card's file name
    tables: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)   # (section, title, caption, png bytes)
    notes: list = field(default_factory=list)
    healing: dict = field(default_factory=dict)  # how the healing table was computed


# ---- the report ---------------------------------------------------------------------------------

def build_report(card: dict, card_path: str | Path, *, data_root: str | Path | None = None,
                 seed: int = 0) -> Report:
    """Everything the page shows, from a validated card (see the module docstring)."""
    from plgafit import plotting

    card_path = Path(card_path)
    rep = Report(title="PLGA film: fitted material properties and pore healing", card=card,
                 source=card_path.name)
    rep.tables["key properties"] = summary_table(card)
    rep.tables["card quantities"] = quantity_table(card)
    rep.tables.update(fit_tables(card))
    states = read(card).states()
    for s in states:
        rep.tables.update(fit_tables(s.card.doc, prefix=f"{s.label}: "))
    why_not = _no_healing(card)
    if why_not is None:
        healing, how = healing_table(card, seed=seed)
        rep.tables["healing times"] = healing
        rep.healing = how
    else:
        rep.notes.append(f"No healing times: {why_not}.")
    fits, state_fits, notes = refit(card, card_path, None if data_root is None else
                                    Path(data_root))
    rep.notes += notes
    for section, f in [("Fits of the card", fits)] + [
            (f"Fits of the state {s.label}", sf)
            for s, sf in zip(states, state_fits, strict=True)]:
        for title, caption, png in plotting.report_figures(f):
            rep.figures.append((section, title, caption, png))
    if why_not is None:
        rep.healing["figure"] = plotting.figure_png(plotting.plot_healing_bands(
            healing, rep.healing.get("crossing")))
    return rep


def _no_healing(card: dict) -> str | None:
    """Why the card's pores have no healing times to tabulate, or None: a card without γ (no
    contact angles), or of a solid (its pores stop short: ``plgafit heal`` gives the depth)."""
    if "gamma" not in card.get("surface", {}):
        return "the card has no surface tension (/surface/gamma: no contact angles were fitted)"
    view = read(card)
    if view.model == "spectrum" and view.general("healing").mu is None:
        return ("the card's material is a solid (equilibrium modulus > 0): its pores stop "
                "short of healing; plgafit heal gives the depth where they stop")
    return None


def write_report(card: dict, card_path: str | Path, output: str | Path, *,
                 tables: str | Path | None = None, data_root: str | Path | None = None,
                 seed: int = 0) -> list[Path]:
    """Build the report of ``card`` and write the page to ``output`` (and the tables under
    ``tables``), all or none; returns the paths written."""
    from plgafit.atomic import add_inputs, check_output, write_all_atomic

    # the files the report re-fits, and their folders, are inputs: no output may replace them
    # (--tables onto the card's data folder once replaced its contact_angles.csv, O6)
    card_dir = Path(card_path).parent
    root = None if data_root is None else Path(data_root)
    found = [p for e in card.get("inputs", []) for p in _candidates(e, card_dir, root)
             if p.is_file()]
    add_inputs([*found, *{p.parent for p in found}])
    check_output(output)
    rep = build_report(card, card_path, data_root=data_root, seed=seed)
    items = [(Path(output), render_html(rep).encode("utf-8"))]
    made = []  # the folders made for the tables, removed again if the write fails
    if tables is not None:
        items += table_files(rep, tables)
        made = [f for f in (Path(tables), *Path(tables).parents) if not f.exists()]
        Path(tables).mkdir(parents=True, exist_ok=True)
    for note in rep.notes:
        logger.warning("%s", note)
    try:
        return write_all_atomic(items)
    except BaseException:
        for folder in made:
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise
