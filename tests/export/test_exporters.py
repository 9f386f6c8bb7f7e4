"""FE exports: write → read → the FE codes' recursive update, against the analytic E(t), E*(ω).

Acceptance bar (brief, O2): the series read back from every format, driven through the
generalized-Maxwell recursive update, reproduces the *original* series' analytic E(t) and
E*(ω) to 1e-9 relative. The update is exact for piecewise-linear strain (a step, a ramp, or a
sine sampled at nodes and joined linearly), and E', E'' are extracted by an exact projection
(plgafit.export.verify), so the only errors are (i) what the file's printed digits lose — none for
17-digit formats, ~1e-14 for LS-DYNA long format — (ii) the closed-form-bounded start-up
transient (< 1e-13) and (iii) rounding (measured ≲ 3e-14). The LS-DYNA standard 10-column
format holds ~6 digits and is tested against its own, looser, bound.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import os
import re

import numpy as np
import pytest

from plgafit.constants import ZERO_CELSIUS, R
from plgafit.errors import LoaderError, UsageError
from plgafit.export import FORMATS, abaqus, ansys, lsdyna, read, tabular, verify, write
from plgafit.models.prony import PronySeries

E_S, E_R = 1.6e9, 1.5e6  # Table 1, Pa
T50 = 50.0 + ZERO_CELSIUS
BAR = 1e-9  # the acceptance bar


def _plga(E_inf: float = 0.0) -> PronySeries:
    tau_s = 6.6e-44 * math.exp(250e3 / (R * T50))  # Table 1
    tau_m = 6.4e-32 * math.exp(206e3 / (R * T50))
    return PronySeries.from_plga(E_S, E_R, tau_s, tau_m, temperature=T50, E_inf=E_inf,
                                 note="dry PLGA 50:50, Table 1, 50 °C")


DRY = _plga()
# A long-term modulus of 1 % of E_r (15 kPa), the order FE codes that need E_inf > 0 would get.
WITH_FLOOR = _plga(E_inf=1.5e4)

CASES = [
    ("abaqus", {}),
    ("abaqus", {"bulk": "same"}),
    ("ansys", {}),
    ("ansys", {"bulk": "same"}),
    ("lsdyna", {}),
    ("lsdyna", {"bulk": "same", "density": 1.3e3, "title": "PLGA 50C"}),
    ("csv", {}),
    ("json", {}),
]
IDS = [f + ("-" + "-".join(f"{k}" for k in o) if o else "") for f, o in CASES]


def _param_errors(back: PronySeries, ref: PronySeries) -> float:
    errs = [abs(a - b) / b for a, b in zip(back.E, ref.E, strict=True)]
    errs += [abs(a - b) / b for a, b in zip(back.tau, ref.tau, strict=True)]
    errs.append(abs(back.E_inf - ref.E_inf) / ref.E0)
    return max(errs)


# ---------------------------------------------------------------------------- the round trip
@pytest.mark.parametrize("series", [DRY, WITH_FLOOR], ids=["dry", "E_inf"])
@pytest.mark.parametrize("fmt, options", CASES, ids=IDS)
def test_round_trip_and_recursive_update_meet_the_bar(fmt, options, series):
    check = verify.check_export(series, fmt, write_options=options, points_per_period=8)
    back = check.series
    assert back.temperature == series.temperature
    assert back.note == series.note
    # Parameters: 17 printed digits are exact; ABAQUS/ANSYS rebuild E_i = g_i E0 (≤ 2 ulp) and
    # E_inf = E0 (1 − Σ g_i) (absolute ~eps E0, i.e. ~1e-16 relative to E0); LS-DYNA long format
    # prints 14 digits and rebuilds E_i through ν from BULK and ΣGI: ~1e-14.
    assert check.parameter_error < 1e-13
    if fmt in ("abaqus", "ansys") and series.E_inf > 0.0:
        # relative to E_inf itself the subtraction costs eps·E0/E_inf ~ 2e-11 here: stated, and
        # the reason E_inf is compared relative to E0 above.
        assert back.E_inf == pytest.approx(series.E_inf, rel=1e-10)
    # (a) relaxation: a step is exact for the update; error = rounding over ~400 hold steps.
    assert check.relaxation.max_rel_error < BAR
    # (b) sines at 0.1/τ_m, 1/τ_m, 1/√(τ_1 τ_m), 1/τ_1, 10/τ_1.
    omegas = [s.omega for s in check.sines]
    assert min(omegas) < 1.0 / series.tau[1] and max(omegas) > 1.0 / series.tau[0]
    for s in check.sines:
        assert s.transient_bound < 1e-13
        assert s.rel_error_storage < BAR, (s.omega, s.rel_error_storage)
        assert s.rel_error_loss < BAR, (s.omega, s.rel_error_loss)
    # Regression guard well inside the bar. Measured ≤ 3e-14 for every case except ABAQUS and
    # ANSYS with E_inf > 0, where late-time E(t) → E_inf inherits the ~eps·E0/E_inf of the
    # rebuilt E_inf (bound 2.4e-11, measured 2.3e-12).
    guard = 1e-12
    if fmt in ("abaqus", "ansys") and series.E_inf > 0.0:
        guard = 10 * np.finfo(float).eps * series.E0 / series.E_inf
    assert check.max_error < guard


def test_recursive_update_of_a_5ms_ramp_is_exact():
    # Paper §2.3.1: 3 % applied in 5 ms. One linear segment, then a hold: exact for the update.
    back = abaqus.read(abaqus.write(DRY))
    r = verify.relaxation_check(back, strain=0.03, rise_time=5e-3, reference=DRY)
    assert r.max_rel_error < 1e-12
    assert r.t[0] == 0.0 and 5e-3 in r.t


def test_sine_result_does_not_depend_on_nodes_per_period():
    # The projection is exact between nodes and divided by the drive's own projection, so N
    # drops out (verify module notes). Projecting σ sampled at the nodes instead is off, at
    # ω = 1/τ_m, by 6e-2 (N = 8), 2e-3 (N = 64) and 9e-5 (N = 1024): first order in Δt/T
    # from the glassy arm (τ_1 ≪ Δt) responding to the secant strain rate.
    w = 1.0 / DRY.tau[1]
    a = verify.sine_check(DRY, w, points_per_period=4)
    b = verify.sine_check(DRY, w, points_per_period=64)
    assert a.storage == pytest.approx(b.storage, rel=1e-13)
    assert a.loss == pytest.approx(b.loss, rel=1e-13)
    # The piecewise-linear drive's fundamental is ε0 sinc²(π/N), exactly.
    for s, N in ((a, 4), (b, 64)):
        assert s.drive_fundamental == pytest.approx((math.sin(math.pi / N) / (math.pi / N)) ** 2,
                                                    rel=1e-14)


def test_stress_history_step_equals_prony_sum_and_jump_convention():
    t = np.array([0.0, 0.0, 1e-3, 1.0, 10.0])  # a repeated time is a jump
    eps = np.array([0.0, 1e-3, 1e-3, 1e-3, 1e-3])
    sigma = verify.stress_history(WITH_FLOOR, t, eps)
    assert sigma[0] == 0.0
    np.testing.assert_allclose(sigma[1:], 1e-3 * WITH_FLOOR.relaxation(t[1:]), rtol=1e-14)
    with pytest.raises(UsageError):
        verify.stress_history(DRY, [0.0, 1.0, 0.5], [0.0, 0.0, 0.0])


def test_lsdyna_standard_format_is_good_to_its_six_digits():
    # 10-column fields hold 5 to 7 significant digits (one column kept blank): each printed
    # value is within 5e-5 relative (2.6667e10: 1.3e-5); E_i = 2(1+ν) GI with ν from BULK and ΣGI
    # adds only (G0/(3K0+G0)) ~ 0.7 % of BULK's rounding.
    check = verify.check_export(DRY, "lsdyna", write_options={"long": False},
                                points_per_period=8)
    assert check.parameter_error < 5e-5
    assert check.max_error < 1e-4


# ---------------------------------------------------------------------------- file structure
NUMBER = re.compile(r"^[+-]?(\d+\.\d*|\.\d+|\d+)([eE][+-]?\d+)?$")


def _ascii_lines(text: str) -> list[str]:
    assert text.endswith("\n")
    text.encode("ascii")  # FE decks: plain ASCII (the note is JSON-escaped)
    return text.splitlines()


def test_abaqus_keyword_lines_and_data():
    for bulk in ("same", "elastic"):
        lines = _ascii_lines(abaqus.write(DRY, bulk=bulk))
        keywords = [s for s in lines if s.startswith("*") and not s.startswith("**")]
        assert keywords == ["*MATERIAL, NAME=PLGA", "*ELASTIC, MODULI=INSTANTANEOUS",
                            "*VISCOELASTIC, TIME=PRONY"]
        data = [s for s in lines if not s.startswith("*")]
        assert all(len(s) <= 256 for s in lines)  # Abaqus input line limit
        rows = [[float(v) for v in s.split(",")] for s in data]
        assert all(all(NUMBER.match(v.strip()) for v in s.split(",")) for s in data)
        (E0, nu), *terms = rows
        assert E0 == pytest.approx(E_S + E_R, rel=1e-15) and nu == 0.49  # Table 1, absolute
        assert [len(r) for r in terms] == [3, 3]
        assert math.fsum(r[0] for r in terms) <= 1.0  # Σ g_i ≤ 1
        for (g, k, tau), gi, ti in zip(terms, DRY.g, DRY.tau, strict=True):
            assert g == pytest.approx(gi, rel=1e-15) and tau == ti
            assert k == (g if bulk == "same" else 0.0)
    assert not abaqus.write(DRY, material=None).count("*MATERIAL")


def test_ansys_commands():
    lines = _ascii_lines(ansys.write(DRY, mat=3, bulk="same"))
    cmds = [s for s in lines if not s.startswith("!")]
    assert cmds[0].startswith("MP,EX,3,") and cmds[1] == "MP,PRXY,3,4.8999999999999999e-01"
    # the absolute moduli written: E0 = E_s + E_r of Table 1 (E_inf = 0), and E0 a_i = E_s, E_r
    E0 = float(cmds[0].split(",")[3])
    assert E0 == pytest.approx(E_S + E_R, rel=1e-15)  # 17 printed digits
    assert cmds[2] == "TB,PRONY,3,1,2,SHEAR" and cmds[4] == "TB,PRONY,3,1,2,BULK"
    for s in cmds:
        assert len(s) <= 640
        if s.startswith("TBDATA"):
            fields = s.split(",")
            assert fields[1] == "1" and len(fields) - 2 <= 6  # TBDATA takes six constants
            values = [float(v) for v in fields[2:]]
            assert values[1::2] == list(DRY.tau)
            assert values[0::2] == pytest.approx(list(DRY.g), rel=1e-15)
            # a_i E0 rebuild the Table 1 moduli to a few ulps (a_i and E0 each printed exactly)
            assert [a * E0 for a in values[0::2]] == pytest.approx([E_S, E_R], rel=4e-16)
    # the default keeps the bulk modulus elastic: no BULK table, and the header says so
    default = ansys.write(DRY)
    assert "BULK" not in [s.split(",")[-1] for s in default.splitlines() if s.startswith("TB,")]
    assert "! bulk = elastic" in default and "keeps\n!   its volume" in default
    # more than three pairs continue at STLOC 7, 13, ...
    many = PronySeries(E=(1.0,) * 4, tau=(1.0, 2.0, 3.0, 4.0), temperature=T50)
    tbdata = [s for s in ansys.write(many).splitlines() if s.startswith("TBDATA")]
    assert [s.split(",")[1] for s in tbdata[:2]] == ["1", "7"]
    assert ansys.read(ansys.write(many)).tau == many.tau


def test_abaqus_and_ansys_default_to_an_elastic_bulk_modulus():
    # issue 8 §1: with k_i = g_i and E_inf = 0 the bulk modulus relaxes to zero and an
    # "incompressible" film loses volume; the default now keeps K = K0 = E0/(3(1 - 2 nu))
    text = abaqus.write(DRY)
    assert "** bulk = elastic" in text and "so the film keeps" in text
    data = [s for s in text.splitlines() if not s.startswith("*")]
    assert [float(r.split(",")[1]) for r in data[1:]] == [0.0, 0.0]  # every k_i = 0


def test_exports_state_the_shear_viscosity_of_the_series():
    # ∫ G dt = Σ E_i τ_i / 3 (ν → 1/2) is the μ of the healing levels: from Table 1 at 50 °C,
    # (E_s τ_1 + E_r τ_m)/3 computed here from the paper's parameters
    tau_s = 6.6e-44 * math.exp(250e3 / (R * T50))
    tau_m = 6.4e-32 * math.exp(206e3 / (R * T50))
    mu = (E_S * tau_s * tau_m / (tau_s + tau_m) + E_R * tau_m) / 3
    line = next(s for s in abaqus.write(DRY).splitlines() if "shear_viscosity_Pa_s" in s)
    assert float(line.split("=")[1]) == pytest.approx(mu, rel=1e-14)


@pytest.mark.parametrize("long", [True, False])
def test_lsdyna_fixed_width_cards(long):
    width = 20 if long else 10
    nu = 0.49
    text = lsdyna.write(WITH_FLOOR, long=long, bulk="same")
    lines = _ascii_lines(text)
    k = next(i for i, s in enumerate(lines) if s.startswith("*"))
    assert lines[k] == "*MAT_GENERAL_VISCOELASTIC" + ("+" if long else "")
    assert all(s.startswith("$") for s in lines[:k])
    cards = [s for s in lines[k + 1:] if not s.startswith("$")]
    assert len(cards) == 2 + 3  # card 1, card 2, two terms + the long-term (β = 0) card
    for s in cards:
        assert len(s) <= 8 * width  # 80 columns standard, 160 long
        assert len(s) % width == 0  # whole fields only
        for j in range(0, len(s), width):
            f = s[j:j + width]
            # right-justified in its field, one blank column kept, a number or blank
            assert f.strip() == "" or (f[0] == " " and f[-1] != " " and NUMBER.match(f.strip()))
    if not long:
        assert all(len(s) <= 80 for s in lines)  # comments wrapped too
    fields = [[c[j:j + width].strip() for j in range(0, len(c), width)] for c in cards]
    rtol = 1e-13 if long else 5e-5
    assert fields[0][0] == "1"
    assert float(fields[0][2]) == pytest.approx(WITH_FLOOR.E0 / (3 * (1 - 2 * nu)), rel=rtol)
    assert fields[1][0] == "0" and fields[1][4] == "0"  # LCID = LCIDK = 0: the GI cards are used
    gi = [(E, 1.0 / t) for E, t in zip(WITH_FLOOR.E, WITH_FLOOR.tau, strict=True)]
    gi.append((WITH_FLOOR.E_inf, 0.0))
    for row, (E, beta) in zip(fields[2:], gi, strict=True):
        assert float(row[0]) == pytest.approx(E / (2 * (1 + nu)), rel=rtol)
        assert float(row[1]) == pytest.approx(beta, rel=rtol)
        assert float(row[2]) == pytest.approx(E / (3 * (1 - 2 * nu)), rel=rtol)
        assert float(row[3]) == pytest.approx(beta, rel=rtol)


def test_lsdyna_elastic_bulk_leaves_ki_blank_and_density_blank_by_default():
    text = lsdyna.write(DRY)
    cards = [s for s in text.splitlines()[1:] if s and not s.startswith(("$", "*"))]
    assert all(len(s) <= 40 for s in cards[2:])  # GI, BETAI only
    assert cards[0][20:40].strip() == ""  # RO blank ...
    assert "RO left BLANK" in text  # ... and said so
    assert "units: SI - kg, m, s, Pa" in text


def test_csv_and_json_structure():
    text = tabular.write_csv(DRY)
    rows = list(csv.reader(io.StringIO("\n".join(
        s for s in text.splitlines() if not s.startswith("#")))))
    assert rows[0] == ["i", "E_i [Pa]", "tau_i [s]", "g_i"]
    assert [float(r[1]) for r in rows[1:]] == list(DRY.E)
    assert [float(r[2]) for r in rows[1:]] == list(DRY.tau)
    doc = json.loads(tabular.write_json(WITH_FLOOR))
    assert doc["schema_version"] == 1 and doc["format"] == "plgafit.prony"
    assert doc["temperature"] == {"value": T50, "unit": "K"}
    assert doc["E_inf"] == {"value": 1.5e4, "unit": "Pa"}
    assert [t["tau"]["value"] for t in doc["terms"]] == list(WITH_FLOOR.tau)
    assert doc["thermorheologically_simple"] is False


def test_json_reader_converts_units_and_refuses_what_it_does_not_know():
    doc = json.loads(tabular.write_json(DRY))
    doc["terms"][1]["E"] = {"value": 1.5, "unit": "MPa"}
    doc["temperature"] = {"value": 50.0, "unit": "°C"}
    back = tabular.read_json(json.dumps(doc))
    assert back.E[1] == 1.5e6 and back.temperature == pytest.approx(T50, abs=1e-12)
    for change, match in [
        ({"schema_version": 2}, "schema_version"),
        ({"format": "other"}, "not a plgafit Prony document"),
        ({"E_inf": {"value": 0.0, "unit": "s"}}, "not a unit of pressure"),
    ]:
        with pytest.raises(LoaderError, match=match):
            tabular.read_json(json.dumps({**doc, **change}))


@pytest.mark.parametrize("fmt, options", CASES, ids=IDS)
def test_every_export_states_temperature_and_not_thermorheologically_simple(fmt, options):
    text = write(DRY, fmt, **options)
    assert "323.15" in text
    assert "NOT thermorheologically simple" in text and "approximation" in text
    if fmt != "json":
        assert "temperature_K = 323.15" in text
        assert "EXACT ONLY AT T = 323.15 K (50.00 degC)" in text


# ---------------------------------------------------------------------------- atomic writes
@pytest.mark.parametrize("fmt", list(FORMATS))
def test_atomic_write_leaves_only_the_file(tmp_path, fmt):
    target = tmp_path / f"plga.{fmt}"
    target.write_text("old contents\n")
    text = write(DRY, fmt, target)
    assert target.read_text(encoding="utf-8") == text
    # the file, and the manifest that lists it as plgafit's (plgafit.atomic): no temporary file
    assert sorted(p.name for p in tmp_path.iterdir()) == [".plgafit-outputs.json", target.name]
    back = read(target.read_text(encoding="utf-8"), fmt)
    assert _param_errors(back, DRY) < 1e-13 and back.temperature == DRY.temperature


def test_failed_write_keeps_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "plga.inp"
    target.write_text("old contents\n")

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    from plgafit.errors import OutputError

    # the error names the path given, not the temporary file (BAD_INPUTS.md O4)
    with pytest.raises(OutputError, match=r"plga\.inp: cannot write: disk full"):
        abaqus.write(DRY, target)
    assert target.read_text() == "old contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plga.inp"]


# ---------------------------------------------------------------------------- errors
@pytest.mark.parametrize(
    "fmt, options",
    [("abaqus", {"poisson": 0.5}), ("ansys", {"poisson": -1.0}), ("abaqus", {"bulk": "both"}),
     ("ansys", {"mat": 0}), ("abaqus", {"material": "two words"}),
     ("lsdyna", {"density": -1.0}), ("lsdyna", {"title": "x" * 81})],
)
def test_invalid_options_raise_usage_error(fmt, options):
    with pytest.raises(UsageError):
        write(DRY, fmt, **options)


def test_too_many_terms_for_lsdyna_and_unknown_format():
    many = PronySeries(E=(1.0,) * 6, tau=tuple(float(k + 1) for k in range(6)), E_inf=1.0,
                       temperature=T50)
    with pytest.raises(UsageError, match="at most 6"):
        lsdyna.write(many)
    lsdyna.write(dataclasses.replace(many, E_inf=0.0))  # six terms, no long-term card: fits
    with pytest.raises(UsageError, match="unknown export format"):
        write(DRY, "nastran")


def test_invalid_series_raise_value_error_before_any_export():
    with pytest.raises(ValueError, match="tau"):
        PronySeries(E=(1.0,), tau=(-1.0,), temperature=T50)
    with pytest.raises(ValueError, match="E_inf"):
        dataclasses.replace(DRY, E_inf=-5.0)


@pytest.mark.parametrize(
    "fmt, mutate, match",
    [
        ("abaqus", lambda s: s.replace("TIME=PRONY", "TIME=RELAXATION TEST DATA"), "TIME=PRONY"),
        ("abaqus", lambda s: s.replace("temperature_K", "temp"), "temperature"),
        ("abaqus", lambda s: s.replace(", 1.2699", ", x1.2699"), "tau_i is not a number"),
        ("abaqus", lambda s: s.replace("9.9906337808304713e-01, 0.00",
                                       "1.9906337808304713e+00, 0.00"), "sum to more than 1"),
        ("ansys", lambda s: s.replace("TB,PRONY,1,1,2,SHEAR", "TB,PRONY,1,1,3,SHEAR"), "NPTS"),
        ("ansys", lambda s: s + "TBTEMP,300\n", "temperature-dependent"),
        ("lsdyna", lambda s: s.replace("*MAT_GENERAL_VISCOELASTIC+", "*MAT_ELASTIC"),
         "no \\*MAT_GENERAL_VISCOELASTIC"),
        ("csv", lambda s: s.replace("tau_i [s]", "tau_i [ms]"), "column header"),
        ("json", lambda s: s[:-3], "invalid JSON"),
    ],
)
def test_malformed_files_raise_loader_error_naming_the_problem(fmt, mutate, match):
    text = write(DRY, fmt)
    bad = mutate(text)
    assert bad != text
    with pytest.raises(LoaderError, match=match):
        read(bad, fmt)


def test_reader_accepts_explicit_temperature_and_long_term_moduli():
    text = abaqus.write(WITH_FLOOR).replace("temperature_K", "T_note")
    assert abaqus.read(text, temperature=T50).temperature == T50
    # *ELASTIC, MODULI=LONG TERM with E = E_inf reads to the same series
    lt = abaqus.write(WITH_FLOOR).replace(
        "MODULI=INSTANTANEOUS\n " + f"{WITH_FLOOR.E0:.16e}",
        "MODULI=LONG TERM\n " + f"{WITH_FLOOR.E_inf:.16e}")
    back = abaqus.read(lt)
    # E0 = E_long/(1 − Σ g_i) amplifies the rounding of 1 − Σ g_i by E0/E_inf ~ 1e5: ~eps E0/E_inf.
    assert _param_errors(back, WITH_FLOOR) < 10 * np.finfo(float).eps * WITH_FLOOR.E0 / 1.5e4


def test_the_check_is_not_vacuous():
    # A series off by 1e-8 in tau_m, or by 1e-8 in E_r, fails the 1e-9 bar.
    for wrong in (dataclasses.replace(DRY, tau=(DRY.tau[0], DRY.tau[1] * (1 + 1e-8))),
                  dataclasses.replace(DRY, E=(DRY.E[0], DRY.E[1] * (1 + 1e-8)))):
        r = verify.relaxation_check(wrong, reference=DRY)
        s = verify.sine_check(wrong, 1.0 / DRY.tau[1], reference=DRY)
        assert max(r.max_rel_error, s.rel_error_storage, s.rel_error_loss) > 5 * BAR
