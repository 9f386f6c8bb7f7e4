"""The smaller user-facing items of issue 18 §4-§5: one-line errors that say what to do, and
library errors of the package's own class with the argument's name."""

from __future__ import annotations

import pytest

from plgafit.cli import main
from plgafit.errors import UsageError

PORE = ["--a0", "2.5um", "--b0", "7um", "--H0", "25um", "--gamma-over-eta", "1e-12"]


def test_a_misspelt_option_is_named_with_the_one_meant(capsys):
    assert main(["heal", *PORE, "--tempreature", "50"]) == 2
    err = capsys.readouterr().err
    assert "unrecognized arguments: --tempreature" in err and "did you mean --temperature?" in err


@pytest.mark.parametrize("command", [["heal", *PORE, "--temperature", "50", "--band", "95"],
                                     ["design", "--card", "c.json"], ["report", "c.json"]])
def test_a_negative_seed_is_a_usage_error_not_an_internal_one(capsys, command):
    # --seed -1 reached numpy's default_rng and exited 3 (an internal error)
    assert main([*command, "--seed", "-1"]) == 2
    assert "a seed is an integer from 0" in capsys.readouterr().err


def test_no_instrument_files_names_the_folder(tmp_path, capsys):
    (tmp_path / "notes.md").write_text("nothing here\n", encoding="utf-8")
    assert main(["card", str(tmp_path), "-o", str(tmp_path / "c.json")]) == 1
    err = capsys.readouterr().err
    assert f"{tmp_path}: no instrument files found" in err


def test_a_file_that_is_not_json_given_as_a_card_says_so(tmp_path, capsys):
    path = tmp_path / "notes.txt"
    path.write_text("Specimen 3 was thicker.\n", encoding="utf-8")
    assert main(["validate-card", str(path)]) == 1
    assert "not a material card" in capsys.readouterr().err


def test_an_empty_list_of_steps_is_a_usage_error_naming_the_argument():
    from plgafit.healing import TemperatureHistory

    with pytest.raises(UsageError, match="segments is empty"):
        TemperatureHistory.steps([])


def test_a_card_with_an_integer_of_5000_digits_is_a_card_error(tmp_path, capsys):
    # Python refuses to convert an integer of more than 4300 digits: exit 3 before
    path = tmp_path / "card.json"
    path.write_text('{"schema": "plgafit.material-card", "n": ' + "7" * 5000 + "}\n",
                    encoding="utf-8")
    assert main(["validate-card", str(path)]) == 1
    err = capsys.readouterr().err
    assert "not a material card" in err and str(path) in err


@pytest.fixture(scope="module")
def card_path(tmp_path_factory, example):
    from plgafit.card import write_card

    return write_card(example.card(), tmp_path_factory.mktemp("card") / "card.json")


LOGNORMAL = ["--lognormal", "2.5um,1.3", "--aspect", "0.36", "--H0", "25um"]


@pytest.mark.parametrize(("extra", "words"), [
    (["--temperature", "1000"], "1000 °C is outside the plausible range"),   # heal's rule
    (["--rtol", "5"], "--rtol is a relative error in (0, 1)"),
    (["--scheduler", "localhost"], "--scheduler takes an address HOST:PORT"),
])
def test_V15_design_refuses_what_heal_refuses(capsys, card_path, extra, words):
    # 1000 °C gave "3.83e-21 s"; --rtol 5 ran; a scheduler without a port was an internal error
    assert main(["design", "--card", str(card_path), *LOGNORMAL, *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and "\n" not in err


@pytest.mark.parametrize(("count", "words"), [
    ("1e300", "the counts sum to 1e+300 pores"), ("1.5", "data row 1: a count is a whole number")])
def test_V15_population_counts_are_whole_and_bounded(capsys, card_path, tmp_path, count, words):
    # counts of 1e300 were an internal error (OverflowError in the bootstrap)
    path = tmp_path / "pores.csv"
    path.write_text(f"a0 [um],b0 [um],count\n2.5,7,{count}\n3,7,1\n", encoding="utf-8")
    assert main(["design", "--card", str(card_path), "--population", str(path),
                 "--H0", "25um"]) == 1
    assert words in capsys.readouterr().err


def test_extrapolated_temperatures_are_marked_in_json_and_in_the_table(capsys, card_path,
                                                                       example):
    import json
    import warnings

    from plgafit.constants import ZERO_CELSIUS
    from plgafit.errors import ExtrapolationWarning

    lo, hi = (T - ZERO_CELSIUS for T in example.card()["viscoelastic"]["mu"]["T_range"])
    pore = ["--a0", "2.5um", "--b0", "7um", "--H0", "25um", "--temperature", "35,50,70"]
    with warnings.catch_warnings():
        warnings.simplefilter("always", ExtrapolationWarning)
        assert main(["heal", "--card", str(card_path), *pore, "--json"]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    # flagged only on stderr before; the rule: more than 0.5 K outside mu's fitted range
    assert [e["extrapolated"] for e in out] == [T < lo - 0.5 or T > hi + 0.5
                                                for T in (35.0, 50.0, 70.0)] == [True, False,
                                                                                True]
    # one temperature is named as one, not as the span "35.00-35.00 °C"
    assert "evaluated at 35.00 °C, outside" in captured.err
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        assert main(["heal", "--card", str(card_path), *pore]) == 0
    table = capsys.readouterr().out
    assert "35.00 *" in table and "70.00 *" in table and "50.00 *" not in table
    assert "* extrapolated: outside the viscosity law's fitted range" in table


@pytest.mark.parametrize(("header", "words"), [
    # the pores' table has no required column: this read "has 0 columns: , each once"
    ("a0 [um],a0 [um],b0 [um]", "the column 'a0' appears more than once: a table of pores "
                                "takes the columns a0, b0"),
    ("a0 [um],b0 [um],depth [um]", "unknown column 'depth [um]'"),
])
def test_a_bad_column_names_the_column_and_the_rule(capsys, card_path, tmp_path, header, words):
    path = tmp_path / "pores.csv"
    path.write_text(f"{header}\n2.5,2.5,7\n", encoding="utf-8")
    assert main(["design", "--card", str(card_path), "--population", str(path),
                 "--H0", "25um"]) == 1
    err = capsys.readouterr().err
    assert words in err and "0 columns" not in err


def test_numpy_warnings_do_not_reach_the_user(capsys, monkeypatch):
    # "plgafit: warning: overflow encountered in exp" leaked from guarded numerics
    import warnings

    from plgafit.cli import commands

    def noisy(args):
        warnings.warn("overflow encountered in exp", RuntimeWarning, stacklevel=1)
        from plgafit.errors import ExtrapolationWarning

        warnings.warn("mu evaluated at 35.00 °C", ExtrapolationWarning, stacklevel=1)
        return 0

    monkeypatch.setattr(commands, "cmd_validate", noisy)
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        assert main(["validate-card", "c.json"]) == 0
    err = capsys.readouterr().err
    assert "overflow" not in err and "plgafit: warning: mu evaluated at 35.00 °C" in err
