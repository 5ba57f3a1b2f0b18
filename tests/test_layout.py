"""The layout rules of the whole project: no import circle between any two modules (imports in
function bodies and for type hints included), no module over 600 lines, every package says what
lives in it, and the layers point one way (docs/development.md)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("microrobot_files", "sdpd", "microrobot_env", "microrobot_experiments")
"""From the bottom layer up: a package imports only those before it (and not all of them)."""
MAY_IMPORT = {
    "microrobot_files": set(),
    "sdpd": {"microrobot_files"},
    "microrobot_env": {"microrobot_files"},
    "microrobot_experiments": {"microrobot_files", "sdpd", "microrobot_env"},
}


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for p in (ROOT / pkg).rglob("*.py"):
            parts = p.relative_to(ROOT).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    return out


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The project's modules that ``name`` imports anywhere in its source."""
    pkg = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in known]
            cands = subs or [target]
        elif isinstance(node, ast.Import):
            cands = [a.name for a in node.names]
        else:
            continue
        found.update(c for c in cands if c in known and c != name)
    return found


MODULES = _modules()
GRAPH = {m: _imports(m, p, set(MODULES)) for m, p in MODULES.items()}


def test_no_import_circle_anywhere():
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(u: str, stack: list[str]) -> None:
        state[u] = 1
        stack.append(u)
        for v in sorted(GRAPH[u]):
            if state.get(v) == 1:
                cycles.append(stack[stack.index(v) :] + [v])
            elif v not in state:
                visit(v, stack)
        stack.pop()
        state[u] = 2

    for m in sorted(GRAPH):
        if m not in state:
            visit(m, [])
    assert cycles == []


def test_the_layers_point_one_way():
    wrong = {
        (m, v)
        for m, deps in GRAPH.items()
        for v in deps
        if v.split(".")[0] != m.split(".")[0] and v.split(".")[0] not in MAY_IMPORT[m.split(".")[0]]
    }
    assert wrong == set()


def test_no_module_over_600_lines():
    long = {m: n for m, p in MODULES.items() if (n := len(p.read_text().splitlines())) > 600}
    assert long == {}


@pytest.mark.parametrize("init", sorted(p for p in MODULES.values() if p.name == "__init__.py"))
def test_every_package_says_what_lives_in_it(init):
    doc = ast.get_docstring(ast.parse(init.read_text()))
    assert doc and len(doc.split()) >= 12, f"{init.relative_to(ROOT)}: no docstring"
