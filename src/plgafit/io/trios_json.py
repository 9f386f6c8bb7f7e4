"""TA Instruments TRIOS JSON export, TRIOS 5 and later (FORMATS.md §1.4).

The official schema (``TRIOSJSONExportSchema.json``) puts the data in ``Results``: one or two data
sets (``Original`` and/or ``Processed``/``Latest``), each with ``ResultsSteps``, ``ColumnHeaders``
(key → ``DisplayName``, ``Unit.Name``) and ``Rows`` (objects keyed by column key, linked to a step
by ``Results Step Id`` or, in other TRIOS versions, ``Procedure Step Id``). The unit always comes
from ``Unit.Name``: keys are ``DisplayName_Unit`` but units hold ``/`` and names hold ``(``, so a
key is never split. ``Original`` is preferred when it is ``Unmodified``; otherwise the edited data
set is read and a warning says so.

This is plain ``json``: the rows are a list of flat objects, and a schema-generated class tree
(tadatakit) would add a dependency and memory for no gain in what plgafit reads.
"""

from __future__ import annotations

import json

import numpy as np

from plgafit.io._table import ArrayBlock
from plgafit.io._text import TextFile
from plgafit.io.detect import geometry_from
from plgafit.io.parsed import ParsedFile, RawStep

NAME = "trios_json"
_LINKS = ("Results Step Id", "Procedure Step Id")


def sniff(text: TextFile) -> bool:
    """A JSON document that mentions the TRIOS schema or its ``Results``/``ResultsSteps``."""
    head = text.data[:8192].lstrip()
    return head.startswith(b"{") and (b"TRIOSJSONExportSchema" in head
                                      or text.data.find(b"ResultsSteps", 0, 1 << 20) >= 0)


def read(text: TextFile) -> ParsedFile:
    """Pick the data set, split its rows by step, keep names and units per column."""
    try:
        doc = json.loads(text.data[:])
    except json.JSONDecodeError as exc:
        raise text.error(f"invalid JSON: {exc.msg}", line=exc.lineno,
                         column_index=exc.colno, expected="a TRIOS JSON export") from None
    except RecursionError:
        raise text.error("JSON nested too deeply to be an export (over ~1000 levels)",
                         expected="a TRIOS JSON export") from None
    if not isinstance(doc, dict) or "Results" not in doc:
        raise text.error("JSON without 'Results'", expected="a TRIOS JSON export (Results, "
                         "Procedure, Sample)")
    results = doc["Results"]
    name, dataset = _choose(results)
    pointer = f"{text.path}#/Results/{name}/Rows"
    configs = (doc.get("Procedure", {}).get("Configuration", {}) or {}).get(
        "InstrumentConfigurations", []) or [{}]
    inst = configs[0] if configs else {}
    geometry = inst.get("Geometry")
    geometry_name = geometry.get("Name") if isinstance(geometry, dict) else geometry
    pf = ParsedFile(
        text=text, path=str(text.path), sha256=text.digest, size=text.size, format=NAME,
        encoding=text.encoding, steps=[], instrument=inst.get("Type"), software="TRIOS",
        software_version=None, sample=(doc.get("Sample") or {}).get("Name"),
        geometry=geometry_from(inst.get("Type"), str(geometry_name or "")),
        run_date=doc.get("StartTime"),
    )
    classification = (dataset.get("Classification") or {}).get("Id")
    if classification and classification != "Unmodified":
        pf.warnings.append(f"data set '{name}' is classified '{classification}': it may include "
                           "edits made in TRIOS")
    headers = dataset.get("ColumnHeaders") or {}
    keys = [k for k in headers if k not in _LINKS]
    names = [str(headers[k].get("DisplayName", k)) for k in keys]
    units = [str((headers[k].get("Unit") or {}).get("Name", "")) for k in keys]
    rows = dataset.get("Rows") or []
    link = next((lk for lk in _LINKS if rows and lk in rows[0]), None)
    steps = dataset.get("ResultsSteps") or []
    titles = {s.get("Id"): s.get("Name", "") for s in steps}
    groups: dict[object, list[int]] = {}
    for k, row in enumerate(rows):
        groups.setdefault(row.get(link) if link else None, []).append(k)
    for step_id, idx in groups.items():
        cells = [[rows[k].get(key) for k in idx] for key in keys]
        block = ArrayBlock(pointer, names, cells, np.asarray(idx, dtype=np.int64),
                           first_line=idx[0] if idx else 0)
        pf.steps.append(RawStep(name=titles.get(step_id, str(step_id or "step")), block=block,
                                units=units))
    return pf


def _choose(results: dict) -> tuple[str, dict]:
    original = results.get("Original")
    if isinstance(original, dict) and (original.get("Classification") or {}).get("Id") == \
            "Unmodified":
        return "Original", original
    for name in ("Processed", "Latest", "Original"):
        if isinstance(results.get(name), dict):
            return name, results[name]
    for name, value in results.items():
        if isinstance(value, dict) and "Rows" in value:
            return name, value
    return "?", {}
