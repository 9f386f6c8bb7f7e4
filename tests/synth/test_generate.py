"""The synthetic generator against the physics it claims and the noise it declares."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from plgafit import vocabulary
from plgafit.constants import ZERO_CELSIUS
from plgafit.synth import (
    DIGITS,
    FORMATS,
    RTOL,
    MaterialTruth,
    NoiseModel,
    Protocol,
    generate,
    generate_dataset,
    printed_precision,
    write,
)

SMALL = Protocol(log_thin_after=10.0)  # the shipped protocol: keeps relaxation files small
TRUTH = MaterialTruth()


def _eq13(t, p):
    """Paper Eq. 13 in its product form, from a step's parameters."""
    return (p["E_r"] + p["E_s"] * np.exp(-t / p["tau_s"])) * np.exp(-t / p["tau_m"])


def _sd_ratio(z: np.ndarray) -> float:
    return float(np.std(z, ddof=1))


# ---------------------------------------------------------------------------------------------
# physics of noise-free data


def test_noise_free_relaxation_with_ideal_step_is_eq13():
    data = generate("stress_relaxation", protocol=SMALL, noise=NoiseModel.none(finite_rise=False))
    assert len(data.steps) == 6
    for step in data.steps:
        p = step.params
        assert (p["E_s"], p["E_r"]) == (TRUTH.E_s, TRUTH.E_r)  # no specimen scatter
        assert p["temperature"] == step.nominal_temperature  # no temperature offset
        t = step.arrays["time"]
        # Prony form vs product form of Eq. 13, then × strain ÷ strain: ~10 eps; 1e-13.
        np.testing.assert_allclose(step.arrays["modulus"], _eq13(t, p), rtol=1e-13)


def test_noise_free_relaxation_after_the_rise_is_eq13_delayed_by_the_ramp():
    data = generate("stress_relaxation", protocol=SMALL, noise=NoiseModel.none())
    rise = SMALL.relaxation_rise_time
    for step in data.steps:
        p = step.params
        t, modulus = step.arrays["time"], step.arrays["modulus"]
        assert t[0] == pytest.approx(SMALL.relaxation_dt, rel=1e-15)  # first sample one dt in
        assert np.all(t > rise)
        # Once the SLS term has decayed below 1e-14 of the flow term, the finite 5 ms rise
        # multiplies Eq. 13 by exactly (e^x − 1)/x, x = t_r/τ_m (models.viscoelastic Notes).
        t_star = p["tau_1"] * math.log(p["E_s"] / p["E_r"] * 1e14) / (1 - p["tau_1"] / p["tau_m"])
        late = t > t_star
        assert late.sum() > 100
        x = rise / p["tau_m"]
        factor = math.expm1(x) / x
        # The neglected SLS term is < 1e-14 relative; ratios of ~10-eps-accurate values: 1e-12.
        np.testing.assert_allclose(modulus[late] / _eq13(t[late], p), factor, rtol=1e-12)
        # and the effect is small: below 1e-3 even at 65 °C (τ_m ≈ 4.2 s, x/2 ≈ 6e-4).
        assert factor - 1 < 1e-3


def test_relaxation_sampling_and_thinning():
    data = generate("stress_relaxation", protocol=SMALL, noise=NoiseModel.none())
    dt, ppd = SMALL.relaxation_dt, SMALL.log_points_per_decade
    for step in data.steps:
        t = step.arrays["time"]
        duration = SMALL.relaxation_duration(step.nominal_temperature, TRUTH)
        assert duration == min(6 * TRUTH.tau_m(step.nominal_temperature), 3600.0)
        assert np.all(np.diff(t) > 0)
        # every 0.01 s sample up to 10 s (0.01 … 10.00), rounding of k·dt allowed
        dense = t[t <= 10.0 + 1e-9]
        np.testing.assert_allclose(dense, dt * np.arange(1, dense.size + 1), rtol=1e-12)
        assert dense.size == min(1000, round(duration / dt))
        if duration > 10.0:
            # then ~200 per decade: the geometric targets number floor(ppd·decades) + 1, one of
            # which duplicates the 10 s point, plus the final sample; ±2 for rounding to the grid
            tail = t.size - dense.size
            assert abs(tail - ppd * math.log10(duration / 10.0)) <= 2
            assert t[-1] == pytest.approx(round(duration / dt) * dt, rel=1e-12)


