"""Every dotted ringlmp name a docstring or a documentation page mentions (``ringlmp.x.y``) exists: the API
reference's cross-references and the pages' names of modules and functions cannot rot (MkDocs checks links only)."""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import ringlmp

PACKAGE = Path(ringlmp.__file__).resolve().parent
ROOT = Path(__file__).resolve().parents[2]
# not docs/records/: a record names the modules of its day
PAGES = [ROOT / "README.md", ROOT / "examples" / "README.md", *sorted((ROOT / "docs").glob("*.md")),
         *sorted((ROOT / "docs" / "guide").glob("*.md")), ROOT / "docs" / "campaigns" / "README.md"]
REFERENCE = re.compile(r"\bringlmp(?:\.[A-Za-z_][A-Za-z0-9_]*)+")
PAGE_REFERENCE = re.compile(r"(?<![\w/.-])" + REFERENCE.pattern)  # not part of a path (../api/ringlmp.config.md)


def resolves(name: str) -> bool:
    """Whether `name` is a module, or an attribute chain of the longest importable module prefix."""
    parts = name.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            target = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attribute in parts[cut:]:
            if not hasattr(target, attribute):
                return False
            target = getattr(target, attribute)
        return True
    return False


def docstring_references():
    for path in PACKAGE.rglob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                text = ast.get_docstring(node) or ""
                for name in REFERENCE.findall(text):
                    yield path.relative_to(PACKAGE.parent), name.rstrip(".")


def test_the_checker_catches_a_broken_name():
    assert resolves("ringlmp.physics.hill.peculiar_velocities") and resolves("ringlmp.model.plan")
    assert not resolves("ringlmp.physics.hill.no_such_function") and not resolves("ringlmp.no_such_module")


def test_every_docstring_reference_resolves():
    broken = sorted({f"{path}: {name}" for path, name in docstring_references() if not resolves(name)})
    assert broken == []


def test_every_page_reference_resolves():
    broken = sorted({f"{page.relative_to(ROOT)}: {name}" for page in PAGES
                     for name in PAGE_REFERENCE.findall(page.read_text()) if not resolves(name.rstrip("."))})
    assert broken == []
