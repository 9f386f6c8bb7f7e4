"""Nothing lost (issue 18 §1; BAD_INPUTS.md F15, O4-O7): outputs only onto regular files that are
not inputs under any route, own outputs known by something a lab file cannot hold by accident,
and the outputs of one command all or none, even across a kill between two renames.

Each test is the smallest reproduction of a way a user's file was destroyed or a command hung;
each failed before its fix.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import subprocess
import sys
import warnings

import pytest

from plgafit.atomic import JOURNAL, MANIFEST, is_own_output, write_all_atomic
from plgafit.cli import main
from plgafit.errors import PlgafitWarning
from tests.conftest import digest


def _error(capsys) -> str:
    err = [e for e in capsys.readouterr().err.splitlines() if e.startswith("plgafit: error:")]
    assert len(err) == 1, err
    return err[0]



@pytest.fixture
def card(tmp_path, data):
    path = tmp_path / "card.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        assert main(["card", str(data), "-o", str(path)]) == 0
    return path


@pytest.mark.slow  # a whole report with its tables (2-4 s of the fast tier)
def test_O6_report_tables_into_the_cards_data_folder_keep_the_raw_files(card, data, tmp_path,
                                                                         capsys):
    # the tables folder was the card's data folder: contact_angles.csv (raw drops) was replaced
    # by the report's table of that name, exit 0
    before = digest(data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        code = main(["report", str(card), "-o", str(tmp_path / "r.html"), "--tables", str(data)])
    assert code == 1
    line = _error(capsys)
    assert "contact_angles.csv" in line and "input" in line, line
    assert digest(data) == before and not (tmp_path / "r.html").exists()


def test_O6_fit_healing_plot_onto_its_own_times_file_is_refused(tmp_path, capsys):
    times = tmp_path / "t.csv"
    times.write_text("temperature [°C],time [s]\n45,9000\n55,2100\n65,600\n", encoding="utf-8")
    before = times.read_bytes()
    code = main(["fit-healing", str(times), "--a0", "5um", "--b0", "14um", "--H0", "50um",
                 "--level", "table", "--plot", str(times)])
    assert code == 1 and str(times) in _error(capsys)
    assert times.read_bytes() == before


@pytest.mark.parametrize("kind", ["fifo", "socket"])
def test_O6_an_output_onto_a_fifo_or_a_socket_is_refused_and_stays_what_it_was(card, tmp_path,
                                                                               capsys, kind):
    # -o onto a device or a FIFO replaced it with a regular file (as root, /dev/full too)
    target = tmp_path / kind
    if kind == "fifo":
        os.mkfifo(target)
    else:
        server = socket.socket(socket.AF_UNIX)
        server.bind(str(target))
    try:
        code = main(["export-prony", str(card), "--format", "csv", "-o", str(target)])
        assert code == 1 and "not a regular file" in _error(capsys)
        is_kind = os.path.stat.S_ISFIFO if kind == "fifo" else os.path.stat.S_ISSOCK
        assert is_kind(os.lstat(target).st_mode)
    finally:
        if kind == "socket":
            server.close()


def test_O5_a_lab_file_that_mentions_the_marker_phrase_is_read_and_never_written_over(
        data, tmp_path, capsys):
    # "written by plgafit" in a lab file's first 4 KiB made it plgafit's own: card dropped it
    # as an input without a word, and -o onto it replaced it
    drops = data / "contact_angles.csv"
    text = drops.read_text(encoding="utf-8")
    drops.write_text("# note: this file was not written by plgafit\n" + text, encoding="utf-8")
    assert not is_own_output(drops)
    before = digest(data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        assert main(["card", str(data), "-o", str(tmp_path / "c.json")]) == 0
        assert main(["card", str(data), "-o", str(drops)]) == 1
    assert "contact_angles.csv" in _error(capsys)
    card = json.loads((tmp_path / "c.json").read_text(encoding="utf-8"))
    assert "contact_angles.csv" in {os.path.basename(i["path"]) for i in card["inputs"]}
    assert digest(data) == before


def test_O5_an_own_output_is_known_by_the_manifest_and_a_changed_one_is_the_users(tmp_path):
    out = tmp_path / "notes.txt"
    write_all_atomic([(out, b"a plgafit table\n")])
    manifest = json.loads((tmp_path / MANIFEST).read_text(encoding="utf-8"))
    assert manifest["files"] == {"notes.txt": hashlib.sha256(b"a plgafit table\n").hexdigest()}
    assert is_own_output(out)
    out.write_text("edited by hand\n", encoding="utf-8")  # now the user's: never replaced
    assert not is_own_output(out)


def test_O4_output_onto_a_hard_link_of_a_file_in_an_input_folder_is_refused(data, tmp_path,
                                                                            capsys):
    link = tmp_path / "elsewhere.csv"
    os.link(data / "contact_angles.csv", link)
    before = link.read_bytes()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlgafitWarning)
        assert main(["card", str(data), "-o", str(link)]) == 1
    assert "inputs" in _error(capsys)
    assert link.read_bytes() == before


_KILLED = """
import os, sys
from plgafit import atomic
real, calls = os.replace, []
stop = sys.argv[2]
def replace(src, dst):
    calls.append(str(dst))
    if stop == "after-first-rename" and len([c for c in calls if "journal" not in c]) == 2:
        os._exit(9)  # a kill: no cleanup of any kind
    real(src, dst)
    if stop == "after-writing-journal" and "journal" in str(dst):
        os._exit(9)