def test_sls_loss_peak_of_noise_free_sweeps_is_at_one_over_tau_s():
    data = generate("dma_frequency_sweep", noise=NoiseModel.none())
    f = SMALL.sweep_frequencies()
    assert f[0] == pytest.approx(1e-3) and f[-1] == 99.0 and np.all(np.diff(f) > 0)
    in_range = 0
    for step in data.steps:
        f_peak = 1.0 / (2 * math.pi * step.params["tau_s"])
        if not f[0] <= f_peak <= f[-1]:
            continue  # 55-65 °C: the peak is above 99 Hz (PHYSICS.md §2)
        in_range += 1
        # E'' of an SLS is symmetric in ln ω about 1/τ_s, so the grid maximum is the grid point
        # nearest to 1/τ_s in log frequency; the flow dashpot and τ_1 ≠ τ_s do not move it.
        i_max = int(np.argmax(step.arrays["loss"]))
        i_near = int(np.argmin(np.abs(np.log(f / f_peak))))
        assert i_max == i_near, step.name
    assert in_range == 6  # 25, 30, 35, 40, 45 and 50 °C (94 Hz)


def test_noise_free_temperature_ramp_glassy_plateau():
    data = generate("dma_temperature_sweep", noise=NoiseModel.none())
    step = data.steps[0]
    assert math.isnan(step.nominal_temperature)
    T = step.arrays["temperature"]
    assert T[0] == pytest.approx(25 + ZERO_CELSIUS) and T[-1] == pytest.approx(70 + ZERO_CELSIUS)
    assert T.size == 181  # 25-70 °C every 0.25 K
    # At 25 °C and 1 Hz, ωτ_1 ≈ 26: E' = E_r + E_s x²/(1+x²) is within 0.15 % of E(0).
    assert step.arrays["storage"][0] == pytest.approx(TRUTH.E_s + TRUTH.E_r, rel=1.5e-3)
    np.testing.assert_allclose(step.arrays["time"], np.arange(181) * 5.0, rtol=1e-12)


def test_noise_free_tga_follows_eq14_during_the_hold():
    T_hold = 55.0 + ZERO_CELSIUS
    data = generate("tga_isothermal", noise=NoiseModel.none(), hold_temperature=T_hold)
    step = data.steps[0]
    p = step.params
    t, w = step.arrays["time"], 1.0 - step.arrays["mass_fraction"]
    assert t[0] == SMALL.tga_first_sample
    hold = t >= p["ramp_time"]
    th = t[hold] - p["ramp_time"]
    # dw/dt = A (C1 − w) from w(t_r) = C1 (1 − e^{−I_r}): Eq. 14 with C1 e^{−I_r} in the hold.
    C1 = TRUTH.solvent_C1
    expected = C1 - C1 * math.exp(-p["ramp_rate_integral"]) * np.exp(-p["solvent_rate"] * th)
    # 1 − m/m0 cancels digits of a number ~1: absolute error ~1e-16 on w ~ 1e-2: atol 1e-14.
    np.testing.assert_allclose(w[hold], expected, atol=1e-14)
    assert p["solvent_rate"] == pytest.approx(5.0e-4, rel=1e-14)  # A at 55 °C by construction
    assert 0 < p["ramp_rate_integral"] < 0.05  # 36 s of ramp at A ≤ 5e-4 1/s


# ---------------------------------------------------------------------------------------------
# noise statistics against the declared NoiseModel


