"""Annealed material states in the card (issue 11 §1.2): data/plga-annealed recovers Table 2.

The truth is the paper's Table 2 (PHYSICS.md §4), from which the synthetic films were made
(data/plga-annealed/README.md); γ at 0.5 and 1 h, which the paper does not give, is the
README's.
"""

from __future__ import annotations

import math
import warnings

import pytest

from plgafit.constants import ZERO_CELSIUS
from plgafit.errors import PlgafitWarning, UsageError
from plgafit.pipeline import Anneal, characterize
from plgafit.synth.annealed import TABLE_2, TG_DRY, state_truth
from tests.conftest import EXAMPLE, ROOT

ANNEALED = ROOT / "data" / "plga-annealed"
T65 = ZERO_CELSIUS + 65.0


@pytest.fixture(scope="module")
def card():
    states = [Anneal(h, T65, (ANNEALED / f"{h:g}h_65C",)) for h in (2.0, 0.5, 1.0)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        return characterize([EXAMPLE], annealed=states)[0]


def _z(q, truth, log=False):
    if log:
        return (math.log(q["value"]) - math.log(truth)) / (q["stderr"] / q["value"])
    return (q["value"] - truth) / q["stderr"]


def test_every_state_recovers_table_2_within_its_stated_uncertainty(card):
    states = card["annealed"]
    assert [s["hours"] for s in states] == [0.5, 1.0, 2.0]  # sorted, whatever the order given
    dry_peak = card["thermal"]["Tg"]["loss_modulus_peak"]["value"]
    for s in states:
        h = s["hours"]
        Tg, eta_m0, Q = TABLE_2[h]
        eta = s["viscoelastic"]["eta_m"]
        # 12 checks of independent estimates: at 3 stderr each passes with 99.7 %, so all
        # twelve with 97 %; the committed data are fixed, so the test is deterministic
        assert abs(_z(eta["Q"], Q * 1e3)) <= 3.0, (h, "Q_m")
        assert abs(_z(eta["prefactor"], eta_m0 * 1e6, log=True)) <= 3.0, (h, "eta_m0")
        assert abs(_z(s["surface"]["gamma"], state_truth(h).gamma)) <= 3.0, (h, "gamma")
        # Tg: the E'' peak moves by Table 2's shift (the synthetic SLS law is moved so at
        # 35 °C); 0.3 K is the 0.25 K grid of the ramp plus that construction's 0.05 K
        shift = s["thermal"]["Tg"]["loss_modulus_peak"]["value"] - dry_peak
        assert shift == pytest.approx(Tg - TG_DRY, abs=0.3), h
        assert s["temperature"] == {"value": T65, "unit": "K", "stderr": None}
        assert {e["kind"] for e in s["inputs"]} == {
            "stress_relaxation", "dma_temperature_sweep", "contact_angle",
            *(["dma_frequency_sweep"] if h == 2.0 else [])}


def _truth(folder: str) -> dict:
    import json

    return json.loads((ANNEALED / folder / "truth.json").read_text(encoding="utf-8"))["material"]


@pytest.mark.parametrize("T_C", [40.0, 50.0, 65.0])
def test_each_state_carries_the_fast_arm_of_its_own_route(card, T_C):
    # issue 21 §1: the 0.5 and 1 h states have ramps but no sweeps, and tau_s is the dry law
    # moved with the E'' peak's Tg shift, Q_s unchanged; the 2 h state has sweeps of its own
    # and its tau_s is fitted from their loss peaks as the dry film's is. Each against the
    # generator's own tau_s (truth.json)
    from plgafit.constants import R

    T = T_C + ZERO_CELSIUS
    for s, folder in zip(card["annealed"], ("0.5h_65C", "1h_65C", "2h_65C"), strict=True):
        route = "dma_frequency_sweep" if folder == "2h_65C" else "tau_s_from_tg_shift"
        assert route in s["fits"], folder
        assert "tau_s_from_tg_shift" not in s["fits"] or route == "tau_s_from_tg_shift"
        tau_s = s["viscoelastic"]["tau_s"]
        truth = _truth(folder)
        exact = math.log(truth["tau_s0"]) + truth["Q_s"] / (R * T)
        Q = tau_s["Q"]["value"]
        T_ref = tau_s["T_ref"]["value"]
        fitted = math.log(tau_s["at_T_ref"]["value"]) + Q / R * (1 / T - 1 / T_ref)
        # the stated ln stderr at T_ref, with Q's share at T (for the moved law dominated by
        # the Tg's and the E''/tan delta spread; for the swept state 0.1 % at T_ref and Q's
        # 100 J/mol over 1/T - 1/T_ref); 3 of them, 9 checks
        dQ = tau_s["Q"]["stderr"] / R * (1 / T - 1 / T_ref)
        se = math.hypot(tau_s["at_T_ref"]["stderr"] / tau_s["at_T_ref"]["value"], dQ)
        assert abs(fitted - exact) < 3.0 * se, (folder, T_C, fitted - exact, se)
        if route == "tau_s_from_tg_shift":   # Q_s kept
            assert Q == pytest.approx(card["viscoelastic"]["tau_s"]["Q"]["value"])
        else:                                # Q_s fitted: within 3 of its stderrs of the truth
            assert abs(Q - truth["Q_s"]) < 3.0 * tau_s["Q"]["stderr"], (Q, tau_s["Q"])
        # the arm is in the state's mu now, with its share stated
        mu = s["viscoelastic"]["mu"]
        assert mu["from"] == ["E_s", "E_r", "tau_s", "tau_m"] and "note" not in mu
        assert 0.0 < mu["sls_share_at_T_ref"] < 1.0


@pytest.mark.parametrize("T_C", [40.0, 65.0])
def test_heal_states_each_arm_s_real_share_of_mu(card, T_C):
    # issue 21 §1: the 2 h state's arm is 44 % of its mu at 40 °C and 4.4 % at 65 °C in the
    # generator's truth; heal states it for every state, against the truth's own closed form
    # E_s tau_1/(E_s tau_1 + E_r tau_m), tau_1 = tau_s tau_m/(tau_s + tau_m)
    from plgafit.healing import PoreGeometry
    from plgafit.pipeline.prediction import predict

    T = T_C + ZERO_CELSIUS
    entry = predict(PoreGeometry(2.5e-6, 7e-6, 25e-6), card=card, temperatures=[T]).entries[0]
    stated = entry["annealing"]["sls_share"]
    for label, folder in (("0.5 h at 65 °C", "0.5h_65C"), ("2 h at 65 °C", "2h_65C")):
        t = _truth(folder)
        tau_s, tau_m = (t[k + "0"] * math.exp(t["Q_" + k[-1]] / (8.314462618 * T))
                        for k in ("tau_s", "tau_m"))
        arm = t["E_s"] * tau_s * tau_m / (tau_s + tau_m)
        exact = arm / (arm + t["E_r"] * tau_m)
        # the share moves with ln(tau_s/tau_m) by share (1 - share): the states' laws meet the
        # truth to ~0.1 in ln there (test above), so 0.03 in the share
        assert stated[label] == pytest.approx(exact, abs=0.03), (label, T_C)


def _relaxation_only(tmp_path, hours: float):
    """A copy of a state's folder with its relaxation and contact angles only."""
    import shutil

    folder = tmp_path / f"{hours:g}h_relaxation_only"
    folder.mkdir()
    for name in ("stress_relaxation.txt", "contact_angles.csv"):
        shutil.copy(ANNEALED / f"{hours:g}h_65C" / name, folder / name)
    return folder


def test_a_state_without_sweeps_or_ramps_borrows_the_arm_its_tg_shift_gives(tmp_path):
    # issue 21 §1: the 1 h state given its relaxation only takes its Tg shift interpolated in
    # X between the 0.5 h state's (ramps) and the 2 h state's (ramps and sweeps), the dry
    # tau_s law moved by it, and the dry E_s; against the generator's own tau_s
    from plgafit.constants import R

    states = [Anneal(0.5, T65, (ANNEALED / "0.5h_65C",)), Anneal(2.0, T65, (ANNEALED / "2h_65C",)),
              Anneal(1.0, T65, (_relaxation_only(tmp_path, 1.0),))]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        card = characterize([EXAMPLE], annealed=states)[0]
    s = next(s for s in card["annealed"] if s["hours"] == 1.0)
    assert "thermal" not in s and "interpolated in X" in s["fits"]["tau_s_from_tg_shift"]["route"]
    truth = _truth("1h_65C")
    tau_s = s["viscoelastic"]["tau_s"]
    Q, T_ref = tau_s["Q"]["value"], tau_s["T_ref"]["value"]
    # the stated ln stderr at T_ref holds the shift's interpolation (half the neighbours'
    # 3.8 K difference): 3 of them at each of 3 temperatures
    se = tau_s["ln_at_T_ref_stderr"]
    for T_C in (40.0, 50.0, 65.0):
        T = T_C + ZERO_CELSIUS
        fitted = math.log(tau_s["at_T_ref"]["value"]) + Q / R * (1 / T - 1 / T_ref)
        exact = math.log(truth["tau_s0"]) + truth["Q_s"] / (R * T)
        assert abs(fitted - exact) < 3.0 * se, (T_C, fitted - exact, se)
    # E_s is the dry film's, and the arm is in mu
    assert s["viscoelastic"]["E_s"]["value"] == card["viscoelastic"]["E_s"]["value"]
    assert s["viscoelastic"]["mu"]["from"] == ["E_s", "E_r", "tau_s", "tau_m"]
    assert abs(_z(s["viscoelastic"]["E_s"], truth["E_s"])) < 3.0


def test_a_state_with_nothing_to_borrow_from_keeps_mu_and_says_so(tmp_path):
    # no state measured a Tg: the arm cannot be placed, and that is warned and recorded
    states = [Anneal(1.0, T65, (_relaxation_only(tmp_path, 1.0),))]
    # (the dry card's own warnings are emitted too; one of them must be this one)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlgafitWarning)
        card = characterize([EXAMPLE], annealed=states)[0]
    assert any("1 h at 65 °C: the SLS arm is left out" in str(w.message) for w in caught)
    s = card["annealed"][0]
    assert "tau_s" not in s["viscoelastic"] and "Tg" in s["fits"]["skipped"]["tau_s"]
    assert "no SLS arm" in s["viscoelastic"]["mu"]["note"]


def test_the_cli_builds_the_states_and_refuses_bad_ones(tmp_path, capsys):
    import json

    from plgafit.cli import main

    out = tmp_path / "card.json"
    argv = ["card", str(EXAMPLE), "-o", str(out), "--annealed",
            f"30min@65C={ANNEALED / '0.5h_65C'}", "--annealed", f"2h@338.15K={ANNEALED / '2h_65C'}"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        assert main(argv) == 0
    capsys.readouterr()
    states = json.loads(out.read_text(encoding="utf-8"))["annealed"]
    assert [(s["hours"], s["temperature"]["value"]) for s in states] == [(0.5, T65), (2.0, T65)]
    for bad in ("0.5@65C=x", "0.5h@65F=x", f"2h@65C={EXAMPLE}", f"-1h@65C={ANNEALED}"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlgafitWarning)  # the dry card's own warnings
            code = main(["card", str(EXAMPLE), "-o", str(tmp_path / "c2.json"), "--annealed",
                         bad])
        assert code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "anneal" in err[0], (bad, err)


def test_an_anneal_out_of_range_is_a_usage_error():
    with pytest.raises(UsageError, match="more than 0 and at most 10,000 h"):
        Anneal(-1.0, T65, ("x",))
    with pytest.raises(UsageError, match="50-1000 K"):
        Anneal(1.0, 65.0 - 300.0, ("x",))


def test_the_script_reproduces_the_shipped_annealed_data(tmp_path):
    # as for data/plga-dry (tests/cli/test_cli.py): the same text between the numbers, and the
    # numbers to rel 1e-12 (an ulp of numpy's exp between builds, far below the 7e-5 noise)
    import importlib.util
    import re

    import numpy as np

    spec = importlib.util.spec_from_file_location("make_annealed_data",
                                                  ROOT / "scripts" / "make_annealed_data.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert script.main(["--outdir", str(tmp_path)]) == 0
    number = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
    shipped = sorted(p.relative_to(ANNEALED) for p in ANNEALED.rglob("*") if p.is_file())
    assert shipped == sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file())
    for rel in shipped:
        made, ours = (tmp_path / rel).read_bytes(), (ANNEALED / rel).read_bytes()
        assert number.split(made) == number.split(ours), rel
        np.testing.assert_allclose([float(x) for x in number.findall(made)],
                                   [float(x) for x in number.findall(ours)], rtol=1e-12,
                                   atol=0, err_msg=str(rel))


@pytest.mark.slow  # three Monte Carlo bands of 10,000 draws
def test_the_full_time_holds_the_truths_with_the_sls_arm(card):
    # issue 21's acceptance: the 2 h state's 85 % time at 40, 50 and 65 °C within its stated
    # 95 % band of the time the generator's truth gives, SLS arm included. The truth's time is
    # the pore's reduced time (geometry alone) times mu/gamma of truth.json, by Eq. 13 here
    from plgafit.healing import PoreGeometry
    from plgafit.pipeline.prediction import predict

    geometry = PoreGeometry.from_volume(91.6e-18, 0.357, 25e-6)
    temperatures = [ZERO_CELSIUS + c for c in (40.0, 50.0, 65.0)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        out = predict(geometry, card=card, temperatures=temperatures, fractions=(0.85,),
                      mode="full", bands=(95.0,), curve=False)
    m = _truth("2h_65C")
    gamma = m["gamma_w"] * (1 + math.cos(math.radians(m["contact_angle"]))) ** 2 / 4
    for T, entry, res in zip(temperatures, out.entries, out.results, strict=True):
        tau_s = m["tau_s0"] * math.exp(m["Q_s"] / (8.314462618 * T))
        tau_m = m["tau_m0"] * math.exp(m["Q_m"] / (8.314462618 * T))
        mu = (m["E_s"] / (1 / tau_s + 1 / tau_m) + m["E_r"] * tau_m) / 3   # Eq. 13, G = E/3
        t_truth = res.xi[0] * mu / gamma
        band = entry["band"]
        lo, hi = band["low_s"]["95"][0], band["high_s"]["95"][0]
        assert lo <= t_truth <= hi, (T - ZERO_CELSIUS, lo, t_truth, hi)