os.replace = replace
folder = sys.argv[1]
atomic.write_all_atomic([(f"{folder}/card.json", b'{"new": 1}'),
                         (f"{folder}/card.report.txt", b"new report")])
"""


@pytest.mark.parametrize("stop", ["after-first-rename", "after-writing-journal"])
def test_O7_a_write_killed_between_renames_is_finished_or_undone_by_the_next_run(tmp_path, stop):
    # a kill after the first rename left a new card beside an old report, and up to 9 hidden
    # temporary files: the next write into the folder finishes a committed write, or removes
    # the temporaries of one that never committed
    (tmp_path / "card.json").write_bytes(b'{"old": 1}')
    (tmp_path / "card.report.txt").write_bytes(b"old report")
    proc = subprocess.run([sys.executable, "-c", _KILLED, str(tmp_path), stop], check=False)
    assert proc.returncode == 9
    assert list(tmp_path.glob(JOURNAL.format("*")))  # the killed write left its journal
    write_all_atomic([(tmp_path / "other.txt", b"x")])  # any later write into the folder
    names = sorted(p.name for p in tmp_path.iterdir())
    assert [n for n in names if n.endswith(".tmp") or "journal" in n] == []
    card = (tmp_path / "card.json").read_bytes()
    report = (tmp_path / "card.report.txt").read_bytes()
    if stop == "after-first-rename":
        assert (card, report) == (b'{"new": 1}', b"new report")  # committed: finished
    else:
        # killed right after the first journal (state "writing"): nothing was committed
        assert (card, report) == (b'{"old": 1}', b"old report")


_HANG = """
import sys
from plgafit.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("what", ["fifo", "/dev/zero", "/dev/urandom", "big"])
def test_F15_a_card_that_is_not_a_regular_file_or_is_too_big_is_refused_at_once(tmp_path, what):
    # a FIFO as a card blocked forever; /dev/zero was read until memory ran out
    if what == "fifo":
        path = tmp_path / "card.json"
        os.mkfifo(path)
    elif what == "big":
        path = tmp_path / "card.json"
        with open(path, "wb") as fh:
            fh.truncate(17 << 20)  # sparse: 17 MiB of zeros, over the 16 MiB cap
    else:
        path = what
    # the run is a child so that a regression hangs only it: 120 s is a hang guard, never a
    # speed bound (the refusal needs one fstat)
    proc = subprocess.run([sys.executable, "-c", _HANG, "validate-card", str(path)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 1, proc.stderr
    line = proc.stderr.strip()
    assert line.startswith(f"plgafit: error: {path}:") and "\n" not in line, line
    assert ("not a regular file" in line) if what != "big" else ("16 MiB" in line)


@pytest.mark.parametrize("flag", ["--history", "--table"])
def test_F15_a_fifo_as_a_history_or_a_table_is_refused(tmp_path, flag):
    fifo = tmp_path / "in.csv"
    os.mkfifo(fifo)
    argv = ["heal", "--gamma-over-eta", "1e-12", "--a0", "2.5um", "--b0", "7um", "--H0", "25um",
            flag, str(fifo)]
    if flag == "--table":
        argv += ["--temperature", "50", "--level", "table"]
    proc = subprocess.run([sys.executable, "-c", _HANG, *argv], capture_output=True, text=True,
                          timeout=120, check=False)  # a hang guard, as above
    assert proc.returncode in (1, 2) and "not a regular file" in proc.stderr, proc.stderr


def test_O8_a_name_that_starts_like_a_formula_stays_text_in_the_csv_and_the_workbook(tmp_path):
    # a film name starting with '=' became a live formula in tables.xlsx
    import io
    from types import SimpleNamespace

    import openpyxl
    import pandas as pd

    from plgafit.report import table_files

    names = ["=HYPERLINK(\"http://x\")", "+1", "-2+3", "@SUM(A1)", "film A"]
    rep = SimpleNamespace(tables={"inputs": pd.DataFrame({"file": names, "E [MPa]": 1.0})})
    files = dict(table_files(rep, tmp_path))
    book = openpyxl.load_workbook(io.BytesIO(files[tmp_path / "tables.xlsx"]))
    cells = [c for c in book.active["A"][1:]]
    assert [c.data_type for c in cells] == ["s"] * 5  # text, never 'f' (a formula)
    assert [c.value for c in cells] == ["'" + n for n in names[:4]] + ["film A"]
    csv = files[tmp_path / "inputs.csv"].decode("utf-8").splitlines()
    assert [line.split(",")[0] for line in csv[2:4]] == ["\"'=HYPERLINK(\"\"http://x\"\")\"", "'+1"]
    assert book.active["B"][1].value == 1.0  # numbers stay numbers


def test_F15_a_card_string_of_megabytes_is_refused_before_it_is_parsed(tmp_path, example):
    # reading a card cost ~120 bytes per character of a long string: a 15 MB name peaked at
    # 1.8 GB. Now a string over 65,536 characters is refused by the pre-parse scan, which a
    # child capped at 1 GiB of address space survives
    import json
    import resource

    card = example.card()
    card["generator"]["name"] = "x" * 15_000_000
    path = tmp_path / "card.json"
    path.write_text(json.dumps(card), encoding="utf-8")

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))

    proc = subprocess.run([sys.executable, "-c", _HANG, "validate-card", str(path)],
                          capture_output=True, text=True, timeout=120, check=False,
                          preexec_fn=cap, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    assert proc.returncode == 1, proc.stderr
    assert "a string of 15,000,000 characters" in proc.stderr and "at most 65,536" in proc.stderr
