"""Outputs never replace an input, re-runs skip their own outputs, and every error names the
path the user gave (BAD_INPUTS.md O4, O5; issue 8 §3 "Data lost")."""

import errno
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

from plgafit.cli import main
from plgafit.errors import PlgafitWarning
from tests.conftest import EXAMPLE, digest


@pytest.fixture
def card(tmp_path):
    path = tmp_path / "card.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        assert main(["card", str(EXAMPLE), "-o", str(path)]) == 0
    return path


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    errors = [e for e in err if e.startswith("plgafit: error:")]
    assert len(errors) == 1, err
    return errors[0]


def test_card_over_one_of_its_input_files_is_refused(data, capsys):
    before = digest(data)
    target = data / "stress_relaxation.txt"
    assert main(["card", str(data), "-o", str(target)]) == 1
    line = _one_error_line(capsys)
    assert str(target) in line and ".tmp" not in line
    assert digest(data) == before  # nothing lost, nothing added


def test_card_whose_report_would_replace_an_input_writes_nothing(tmp_path, capsys):
    # the loader goes by content, so a contact-angle table may be called x.report.txt; the
    # card x.json would put its report there
    named = tmp_path / "x.report.txt"
    shutil.copy(EXAMPLE / "contact_angles.csv", named)
    before = named.read_bytes()
    assert main(["card", str(named), "-o", str(tmp_path / "x.json")]) == 1
    assert str(named) in _one_error_line(capsys)
    assert named.read_bytes() == before
    assert not (tmp_path / "x.json").exists()  # all or nothing, checked before any work


def test_export_over_its_own_card_is_refused(card, capsys):
    before = card.read_bytes()
    assert main(["export-prony", str(card), "--format", "abaqus", "-o", str(card)]) == 1
    assert str(card) in _one_error_line(capsys)
    assert card.read_bytes() == before


def test_a_symlink_to_an_input_is_refused_and_other_symlinks_are_written_through(card, tmp_path,
                                                                              capsys):
    link = tmp_path / "link.csv"
    link.symlink_to(card)
    assert main(["export-prony", str(card), "--format", "csv", "-o", str(link)]) == 1
    assert str(link) in _one_error_line(capsys)
    target = tmp_path / "old.csv"
    target.write_text("old", encoding="utf-8")
    link2 = tmp_path / "through.csv"
    link2.symlink_to(target)
    assert main(["export-prony", str(card), "--format", "csv", "-o", str(link2)]) == 0
    assert link2.is_symlink()  # the link stays a link (documented in plgafit.atomic)
    assert target.read_text(encoding="utf-8").startswith("# Prony series export (CSV)")


def test_bad_output_paths_are_named_as_given(card, tmp_path, capsys):
    folder = tmp_path / "adir"
    folder.mkdir()
    assert main(["export-prony", str(card), "--format", "csv", "-o", str(folder)]) == 1
    line = _one_error_line(capsys)
    assert str(folder) in line and "folder" in line and ".tmp" not in line
    missing = tmp_path / "nope" / "p.csv"
    assert main(["export-prony", str(card), "--format", "csv", "-o", str(missing)]) == 1
    assert str(missing) in _one_error_line(capsys)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_folder_is_named(card, tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert main(["export-prony", str(card), "--format", "csv", "-o", str(ro / "p.csv")]) == 1
        line = _one_error_line(capsys)
        assert str(ro / "p.csv") in line and ".tmp" not in line
    finally:
        ro.chmod(0o700)


@pytest.mark.slow  # two whole card runs (2-4 s of the fast tier)
def test_rerun_with_outputs_inside_the_input_folder_skips_them(data, capsys):
    argv = ["card", str(data), "-o", str(data / "card.json")]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        # the first run also leaves its figures in the folder that the second run walks
        assert main([*argv, "--plot", str(data / "figs")]) == 0
        first = json.loads((data / "card.json").read_text(encoding="utf-8"))
        assert main(argv) == 0  # failed before: the walk read its own card.report.txt
    second = json.loads((data / "card.json").read_text(encoding="utf-8"))
    assert [i["path"] for i in second["inputs"]] == [i["path"] for i in first["inputs"]]
    assert len(second["inputs"]) == 9  # the nine measurement files of data/plga-dry
    capsys.readouterr()


def test_a_stray_file_in_a_folder_is_skipped_loudly_and_named_alone_is_an_error(data, capsys):
    notes = data / "notes.txt"
    notes.write_text("Specimen 3 was thicker than the others.\nOven door left open.\n",
                     encoding="utf-8")
    out = data.parent / "card.json"
    with warnings.catch_warnings():
        warnings.simplefilter("always", PlgafitWarning)  # shown by the CLI, not raised
        assert main(["card", str(data), "-o", str(out)]) == 0
    assert f"warning: {notes}: skipped" in capsys.readouterr().err
    card = json.loads(out.read_text(encoding="utf-8"))
    assert str(notes) in card["fits"]["skipped"]
    assert main(["fit-relaxation", str(notes)]) == 1
    line = _one_error_line(capsys)
    assert "notes.txt" in line and "--kind" in line
    # --kind PATH=KIND applies to that file: it is then read as that kind, and fails as one
    assert main(["card", str(data), "-o", str(out), "--kind",
                 f"{notes}=contact_angle"]) == 1
    assert "notes.txt" in _one_error_line(capsys)
    assert main(["card", str(data), "-o", str(out), "--kind", "creep"]) == 2
    assert "unknown kind 'creep'" in _one_error_line(capsys)


def test_an_unexpected_exception_is_one_line_and_writes_nothing(data, monkeypatch, capsys):
    import plgafit.pipeline

    def boom(*args, **kwargs):
        raise RecursionError("maximum recursion depth exceeded")

    monkeypatch.setattr(plgafit.pipeline, "card_report", boom)
    out = data.parent / "card.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        code = main(["card", str(data), "-o", str(out)])
    assert code != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [e for e in err if e.startswith("plgafit:")] and len(err) == 1
    assert "internal error in 'card'" in err[0] and "RecursionError" in err[0]
    assert not out.exists() and not out.with_suffix(".report.txt").exists()


# issue 10 §1: output safety under a full disk, a refused folder, a kill, and a second writer
def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir()
                  if p.name.endswith(".tmp") or p.name.startswith(".plgafit-journal"))


