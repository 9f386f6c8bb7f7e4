"""The report a lab hands on (issue 11 §5): ``plgafit report CARD -o report.html --tables DIR``.

The page is checked against the card it reports (every quantity, converted to display units by
hand here), the healing times against an independent run of the healing integrator, the CSV and
Excel tables against each other and the card, and the page itself in headless Chromium (every
figure decodes, nothing outside the page is requested).
"""

from __future__ import annotations

import html
import math
import os
import re
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
from python_calamine import CalamineWorkbook

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import ExtrapolationWarning, PlgafitWarning
from tests.conftest import EXAMPLE

ANNEALED = EXAMPLE.parent / "plga-annealed"
#: Chromium as Debian installs it (package chromium); CI installs it and sets
#: PLGAFIT_REQUIRE_BROWSER=1, so that the browser test fails there instead of skipping.
CHROMIUM = Path(os.environ.get("PLGAFIT_CHROMIUM", "/usr/bin/chromium"))


@pytest.fixture(scope="module")
def made(tmp_path_factory, annealed_example):
    """A card of the shipped dry and annealed data (the session's, fitted with absolute input
    paths), and its report and tables."""
    from plgafit.card import write_card
    from plgafit.cli import main

    card = annealed_example.card()
    out = tmp_path_factory.mktemp("report")
    write_card(card, out / "card.json")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        assert main(["report", str(out / "card.json"), "-o", str(out / "report.html"),
                     "--tables", str(out / "tables")]) == 0
    return card, out


def _text(page: str) -> str:
    """The page's visible text, tags and figures removed."""
    return html.unescape(re.sub(r"<[^>]+>", " ", re.sub(r'src="data:[^"]*"', "", page)))


def test_every_card_quantity_is_on_the_page_in_display_units(made):
    from plgafit.report.tables import _quantities

    card, out = made
    page = (out / "report.html").read_text(encoding="utf-8")
    text = _text(page)
    n = 0
    for section in ("thermal", "viscoelastic", "surface", "solvent", "annealed"):
        for pointer, _q in _quantities(card[section], f"/{section}"):
            assert pointer in text, pointer
            n += 1
    assert n > 80  # the dry card and three states hold over 80 quantities
    # conversions by hand: the E'' peak Tg in °C, γ in mN/m, Q in kJ/mol, each rounded to
    # the last digit of its stderr given to two significant digits (issue 18 §5)
    def shown(q, k=1.0, off=0.0):
        v, se = q["value"] * k + off, q["stderr"] * k
        d = 1 - math.floor(math.log10(se))
        return f"{round(v, d):.{max(d, 0)}f} ± {round(se, d):.{max(d, 0)}f}"

    tg = card["thermal"]["Tg"]["loss_modulus_peak"]
    for expected in (shown(tg, off=-273.15), shown(card["surface"]["gamma"], k=1e3),
                     shown(card["viscoelastic"]["tau_m"]["Q"], k=1e-3)):
        value, stderr = expected.split(" ± ")
        assert re.search(rf"{re.escape(value)}\s+{re.escape(stderr)}", text), expected
    # the key properties in words, with their dof
    assert "Tg, E'' peak" in text and "mu (shear, heals pores)" in text


def test_the_page_holds_every_fit_figure_and_the_provenance(made):
    card, out = made
    page = (out / "report.html").read_text(encoding="utf-8")
    alts = re.findall(r'<img alt="([^"]*)" src="data:image/png;base64,', page)
    # the card: relaxation windows and its Arrhenius law, temperature sweeps, the τ_s law, the
    # loss peaks, contact angles, three TGA holds and the rate law (10); each annealed state:
    # relaxation, its law, sweeps, contact angles (4 × 3), and for the 2 h state with
    # frequency sweeps its τ_s law and loss peaks (2); and the healing figure
    assert len(alts) == 10 + 12 + 2 + 1
    assert sum("Solvent escape" in a for a in alts) == 3
    text = _text(page)
    for e in [*card["inputs"], *(i for s in card["annealed"] for i in s["inputs"])]:
        assert e["sha256"] in text and e["path"] in text
    assert card["generator"]["libraries"]["numpy"] in text
    assert "left out" not in text  # every input was found with its sha256


