"""Reduced time ξ = ∫ γ/μ dt: exact for holds and steps, quadrature-checked for ramps.

References: closed forms for holds and steps, scipy.integrate.quad for ramps, Eq. 7 for the
spherical void, and the paper's wet-film numbers (§3.3).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from plgafit.constants import R
from plgafit.errors import ExtrapolationWarning, HealingError, UsageError
from plgafit.healing import (
    ArrheniusViscosity,
    FlowLaw,
    PoreGeometry,
    ShearViscosity,
    TemperatureHistory,
    heal,
)

# Dry PLGA (Table 1) without its SLS arm: the shear viscosity μ_m = E_m τ_m/3 =
# 1.5e6 Pa × 6.4e-32 s e^{Q/RT}/3 (PHYSICS.md §5), Q = 206 kJ/mol; γ = 31 mN/m.
DRY = FlowLaw.from_prefactor(gamma=31e-3, eta0=1.5e6 * 6.4e-32 / 3, Q=206e3)


def rate(T):
    return 31e-3 / (1.5e6 * 6.4e-32 / 3 * math.exp(206e3 / (R * T)))


def test_flow_law_in_log_space_matches_the_direct_formula():
    for T in (310.0, 323.15, 338.15):
        # The direct product is fine in double precision here; the law never forms it.
        assert DRY.rate(T) == pytest.approx(rate(T), rel=1e-12)


def test_wet_film_rate_of_the_paper():
    law = FlowLaw.from_rate_prefactor(7.9e21, 193e3)
    T = 53.0 + 273.15
    assert law.rate(T) == pytest.approx(7.9e21 * math.exp(-193e3 / (R * T)), rel=1e-12)


def test_isothermal_and_steps_are_exact():
    h = TemperatureHistory.isothermal(323.15)
    assert h.xi(DRY, 1000.0)[0] == pytest.approx(rate(323.15) * 1000.0, rel=1e-14)
    steps = TemperatureHistory.steps([(600.0, 318.15), (300.0, 328.15), (1.0, 338.15)])
    expected = 600 * rate(318.15) + 300 * rate(328.15) + 100 * rate(338.15)
    assert steps.xi(DRY, 1000.0)[0] == pytest.approx(expected, rel=1e-13)


def test_ramp_matches_adaptive_quadrature():
    h = TemperatureHistory.ramp(313.15, 3.0 / 60.0, 338.15)  # 40 → 65 °C at 3 °C/min
    t_end = 500.0
    ref, _ = quad(lambda t: rate(313.15 + 0.05 * t), 0.0, t_end, epsabs=0, epsrel=1e-13,
                    limit=200)
    # 16-point Gauss-Legendre on pieces of <= 1 K integrates to rounding (1e-12 here).
    assert h.xi(DRY, t_end)[0] == pytest.approx(ref, rel=1e-12)


def test_time_at_inverts_xi():
    h = TemperatureHistory.steps([(600.0, 318.15), (1.0, 333.15)])
    t = np.array([10.0, 599.0, 601.0, 5000.0])
    # closed form in the holds: the round trip is exact to ~1e-12 s.
    np.testing.assert_allclose(h.time_at(DRY, h.xi(DRY, t)), t, rtol=1e-12)


def test_many_targets_inside_a_ramp_are_the_roots_of_adaptive_quadrature():
    """A population's pores share one pass through a ramp; each time against an independent
    root: brentq on scipy's adaptive quadrature of γ/μ."""
    from scipy.optimize import brentq

    h = TemperatureHistory.ramp(313.15, 3.0 / 60.0, 338.15)  # 40 → 65 °C in 500 s
    xi_end = h.xi(DRY, 500.0)[0]
    targets = np.geomspace(1e-4, 0.999, 2000) * xi_end
    got = h.time_at(DRY, targets)
    for x, t in zip(targets[::200], got[::200], strict=True):
        ref = brentq(lambda s, x=x: quad(lambda u: rate(313.15 + 0.05 * u), 0.0, s,
                                         epsabs=0, epsrel=1e-13, limit=200)[0] - x,
                     0.0, 500.0, xtol=1e-12, rtol=1e-14)
        # Newton on 16-point Gauss-Legendre pieces of 1 K against adaptive quadrature:
        # both to rounding, 1e-11 relative
        assert t == pytest.approx(ref, rel=1e-11)
    assert np.all(np.diff(got) > 0)