def test_stress_strain_and_temperature_noise_match_the_declaration():
    noise = NoiseModel()
    data = generate("stress_relaxation", protocol=SMALL, noise=noise, seed=11)
    z_stress, d_strain, d_T = [], [], []
    for step in data.steps:
        a, tr = step.arrays, step.true
        z_stress.append((a["stress"] - tr["stress"]) / noise.stress_sd(tr["stress"]))
        d_strain.append(a["strain"] - tr["strain"])
        d_T.append(a["temperature"] - tr["temperature"])
    z = np.concatenate(z_stress)
    n = z.size
    assert n > 7000
    # The sample SD of n Gaussian values has relative SE 1/sqrt(2(n−1)) ≈ 0.8 % here; the
    # asked-for 10 % band is > 10 SE wide, so only a wrong noise model can fail it.
    assert _sd_ratio(z) == pytest.approx(1.0, rel=0.10)
    assert abs(np.mean(z)) < 4 / math.sqrt(n)  # unbiased: within 4 standard errors
    assert _sd_ratio(np.concatenate(d_strain)) == pytest.approx(noise.strain_abs, rel=0.10)
    assert _sd_ratio(np.concatenate(d_T)) == pytest.approx(noise.temperature_noise_sd, rel=0.10)


def test_dma_modulus_noise_matches_the_declaration():
    noise = NoiseModel()
    z = []
    for i in range(3):
        ramp = generate("dma_temperature_sweep", noise=noise, seed=100 + i).steps
        for step in ramp + generate("dma_frequency_sweep", noise=noise, seed=200 + i).steps:
            for key in ("storage", "loss"):
                tr = step.true[key]
                z.append((step.arrays[key] - tr) / noise.modulus_sd(tr))
    z = np.concatenate(z)
    assert z.size > 2000
    # Relative SE of the SD ≈ 1/sqrt(2n) ≈ 1.5 %: the 10 % band is ~6 SE.
    assert _sd_ratio(z) == pytest.approx(1.0, rel=0.10)
    for step in ramp:  # tan δ is the ratio of the noisy moduli
        np.testing.assert_allclose(step.arrays["tan_delta"],
                                   step.arrays["loss"] / step.arrays["storage"], rtol=1e-15)


def test_tga_balance_noise_matches_the_declaration():
    noise = NoiseModel()
    step = generate("tga_isothermal", noise=noise, seed=5).steps[0]
    d = step.arrays["mass"] - step.true["mass"]
    # ~4800 points: relative SE of the SD ≈ 1 %; 10 % is 10 SE.
    assert _sd_ratio(d) == pytest.approx(noise.mass_abs, rel=0.10)
    m0 = step.params["initial_mass"]
    # The specimen mass scatters by 2 % about 20 mg: 5 SD is a generous bound for one draw.
    assert abs(m0 / SMALL.tga_mass - 1) < 5 * noise.sample_mass_rel


def test_temperature_offsets_and_specimen_scatter_match_the_declaration():
    noise = NoiseModel()
    many = Protocol(
        sweep_temperatures=tuple(np.linspace(25.0, 65.0, 1000) + ZERO_CELSIUS),
        relaxation_temperatures=tuple(np.linspace(60.0, 65.0, 1000) + ZERO_CELSIUS),
        relaxation_max_duration=0.05,
    )
    sweeps = generate("dma_frequency_sweep", protocol=many, noise=noise, seed=3).steps
    offsets = np.array([s.params["temperature_offset"] for s in sweeps])
    # 1000 offsets: relative SE of the SD ≈ 2.2 %, so the 10 % band is ~4.5 SE.
    assert _sd_ratio(offsets) == pytest.approx(noise.temperature_offset_sd, rel=0.10)
    for s in sweeps:  # the physics uses the offset temperature
        assert s.params["tau_s"] == pytest.approx(float(TRUTH.tau_s(s.params["temperature"])),
                                                  rel=1e-14)
    specimens = generate("stress_relaxation", protocol=many, noise=noise, seed=4).steps
    for key, value in (("E_s", TRUTH.E_s), ("E_r", TRUTH.E_r)):
        log_factor = np.log([s.params[key] / value for s in specimens])
        # 1000 specimens: same 2.2 % SE; the mean of the log factor is 0 within 4 SE.
        assert _sd_ratio(log_factor) == pytest.approx(noise.sample_modulus_sd, rel=0.10)
        assert abs(np.mean(log_factor)) < 4 * noise.sample_modulus_sd / math.sqrt(1000)


