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

from plgafit.errors import LoaderError
from plgafit.io._cells import ArrayBlock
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
    """Pick the data set, split its rows by step, keep names and units per column.

    The data set (its ``ColumnHeaders``, ``Rows`` and ``ResultsSteps``) must have the schema's
    types: a node of another type is an error naming its JSON pointer. Metadata of another
    type (sample, instrument configuration, start time) is treated as absent.
    """
    try:
        doc = json.loads(text.data[:], parse_int=_integer)
    except json.JSONDecodeError as exc:
        raise text.error(f"invalid JSON: {exc.msg}", line=exc.lineno,
                         column_index=exc.colno, expected="a TRIOS JSON export") from None
    except RecursionError:
        raise text.error("JSON nested too deeply to be an export (over ~1000 levels)",
                         expected="a TRIOS JSON export") from None
    if not isinstance(doc, dict) or "Results" not in doc:
        raise text.error("JSON without 'Results'", expected="a TRIOS JSON export (Results, "
                         "Procedure, Sample)")
    results = _node(text, doc["Results"], dict, "/Results")
    name, dataset = _choose(results)
    where = f"/Results/{name}"
    pointer = f"{text.path}#{where}/Rows"
    procedure = _meta(doc.get("Procedure"), dict)
    configs = _meta(_meta(procedure.get("Configuration"), dict).get(
        "InstrumentConfigurations"), list)
    inst = _meta(configs[0] if configs else None, dict)
    geometry = inst.get("Geometry")
    geometry_name = geometry.get("Name") if isinstance(geometry, dict) else geometry
    pf = ParsedFile(
        text=text, path=str(text.path), sha256=text.digest, size=text.size, format=NAME,
        encoding=text.encoding, steps=[], instrument=_text_or_none(inst.get("Type")),
        software="TRIOS", software_version=None,
        sample=_text_or_none(_meta(doc.get("Sample"), dict).get("Name")),
        geometry=geometry_from(_text_or_none(inst.get("Type")),
                               _text_or_none(geometry_name) or ""),
        run_date=_text_or_none(doc.get("StartTime")),
    )
    classification = _meta(dataset.get("Classification"), dict).get("Id")
    if classification and classification != "Unmodified":
        pf.warnings.append(f"data set '{name}' is classified '{classification}': it may include "
                           "edits made in TRIOS")
    headers = _node(text, dataset.get("ColumnHeaders") or {}, dict, f"{where}/ColumnHeaders")
    keys = [k for k in headers if k not in _LINKS]
    names, units = [], []
    for k in keys:
        header = _node(text, headers[k], dict, f"{where}/ColumnHeaders/{k}")
        unit = _node(text, header.get("Unit") or {}, dict, f"{where}/ColumnHeaders/{k}/Unit")
        names.append(str(header.get("DisplayName", k)))
        units.append(str(unit.get("Name", "")))
    rows = _node(text, dataset.get("Rows") or [], list, f"{where}/Rows")
    for k, row in enumerate(rows):
        _node(text, row, dict, f"{where}/Rows/{k}")
    link = next((lk for lk in _LINKS if rows and lk in rows[0]), None)
    steps = _node(text, dataset.get("ResultsSteps") or [], list, f"{where}/ResultsSteps")
    titles = {}
    for k, step in enumerate(steps):
        step = _node(text, step, dict, f"{where}/ResultsSteps/{k}")
        titles[_step_key(text, step.get("Id"), f"{where}/ResultsSteps/{k}/Id")] = step.get(
            "Name", "")
    groups: dict[object, list[int]] = {}
    for k, row in enumerate(rows):
        step_id = _step_key(text, row.get(link), f"{where}/Rows/{k}/{link}") if link else None
        groups.setdefault(step_id, []).append(k)
    for step_id, idx in groups.items():
        cells = [[rows[k].get(key) for k in idx] for key in keys]
        block = ArrayBlock(pointer, names, cells, np.asarray(idx, dtype=np.int64),
                           first_line=idx[0] if idx else 0)
        pf.steps.append(RawStep(name=str(titles.get(step_id, step_id or "step")), block=block,
                                units=units))
    return pf


def _integer(literal: str) -> int | float:
    """A JSON integer. One of over 300 digits is beyond any double (and Python refuses to
    convert more than 4300 digits to an int): it is read as the float it is, inf, and refused
    where it is used."""
    return int(literal) if len(literal) <= 300 else float(literal)


_TYPE_NAMES = {dict: "an object", list: "an array", str: "a string"}


def _json_type(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    return _TYPE_NAMES.get(type(value), type(value).__name__)


def _node(text: TextFile, value, kind: type, pointer: str):
    """``value`` if it is of ``kind``; else an error naming the JSON pointer."""
    if isinstance(value, kind):
        return value
    raise LoaderError(f"{text.path}#{pointer}", f"{_json_type(value)} where the TRIOS schema has "
                      f"{_TYPE_NAMES[kind]}", expected="a TRIOS JSON export")


def _meta(value, kind: type):
    """A metadata node, or an empty one of its type when it is missing or of another type."""
    return value if isinstance(value, kind) else kind()


def _text_or_none(value) -> str | None:
    """A metadata text; anything else is treated as absent."""
    return value if isinstance(value, str) else None


def _step_key(text: TextFile, value, pointer: str):
    """A step id (a string or a number, as TRIOS writes them)."""
    if value is None or isinstance(value, str | int | float):
        return value
    raise LoaderError(f"{text.path}#{pointer}", f"step id is {_json_type(value)}",
                      expected="a string (the step's Id)")


def _choose(results: dict) -> tuple[str, dict]:
    original = results.get("Original")
    if isinstance(original, dict) and _meta(original.get("Classification"), dict).get("Id") == \
            "Unmodified":
        return "Original", original
    for name in ("Processed", "Latest", "Original"):
        if isinstance(results.get(name), dict):
            return name, results[name]
    for name, value in results.items():
        if isinstance(value, dict) and "Rows" in value:
            return name, value
    return "?", {}
