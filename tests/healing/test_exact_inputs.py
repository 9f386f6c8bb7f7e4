"""Bands from a card with inputs stated without a stderr (issue 18 §5, BAD_INPUTS.md V16).

One DMA temperature ramp gives E_s with no stderr (V10: an uncertainty is never invented).
E_s enters the healing time only through the SLS arm of μ (Eq. 13), a few percent of it, so a
band can still be stated with E_s taken as exact, and says so. References: the limit of a
vanishing stderr, the closed form of the SLS arm's share of μ, and first-order propagation,
in which an assumed relative stderr r of E_s adds (share · r)² to var(ln t).
"""

from __future__ import annotations

import copy
import math
import shutil

import numpy as np
import pytest

from plgafit.cli import main
from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import HealingError, UsageError
from plgafit.healing.uncertainty.bands import MAX_EXACT_SHARE, assume_stderrs, healing_time_bands
from plgafit.healing.uncertainty.inputs import MaterialUncertainty

T_LAB = ZERO_CELSIUS + np.array([40.0, 50.0, 60.0])


def _without_stderr(card: dict) -> dict:
    c = copy.deepcopy(card)
    c["viscoelastic"]["E_s"]["stderr"] = None
    c["viscoelastic"]["E_s"].pop("dof", None)
    return c


def _sls_share(card: dict, T: float) -> float:
    """E_s τ_1/(E_s τ_1 + E_r τ_m) from the card's values, τ_1 = (1/τ_s + 1/τ_m)⁻¹ (Eq. 13)."""
    v = card["viscoelastic"]

    def tau(g):
        R = 8.314462618
        return g["at_T_ref"]["value"] * math.exp(g["Q"]["value"] / R
                                                 * (1.0 / T - 1.0 / g["T_ref"]["value"]))

    tau_m, tau_s = tau(v["tau_m"]), tau(v["tau_s"])
    tau_1 = 1.0 / (1.0 / tau_s + 1.0 / tau_m)
    a, b = v["E_s"]["value"] * tau_1, v["E_r"]["value"] * tau_m
    return a / (a + b)


def test_V16_an_input_without_stderr_is_the_limit_of_a_vanishing_one(example):
    card = example.card()
    exact = healing_time_bands(_without_stderr(card), [1.0], T_LAB, method="linear")
    tiny = copy.deepcopy(card)
    tiny["viscoelastic"]["E_s"]["stderr"] *= 1e-9
    limit = healing_time_bands(tiny, [1.0], T_LAB, method="linear")
    # the band of the limit differs by (1e-9 share)² in var: far below 1e-12 relative
    for b in ("68", "95"):
        np.testing.assert_allclose(exact["high_s"][b], limit["high_s"][b], rtol=1e-12)
    assert [e["pointer"] for e in exact["exact"]] == ["/viscoelastic/E_s"]
    mc = healing_time_bands(_without_stderr(card), [1.0], T_LAB, n=4000)
    tiny["viscoelastic"]["E_s"].pop("dof")  # a normal draw: the same random stream
    mc_tiny = healing_time_bands(tiny, [1.0], T_LAB, n=4000)
    # the same draws with E_s moved by 1e-9 of its stderr: quantiles equal to ~1e-10
    np.testing.assert_allclose(mc["high_s"]["95"], mc_tiny["high_s"]["95"], rtol=1e-8)


def test_V16_the_stated_share_is_the_sls_arm_of_eq13(example):
    card = _without_stderr(example.card())
    mu = MaterialUncertainty.from_card(card)
    for T in T_LAB:
        share = mu.exact_shares([T])["/viscoelastic/E_s"]
        # the closed form against the analytic Jacobian of ln μ: both exact in double precision
        assert share == pytest.approx(_sls_share(card, T), rel=1e-9)
        assert 0.0 < share < MAX_EXACT_SHARE
    band = healing_time_bands(card, [1.0], T_LAB)
    assert band["exact"][0]["share"] == pytest.approx(max(_sls_share(card, T) for T in T_LAB),
                                                      rel=1e-9)
    assert "taken as exact: /viscoelastic/E_s" in band["notes"][0]


def test_V16_an_assumed_stderr_adds_share_times_rel_in_quadrature(example):
    card = _without_stderr(example.card())
    rel = 0.3
    base = MaterialUncertainty.from_card(card)
    more = MaterialUncertainty.from_card(assume_stderrs(card, {"/viscoelastic/E_s": rel}))
    assert more.exact == () and base.exact == ("/viscoelastic/E_s",)
    for T in T_LAB:
        # first order: a relative error r of E_s moves ln t by ∂ln μ/∂ln E_s · r = share · r
        # (Eq. 13), independent of the other blocks, so the variances add
        expected = base.linear([T])[1][0] ** 2 + (_sls_share(card, T) * rel) ** 2
        assert more.linear([T])[1][0] ** 2 == pytest.approx(expected, rel=1e-9)
    band = healing_time_bands(card, [1.0], T_LAB, assume={"/viscoelastic/E_s": rel})
    assert band["exact"] == [] and not any("taken as exact" in n for n in band["notes"])