def test_mean_contact_angle_is_the_true_angle():
    noise = NoiseModel()
    n_s, n_p = 500, 4
    protocol = Protocol(contact_samples=n_s, contact_spots=n_p)
    step = generate("contact_angle", protocol=protocol, noise=noise, seed=8).steps[0]
    angle = step.arrays["angle"]
    assert angle.size == n_s * n_p
    # Standard error of the grand mean with film offsets shared by the 4 drops of a film:
    # var = sd_film²/n_s + (sd_drop² + sd_read²/2)/(n_s n_p).
    se = math.sqrt(noise.sample_angle_sd**2 / n_s
                   + (TRUTH.contact_angle_sd**2 + noise.angle_reading_sd**2 / 2) / (n_s * n_p))
    assert abs(angle.mean() - TRUTH.contact_angle) < 4 * se  # 4 SE: a 6e-5 chance for a seed
    # Left − right carries only the reading noise, SD sqrt(2)·0.3°; 2000 drops: SE 1.6 %.
    d = step.arrays["angle_left"] - step.arrays["angle_right"]
    assert _sd_ratio(d) == pytest.approx(math.sqrt(2) * noise.angle_reading_sd, rel=0.10)
    assert set(step.arrays["liquid"]) == {"water"}
    assert len(set(step.arrays["sample"])) == n_s


def test_noise_free_model_has_no_randomness():
    a = generate("stress_relaxation", protocol=SMALL, noise=NoiseModel.none(), seed=1)
    b = generate("stress_relaxation", protocol=SMALL, noise=NoiseModel.none(), seed=2)
    for sa, sb in zip(a.steps, b.steps, strict=True):
        np.testing.assert_array_equal(sa.arrays["stress"], sb.arrays["stress"])
        np.testing.assert_array_equal(sa.arrays["stress"], sa.true["stress"])


# ---------------------------------------------------------------------------------------------
# reproducibility and the file set


def test_same_seed_gives_byte_identical_dataset(tmp_path):
    first = generate_dataset(tmp_path / "a", protocol=SMALL, seed=42)
    second = generate_dataset(tmp_path / "b", protocol=SMALL, seed=42)
    other = generate_dataset(tmp_path / "c", protocol=SMALL, seed=43)
    names = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "b").iterdir())
    assert "truth.json" in names and len(names) == len(first) + 1
    for name in names:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    for r1, r3 in zip(first, other, strict=True):
        assert r1.path.read_bytes() != r3.path.read_bytes(), r1.path.name
    assert len(second) == len(first)


def test_dataset_contents(tmp_path):
    records = generate_dataset(tmp_path, protocol=SMALL)
    by_kind = {}
    for r in records:
        by_kind.setdefault(r.kind, []).append(r)
    assert [r.format for r in by_kind["stress_relaxation"]] == ["trios_text"]
    assert len(by_kind["stress_relaxation"][0].steps) == 6
    assert [r.format for r in by_kind["dma_temperature_sweep"]] == ["trios_lims"] * 3
    assert [len(r.steps) for r in by_kind["dma_frequency_sweep"]] == [9]
    assert [r.format for r in by_kind["contact_angle"]] == ["table"]
    assert sorted(r.format for r in by_kind["tga_isothermal"]) == [
        "plgafit_tidy", "ta_universal", "ta_universal"]
    holds = sorted(r.steps[0].nominal_temperature - ZERO_CELSIUS for r in by_kind["tga_isothermal"])
    assert holds == pytest.approx([50.0, 55.0, 65.0])
    # the shipped dataset must stay well under 2 MB
    assert sum(p.stat().st_size for p in tmp_path.iterdir()) < 1.5e6


