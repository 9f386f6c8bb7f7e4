"""heal() with the nonlinear and table levels: reduced time, caching, profiles, the CLI.

The reference values are physical invariants: Stokes flow is linear in γ/η, so t = ξ/(γ/η)
for a fixed rate whatever its size; a ramp's ξ is the integral of γ/η; the table must agree
with a fresh nonlinear run within its stated error; volume is conserved in a profile.
"""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest
from scipy.integrate import quad, trapezoid

from plgafit.errors import FitError, HealingError, PlgafitError
from plgafit.healing import FlowLaw, PoreGeometry, TemperatureHistory, heal
from plgafit.healing.levels import film
from plgafit.healing.levels import master_curves as table

FIG9 = PoreGeometry(a0=2.5e-6, b0=7e-6, H0=25e-6)   # a0/b0 = 2.5/7, H0/b0 = 25/7


@pytest.fixture(scope="module")
def nonlinear():
    law = FlowLaw(gamma_over_eta=1e-12)
    return heal(FIG9, law, TemperatureHistory.isothermal(330.0), fractions=(0.5, 0.85),
                level="nonlinear", rtol=0.01)


def test_fixed_rate_over_ten_decades_is_exactly_reduced_time(nonlinear, monkeypatch):
    xi = np.array(nonlinear.xi)
    # one dimensionless solution serves every rate: the run is cached, not repeated, so the
    # free-boundary solver is never called again (a count, which no machine load changes)
    monkeypatch.setattr(film, "simulate", lambda *a, **k: pytest.fail("solved again"))
    for rate in (1e-19, 1e-14, 1e-9):
        res = heal(FIG9, FlowLaw(gamma_over_eta=rate), TemperatureHistory.isothermal(330.0),
                   fractions=(0.5, 0.85), level="nonlinear", rtol=0.01)
        # t = ξ/(γ/η) to round-off (PHYSICS.md §3)
        np.testing.assert_allclose(res.t_s, xi / rate, rtol=1e-12)
        assert np.all(np.isfinite(res.curve_t)) and np.all(np.isfinite(res.curve_depth))
    assert nonlinear.tau == pytest.approx(xi / FIG9.V0 ** (1 / 3), rel=1e-12)


def test_table_agrees_with_a_fresh_nonlinear_run(nonlinear):
    tau = table.healing_tau(FIG9, [0.5, 0.85])
    # the table's stated error plus the nonlinear run's own (rtol = 0.01 gives n = 12,
    # about 1e-3 in the benchmark)
    bound = table.load().error + 2e-3
    np.testing.assert_allclose(tau, nonlinear.tau, rtol=bound)


def test_a_ramp_is_the_integral_of_gamma_over_eta(nonlinear):
    law = FlowLaw.from_rate_prefactor(7.9e21, 193e3)        # the paper's wet film
    ramp = TemperatureHistory.ramp(310.15, 1.0 / 60.0, 338.15)  # 37 to 65 °C at 1 K/min
    res = heal(FIG9, law, ramp, fractions=(0.5, 0.85), level="nonlinear", rtol=0.01)
    t_end = ramp.times[-1]
    for t, xi in zip(res.t_s, nonlinear.xi, strict=True):
        def rate(s):
            return float(law.rate(ramp.temperature(s)))
        got = (quad(rate, 0.0, min(t, t_end), epsrel=1e-13, limit=200)[0]
               + max(t - t_end, 0.0) * rate(t_end))
        # the reduced time reached at t is the ξ of the fraction (quadrature to 1e-12)
        assert got == pytest.approx(xi, rel=1e-9)


@pytest.fixture(scope="module")
def profiled():
    """Fig. 9 with profiles asked for, at the default level: auto must leave the table."""
    return heal(FIG9, FlowLaw(gamma_over_eta=1e-12), TemperatureHistory.isothermal(330.0),
                fractions=(0.85,), rtol=0.01, profiles=[1e6, 4e6])


