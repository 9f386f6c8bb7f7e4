"""Print pip constraints pinning every direct dependency at the lowest version its range allows.

Read from ``pyproject.toml`` (the dependencies and every optional extra), so the ranges CI tests
are the ranges users install from. Each requirement must have a lower bound (``>=`` or ``==``);
one without is an error, since "any version" cannot be tested.

Usage: ``python .ci/lowest_constraints.py [pyproject.toml] > constraints.txt``
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.version import Version


def lowest_pins(pyproject: Path) -> list[str]:
    """One ``name==version`` line per distinct direct requirement of ``pyproject``."""
    project = tomllib.loads(pyproject.read_text(encoding="utf-8"))["project"]
    specs = list(project.get("dependencies", []))
    for extra in project.get("optional-dependencies", {}).values():
        specs.extend(extra)
    pins: dict[str, str] = {}
    for text in specs:
        req = Requirement(text)
        lows = [s.version for s in req.specifier if s.operator in (">=", "==", "~=")]
        if not lows:
            raise SystemExit(f"{pyproject}: {text!r} has no lower bound; give it one")
        low = str(max(lows, key=Version))
        if pins.setdefault(req.name.lower(), low) != low:
            raise SystemExit(f"{pyproject}: {req.name} has two lower bounds, "
                             f"{pins[req.name.lower()]} and {low}")
    return [f"{name}=={version}" for name, version in sorted(pins.items())]


if __name__ == "__main__":
    path = Path(sys.argv[1] if len(sys.argv) > 1 else "pyproject.toml")
    sys.stdout.write("".join(line + "\n" for line in lowest_pins(path)))