@pytest.mark.parametrize(
    ("kind", "fmt"), [(k, f) for f, kinds in FORMATS.items() for k in kinds]
)
def test_every_kind_and_format_writes_reproducibly(tmp_path, kind, fmt):
    data = generate(kind, protocol=Protocol(log_thin_after=1.0, relaxation_max_duration=60.0),
                    seed=7)
    one = write(data, tmp_path / "one", fmt)
    two = write(data, tmp_path / "two", fmt)
    assert one.path.read_bytes() == two.path.read_bytes()
    assert one.rtol == RTOL[fmt] == printed_precision(one.path)
    assert one.steps is data.steps


def test_format_fingerprints_and_encodings(tmp_path):
    tga = generate("tga_isothermal", seed=1)
    ua = write(tga, tmp_path / "ua.txt", "ta_universal").path.read_bytes()
    assert ua.startswith(b"\xff\xfe")  # UTF-16 LE BOM, as the real Q500 export
    text = ua[2:].decode("utf-16-le")
    lines = text.split("\r\n")
    assert lines[0] == "CLOSED" and "Sig3\tWeight (mg)" in lines
    start = lines.index("StartOfData")
    assert lines[start + 1] == "-3.000000\t1.000000\t0.0000000"
    # 0.04 s = 6.66667E-4 min: the E-notation quirk of the real file's first row
    assert lines[start + 2].startswith("6.66667E-4\t")
    assert lines[-2].startswith("-1.000000\t") and lines[-1] == ""
    ansi = write(tga, tmp_path / "ua8.txt", "ta_universal", encoding="cp1252").path.read_bytes()
    assert b"Temperature (\xb0C)" in ansi

    sweep = generate("dma_frequency_sweep", seed=1)
    lims = write(sweep, tmp_path / "lims.txt", "trios_lims", newline="\r\n").path.read_bytes()
    assert lims.startswith(b"[Version]\r\nTA Instruments LIMS export format version\t0\r\n")
    assert "Step name\tFrequency sweep (25.0 °C)".encode() in lims
    csv = write(sweep, tmp_path / "t.csv", "trios_text", delimiter=",").path.read_text("utf-8")
    assert csv.startswith("Filename,") and "\n[step]\nFrequency sweep (25.0 °C) - 1\n" in csv

    ca = generate("contact_angle", seed=1)
    gon = write(ca, tmp_path / "ca.csv", "table").path.read_bytes()
    header = "\ufeffSample;Spot;Liquid;Theta(L) [°];Theta(R) [°];Mean [°]\r\n"
    assert gon.startswith(header.encode())
    tidy = write(ca, tmp_path / "ca_tidy.csv", "plgafit_tidy", delimiter=";", decimal=",")
    head = tidy.path.read_text("utf-8").split("\n")
    assert head[:2] == ["# plgafit tidy csv v1", "# kind: contact_angle"]
    assert head[4] == "sample;position;liquid;angle left [°];angle right [°];angle [°]"


def test_synth_names_its_formats_as_the_loaders_do():
    # One vocabulary: every format the writers know is a format the loaders read.
    assert set(FORMATS) <= set(vocabulary.FILE_FORMATS)
    assert set(DIGITS) == set(RTOL) == set(FORMATS)


WRITTEN = [(fmt, kinds[0], {}) for fmt, kinds in FORMATS.items()]
WRITTEN.append(("trios_text", "dma_frequency_sweep", {"delimiter": ","}))


@pytest.mark.parametrize(("fmt", "kind", "options"), WRITTEN,
                         ids=[f"{f}-{k}-{'-'.join(o)}" for f, k, o in WRITTEN])
