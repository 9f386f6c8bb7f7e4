"""One-way imports (STYLE.md): a module imports only from lower layers or its own package.

    __main__
    cli
    pipeline | plotting
    fitting | export | healing | synth
    io | models | card
    errors, units, constants, types, atomic, vocabulary

Read from the source with ast, so a violation fails here before it becomes a cycle.
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "plgafit"
LAYERS = [
    {"errors", "units", "constants", "types", "atomic", "vocabulary"},
    {"io", "models", "card"},
    {"fitting", "export", "healing", "synth"},
    {"pipeline", "plotting"},
    {"cli"},
    {"__main__"},
]
LEVEL = {name: i for i, names in enumerate(LAYERS) for name in names}


def _top(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if parts[0] == "plgafit" and len(parts) > 1 else None


def _imports(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.lineno, node.module
            if node.module == "plgafit":
                for alias in node.names:
                    yield node.lineno, f"plgafit.{alias.name}"


FILES = sorted(p for p in SRC.rglob("*.py") if p.name != "__init__.py" or p.parent != SRC)


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(SRC)) for p in FILES])
def test_imports_go_down_the_layers(path):
    rel = path.relative_to(SRC)
    own = rel.parts[0].removesuffix(".py")
    assert own in LEVEL, f"{rel}: module not assigned to a layer in this test"
    for lineno, module in _imports(path):
        other = _top(module)
        if other is None or other == own or other == "__version__":
            continue
        assert other in LEVEL, f"{rel}:{lineno}: imports unknown plgafit.{other}"
        assert LEVEL[other] < LEVEL[own] or (LEVEL[own] == 0 and LEVEL[other] == 0), (
            f"{rel}:{lineno}: layer {LEVEL[own]} module imports plgafit.{other} "
            f"(layer {LEVEL[other]})"
        )
