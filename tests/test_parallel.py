"""Big studies on Dask (issue 12 §3): ``card --batch``, ``table build`` and the cluster they run on.

References: the in-process run of the same tasks (a cluster must give the same results: the
fits exactly, the nonlinear level's adaptive runs to 1e-9), the
shipped master curves (a rebuilt slice must reproduce them), and a killed worker or an
interrupted build (no finished result may be lost or redone).
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

from plgafit.errors import LoaderError, PlgafitWarning, UsageError
from plgafit.parallel import cluster, run_tasks
from tests.conftest import EXAMPLE

#: A coarse resolution for the tests that compare runs with each other (2-3 s a run).
FAST = {"n": 12, "rtol": 2e-3}


def _archive(root: Path, good: int = 2) -> Path:
    for i in range(good):
        shutil.copytree(EXAMPLE, root / f"sample{i + 1}")
    (root / "broken").mkdir()
    (root / "broken" / "notes.txt").write_text("not a measurement\n", encoding="utf-8")
    return root


def test_tasks_run_in_process_in_order_with_each_result_recorded():
    seen = []
    out = run_tasks(abs, [-3, 1, -2], on_result=lambda item, r: seen.append((item, r)))
    assert out == [3, 1, 2] and seen == [(-3, 3), (1, 1), (-2, 2)]
    with pytest.raises(UsageError, match="not both"):
        with cluster(workers=2, scheduler="tcp://127.0.0.1:8786"):
            pass
    with pytest.raises(UsageError, match="--workers"):
        with cluster(workers=0):
            pass


def test_card_batch_writes_a_card_per_sample_and_a_bad_one_stops_nothing(tmp_path, capsys):
    from plgafit.cli import main

    archive = _archive(tmp_path / "archive")
    out = tmp_path / "cards"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        code = main(["card", "--batch", str(archive), "-o", str(out)])
    assert code == 1                      # one sample failed: said by the exit code
    text = capsys.readouterr().out
    assert "2 of 3 samples made a card" in text and "broken: no instrument files" in text
    lines = (out / "summary.csv").read_text(encoding="utf-8").splitlines()
    rows = list(csv.DictReader(line for line in lines if not line.startswith("#")))
    assert [r["sample"] for r in rows] == ["broken", "sample1", "sample2"]
    assert [r["status"] for r in rows] == ["error", "ok", "ok"]
    card = json.loads((out / "sample1.card.json").read_text(encoding="utf-8"))
    # the summary's numbers are the card's, in display units
    tg = card["thermal"]["Tg"]["loss_modulus_peak"]["value"] - 273.15
    assert float(rows[1]["Tg E'' peak [°C]"]) == pytest.approx(tg, rel=1e-6)
    assert (out / "sample1.card.report.txt").exists()
    assert main(["card", str(EXAMPLE), "--batch", str(archive), "-o", str(out)]) == 2


def test_a_grid_file_is_checked_with_its_file_and_key(tmp_path):
    from plgafit.healing.levels.table_build import Grid

    p = tmp_path / "grid.json"
    p.write_text('{"aspect": [1.0, 1.5], "thickness": [6, 9], "resolution": {"n": 12}}',
                 encoding="utf-8")
    g = Grid.read(p)
    assert g.n == 12 and len(g.cases()) == 4 + 1       # 4 nodes and 1 off-grid centre
    for bad in ('{"aspect": [1.0]}', '{"aspect": [0.2, 1], "thickness": [2, 3]}', "[1, 2",
                '{"aspect": [2, 1], "thickness": [2, 3]}'):
        p.write_text(bad, encoding="utf-8")
        with pytest.raises(LoaderError) as err:
            Grid.read(p)
        assert "grid.json" in str(err.value)


@pytest.mark.slow
def test_a_rebuilt_slice_of_the_shipped_table_reproduces_it_on_a_local_cluster(tmp_path):
    from plgafit.healing.levels import master_curves as table
    from plgafit.healing.levels.table_build import Grid, build_table

    shipped = table.load()
    grid = Grid(aspect=(1.0, 1.5), thickness=(6.0, 9.0), fractions=tuple(shipped.fractions),
                n=16, rtol=3e-4)                         # the shipped table's resolution
    with cluster(workers=2) as client:
        data = build_table(grid, tmp_path / "slice.json", client=client)
    ours = table.read(tmp_path / "slice.json")
    for a in grid.aspect:
        for h in grid.thickness:
            i, j = list(shipped.aspect).index(a), list(shipped.thickness).index(h)
            k, m = list(ours.aspect).index(a), list(ours.thickness).index(h)
            # the same runs at the same resolution: equal to the solver's rounding (measured
            # 4e-10), far inside the table's stated 0.72 %
            np.testing.assert_allclose(ours.tau[k, m], shipped.tau[i, j], rtol=1e-8)
    assert data["interpolation_error"] > 0 and not (tmp_path / "slice.json.partial.jsonl").exists()


@pytest.mark.slow
def test_the_cluster_gives_the_in_process_table_and_an_interrupted_build_resumes(tmp_path,
                                                                                 monkeypatch):
    from plgafit.healing.levels import table_build as tablebuild
    from plgafit.healing.levels.table_build import Grid, build_table

    grid = Grid(aspect=(1.0, 2.0), thickness=(4.0, 8.0), n=FAST["n"], rtol=FAST["rtol"])
    with cluster(workers=2) as client:
        on_cluster = build_table(grid, tmp_path / "cluster.json", client=client)
    # an in-process build interrupted after two runs ...
    calls = []
    real = tablebuild.run_case

    def interrupted(task):
        if len(calls) == 2:
            raise KeyboardInterrupt
        calls.append(task)
        return real(task)

    monkeypatch.setattr(tablebuild, "run_case", interrupted)
    with pytest.raises(KeyboardInterrupt):
        build_table(grid, tmp_path / "local.json")
    checkpoint = tmp_path / "local.json.partial.jsonl"
    assert len(checkpoint.read_text(encoding="utf-8").splitlines()) == 2
    # ... resumes: only the three runs not yet done are run again
    resumed = []
    monkeypatch.setattr(tablebuild, "run_case", lambda task: resumed.append(task) or real(task))
    local = build_table(grid, tmp_path / "local.json")
    assert len(resumed) == len(grid.cases()) - 2
    assert {tuple(t[:2]) for t in resumed}.isdisjoint({tuple(t[:2]) for t in calls})
    # the cluster and the process give the same numbers: to 1e-9, not bit for bit, since
    # numpy's SIMD sums depend on array alignment in the last bit, which another process's
    # allocator changes, and the solver's adaptive steps carry that to ~1e-12
    np.testing.assert_allclose(np.array(local["tau"], dtype=float),
                               np.array(on_cluster["tau"], dtype=float), rtol=1e-9)
    assert [c["fraction"] for c in local["checks"]] == [c["fraction"] for c in
                                                        on_cluster["checks"]]


@pytest.mark.slow
def test_a_worker_killed_during_a_run_loses_no_finished_result(tmp_path):
    from plgafit.pipeline.batch import characterize_sample

    archive = _archive(tmp_path / "archive", good=6)
    folders = sorted(str(p) for p in archive.iterdir())
    finished: dict[str, dict] = {}
    killed = []
    with cluster(workers=2) as client:
        pids = client.run(os.getpid)

        def record(folder, result):
            assert folder not in finished          # each result is recorded once
            finished[folder] = result
            if not killed:
                # one worker dies while the others' tasks run: its task is rescheduled
                victim = next(iter(pids.values()))
                os.kill(victim, 9)
                killed.append(victim)

        results = run_tasks(characterize_sample, folders, client=client, on_result=record)
    assert killed and sorted(finished) == folders
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        alone = [characterize_sample(f) for f in folders]
    for ours, ref in zip(results, alone, strict=True):
        assert ours["sample"] == ref["sample"] and ("error" in ours) == ("error" in ref)
        if "card" in ref:
            # the same fits on another process: the card's numbers agree (its creation time
            # differs)
            assert ours["card"]["viscoelastic"] == ref["card"]["viscoelastic"]


def test_the_shipped_grid_file_is_the_grid_of_the_shipped_table():
    from plgafit.healing.levels import master_curves as table
    from plgafit.healing.levels.table_build import Grid

    g = Grid.read(Path(__file__).resolve().parents[1] / "scripts" / "master_curves_grid.json")
    t = table.load()
    assert list(g.aspect) == list(t.aspect) and list(g.thickness) == list(t.thickness)
    assert list(g.fractions) == list(t.fractions)
    assert {"n": g.n, "rtol": g.rtol} == t.meta["resolution"]


@pytest.mark.slow
def test_an_existing_cluster_started_with_dasks_own_commands_runs_the_batch(tmp_path, capsys):
    """``--scheduler ADDRESS``: a scheduler and a worker started by ``dask scheduler`` and
    ``dask worker``, as a lab's cluster would be; the cards are those of the in-process run."""
    import subprocess
    import sys
    import time

    from plgafit.cli import main

    dask = Path(sys.executable).with_name("dask")
    info = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([str(dask), "scheduler", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(info)], stderr=subprocess.DEVNULL)]
    try:
        for _ in range(300):
            if info.exists() and info.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(info.read_text(encoding="utf-8"))["address"]
        procs.append(subprocess.Popen([str(dask), "worker", address, "--nthreads", "1",
                                       "--no-dashboard"], stderr=subprocess.DEVNULL))
        archive = _archive(tmp_path / "archive", good=2)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PlgafitWarning)
            assert main(["card", "--batch", str(archive), "-o", str(tmp_path / "remote"),
                         "--scheduler", address]) == 1
            assert main(["card", "--batch", str(archive), "-o", str(tmp_path / "local")]) == 1
    finally:
        for p in procs[::-1]:
            p.terminate()
            p.wait(timeout=30)
    capsys.readouterr()
    for name in ("sample1", "sample2"):
        remote = json.loads((tmp_path / "remote" / f"{name}.card.json").read_text("utf-8"))
        local = json.loads((tmp_path / "local" / f"{name}.card.json").read_text("utf-8"))
        assert remote["viscoelastic"] == local["viscoelastic"]
        assert remote["surface"] == local["surface"]


