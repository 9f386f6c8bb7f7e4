"""``plgafit heal`` refuses contradicting and absurd options by name (issue 18 §2; BAD_INPUTS.md
V12, V15). Each of these exited 0 with a healing time before: from 3e-306 s to 2e303 s."""

from __future__ import annotations

import pytest

from plgafit.cli import main

PORE = ["--a0", "2.5um", "--b0", "7um", "--H0", "25um"]
RATE = ["--gamma-over-eta", "1e-12"]
AT = ["--temperature", "50"]


def _refused(capsys, argv, *names):
    assert main(["heal", *argv]) == 2  # a usage error, before any work
    err = capsys.readouterr().err.strip()
    assert err.startswith("plgafit: error:") and "\n" not in err, err
    for name in names:
        assert name in err, err
    return err


@pytest.mark.parametrize(("extra", "names"), [
    (["--card", "c.json", "--gamma", "0.03"], ("--card", "--gamma")),
    (["--card", "c.json", "--gamma-over-eta", "1e-12"], ("--card", "--gamma-over-eta")),
    (["--a0", "1um", "--volume", "91.6um3"], ("--a0", "--volume")),
    # both pores complete: the volume and aspect won, a0 and b0 were dropped without a word
    (["--volume", "91.6um3", "--aspect", "0.357", "--H0", "25um", "--a0", "1um", "--b0", "2um"],
     ("--a0", "--volume")),
    (["--history", "h.csv", "--temperature", "50"], ("--history", "--temperature")),
])
def test_V15_conflicting_options_are_refused_by_name(capsys, extra, names):
    # the card and the history need not exist: the conflict is refused before they are read
    _refused(capsys, [*RATE, *extra] if "--card" not in extra else extra, *names)


@pytest.mark.parametrize(("argv", "name"), [
    ([*PORE, *AT, "--gamma", "1e10", "--eta0", "1e-25", "--Q", "2e5"], "--gamma"),
    ([*PORE, *AT, "--gamma", "1e-300", "--eta0", "1e-25", "--Q", "2e5"], "--gamma"),
    ([*PORE, *AT, "--gamma", "1e300", "--eta0", "1e-25", "--Q", "2e5"], "--gamma"),
    ([*PORE, *AT, "--gamma", "0.03", "--eta0", "1e-25", "--Q", "-1"], "--Q"),
    ([*PORE, *AT, *RATE, "--band", "1e-300"], "--band"),
    ([*PORE, *AT, *RATE, "--time-budget", "nan"], "--time-budget"),
    ([*PORE, *AT, "--gamma-over-eta", "inf"], "--gamma-over-eta"),
])
def test_V12_an_option_outside_its_plausible_range_is_refused(capsys, argv, name):
    err = _refused(capsys, argv, name)
    assert "plausible range" in err


def test_V15_export_prony_takes_heals_temperature_rule(capsys, example, tmp_path):
    # 323.15 typed as kelvin is 596 K in °C: heal refused it, export-prony wrote a series for it
    from plgafit.card import write_card

    card = write_card(example.card(), tmp_path / "card.json")
    argv = ["export-prony", str(card), "--format", "csv", "--temperature", "323.15"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "323.15 °C is outside the plausible range" in err and "--extrapolate" in err
    import warnings

    from plgafit.errors import ExtrapolationWarning

    with warnings.catch_warnings():
        warnings.simplefilter("always", ExtrapolationWarning)
        assert main([*argv, "--extrapolate"]) == 0  # asked for: written, and it warns
    assert "plgafit: warning:" in capsys.readouterr().err
    # inside both laws' fitted ranges (tau_s 25-45 °C, tau_m 40-65 °C): no warning
    assert main(["export-prony", str(card), "--format", "csv", "--temperature", "42"]) == 0


@pytest.mark.parametrize(("states", "words"), [
    (["1h@65C={a}", "2h@65C={a}"], "two annealed states"),
    (["1h@65C={a}", "1h@65C={b}"], "given twice"),
    (["0h@65C={a}"], "more than 0"),
])
def test_V15_card_refuses_one_folder_for_two_states_a_state_twice_and_a_0_h_anneal(
        capsys, tmp_path, states, words):
    from tests.conftest import EXAMPLE

    folders = {"a": EXAMPLE.parent / "plga-annealed" / "1h_65C",
               "b": EXAMPLE.parent / "plga-annealed" / "2h_65C"}
    argv = ["card", str(EXAMPLE), "-o", str(tmp_path / "c.json")]
    for s in states:
        argv += ["--annealed", s.format(**folders)]
    assert main(argv) == 2
    assert words in capsys.readouterr().err
    assert not (tmp_path / "c.json").exists()


@pytest.mark.parametrize(("rows", "extra", "words"), [
    ("45,9000\n2000,600\n", [], "data row 2: 2000 °C"),
    ("45,9000\n55,1e308\n", [], "data row 2"),
    ("45,9000\n55,-5\n", [], "data row 2"),
    ("45,9000\n55,2100\n", ["--Q", "1e308"], "--Q 1e+308 is outside the plausible range"),
])
def test_V12_fit_healing_refuses_times_temperatures_and_Q_no_experiment_gives(
        capsys, tmp_path, rows, extra, words):
    # 1e308 s, 2000 °C and --Q 1e308 were fitted (Q = ±6e7 J/mol) or ended in an internal error
    path = tmp_path / "t.csv"
    path.write_text("temperature [°C],time [s]\n" + rows, encoding="utf-8")
    argv = ["fit-healing", str(path), "--a0", "5um", "--b0", "14um", "--H0", "50um", "--level",
            "table", *extra]
    assert main(argv) in (1, 2)
    err = capsys.readouterr().err.strip()
    assert words in err and "\n" not in err, err


@pytest.mark.parametrize(("times", "words"), [
    (",".join(str(60.0 * (k + 1)) for k in range(20_000)), "asks 20,000 profiles; at most 100"),
    ("60,-1", "-1.0 is not a time in (0, 1e+12] s"),
    ("60,nan", "nan is not a time"),
])
def test_V12_profile_times_are_capped_and_each_a_time(capsys, times, words):
    # 20,000 profile times ran past 180 s; a negative or NaN time was passed to the solver
    _refused(capsys, [*PORE, *AT, *RATE, "--profile-times", times], "--profile-times", words)


@pytest.mark.parametrize("a0", ["100um", "50um"])   # a0/H0 = 4 and 2 with H0 = 25 um
def test_V12_a_level_asked_for_by_name_outside_its_domain_is_refused(capsys, a0):
    # both ran without a word: only --level auto checked the thin-film domain (a0/H0 >= 5)
    _refused(capsys, ["--a0", a0, "--b0", "7um", "--H0", "25um", *AT, *RATE, "--level",
                      "thinfilm"], "thinfilm level's domain is a0/H0 >= 5", "--level auto")


def test_a_level_asked_for_by_name_states_its_error_for_the_pore(capsys):
    # the Fig. 9 pore's small-slope error is 0.69 (the level choice of the report): named,
    # and said to exceed the tolerance
    assert main(["heal", *PORE, *AT, *RATE, "--level", "linear"]) == 0
    out = capsys.readouterr().out
    assert "requested; its estimated error here is 0.69, above the tolerance 0.01" in out
