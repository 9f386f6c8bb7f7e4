"""Every document the code cites is in the repository's docs/, with the section or row cited.

The code, tests and notebooks cite PHYSICS.md §N, FORMATS.md §N.M, HEALING_NUMERICS.md,
BAD_INPUTS.md rows (F1, V2, N3, O4, ...) and CARD.md; a clone must be able to follow each one.
"""

import re
import warnings
from pathlib import Path

import pytest

from plgafit.errors import PlgafitWarning

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
CITING = sorted([*(ROOT / "src").rglob("*.py"), *(ROOT / "tests").rglob("*.py"),
                 *(ROOT / "notebooks").glob("*.ipynb"), *(ROOT / "benchmarks").rglob("*.py"),
                 *DOCS.glob("*.md"), ROOT / "README.md"])
CITED = re.compile(r"((?:[\w.-]+/)*)\b([A-Z][A-Z_]+)\.md\b")
SECTION = re.compile(r"\b(PHYSICS|FORMATS)\.md,? §§?(\d+(?:\.\d+)?)")
ROW = re.compile(r"\bBAD_INPUTS(?:\.md)?,? ([A-Z]\d+)(?:\s*[-–]\s*[A-Z]?(\d+))?")


def _texts():
    for path in CITING:
        yield path, path.read_text(encoding="utf-8")


def _sections(name: str) -> set[str]:
    """Numbered headings (``## 3.``, ``### 4.1``) and numbered items (``- **7.14**``)."""
    text = (DOCS / f"{name}.md").read_text("utf-8")
    heads = re.findall(r"^#+ (\d+(?:\.\d+)?)[. ]", text, flags=re.M)
    items = re.findall(r"^- \*\*(\d+\.\d+)\*\*", text, flags=re.M)
    return {*heads, *items}


def test_every_cited_document_is_in_docs():
    # a bare name is a document of docs/ or one beside the file citing it; a name with a
    # folder is that file of the repository
    def found(p: Path, folder: str, name: str) -> bool:
        if folder and folder != "docs/":
            return (ROOT / folder / f"{name}.md").exists()
        return (DOCS / f"{name}.md").exists() or (p.parent / f"{name}.md").exists()

    missing = {(p.relative_to(ROOT).as_posix(), f"{folder}{name}") for p, text in _texts()
               for folder, name in CITED.findall(text)
               if name != "README" and not found(p, folder, name)}
    assert not missing, sorted(missing)


@pytest.mark.parametrize("doc", ["PHYSICS", "FORMATS"])
def test_every_cited_section_exists(doc):
    have = _sections(doc)
    assert have, f"{doc}.md has no numbered sections"
    cited = {(p.relative_to(ROOT).as_posix(), s) for p, text in _texts()
             for d, s in SECTION.findall(text) if d == doc}
    missing = sorted((where, s) for where, s in cited if s not in have)
    assert not missing, missing


def test_every_cited_bad_input_row_exists():
    rows = set(re.findall(r"^\| ([A-Z]\d+) \|", (DOCS / "BAD_INPUTS.md").read_text("utf-8"),
                          flags=re.M))
    assert {"F1", "V1", "O1"} <= rows
    missing = set()
    for p, text in _texts():
        for first, last in ROW.findall(text):
            names = [first] if not last else \
                [f"{first[0]}{i}" for i in range(int(first[1:]), int(last) + 1)]
            missing |= {(p.relative_to(ROOT).as_posix(), n) for n in names if n not in rows}
    assert not missing, sorted(missing)


def test_every_bad_input_row_names_tests_that_exist():
    # issue 10: each BAD_INPUTS.md row is referenced by a test. Each row's "Tests:" entry names
    # test functions (a trailing * is a prefix) or test files; every name must exist under tests/,
    # so a renamed or deleted test fails here rather than leaving a row without one.
    defined = {m for p in (ROOT / "tests").rglob("test_*.py")
               for m in re.findall(r"^def (test_\w+)", p.read_text("utf-8"), flags=re.M)}
    files = {p.relative_to(ROOT).as_posix() for p in (ROOT / "tests").rglob("test_*.py")}
    names = {p.name for p in (ROOT / "tests").rglob("test_*.py")}
    problems = []
    for line in (DOCS / "BAD_INPUTS.md").read_text("utf-8").splitlines():
        row = re.match(r"^\| ([A-Z]\d+) \|", line)
        if not row:
            continue
        entry = re.search(r"Tests?: (.*?)(?:\|\s*$)", line)
        cited = re.findall(r"`([^`]+)`", entry.group(1)) if entry else []
        refs = [c for c in cited if c.startswith(("test_", "tests/"))]
        if not refs:
            problems.append(f"{row.group(1)}: names no test")
        for ref in refs:
            found = (any(d.startswith(ref[:-1]) for d in defined) if ref.endswith("*")
                     else ref in defined or ref in files or ref in names)
            if not found:
                problems.append(f"{row.group(1)}: no test {ref}")
    assert not problems, problems


def test_the_readme_python_examples_run(monkeypatch):
    # each ```python block of the README, run from the repository root as a user would paste it
    monkeypatch.chdir(ROOT)
    blocks = re.findall(r"^```python\n(.*?)^```", (ROOT / "README.md").read_text("utf-8"),
                        flags=re.M | re.S)
    assert len(blocks) >= 2
    for block in blocks:
        namespace = {}
        with warnings.catch_warnings():
            # the example data hold no loss peak at 50-65 °C, which characterize reports
            warnings.simplefilter("ignore", PlgafitWarning)
            exec(compile(block, "README.md", "exec"), namespace)
    # the last block's answer: 85 % healed at 50 °C takes longer than 50 % (a physics order)
    t50, t85 = (h["t_s"] for h in namespace["result"].summary()["healing"])
    assert 0 < t50 < t85