def test_a_written_file_loads_as_the_format_its_record_names(tmp_path, fmt, kind, options):
    from plgafit.io import load

    data = generate(kind, protocol=Protocol(log_thin_after=1.0, relaxation_max_duration=60.0,
                                            tga_hold=1800.0, tga_dt=30.0), seed=5)
    record = write(data, tmp_path / f"{fmt}.txt", fmt, **options)
    assert record.format in vocabulary.FILE_FORMATS
    assert load(record.path).meta.source.format == record.format
    if options.get("delimiter") == ",":
        assert record.format == "trios_csv"  # the comma export, as the loader names it


def test_writer_rejects_what_it_cannot_write(tmp_path):
    data = generate("contact_angle", seed=1)
    with pytest.raises(ValueError, match="cannot hold"):
        write(data, tmp_path / "x.txt", "trios_lims")
    with pytest.raises(ValueError, match="unknown format"):
        write(data, tmp_path / "x.txt", "netzsch")
    with pytest.raises(ValueError, match="delimiter"):
        write(data, tmp_path / "x.csv", "plgafit_tidy", decimal=",")
    with pytest.raises(ValueError, match="unknown measurement kind"):
        generate("creep")


def test_parameters_are_frozen_and_serializable():
    with pytest.raises(dataclasses.FrozenInstanceError):
        TRUTH.E_s = 1.0  # type: ignore[misc]
    assert Protocol().to_dict()["run_date"] == "2023-06-26T13:34:19"
    assert NoiseModel.none().to_dict()["stress_abs"] == 0.0
    # Derived quantities of the truth (PHYSICS.md §1-2), 4 and 3 significant digits.
    assert float(f"{float(TRUTH.tau_m(40 + ZERO_CELSIUS)):.4g}") == 1469
    assert float(f"{TRUTH.gamma * 1e3:.3g}") == 31.3


@pytest.mark.slow  # a million-row file written and read (2-4 s of the fast tier)
def test_sub_millisecond_sampling_prints_times_that_load_back(tmp_path):
    """0.5 ms sampling past 100 s: TRIOS text's 6 digits printed 100.001 twice and the loader
    refused the file (issue 8 §3). The time column gets the digits its sampling needs."""
    from plgafit.io import load
    from plgafit.synth import Protocol, write

    protocol = Protocol(relaxation_temperatures=(60.0 + 273.15,), relaxation_dt=5e-4,
                        relaxation_tau_multiple=15.0)   # 190 s at 60 °C
    data = generate("stress_relaxation", protocol=protocol, seed=1)
    rec = write(data, tmp_path / "fast.txt", "trios_text")
    import warnings

    from plgafit.errors import LoaderWarning

    with warnings.catch_warnings():
        # 15 τ_m runs the stress into the transducer noise: a few negative moduli, warned of
        warnings.simplefilter("ignore", LoaderWarning)
        loaded = load(rec.path).relaxations[0].time
    true = data.steps[0].arrays["time"]
    assert loaded.size == true.size
    # printed with 2 digits beyond t_max/dt: each time within 1 % of an interval
    assert np.max(np.abs(loaded - true)) < 0.01 * 5e-4


def test_the_stretched_spectrum_is_kohlrausch_with_beta_one_half():
    from plgafit.models.viscoelastic import prony_relaxation
    from plgafit.synth.broad import BroadTruth

    truth = BroadTruth(shape="stretched", tau_peak=0.1)
    E, tau = truth.spectrum()
    t = np.logspace(-5, 1.5, 40)
    exact = np.exp(-np.sqrt(t / 0.1))
    # 8 times a decade of the closed-form Lévy density: the sum's quadrature error is 5e-4
    # of E_glassy over 6.5 decades of t (the truncation of the range adds < 1e-4)
    assert np.max(np.abs(prony_relaxation(t, E, tau) / truth.E_glassy - exact)) < 1e-3
    # the mean relaxation time, ∫ exp(−(t/τ)^β) dt = τ Γ(1/β)/β = 2τ for β = 1/2
    assert np.sum(E * tau) / truth.E_glassy == pytest.approx(2 * 0.1, rel=1e-3)