def test_extrapolation_of_a_fitted_law_warns():
    law = FlowLaw(gamma=31e-3, viscosity=ArrheniusViscosity(
        ln_ref=math.log(1e8), Q=206e3, T_ref=325.0, T_range=(313.15, 338.15)))
    with pytest.warns(ExtrapolationWarning):
        TemperatureHistory.isothermal(303.15).xi(law, 1.0)
    with pytest.warns(ExtrapolationWarning):  # heal() goes through the inverse
        TemperatureHistory.isothermal(303.15).time_at(law, 1e-6)


def test_a_set_point_at_the_edge_of_the_fitted_range_does_not_warn():
    import warnings

    law = FlowLaw(gamma=31e-3, viscosity=ArrheniusViscosity(
        ln_ref=math.log(1e8), Q=206e3, T_range=(313.05, 338.11), T_ref=325.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error", ExtrapolationWarning)
        # 65 °C against a hold measured at 64.96 °C: within the 0.5 K nominal rounding
        TemperatureHistory.isothermal(338.15).xi(law, 1.0)
    with pytest.warns(ExtrapolationWarning, match="65.90"):
        TemperatureHistory.isothermal(339.05).xi(law, 1.0)


def test_bad_histories_and_laws_are_usage_errors():
    with pytest.raises(UsageError):
        TemperatureHistory((0.0, 10.0, 5.0), (300.0, 310.0, 320.0))
    with pytest.raises(UsageError):
        TemperatureHistory.isothermal(-5.0)
    with pytest.raises(UsageError):
        FlowLaw(gamma=-1.0, viscosity=ArrheniusViscosity(ln_ref=0.0, Q=0.0, T_ref=300.0))


def test_sphere_level_is_eq_7():
    g = PoreGeometry(a0=2.5e-6, b0=2.5e-6, H0=16e-6)
    h = TemperatureHistory.isothermal(323.15)
    res = heal(g, DRY, h, fractions=(0.5, 0.85), level="sphere")
    # Eq. 7: a = a0 − γt/(2η): a fraction f closes at t = 2 η a0 f / γ.
    for f, t in zip(res.fractions, res.t_s, strict=True):
        assert t == pytest.approx(2 * a0_over_rate(2.5e-6) * f, rel=1e-12)
    assert res.curve_depth[-1] == pytest.approx(0.15, abs=1e-12)


def a0_over_rate(a0):
    return a0 / rate(323.15)


def test_auto_level_picks_the_cheapest_adequate_level_and_says_why():
    from plgafit.healing import choose_level

    shallow = PoreGeometry(a0=10e-6, b0=0.1e-6, H0=50e-6)     # b0/a0 = 0.01
    level, why = choose_level(shallow, "auto", 0.01)
    assert level == "linear" and "small-slope error" in why
    deep = PoreGeometry(a0=2.5e-6, b0=7e-6, H0=25e-6)         # the paper's Fig. 9 pore
    level, why = choose_level(deep, "auto", 0.02)
    assert level == "table" and "table covers" in why
    level, why = choose_level(deep, "auto", 0.005)            # tighter than the table
    assert level == "nonlinear" and "table error" in why
    narrow = PoreGeometry(a0=1e-6, b0=10e-6, H0=20e-6)        # a0/b0 = 0.1: off the table
    assert choose_level(narrow, "auto", 0.01)[0] == "nonlinear"
    with pytest.raises(UsageError, match="free-slip"):
        choose_level(PoreGeometry(2.5e-6, 7e-6, 25e-6, base="no-slip"), "nonlinear")


def test_volume_and_aspect_give_the_papers_fig_9_pore():
    g = PoreGeometry.from_volume(91.6e-18, 2.5 / 7.0, 16e-6)
    # PHYSICS.md §3: V0 = 91.6 µm³ and a0/b0 = 2.5/7 give b0 = 7.0 µm, a0 = 2.5 µm.
    assert g.b0 == pytest.approx(7.0e-6, rel=2e-3) and g.a0 == pytest.approx(2.5e-6, rel=2e-3)


def test_heal_cli_sphere_level_and_geometry_suffixes(capsys):
    import json as _json

    from plgafit.cli import main

    assert main(["heal", "--gamma", "31e-3", "--eta0", str(1.5e6 * 6.4e-32 / 3), "--Q", "206e3",
                 "--a0", "2.5um", "--b0", "2500nm", "--H0", "16e-6m", "--level", "sphere",
                 "--temperature", "50,60", "--healed", "0.5,0.85", "--json"]) == 0
    out = _json.loads(capsys.readouterr().out)
    assert [e["temperature_C"] for e in out] == [50.0, 60.0]
    for e in out:
        T = e["temperature_C"] + 273.15
        for h in e["healing"]:
            # Eq. 7: t_f = 2 η a0 f / γ.
            assert h["t_s"] == pytest.approx(2 * 2.5e-6 * h["fraction"] / rate(T), rel=1e-12)


@pytest.mark.parametrize("argv", [
    ["heal", "--a0", "2.5um", "--b0", "1um", "--H0", "16um", "--temperature", "50"],
    ["heal", "--gamma-over-eta", "1e-9", "--a0", "bad", "--b0", "1um", "--H0", "16um",
     "--temperature", "50"],
    ["heal", "--gamma-over-eta", "1e-9", "--a0", "1um", "--b0", "10um", "--H0", "16um",
     "--temperature", "50", "--level", "table"],
])
def test_heal_cli_errors_are_one_line(argv, capsys):
    from plgafit.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("plgafit: error:")


_LAW = ["heal", "--gamma", "31e-3", "--eta0", "3.2e-26", "--Q", "206e3"]


@pytest.mark.parametrize(("options", "message"), [
    # issue 8 §3: a bare 25 was read as 25 m and the run grew until the process was killed
    (["--volume", "91.6um3", "--aspect", "0.357", "--H0", "25", "--temperature", "50"],
     "--H0 25: the length has no unit"),
    (["--volume", "91.6um3", "--aspect", "0.357", "--H0", "25m", "--temperature", "50"],
     "outside the plausible range 1e-09-0.01 m"),
    (["--volume", "91.6", "--aspect", "0.357", "--H0", "25um", "--temperature", "50"],
     "--volume 91.6: the volume has no unit"),
    (["--volume", "91.6um", "--aspect", "0.357", "--H0", "25um", "--temperature", "50"],
     "a volume was expected"),
    (["--volume", "91.6um3", "--aspect", "1e-300", "--H0", "25um", "--temperature", "50"],
     "aspect a0/b0 = 1e-300 is outside the plausible range 0.001-1000"),   # the library's words
    (["--volume", "91.6um3", "--aspect", "0.357", "--H0", "25um", "--temperature", "323"],
     "323 °C is outside the plausible range -50-200 °C"),
    (["--volume", "91.6um3", "--aspect", "0.357", "--H0", "25um",
      "--temperature", "0:1e9:1e-3"], "1e+12 temperatures; at most 10000"),
])
def test_heal_cli_refuses_implausible_values_before_any_work(options, message, capsys):
    from plgafit.cli import main

    assert main([*_LAW, *options]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


@pytest.mark.parametrize("volume", ["91.6um3", "91.6um^3", "91.6µm³", "9.16e-17m3"])
def test_heal_cli_takes_a_volume_in_any_spelling(volume, capsys):
    from plgafit.cli import main

    assert main([*_LAW, "--volume", volume, "--aspect", "1", "--H0", "25um",
                 "--temperature", "50", "--level", "sphere", "--json"]) == 0
    out = _json_out(capsys)
    # Eq. 7 closes a fraction f at t = 2 μ a0 f/γ, with a0 = b0 from V0 = (2/3) π a0³
    a0 = (3 * 91.6e-18 / (2 * math.pi)) ** (1 / 3)
    mu = 3.2e-26 * math.exp(206e3 / (R * 323.15))
    assert out[0]["healing"][0]["t_s"] == pytest.approx(2 * mu * a0 * 0.85 / 31e-3, rel=1e-12)


def _json_out(capsys):
    import json as _json

    return _json.loads(capsys.readouterr().out)


def test_extrapolate_flag_computes_outside_the_plausible_range(capsys):
    from plgafit.cli import main

    assert main([*_LAW, "--a0", "2um", "--b0", "2um", "--H0", "25um", "--temperature", "230",
                 "--level", "sphere", "--extrapolate", "--json"]) == 0
    assert _json_out(capsys)[0]["temperature_C"] == 230.0


def test_linear_level_through_heal_uses_reduced_time():
    # A shallow pore on a deep film: PHYSICS.md §3's exact infinite-depth result,
    # D = 0.15 at γt/(ηa0) = 2.57242, reached at t = 2.57242 a0 / (γ/η).
    g = PoreGeometry(a0=10e-6, b0=0.2e-6, H0=10e-3)  # H0/a0 = 1000: effectively infinite
    law = FlowLaw(gamma_over_eta=1e-9)
    res = heal(g, law, TemperatureHistory.isothermal(323.15), fractions=(0.5, 0.85))
    assert res.level == "linear"
    # The finite H0/a0 = 1000 shifts the times by less than 1e-4 relative (a film 1000 pore
    # widths deep); the 5-digit constants of PHYSICS.md set the rest.
    assert res.t_s[0] == pytest.approx(0.85796 * 10e-6 / 1e-9, rel=1e-4)
    assert res.t_s[1] == pytest.approx(2.57242 * 10e-6 / 1e-9, rel=1e-4)
    assert res.tau[1] == pytest.approx(res.xi[1] / g.V0 ** (1 / 3), rel=1e-14)


@pytest.mark.parametrize("rate_m_s", [1e-15, 1e-10, 1e-5])
@pytest.mark.parametrize("H_over_a0", [0.06, 1.0, 10.0, 1000.0])
def test_linear_level_stress_cases_are_finite_and_ordered(rate_m_s, H_over_a0):
    # Issue 4's stress ranges for the levels available: γ/η over 10 decades, films from 0.06
    # to 1000 pore widths, healing to 99.9 %. Nothing may be NaN, and times must increase with
    # the fraction and scale exactly as 1/(γ/η) (time enters only through ξ).
    a0 = 10e-6
    g = PoreGeometry(a0=a0, b0=min(0.02 * a0, 0.5 * H_over_a0 * a0), H0=H_over_a0 * a0)
    res = heal(g, FlowLaw(gamma_over_eta=rate_m_s), TemperatureHistory.isothermal(323.15),
               fractions=(0.5, 0.85, 0.999), level="linear")
    t = np.array(res.t_s)
    assert np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)
    assert np.all(np.isfinite(res.curve_depth))
    ref = heal(g, FlowLaw(gamma_over_eta=1.0), TemperatureHistory.isothermal(323.15),
               fractions=(0.5, 0.85, 0.999), level="linear")
    np.testing.assert_allclose(t * rate_m_s, np.array(ref.t_s), rtol=1e-12)


def test_heal_from_the_material_card(example):
    card = example.card()
    law = FlowLaw.from_card(card)
    v = card["viscoelastic"]

    def at(name, T):
        g = v[name]
        return g["at_T_ref"]["value"] * math.exp(g["Q"]["value"] / R
                                                 * (1 / T - 1 / g["T_ref"]["value"]))

    def mu(T):
        # PHYSICS.md §1, §5: μ = ∫ G dt = (E_s τ_1 + E_r τ_m)/3, τ_1 = (1/τ_s + 1/τ_m)^-1,
        # evaluated here by hand from the card's groups
        tau_s, tau_m = at("tau_s", T), at("tau_m", T)
        return (v["E_s"]["value"] / (1 / tau_s + 1 / tau_m) + v["E_r"]["value"] * tau_m) / 3

    T = 50.0 + 273.15
    assert law.rate(T) == pytest.approx(card["surface"]["gamma"]["value"] / mu(T), rel=1e-12)
    # the card states μ at τ_m's T_ref, by the same formula
    T_ref = v["mu"]["T_ref"]["value"]
    assert v["mu"]["at_T_ref"]["value"] == pytest.approx(mu(T_ref), rel=1e-12)
    # η_m is the uniaxial viscosity 3 μ_m: μ = (η_m/3)(1 + SLS share), the share 1.4 % at
    # 50 °C for Table 1 (PHYSICS.md §5); this card's fitted moduli give 1.2-1.6 %
    ratio = mu(T) / (at("eta_m", T) / 3)
    assert 1.010 < ratio < 1.018


def test_finite_viscous_sphere_law():
    from scipy.integrate import solve_ivp

    from plgafit.healing.levels.sphere import finite_void_rate, finite_void_xi

    # R0 → ∞ is Eq. 7: da/dξ = −1/2, closing at ξ = 2 a0. At R0 = 1e4 a0 the rate differs by
    # a/R ≤ 1e-4, so the closing time agrees with Eq. 7 to 1e-4.
    assert finite_void_xi([0.0], 1e4)[0] == pytest.approx(2.0, rel=1e-4)
    # At R0 = 10 a0 the initial rate is (1 + 0.1)/(1 − 0.001) = 1.1011 times Eq. 7's:
    # HEALING_NUMERICS.md's "about 10 %".
    assert finite_void_rate(1.0, 10.0) / -0.5 == pytest.approx(1.1 / 0.999, rel=1e-12)
    # Independent check of the quadrature: integrate the ODE with an adaptive RK solver.
    sol = solve_ivp(lambda xi, a: finite_void_rate(a, 10.0), (0.0, 1.8), [1.0], rtol=1e-12,
                    atol=1e-14, dense_output=True)
    a_at = float(sol.sol(1.5)[0])
    assert finite_void_xi([a_at], 10.0)[0] == pytest.approx(1.5, rel=1e-9)


def test_heal_cli_reads_a_history_csv_in_its_own_units(tmp_path, capsys):
    from plgafit.cli import main

    # 40 °C for 1 min, a step to 60 °C (two breakpoints at one time), held: in min and °C,
    # with a comment, a blank line and a UTF-8 BOM, as a spreadsheet writes it
    path = tmp_path / "process.csv"
    path.write_text("\ufefftime [min],temperature [°C]\n# the film's incubation\n0,40\n1,40\n\n"
                    "1,60\n", encoding="utf-8")
    before = path.read_bytes()
    assert main(["heal", "--gamma", "31e-3", "--eta0", str(1.5e6 * 6.4e-32 / 3), "--Q", "206e3",
                 "--a0", "2.5um", "--b0", "2.5um", "--H0", "16um", "--level", "sphere",
                 "--history", str(path), "--healed", "0.85", "--json"]) == 0
    out = _json_out(capsys)
    # Eq. 7 closes f when ξ = ∫ γ/μ dt reaches 2 a0 f: 60 s at 40 °C, the rest at 60 °C
    # (the 40 °C minute gives 6e-9 of the 4.25e-6 m needed, so the answer lies past the step)
    need = 2 * 2.5e-6 * 0.85
    t85 = 60.0 + (need - 60.0 * rate(313.15)) / rate(333.15)
    assert out[0]["healing"][0]["t_s"] == pytest.approx(t85, rel=1e-12)  # closed forms
    assert path.read_bytes() == before


@pytest.mark.parametrize(("text", "message"), [
    ("time [s],temperature [°C]\n", "no data rows"),
    ("time [s];temperature [°C]\n0;40\n", ":1: unknown column 'time [s];temperature [°C]': a "
                                              "history has two columns"),
    ("time [s],temperature [fahrenheit]\n0,40\n", ":1: unit 'fahrenheit'"),
    ("time,temperature [°C]\n0,40\n", ":1: missing unit"),
    ("time [s],temperature [°C]\n0,40\n60,4O\n", ":3: not two finite numbers"),
    ("time [s],temperature [°C]\n0,40\n60,nan\n", ":3: not two finite numbers"),
    ("time [s],temperature [°C]\n0,40\n60,40,1\n", ":3: not two finite numbers"),
    ("time [s],temperature [°C]\n0,40\n-60,40\n", "must start at 0 s and never decrease"),
    ("time [s],temperature [K]\n0,40\n60,0\n", "in (0, 2000] K; found 0 K"),
])
def test_a_bad_history_csv_is_one_line_naming_the_file_and_line(tmp_path, capsys, text,
                                                                 message):
    from plgafit.cli import main

    path = tmp_path / "process.csv"
    path.write_text(text, encoding="utf-8")
    assert main([*_LAW, "--a0", "2.5um", "--b0", "2.5um", "--H0", "16um", "--level",
                 "sphere", "--history", str(path)]) == 1  # a data error (errors.LoaderError)
    err = capsys.readouterr().err.strip().splitlines()
    # the line, where the fault is on one, follows the file name as file:line
    located = f"process.csv{message}" if message.startswith(":") else message
    assert len(err) == 1 and "process.csv" in err[0] and located in err[0], err


def test_a_logged_history_of_small_steps_integrates_as_quadrature():
    # 2,000 breakpoints of a logger, T wandering by < 1 K per step (the vectorised path): ξ at
    # the end against scipy's adaptive quadrature of γ/μ(T(t)) segment by segment
    rng = np.random.default_rng(4)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(1.0, 30.0, 1999))])
    T = 323.15 + np.cumsum(rng.uniform(-0.4, 0.4, 2000))
    history = TemperatureHistory(tuple(t), tuple(T))
    ref = sum(quad(lambda s, k=k: rate(np.interp(s, t, T)), t[k], t[k + 1],
                   epsabs=0, epsrel=1e-13)[0] for k in range(1999))
    # 16-point Gauss-Legendre over < 1 K is exact to rounding (the docstring's argument):
    # 1e-12 leaves room for summing 2,000 terms
    assert history.xi(DRY, [t[-1]])[0] == pytest.approx(ref, rel=1e-12)