def test_V16_an_exact_input_that_decides_the_time_is_refused_with_the_way_out(example, capsys,
                                                                                tmp_path):
    card = example.card()
    card["viscoelastic"]["E_r"]["stderr"] = None
    # E_r τ_m is ~98 % of μ: leaving its uncertainty out would promise far too much
    with pytest.raises(HealingError, match=r"E_r has no stderr and makes up 9[0-9.]* %") as exc:
        healing_time_bands(card, [1.0], T_LAB)
    assert "--assume-stderr /viscoelastic/E_r=REL" in str(exc.value)
    ok = healing_time_bands(card, [1.0], T_LAB, assume={"/viscoelastic/E_r": 0.05})
    assert ok["exact"] == []
    from plgafit.card import write_card

    path = tmp_path / "card.json"
    write_card(card, path)
    pore = ["--a0", "2.5um", "--b0", "7um", "--H0", "25um", "--temperature", "50"]
    # a data problem, exit 1 (it was a usage error, exit 2)
    assert main(["heal", "--card", str(path), *pore, "--band", "95"]) == 1
    assert "--assume-stderr /viscoelastic/E_r=REL" in capsys.readouterr().err
    assert main(["heal", "--card", str(path), *pore, "--band", "95",
                 "--assume-stderr", "/viscoelastic/E_r=0.05"]) == 0


def test_V16_assume_stderr_refuses_what_it_cannot_mean(example):
    card = _without_stderr(example.card())
    for assumed, match in [({"/viscoelastic/E_x": 0.1}, "no such quantity"),
                           ({"/viscoelastic/E_r": 0.1}, "a stderr of its own"),
                           ({"/viscoelastic/E_s": 0.0}, r"in \(0, 10\]"),
                           ({"/viscoelastic/tau_s": 0.1}, "not a quantity with a value")]:
        with pytest.raises(UsageError, match=match):
            assume_stderrs(card, assumed)
    group = copy.deepcopy(card)
    group["viscoelastic"]["tau_s"]["ln_at_T_ref_stderr"] = None
    group["viscoelastic"]["tau_s"]["at_T_ref"]["stderr"] = None
    c = assume_stderrs(group, {"/viscoelastic/tau_s/at_T_ref": 0.02})
    assert c["viscoelastic"]["tau_s"]["ln_at_T_ref_stderr"] == 0.02  # δ ln τ = δτ/τ


@pytest.fixture(scope="module")
def one_ramp(tmp_path_factory):
    """A lab folder with one DMA temperature ramp: the shipped example less two ramps."""
    import warnings

    from plgafit.errors import PlgafitWarning
    from tests.conftest import EXAMPLE

    folder = tmp_path_factory.mktemp("one-ramp") / "lab"
    shutil.copytree(EXAMPLE, folder)
    for k in (2, 3):
        (folder / f"dma_temperature_ramp_sample{k}.txt").unlink()
    (folder / "truth.json").unlink()
    card = folder.parent / "card.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)  # the frequency sweeps' peakless T
        assert main(["card", str(folder), "-o", str(card)]) == 0
    return card


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::plgafit.errors.ExtrapolationWarning")
def test_V16_one_dma_ramp_gives_a_band_a_report_and_a_design(one_ramp, capsys):
    import json

    card = json.loads(one_ramp.read_text(encoding="utf-8"))
    assert card["viscoelastic"]["E_s"]["stderr"] is None      # one ramp: no spread to state
    capsys.readouterr()
    pore = ["--a0", "2.5um", "--b0", "7um", "--H0", "25um", "--temperature", "50"]
    assert main(["heal", "--card", str(one_ramp), *pore, "--band", "95"]) == 0
    out = capsys.readouterr().out
    assert "taken as exact: /viscoelastic/E_s" in out
    html = one_ramp.parent / "report.html"
    assert main(["report", str(one_ramp), "-o", str(html)]) == 0
    assert "taken as exact: /viscoelastic/E_s" in html.read_text(encoding="utf-8")
    capsys.readouterr()
    assert main(["design", "--card", str(one_ramp), "--lognormal", "2.5um,1.3", "--aspect",
                 "0.36", "--H0", "25um", "--temperature", "50:60:5", "--draws", "400"]) == 0
    assert "taken as exact: /viscoelastic/E_s" in capsys.readouterr().err