@pytest.mark.slow
def test_the_nonlinear_level_over_a_population_outside_the_table_runs_on_the_cluster():
    """Pores in films deeper than the table where the thickness still matters: with
    nonlinear=True each distinct shape is one nonlinear run (on the cluster), the same numbers
    as heal() on that pore alone, and identical to the in-process run."""
    from plgafit.healing import FlowLaw, PoreGeometry, TemperatureHistory, heal
    from plgafit.healing.process.population import PorePopulation, pore_levels

    # a0/b0 = 3 in films of 30 and 40 b0: deeper than the table's 20 b0, where the wide pore
    # still feels its film (over the 1 % tolerance); two pores share the first shape
    a = np.array([3e-6, 6e-6, 3e-6])
    b = a / 3.0
    H = np.array([30e-6, 60e-6, 40e-6])
    pop = PorePopulation(a, b, H, np.ones(3), False, False)
    level, _, _ = pore_levels(pop)
    assert list(level) == [3, 3, 3]               # outside every cheap level
    with cluster(workers=2) as client:
        level, xi, _ = pore_levels(pop, nonlinear=True, client=client)
    assert list(level) == [5, 5, 5]
    _, xi_local, _ = pore_levels(pop, nonlinear=True)
    # the cluster gives the process's numbers, to 1e-9 (the last bits, as the table test says)
    np.testing.assert_allclose(xi, xi_local, rtol=1e-9)
    for i in (0, 2):
        ref = heal(PoreGeometry(a[i], b[i], H[i]), FlowLaw(gamma_over_eta=1.0),
                   TemperatureHistory.isothermal(300.0), level="nonlinear").xi[0]
        # the same run (the nonlinear level is dimensionless): equal to rounding
        assert xi[i] == pytest.approx(ref, rel=1e-9)
    assert xi[1] == pytest.approx(2 * xi[0], rel=1e-9)   # the same shape, twice the size


