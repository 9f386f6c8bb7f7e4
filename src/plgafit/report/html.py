"""The report's HTML page: one self-contained file, every figure a PNG inside it (``data:``
URIs), and a Content-Security-Policy that lets it load nothing else.
"""

from __future__ import annotations

import base64
import html
import logging
import math
from typing import TYPE_CHECKING

import numpy as np

from plgafit.card.reader import read
from plgafit.report.tables import _number_text, rounded_table

logger = logging.getLogger(__name__)

if TYPE_CHECKING:
    from plgafit.report import Report


_CSS = """
body{font:15px/1.45 system-ui,sans-serif;max-width:68rem;margin:2rem auto;padding:0 1rem;
color:#222}
h1{font-size:1.6rem}h2{border-bottom:1px solid #ccc;padding-bottom:.2rem;margin-top:2.2rem}
table{border-collapse:collapse;margin:.6rem 0 1.2rem;font-size:.85rem;max-width:100%}
th,td{border:1px solid #ccc;padding:.2rem .45rem;text-align:right}
th{background:#f1f1f1}td.t{text-align:left;overflow-wrap:anywhere}
figure{margin:1rem 0 2rem}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.85rem;color:#444;max-width:50rem}
.note{background:#fff6dd;border-left:4px solid #e0b000;padding:.4rem .8rem}
code{font-size:.85rem}
"""


def _cell(v, d=None) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "<td>-</td>"
    if isinstance(v, bool):
        return f"<td>{'yes' if v else 'no'}</td>"
    if isinstance(v, int | np.integer):
        return f"<td>{int(v)}</td>"
    if isinstance(v, float | np.floating):
        return f"<td>{_number_text(float(v), d)}</td>"
    return f'<td class="t">{html.escape(str(v))}</td>'


def _table_html(df) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    values, decimals = rounded_table(df)
    body = "".join("<tr>" + "".join(_cell(v, d) for v, d in zip(row, drow, strict=True))
                   + "</tr>" for row, drow in zip(values.itertuples(index=False),
                                                  decimals.itertuples(index=False),
                                                  strict=True))
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _provenance(card: dict) -> str:
    import pandas as pd

    rows = []
    for where, inputs in [("card", card.get("inputs", []))] + [
            (s.label, s.card.doc.get("inputs", [])) for s in read(card).states()]:
        for e in inputs:
            p = e.get("parser", {})
            rows.append({"for": where, "file": e["path"], "kind": e["kind"],
                         "format": e["format"], "encoding": p.get("encoding"),
                         "rows used": e.get("rows"), "rows dropped": e.get("dropped_rows"),
                         "sha256": e["sha256"]})
    gen = card.get("generator", {})
    libs = ", ".join(f"{k} {v}" for k, v in gen.get("libraries", {}).items())
    return (f"<p>Card made {html.escape(card.get('created', '?'))} by "
            f"{html.escape(gen.get('name', '?'))} {html.escape(gen.get('version', '?'))} "
            f"(Python {html.escape(gen.get('python', '?'))}; {html.escape(libs)}); schema "
            f"{html.escape(card.get('schema', '?'))} version {card.get('schema_version')}.</p>"
            + _table_html(pd.DataFrame(rows)))


def _figure_html(title: str, caption: str, png: bytes) -> str:
    uri = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
    esc = html.escape
    return (f'<figure><img alt="{esc(title)}" src="{uri}"><figcaption><b>{esc(title)}.</b> '
            f"{esc(caption)}</figcaption></figure>")


def render_html(rep: Report) -> str:
    """The page: inline CSS, figures as ``data:`` PNGs, and a Content-Security-Policy that
    allows nothing else to load."""
    from plgafit import __version__
    from plgafit.atomic import MARKER
    from plgafit.plotting import HEALING_BANDS_CAPTION

    esc = html.escape
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        # nothing outside the page may load: images only as data: URIs, styles inline
        '<meta http-equiv="Content-Security-Policy" content="default-src \'none\'; '
        "img-src data:; style-src 'unsafe-inline'\">",
        f'<meta name="generator" content="{MARKER} {__version__}">',
        f"<title>{esc(rep.title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{esc(rep.title)}</h1>",
        f"<p>From the material card {esc(rep.source)}, made "
        f"{esc(rep.card.get('created', '?'))} from {len(rep.card.get('inputs', []))} instrument "
        f"files. Written by plgafit {__version__}. Every ± below is the card's stderr: the "
        "standard error scaled by t(dof)/z, so that ± 2 stderr is a 95.4 % interval whatever "
        "the dof. Temperatures are in °C; the card itself holds SI units.</p>"]
    for note in rep.notes:
        parts.append(f'<p class="note">{esc(note)}</p>')
    parts += ["<h2>Key properties</h2>", _table_html(rep.tables["key properties"]),
              "<h2>Every card quantity</h2>", _table_html(rep.tables["card quantities"])]
    parts.append("<h2>Fits and their per-temperature tables</h2>")
    for name, df in rep.tables.items():
        if name in ("key properties", "card quantities", "healing times"):
            continue
        parts += [f"<h3>{esc(name[0].upper() + name[1:])}</h3>", _table_html(df)]
    section = None
    for sec, title, caption, png in rep.figures:
        if sec != section:
            parts.append(f"<h2>{esc(sec)}</h2>")
            section = sec
        parts.append(_figure_html(title, caption, png))
    h = rep.healing
    if h:
        parts += ["<h2>Healing times</h2>",
                  f"<p>The pore of the paper's Fig. 9 ({esc(h['pore'])}), healing level "
                  f"{esc(h['level'])} ({esc(h['reason'])}); reduced time to 85 % "
                  f"ξ = {h['xi_85_m']:.4g} m. The bands are Monte Carlo over the card's "
                  + ("correlated uncertainties ("
                     + ", ".join(f"annealing {esc(m)}: {n:,} draws"
                                 for m, n in h["draws"].items())
                     + "); the coupled mode integrates each draw along the solvent state "
                     "X(t). " if len(h["draws"]) > 1 else
                     f"correlated uncertainties ({h['draws']['none']:,} draws); the card holds "
                     "no annealed states, so the material is the film as measured. ")
                  + " ".join(esc(n[0].upper() + n[1:].rstrip(".") + ".") for n in h["notes"])
                  + "</p>",
                  _figure_html("Time to 85 % healing against temperature",
                               HEALING_BANDS_CAPTION, h["figure"]),
                  _table_html(rep.tables["healing times"])]
    parts += ["<h2>Provenance</h2>", _provenance(rep.card), "</body></html>"]
    return "\n".join(parts) + "\n"