def test_profiles_at_requested_times(profiled):
    res = profiled
    assert sorted(res.profiles) == [1e6, 4e6]
    for t, (r, z) in res.profiles.items():
        depth = np.interp(t, res.curve_t, res.curve_depth)
        # the profile's axis depth, from its own surface at the wall, is the curve's depth;
        # the curve is interpolated linearly between accepted steps, whose depth changes by
        # up to ~1e-2 b0 here, so its chord error is a few 1e-3 at most
        assert (z[-1] - z[0]) / FIG9.b0 == pytest.approx(depth, abs=2e-3)
        # liquid volume under the profile: conserved (free slip). The drift of this run is
        # below 1e-3 V0, and V0 is 1/536 of the liquid in the wall, so 2e-4 of the liquid is
        # what the trapezoid rule on the nodes (second order, ~60 nodes) leaves
        V = trapezoid(z * 2 * math.pi * r, r)
        S0 = 10 * FIG9.a0
        V_init = math.pi * S0**2 * FIG9.H0 - FIG9.V0
        assert V == pytest.approx(V_init, rel=2e-4)
    assert json.dumps(res.summary())          # JSON-safe, with the profiles


def test_profiles_are_refused_by_the_table_and_move_auto_to_nonlinear(profiled):
    from plgafit.errors import UsageError

    law = FlowLaw(gamma_over_eta=1e-12)
    h = TemperatureHistory.isothermal(330.0)
    with pytest.raises(UsageError, match="no surface profiles"):
        heal(FIG9, law, h, level="table", profiles=[1e6])
    # without profiles auto takes the table for this pore at rtol = 0.01 (its error 0.72 %)
    assert heal(FIG9, law, h, fractions=(0.85,), rtol=0.01).level == "table"
    assert profiled.level == "nonlinear" and 1e6 in profiled.profiles


def test_cli_profiles_json_and_plot(tmp_path, capsys):
    # The CLI path of profiles, JSON and the figure, on the cheap linear level: the nonlinear
    # level's profiles are checked by test_profiles_at_requested_times above.
    from plgafit.cli import main

    png = tmp_path / "heal.png"
    assert main(["heal", "--gamma-over-eta", "1e-12", "--volume", "91.6um3", "--aspect",
                 str(2.5 / 7), "--H0", "25um", "--temperature", "50", "--level", "linear",
                 "--healed", "0.5,0.85", "--profile-times", "1e6", "--json",
                 "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    e = out[0]
    assert e["level"] == "linear" and [h["fraction"] for h in e["healing"]] == [0.5, 0.85]
    assert e["profiles"][0]["t_s"] == 1e6
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_progress_bar_draws_on_a_terminal(monkeypatch):
    from plgafit.cli import healing_verbs as cli

    buf = io.StringIO()
    monkeypatch.setattr(cli.sys, "stderr", buf)
    bar = cli._ProgressBar(width=10)
    bar(0.5)
    bar(1.0)
    bar.close()
    text = buf.getvalue()
    assert "[#####.....]  50.0 %" in text and "[##########] 100.0 %" in text


def test_a_nonlinear_run_stops_at_its_time_budget():
    # issue 8 §3: every healing run has a time budget and ends with a clear error beyond it: a
    # healing error, not a fit's, and still a PlgafitError for callers that catch those
    with pytest.raises(HealingError, match=r"time budget of 0\.001 s") as caught:
        heal(FIG9, FlowLaw(gamma_over_eta=1e-12), TemperatureHistory.isothermal(330.0),
             level="nonlinear", time_budget=1e-3)
    assert isinstance(caught.value, PlgafitError) and not isinstance(caught.value, FitError)
    assert caught.value.exit_code == 1


def test_cli_time_budget_gives_one_line_and_exit_1(capsys):
    from plgafit.cli import main

    # 0.6 healed: a fraction no other test asks for, so the run is not in heal()'s cache
    assert main(["heal", "--gamma-over-eta", "1e-12", "--volume", "91.6um3", "--aspect",
                 str(2.5 / 7), "--H0", "25um", "--temperature", "50", "--level", "nonlinear",
                 "--healed", "0.6", "--time-budget", "0.001"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("plgafit: error: the nonlinear run exceeded "
                                               "its time budget of 0.001 s"), err


def test_readable_durations():
    from plgafit.units import readable_duration

    # the unit that reads best: s below 2 min, min below 2 h, h below 2 d, d below 2 yr
    assert readable_duration(45.0) == "45 s"
    assert readable_duration(600.0) == "10 min"
    assert readable_duration(5.4e4) == "15 h"
    assert readable_duration(1.9e5) == "2.2 d"
    assert readable_duration(1e8) == "3.17 yr"
