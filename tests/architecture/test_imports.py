"""The package's import graph: no cycles (every import statement counts, those inside functions too) and the
layering of docs/design.md ("Module map")."""

from __future__ import annotations

import ast
from pathlib import Path

import ringlmp

PACKAGE_DIR = Path(ringlmp.__file__).resolve().parent

# package -> the ringlmp packages/modules it may import (itself always allowed)
ALLOWED = {
    "ringlmp.physics": set(),
    "ringlmp.io": {"ringlmp.physics"},
    "ringlmp.analysis": {"ringlmp.physics", "ringlmp.io"},
    "ringlmp.config": {"ringlmp.physics", "ringlmp.io"},
    "ringlmp.model": {"ringlmp.physics", "ringlmp.io", "ringlmp.config"},
    "ringlmp.engine": {"ringlmp.physics", "ringlmp.io", "ringlmp.config", "ringlmp.model", "ringlmp._version"},
    "ringlmp.lifecycle": {"ringlmp.physics", "ringlmp.io", "ringlmp.config", "ringlmp.model", "ringlmp.engine",
                          "ringlmp.analysis", "ringlmp._version"},
}


def module_names() -> dict[str, Path]:
    modules = {}
    for path in PACKAGE_DIR.rglob("*.py"):
        parts = path.relative_to(PACKAGE_DIR.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        modules[name] = path
    return modules


def imports_of(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """ringlmp modules `name` imports: `import a.b`, `from a import b` (module b if a.b is one), relative ones."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[:len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names]
        else:
            continue
        found.update(t for t in targets if t in modules and t != name)
    return found


def graph() -> dict[str, set[str]]:
    modules = module_names()
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on_stack, result, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                result.append(sorted(component))

    for v in edges:
        if v not in index:
            visit(v)
    return result


def test_cycle_finder_finds_a_planted_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_among_ringlmp_modules():
    assert cycles(graph()) == []


def wing_of(module: str) -> str:
    """The package (wing) a module belongs to: ringlmp.<first name>."""
    return ".".join(module.split(".")[:2])


def test_no_cycle_among_the_wings():
    """Packages, not only modules, import one way: no wing imports one that imports it back."""
    wings: dict[str, set[str]] = {}
    for name, targets in graph().items():
        wings.setdefault(wing_of(name), set()).update(wing_of(t) for t in targets if wing_of(t) != wing_of(name))
    assert cycles(wings) == []


def test_layers_import_only_what_they_may():
    violations = []
    for name, targets in graph().items():
        for layer, allowed in ALLOWED.items():
            if name == layer or name.startswith(layer + "."):
                for target in targets:
                    ok = target.startswith(layer) or any(target == a or target.startswith(a + ".") for a in allowed)
                    if not ok:
                        violations.append(f"{name} imports {target}")
    assert violations == []
