"""The inputs of ``plgafit table build`` (issue 18 §2-§4, BAD_INPUTS.md V12, F15, O4): a grid
read strictly, a budget of runs, a checkpoint that is checked and not trusted, and a full disk
that names the path. The nonlinear runs are replaced by a closed form: these tests are about
what the build accepts, not about the level (tests/test_parallel.py runs it)."""

from __future__ import annotations

import errno
import json

import pytest

from plgafit.cli import main
from plgafit.errors import LoaderError, OutputError
from plgafit.healing.levels import table_build as tablebuild
from plgafit.healing.levels.table_build import Grid, build_table

GRID = Grid(aspect=(1.0, 2.0), thickness=(4.0, 8.0), fractions=(0.5, 0.85), n=12, rtol=2e-3)


def _fake_run(task):
    """τ rising with the fraction, smooth in a0/b0 and H0/b0: what a run returns."""
    a, h, fractions, _, _ = task
    return {"aspect": a, "thickness": h, "tau": [(1.0 + f) * a**0.5 * h**0.2 for f in fractions],
            "stopped": "", "wall_s": 0.0}


@pytest.fixture
def fake_runs(monkeypatch):
    calls = []
    monkeypatch.setattr(tablebuild, "run_case", lambda task: calls.append(task) or _fake_run(task))
    return calls


@pytest.mark.parametrize(("text", "match"), [
    ('{"aspect": "3456789", "thickness": [2, 3]}', '/aspect: a list of numbers'),
    ('{"aspect": [3, 4], "thickness": {"2": 1, "3": 1}}', '/thickness: .* not an object'),
    ('{"aspect": [3, 4], "thickness": [2, 3], "resolution": {"n": 16.9}}',
     '/resolution/n: an integer was expected, not 16.9'),
    ('{"aspect": [3, 4], "thickness": [2, 3], "fractoins": [0.5]}',
     "did you mean 'fractions'"),
    ('{"aspect": [3, 1e6], "thickness": [2, 3]}', r'a0/b0\) lies in \[0.3, 20\]'),
    ('{"aspect": [3, 4], "thickness": [2, "3"]}', '/thickness/1: a number was expected'),
    ('{"aspect": [3, 4], "aspect": [3, 5], "thickness": [2, 3]}', 'appears more than once'),
    ("[" * 100_000, "nested deeper than 64"),
])
def test_V12_a_grid_is_read_strictly_with_its_json_pointer(tmp_path, text, match):
    # each was accepted before (the digits one by one, an object by its keys, n as 16) or,
    # for the nesting, refused only by the json module's own recursion limit
    path = tmp_path / "grid.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(LoaderError, match=match) as err:
        Grid.read(path)
    assert str(path) in str(err.value)


def test_V12_a_grid_beyond_the_run_budget_is_refused_before_any_run(tmp_path, fake_runs,
                                                                     capsys):
    path = tmp_path / "grid.json"
    aspect = [0.3 + 0.0197 * i for i in range(1000)]
    path.write_text(json.dumps({"aspect": aspect, "thickness": [2.0 + 0.09 * i
                                                               for i in range(1000)]}),
                    encoding="utf-8")
    # 1000 x 1000 nodes were accepted and started: 1.5 million nonlinear runs
    assert main(["table", "build", "--grid", str(path), "--out", str(tmp_path / "t.json")]) == 1
    err = capsys.readouterr().err
    assert "1,499,500 nonlinear runs" in err and "at most 1,000" in err and not fake_runs


def _checkpoint(tmp_path, lines: list[str], *, torn: str = "") -> tuple:
    out = tmp_path / "table.json"
    cp = tmp_path / "table.json.partial.jsonl"
    cp.write_text("".join(line + "\n" for line in lines) + torn, encoding="utf-8")
    return out, cp


def _record(a, h, tau=None):
    rec = _fake_run((a, h, GRID.fractions, GRID.n, GRID.rtol))
    if tau is not None:
        rec["tau"] = tau
    return json.dumps({**rec, "grid": [list(GRID.fractions), GRID.n, GRID.rtol]})


@pytest.mark.parametrize("tau", [[1e300, 2e300], [-5.0, 1.0], [2.0, 1.0], [1.0]])
def test_a_forged_checkpoint_record_is_refused_at_its_line(tmp_path, fake_runs, tau):
    # forged runs (τ 1e300, −5) went into the table, with a stated error of "nan"
    out, _ = _checkpoint(tmp_path, [_record(1.0, 4.0), _record(1.0, 8.0, tau)])
    with pytest.raises(LoaderError, match=r":2: .*not a record plgafit table build writes"):
        build_table(GRID, out)
    assert not fake_runs and not out.exists()


def test_a_malformed_checkpoint_line_is_an_error_but_a_torn_last_line_is_run_again(
        tmp_path, fake_runs):
    out, cp = _checkpoint(tmp_path, ['{"aspect": 1.0, "thick', _record(1.0, 8.0)])
    # a malformed line that is not the last: exit 3 before (an internal error)
    with pytest.raises(LoaderError, match=":1: not JSON"):
        build_table(GRID, out)
    out, cp = _checkpoint(tmp_path, [_record(1.0, 4.0)], torn='{"aspect": 2.0, "thick')
    data = build_table(GRID, out)
    # the record kept, the torn one run again with every other case: 5 cases, 1 done
    assert len(fake_runs) == len(GRID.cases()) - 1
    assert data["tau"][0][0] == pytest.approx(_fake_run((1.0, 4.0, GRID.fractions, 0, 0))["tau"])
    assert not cp.exists()


def test_a_full_disk_names_the_checkpoint_and_leaves_no_empty_one(tmp_path, fake_runs,
                                                                   monkeypatch):
    real_open = open

    class Full:
        def __init__(self, *args, **kwargs):
            self._fh = real_open(*args, **kwargs)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self._fh.close()

        def write(self, text):
            raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(tablebuild, "open", Full, raising=False)
    out = tmp_path / "table.json"
    with pytest.raises(OutputError, match=r"table\.json\.partial\.jsonl: cannot write the "
                                          r"checkpoint .*No space left on device"):
        build_table(GRID, out)
    assert not (tmp_path / "table.json.partial.jsonl").exists() and not out.exists()
