"""The normal form of the outputs pinned across a restructuring (tests/data/pinned/README.md).

What may change between two builds of the same physics is taken out: the creation time, the
versions of plgafit and its libraries, the folder the inputs were read from and the path from the
card to them.
"""

from __future__ import annotations

import math
from pathlib import Path

#: Keys whose values are a time, a version or where the card was written: not part of the answer.
UNPINNED = frozenset({"created", "from_card", "generator", "versions", "written_by"})
#: Keys of a least-squares solver's own trace: which stopping test fired, after how many calls.
#: Other versions of scipy stop at another point within the same tolerances.
SOLVER_TRACE = frozenset({"message", "nfev", "njev", "nit", "optimality", "status"})


def normal(node, root: str, drop: frozenset = UNPINNED):
    """``node`` without the keys ``drop`` and with every path under ``root`` made relative."""
    if isinstance(node, dict):
        return {k: normal(v, root, drop) for k, v in node.items() if k not in drop}
    if isinstance(node, list):
        return [normal(v, root, drop) for v in node]
    if isinstance(node, str) and node.startswith(root):
        return "<data>/" + Path(node).relative_to(root).as_posix()
    return node


def differences(new, old, rtol: float, where: str = "") -> list[str]:
    """Every JSON pointer at which ``new`` and ``old`` differ: structure and text exactly, numbers
    to the relative tolerance ``rtol``, a correlation (bounded by 1, and zero to rounding for
    independent groups) to the absolute tolerance ``rtol``."""
    if isinstance(old, dict) and isinstance(new, dict):
        out = [f"{where}/{k}: missing" for k in old if k not in new]
        out += [f"{where}/{k}: not in the pinned output" for k in new if k not in old]
        for k in old.keys() & new.keys():
            out += differences(new[k], old[k], rtol, f"{where}/{k}")
        return out
    if isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            return [f"{where}: {len(new)} items, pinned {len(old)}"]
        return [d for i, (a, b) in enumerate(zip(new, old, strict=True))
                for d in differences(a, b, rtol, f"{where}/{i}")]
    both_numbers = all(isinstance(x, (int, float)) and not isinstance(x, bool)
                       for x in (new, old))
    atol = rtol if where.endswith("/correlation") else 0.0
    if both_numbers and math.isclose(new, old, rel_tol=rtol, abs_tol=atol):
        return []
    return [] if new == old else [f"{where}: {new!r}, pinned {old!r}"]