def test_heal_reads_a_table_given_with_table(tmp_path, capsys):
    """A table file in the shipped format is the one ``--table`` heals with: the shipped
    curves with every τ doubled double the healing time."""
    from importlib import resources

    from plgafit.cli import main

    data = json.loads(resources.files("plgafit.healing.levels").joinpath(
        "data", "master_curves.json").read_text("utf-8"))
    data["tau"] = [[[None if v is None else 2 * v for v in row] for row in plane]
                   for plane in data["tau"]]
    path = tmp_path / "doubled.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    argv = ["heal", "--gamma-over-eta", "1e-9", "--volume", "91.6um3", "--aspect", "0.357",
            "--H0", "25um", "--temperature", "50", "--level", "table", "--json"]
    assert main(argv) == 0
    shipped = json.loads(capsys.readouterr().out)[0]["healing"][0]["t_s"]
    assert main([*argv, "--table", str(path)]) == 0
    doubled = json.loads(capsys.readouterr().out)[0]["healing"][0]["t_s"]
    # the tricubic interpolant of ln τ carries a constant shift (ln 2) to 2e-5, not to
    # rounding (scipy's cubic solve near the table's empty cells; measured 1.7e-5)
    assert doubled == pytest.approx(2 * shipped, rel=1e-4)
    path.write_text('{"schema": "other"}', encoding="utf-8")
    assert main([*argv, "--table", str(path)]) == 1
    assert "doubled.json" in capsys.readouterr().err