@pytest.mark.parametrize(("times", "temperatures", "message"), [
    ((0.0,), (1e300,), r"in \(0, 2000\] K; found 1e\+300 K"),
    ([[0.0, 1.0]], [[300.0, 300.0]], "not arrays of shape"),
    (("a",), ("b",), "must be numbers"),
    ((0.0, 1.0), (300.0,), "as many times as temperatures"),
])
def test_a_history_that_is_not_one_is_a_usage_error(times, temperatures, message):
    with pytest.raises(UsageError, match=message):
        TemperatureHistory(times, temperatures)


_POUR = PoreGeometry(2.5e-6, 2.5e-6, 16e-6)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"curve_points": -1}, "curve_points is a number of points in 2-100000"),
    ({"curve_points": 2.5}, "curve_points"),
    ({"profiles": (-5.0,)}, "profile times must be finite and after 0 s"),
    ({"profiles": ("soon",)}, "profile times are times in s"),
    ({"profiles": (1e12,), "level": "linear"}, "lies after the pore reaches 0.85 healing"),
])
def test_heal_refuses_requests_it_cannot_answer(kwargs, message):
    with pytest.raises(UsageError, match=message):
        heal(_POUR, DRY, TemperatureHistory.isothermal(323.15), **kwargs)


def test_a_viscosity_law_that_overflows_is_a_healing_error_not_0_s():
    # τ_m of 1e250 s at 900 K with Q = 1.9 MJ/mol gives ln μ ≈ 1070 at 37 °C: e^1070 is inf,
    # and the healing time was printed as inf (or 0 s for the mirror case) with exit 0
    over = FlowLaw(gamma=31e-3, viscosity=ArrheniusViscosity(
        ln_ref=math.log(1e250), Q=1.9e6, T_ref=900.0))
    with pytest.raises(HealingError, match=r"at 37 °C is e\^1\d{3} Pa s.*the viscosity law given"):
        heal(_POUR, over, TemperatureHistory.isothermal(310.15), level="sphere")
    # from a card, the message names the groups by their JSON pointers
    card_law = FlowLaw(gamma=31e-3, viscosity=ShearViscosity(
        E_s=1.6e9, E_r=1.5e6, tau_m=(1.9e6, math.log(1e250), 900.0)))
    with pytest.raises(HealingError, match="/viscoelastic/tau_m"):
        heal(_POUR, card_law, TemperatureHistory.isothermal(310.15), level="sphere")
