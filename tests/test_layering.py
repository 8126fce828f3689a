"""Real-cell code never imports the twin: a static check over the source files with ``ast``.

Every ``import`` in a module counts, also one inside a function (it runs when that function does).
The only exception is a module that *is* a twin-only entry point, by its name: ``twin.py`` or
``twin_*.py`` (the console's twin factory, the loop's twin adapter), which a caller reaches only
through a ``--twin`` choice. A real-cell module that imports such a module, or any module that
leads to the twin (e.g. ``covillm.studies``), fails too: the check follows imports transitively.
"""

from __future__ import annotations

import ast
from collections import deque
from functools import cache
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "covillm"
REAL_CELL = ("calibration", "camera", "cell", "console", "geometry", "grounding", "memory",
             "perception", "planning", "robot", "board", "catalog", "config", "errors",
             "products")
FORBIDDEN = "covillm.twin"


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def is_twin_only(name: str) -> bool:
    last = name.rsplit(".", 1)[-1]
    return last == "twin" or last.startswith("twin_")


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py")}


def _package_of(name: str) -> str:
    return name if MODULES[name].name == "__init__.py" else name.rsplit(".", 1)[0]


@cache
def imports_of(name: str) -> frozenset[str]:
    """Every ``covillm`` module ``name`` imports (resolved; parent packages included)."""
    tree = ast.parse(MODULES[name].read_text(), filename=str(MODULES[name]))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = _package_of(name).split(".")
                base = base[: len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            found.add(module)
            found.update(f"{module}.{alias.name}" for alias in node.names)  # submodules
    out: set[str] = set()
    for module in found:
        if not module.startswith("covillm"):
            continue
        parts = module.split(".")
        out.update(".".join(parts[:k]) for k in range(1, len(parts) + 1))
    return frozenset(m for m in out if m in MODULES or m.startswith(FORBIDDEN))


def path_to_twin(start: str) -> list[str] | None:
    """The import chain from ``start`` to ``covillm.twin``, or ``None`` when there is none."""
    parent: dict[str, str | None] = {start: None}
    queue = deque([start])
    while queue:
        name = queue.popleft()
        if name == FORBIDDEN or name.startswith(FORBIDDEN + "."):
            chain = [name]
            while (step := parent[chain[-1]]) is not None:
                chain.append(step)
            return chain[::-1]
        for nxt in sorted(imports_of(name)):
            if nxt not in parent:
                parent[nxt] = name
                queue.append(nxt)
    return None


REAL_MODULES = sorted(
    name for name in MODULES
    if name.split(".")[1:2] and name.split(".")[1] in REAL_CELL and not is_twin_only(name)
)


def test_the_check_sees_the_real_cell_and_finds_a_known_twin_import() -> None:
    assert len(REAL_MODULES) > 50
    assert "covillm.calibration.board_pose" in REAL_MODULES
    assert "covillm.cell.twin_adapter" not in REAL_MODULES
    # the check is live: the twin adapter does lead to the twin, and so does the twin CLI
    assert path_to_twin("covillm.cell.twin_adapter") is not None
    assert path_to_twin("covillm.cli.twin") is not None


@pytest.mark.parametrize("name", REAL_MODULES)
def test_real_cell_module_never_reaches_the_twin(name: str) -> None:
    chain = path_to_twin(name)
    assert chain is None, "real-cell code imports the twin: " + " -> ".join(chain or [])
