"""Outputs never replace an input, re-runs skip their own outputs, and every error names the
path the user gave (BAD_INPUTS.md O4, O5; issue 8 §3 "Data lost")."""

import hashlib
import json
import os
import shutil
import warnings

import pytest

from plgafit.cli import main
from plgafit.errors import PlgafitWarning
from tests.conftest import EXAMPLE


def _digest(folder):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def data(tmp_path):
    """A private copy of the example folder (the tests write into it)."""
    folder = tmp_path / "in"
    shutil.copytree(EXAMPLE, folder)
    return folder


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
    before = _digest(data)
    target = data / "stress_relaxation.txt"
    assert main(["card", str(data), "-o", str(target)]) == 1
    line = _one_error_line(capsys)
    assert str(target) in line and ".tmp" not in line
    assert _digest(data) == before  # nothing lost, nothing added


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