def test_healing_times_are_the_integrators_with_bands_around_them(made):
    """The table's t85 against ``heal`` run here on the same pore, and the bands in order."""
    import pandas as pd

    from plgafit.healing import FlowLaw, PoreGeometry, TemperatureHistory, heal
    from plgafit.healing.material.annealing import AnnealedMaterial
    from plgafit.pipeline import REFERENCE_PORE

    card, out = made
    df = pd.read_csv(out / "tables" / "healing_times.csv", comment="#")
    assert set(df["annealing"]) == {"none", "full", "coupled"}
    pore = PoreGeometry.from_volume(REFERENCE_PORE["V0"], REFERENCE_PORE["aspect"],
                                    REFERENCE_PORE["H0"])
    material = AnnealedMaterial.from_card(card)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        for _, row in df.iterrows():
            h = TemperatureHistory.isothermal(ZERO_CELSIUS + row["T [°C]"])
            law = FlowLaw.from_card(card) if row["annealing"] == "none" else \
                material.law("full")
            res = heal(pore, law, h, level="table")
            t = res.t_s[0]
            if row["annealing"] == "coupled":
                t = material.time_at(h, res.xi)[0]
            # the same level and law; the table gives 6 significant digits (half a unit of
            # the 6th is 5e-6 relative at most)
            assert row["t85, card values [h]"] * 3600.0 == pytest.approx(t, rel=5e-6)
            lo95, lo68 = row["95 % band from [h]"], row["68 % band from [h]"]
            hi68, hi95 = row["68 % band to [h]"], row["95 % band to [h]"]
            assert lo95 < lo68 < row["t85, median [h]"] < hi68 < hi95
    # the paper's ordering (Fig. 10): annealing slows healing at every temperature
    piv = df.pivot(index="T [°C]", columns="annealing", values="t85, card values [h]")
    assert np.all(piv["none"] < piv["coupled"]) and np.all(piv["coupled"] <= piv["full"] * 1.001)


def test_csv_and_excel_tables_agree_and_carry_units(made):
    import pandas as pd

    card, out = made
    folder = out / "tables"
    csvs = sorted(folder.glob("*.csv"))
    # read by calamine (openpyxl wrote it), through the reader itself: pandas has its engine
    # only from 2.2
    book = CalamineWorkbook.from_path(str(folder / "tables.xlsx"))
    sheets = {}
    for name in book.sheet_names:
        rows = book.get_sheet_by_name(name).to_python()
        sheets[name] = pd.DataFrame([[None if v == "" else v for v in r] for r in rows[1:]],
                                    columns=rows[0])  # an empty cell is NaN, as in read_excel
    assert len(sheets) == len(csvs)
    for path in csvs:
        first = path.read_text(encoding="utf-8").splitlines()[0]
        assert "written by plgafit" in first  # a re-run recognises its own tables
    relax = pd.read_csv(folder / "stress_relaxation.csv", comment="#")
    steps = card["fits"]["stress_relaxation"]["details"]["steps"]
    # T to 6 significant digits (no stderr beside it): half a unit of the 6th, 5e-6 relative
    np.testing.assert_allclose(relax["T [°C]"], [s["T"] - 273.15 for s in steps], rtol=5e-6)
    # E_m to the last digit of its stderr (two significant digits of the stderr)
    for got, s in zip(relax["E_m [MPa]"], steps, strict=True):
        assert abs(got - s["E_m"] / 1e6) <= 0.05 * s["E_m_stderr"] / 1e6 * 1.0001
    sheet = sheets["stress relaxation"]
    assert list(sheet.columns) == list(relax.columns)
    # the CSV and the workbook hold the same rounded numbers (17 digits in the CSV text)
    np.testing.assert_allclose(sheet["tau_m [s]"], relax["tau_m [s]"], rtol=1e-15)
    for df in [relax, *sheets.values()]:
        if "unit" in df.columns:
            continue  # the quantity tables: a unit column beside each value
        for col in df.columns:
            # a number's header names its unit; text columns (files, flags, modes) need none
            if pd.api.types.is_float_dtype(df[col]):
                assert "[" in col, col


def test_missing_or_changed_inputs_leave_their_figures_out_and_say_why(made, tmp_path):
    import json

    from plgafit.cli import main

    card, _ = made
    data = tmp_path / "copy"
    shutil.copytree(EXAMPLE, data)
    moved = json.loads(json.dumps(card))
    for e in moved["inputs"]:
        e["path"] = str(Path("elsewhere") / Path(e["path"]).name)
        e.pop("from_card")
    moved.pop("annealed")
    (tmp_path / "card.json").write_text(json.dumps(moved), encoding="utf-8")
    argv = ["report", str(tmp_path / "card.json"), "-o", str(tmp_path / "r.html")]
    assert main(argv) == 0
    text = _text((tmp_path / "r.html").read_text(encoding="utf-8"))
    assert "left out" in text and "not found" in text and "--data" in text
    # found under --data: the figures return
    assert main([*argv, "--data", str(data)]) == 0
    page = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert "left out" not in _text(page) and page.count("<img") == 11
    # an input changed since the card was made: named, with its sha256 mismatch
    with open(data / "contact_angles.csv", "a", encoding="utf-8") as fh:
        fh.write("\n")
    assert main([*argv, "--data", str(data)]) == 0
    text = _text((tmp_path / "r.html").read_text(encoding="utf-8"))
    assert "contact_angles.csv: its sha256 differs" in text