@pytest.mark.parametrize(("where", "error"), [
    ("os.fsync", OSError(errno.ENOSPC, "No space left on device")),
    ("os.fchmod", PermissionError(errno.EACCES, "Permission denied")),
])
def test_a_full_disk_or_a_refused_folder_names_the_path_and_keeps_the_old_file(
        card, tmp_path, capsys, monkeypatch, where, error):
    # the failures of a real disk, raised where the OS raises them: the temporary file goes, the
    # old export stays byte for byte, and the message names the path as given (as root, a real
    # read-only folder cannot be made, hence the refused chmod of the new file)
    out = tmp_path / "p.csv"
    assert main(["export-prony", str(card), "--format", "csv", "-o", str(out)]) == 0
    before = out.read_bytes()
    module, name = where.split(".")

    def fail(*args, **kwargs):
        raise error

    monkeypatch.setattr(f"{module}.{name}", fail)
    assert main(["export-prony", str(card), "--format", "abaqus", "-o", str(out)]) == 1
    line = _one_error_line(capsys)
    assert str(out) in line and error.strerror in line and ".tmp" not in line
    assert out.read_bytes() == before and _leftovers(tmp_path) == []


_WRITER = """
import sys
from plgafit.atomic import write_bytes_atomic
target, fill, n = sys.argv[1], sys.argv[2].encode(), int(sys.argv[3])
for i in range(n):
    write_bytes_atomic(target, fill * (1 << 20) + str(i).encode())
"""


def _writer(target, fill: str, n: int):
    return subprocess.Popen([sys.executable, "-c", _WRITER, str(target), fill, str(n)])


def _whole(data: bytes) -> bool:
    """One writer's complete output: 1 MiB of one letter, then its counter."""
    head, tail = data[: 1 << 20], data[1 << 20:]
    return len(set(head)) == 1 and tail.isdigit()


@pytest.mark.slow
def test_a_write_killed_at_any_moment_leaves_the_old_file_or_a_whole_new_one(tmp_path):
    # SIGKILL gives no chance to clean up: the target must still be one whole version (the
    # rename is atomic); a hidden temporary file and a journal may stay behind until the next
    # write into the folder
    target = tmp_path / "card.json"
    target.write_bytes(b"o" * (1 << 20) + b"0")
    for delay in np.linspace(0.05, 0.6, 12):
        proc = _writer(target, "n", 1000)
        time.sleep(float(delay))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        assert _whole(target.read_bytes()), f"a torn file after a kill at {delay:.2f} s"
    # the next write recovers what the kills left: no temporary file, no journal (O7)
    from plgafit.atomic import write_bytes_atomic

    write_bytes_atomic(target, b"o" * (1 << 20) + b"1")
    assert _leftovers(tmp_path) == []


@pytest.mark.slow
def test_two_writers_of_one_file_never_interleave(tmp_path):
    target = tmp_path / "card.json"
    procs = [_writer(target, fill, 60) for fill in "ab"]
    seen = set()
    while any(p.poll() is None for p in procs):
        if target.exists():
            data = target.read_bytes()
            assert _whole(data), "a reader saw a mixture of two writers"
            seen.add(data[:1])
    assert all(p.returncode == 0 for p in procs)
    assert _whole(target.read_bytes()) and seen <= {b"a", b"b"}


def test_a_failed_fit_leaves_a_failure_report_and_no_card(data, capsys):
    # BAD_INPUTS.md O3: a relaxation whose modulus never changes cannot be fitted; the card run
    # says so in one line, writes a report naming every input and the reason, and no card.
    rows = "".join(f"{step},{t},0.045,3.0,1.5,{T}\n"
                   for step, T in (("A", 40.0), ("B", 45.0)) for t in range(1, 21))
    (data / "stress_relaxation.txt").unlink()
    (data / "flat_relaxation.csv").write_text(
        "# plgafit tidy csv v1\n# kind: stress_relaxation\n"
        "step,time [s],stress [MPa],strain [%],modulus [MPa],temperature [°C]\n" + rows,
        encoding="utf-8")
    out = data.parent / "out" / "card.json"
    out.parent.mkdir()
    before = digest(data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        code = main(["card", str(data), "-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1
    assert "E(t) is constant" in err[0] and "card.report.txt" in err[0]
    assert not out.exists()
    report = out.with_suffix(".report.txt").read_text(encoding="utf-8")
    assert "NOT written" in report and "E(t) is constant" in report
    # every input file is named with its hash, as the card would have recorded it
    for p in sorted(data.iterdir()):
        if p.suffix == ".md" or p.name == "truth.json":
            continue  # the folder's README and truth are not measurements (the walk skips them)
        assert f"{p}: " in report and hashlib.sha256(p.read_bytes()).hexdigest() in report
    assert digest(data) == before  # inputs untouched
