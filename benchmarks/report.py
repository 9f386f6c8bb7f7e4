"""``plgafit report``: where the time of the lab's HTML page goes, phase by phase.

The card of the shipped example with data/plga-annealed's three states (the largest report the
shipped data makes: 23 figures, the three annealing modes). Each phase of
:func:`plgafit.report.build_report` is timed alone (best of ``--repeat``), then the whole
command. The healing table's Monte Carlo draws are :data:`plgafit.report.DRAWS`.

Run: ``python benchmarks/report.py [--quick]``.
"""

from __future__ import annotations

import argparse
import tempfile
import warnings
from pathlib import Path

from _timing import best_of
from plgafit.card import write_card
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import PlgafitWarning
from plgafit.pipeline import Anneal, characterize

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    from plgafit import plotting
    from plgafit.report import (
        build_report,
        fit_tables,
        healing_table,
        quantity_table,
        refit,
        render_html,
        table_files,
    )

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    repeat = 1 if args.quick else args.repeat
    states = [Anneal(h, ZERO_CELSIUS + 65.0, (ROOT / "data" / "plga-annealed" / f"{h:g}h_65C",))
              for h in (0.5, 1, 2)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        card = characterize([ROOT / "data" / "plga-dry"], annealed=states)[0]
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "card.json"
            write_card(card, path)
            rows = []
            t, _ = best_of(lambda: (quantity_table(card), fit_tables(card)), repeat)
            rows.append(("card quantities and per-temperature tables", t))
            t, _ = best_of(lambda: healing_table(card), repeat)
            rows.append(("t85 at 7 temperatures, 3 modes with bands", t))
            t, (fits, state_fits, _) = best_of(lambda: refit(card, path), repeat)
            n_in = len(card["inputs"]) + sum(len(s["inputs"]) for s in card["annealed"])
            rows.append((f"re-fit of the {1 + len(state_fits)} sections from their {n_in} "
                         "input files", t))
            t, figs = best_of(lambda: [plotting.report_figures(f) for f in (fits, *state_fits)],
                            repeat)
            rows.append((f"{sum(map(len, figs))} fit figures drawn to PNG", t))
            total, rep = best_of(lambda: build_report(card, path), repeat)
            t, page = best_of(lambda: render_html(rep), repeat)
            rows.append(("the HTML page (figures base64)", t))
            t, _ = best_of(lambda: table_files(rep, tmp), repeat)
            rows.append(("CSV files and the Excel workbook", t))
    print("| phase | wall time, s |")
    print("|---|---|")
    for what, t in rows:
        print(f"| {what} | {t:.2f} |")
    print(f"| **build_report, all phases** | **{total:.2f}** |")
    print(f"\nPage: {len(page) / 1e6:.1f} MB, {page.count('<img')} figures.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