def test_the_report_never_writes_over_its_card_and_errors_are_one_line(made, tmp_path, capsys):
    from plgafit.cli import main

    _, out = made
    card = tmp_path / "card.json"
    shutil.copy(out / "card.json", card)
    before = card.read_bytes()
    assert main(["report", str(card), "-o", str(card)]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "inputs" in err[0]
    assert card.read_bytes() == before
    (tmp_path / "bad.json").write_text("{", encoding="utf-8")
    assert main(["report", str(tmp_path / "bad.json"), "-o", str(tmp_path / "r.html")]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.json" in err[0]
    assert not (tmp_path / "r.html").exists()


def test_the_page_asks_for_nothing_outside_itself(made):
    page = (made[1] / "report.html").read_text(encoding="utf-8")
    assert "default-src 'none'" in page  # the Content-Security-Policy
    for attr in re.findall(r'(?:src|href)="([^"]*)"', page):
        assert attr.startswith("data:image/png;base64,"), attr[:60]


def _chromium_or_skip():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:  # pragma: no cover - a test extra
        sync_playwright = None
    if sync_playwright is None or not CHROMIUM.is_file():
        if os.environ.get("PLGAFIT_REQUIRE_BROWSER"):
            pytest.fail(f"PLGAFIT_REQUIRE_BROWSER is set but {CHROMIUM} or playwright is "
                        "missing")
        pytest.skip(f"headless Chromium ({CHROMIUM}) or playwright not installed")
    return sync_playwright


def test_headless_chromium_renders_every_figure_offline(made):
    sync_playwright = _chromium_or_skip()
    page_path = made[1] / "report.html"
    n_img = page_path.read_text(encoding="utf-8").count("<img")
    with sync_playwright() as pw:
        # the flags keep Chromium from its own background connections (a closed network)
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=[
            "--no-sandbox", "--disable-gpu", "--disable-background-networking",
            "--disable-component-update", "--disable-sync", "--no-first-run"])
        try:
            page = browser.new_page()
            requests, failed = [], []
            page.on("request", lambda r: requests.append(r.url))
            page.on("requestfailed", lambda r: failed.append(r.url))
            page.goto(page_path.as_uri(), wait_until="load")
            images = page.evaluate("Array.from(document.images).map(i => "
                                   "[i.alt, i.complete, i.naturalWidth, i.naturalHeight])")
            title = page.title()
        finally:
            browser.close()
    assert len(images) == n_img == 25   # as counted in the test above
    for alt, complete, w, h in images:
        # the PNGs are drawn at 120 dpi on a 6.4 x 5.2 in figure: 768 x 624 px
        assert complete and w >= 600 and h >= 400, alt
    external = [u for u in requests if not (u == page_path.as_uri() or u.startswith("data:"))]
    assert external == [] and failed == []
    # the page says what it is, not which file it came from (that is in its first lines)
    assert title == "PLGA film: fitted material properties and pore healing"


@pytest.mark.slow
def test_a_card_moved_with_its_data_keeps_its_figures_from_any_folder(tmp_path, monkeypatch):
    # the card stored its input paths as typed: run from another folder, the report lost every
    # figure. Now each input is also stated relative to the card, and looked for there first
    from plgafit.cli import main

    lab = tmp_path / "lab"
    shutil.copytree(EXAMPLE, lab / "data")
    (lab / "data" / "truth.json").unlink()
    (lab / "out").mkdir()
    monkeypatch.chdir(lab)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        assert main(["card", "data", "-o", "out/card.json"]) == 0   # relative, as typed
    import json

    card = json.loads((lab / "out" / "card.json").read_text(encoding="utf-8"))
    assert {e["from_card"] for e in card["inputs"]} == {
        os.path.join("..", "data", p.name) for p in (lab / "data").iterdir()
        if p.name != "README.md"}                               # notes: skipped, not an input
    moved = tmp_path / "archive" / "lab-2026"
    shutil.move(lab, moved)
    monkeypatch.chdir(tmp_path)                          # neither the old cwd nor the card's
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        assert main(["report", str(moved / "out" / "card.json"), "-o",
                     str(tmp_path / "r.html")]) == 0
    page = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert "left out" not in _text(page) and page.count("<img") >= 8


def test_numbers_are_rounded_to_their_stderr_with_excel_formats():
    # "4 ± 0.000985 MPa", "44.999900000000025 °C" and General-format cells (issue 18 §5):
    # the rule written out here, against the report's tables
    import pandas as pd

    from plgafit.report import excel_format, rounded_table

    df = pd.DataFrame({"property": ["E", "T"], "value": [4.0, 44.999900000000025],
                       "stderr": [0.000987, None], "unit": ["MPa", "°C"]})
    values, decimals = rounded_table(df)
    # stderr 0.000987 to two significant digits is 0.00099: the value to 5 decimals
    assert values["value"][0] == 4.0 and decimals["value"][0] == 5
    assert values["stderr"][0] == 0.00099 and decimals["stderr"][0] == 5
    # no stderr: six significant digits, the conversion noise gone
    assert values["value"][1] == 44.9999
    assert excel_format(4.0, 5) == "0.00000" and excel_format(44.9999, 4) == "0.0000"
    # 1.234e-7 to 10 decimals keeps 4 significant digits; 5.0e9 to 1e8 keeps 2
    assert excel_format(1.234e-7, 10) == "0.000E+00" and excel_format(5.0e9, -8) == "0.0E+00"
    from plgafit.report.html import _table_html

    assert "<td>4.00000</td><td>0.00099</td>" in _table_html(df)
