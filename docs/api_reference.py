"""MkDocs hook (mkdocs.yml `hooks:`): one API reference page per public ringlmp module, rendered from its
docstrings by mkdocstrings, listed in the nav under "API reference", before the "Records" section.

A module is public unless a part of its dotted name starts with "_" (``__init__.py`` stands for its package);
``ringlmp.cli.__main__`` only runs the CLI. The modules are found in the source tree, so a new module gets its page
without an edit here.
"""

from __future__ import annotations

from pathlib import Path

from mkdocs.structure.files import File

PACKAGE = Path(__file__).resolve().parent.parent / "ringlmp"
RECORDS_SECTION = "Records"  # mkdocs.yml's nav section of the dated records


def public_modules() -> list[str]:
    """Dotted names of ringlmp's public modules, each package before its modules."""
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if not any(part.startswith("_") for part in parts):
            names.append(".".join(parts))
    return sorted(names, key=lambda name: name.split("."))


def page_path(module: str) -> str:
    """The generated page of `module`, relative to docs/ (link to it as ../api/ringlmp.config.md from a guide page)."""
    return f"api/{module}.md"


def _nav(modules: list[str], package: str) -> list:
    """The nav entries of `package`: its own page, then its modules, a subpackage as a section of its own."""
    entries = [{package: page_path(package)}]
    children = [name for name in modules if name.rpartition(".")[0] == package]
    for child in children:
        if any(name.startswith(child + ".") for name in modules):
            entries.append({child: _nav(modules, child)})
        else:
            entries.append({child: page_path(child)})
    return entries


def on_config(config):
    """The API reference goes after the user guide and the design pages, before the Records section (at the end
    of a nav without one)."""
    titles = [next(iter(entry)) if isinstance(entry, dict) else None for entry in config.nav]
    at = titles.index(RECORDS_SECTION) if RECORDS_SECTION in titles else len(config.nav)
    config.nav.insert(at, {"API reference": _nav(public_modules(), "ringlmp")})
    return config


def on_files(files, config):
    for module in public_modules():
        files.append(File.generated(config, page_path(module), content=f"# `{module}`\n\n::: {module}\n"))
    return files
