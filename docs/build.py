"""Build the documentation site: the user guide (docs/guide/*.md), the design and validation records (docs/*.md) and
the API reference generated from the docstrings by pdoc.

    python docs/build.py [OUT_DIR]          # default: docs/_site; open OUT_DIR/guide/index.html

Fails (exit 1, each problem on a line) on a pdoc warning (a module that cannot be imported, a broken docstring
include or reference pdoc reports) and on a Markdown link to a file that does not exist. tests/docs/ builds it.
pdoc renders the API from the source checkout next to this file, whatever copy of ringlmp is installed.
"""
from __future__ import annotations

import html
import re
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
# `python -m ringlmp.cli` runs the CLI at import; ringlmpplugin.so is the LAMMPS plugin, not a Python module
SKIPPED_MODULES = ("ringlmp.cli.__main__", "ringlmp.ringlmpplugin")
LINK = re.compile(r"\[([^\]]+)\]\(([^)\s#]+)(#[^)\s]*)?\)")
PAGE = """<!doctype html><html><head><meta charset="utf-8"><title>{title}</title>
<style>body{{max-width:60rem;margin:2rem auto;padding:0 1rem;font-family:sans-serif;line-height:1.45}}
code,pre{{background:#f4f4f4}}pre{{padding:.6rem;overflow-x:auto}}table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:.2rem .5rem}}img{{max-width:100%}}</style></head>
<body><p><a href="{home}">user guide</a> · <a href="{api}">API reference</a></p>{body}</body></html>"""


def markdown_pages() -> list[Path]:
    """The pages of the site: the guide, the records in docs/, examples/README.md, and every Markdown file of the
    repository these link to, followed link by link (a record's report.md or a campaign README), so that no
    link of the built site points to a page it lacks."""
    pages = sorted((DOCS / "guide").glob("*.md")) + sorted(DOCS.glob("*.md")) + [ROOT / "examples" / "README.md"]
    seen = set(pages)
    for page in pages:  # grows while it is walked
        for _text, target, _anchor in LINK.findall(page.read_text()):
            linked = (page.parent / target).resolve()
            if target.endswith(".md") and not re.match(r"[a-z]+:", target) and linked.is_file() \
                    and linked.is_relative_to(ROOT) and linked not in seen:
                seen.add(linked)
                pages.append(linked)
    return pages


def broken_links(page: Path) -> list[str]:
    """Markdown links of `page` to local files that do not exist (web links and anchors are not checked)."""
    problems = []
    for _text, target, _anchor in LINK.findall(page.read_text()):
        if re.match(r"[a-z]+:", target):
            continue
        if target.startswith("api/"):  # the generated reference
            continue
        if not (page.parent / target).exists():
            problems.append(f"{page.relative_to(ROOT)}: link to {target}: no such file")
    return problems


def _site_path(source: Path, out_dir: Path) -> Path:
    return out_dir / source.relative_to(ROOT).with_suffix(".html") if source.suffix == ".md" else \
        out_dir / source.relative_to(ROOT)


def render_page(page: Path, out_dir: Path) -> Path:
    """One Markdown page as HTML in out_dir (mirroring the repository's layout, .md links made .html)."""
    import markdown2  # pdoc's own Markdown renderer (a pdoc dependency)

    def relink(match):
        text, target, anchor = match.group(1), match.group(2), match.group(3) or ""
        if target.endswith(".md") and not re.match(r"[a-z]+:", target):
            target = target[:-3] + ".html"
        return f"[{text}]({target}{anchor})"

    text = LINK.sub(relink, page.read_text())
    body = markdown2.markdown(text, extras=["tables", "fenced-code-blocks", "header-ids"])
    target = _site_path(page, out_dir)
    target.parent.mkdir(parents=True, exist_ok=True)
    depth = len(target.relative_to(out_dir).parts) - 1
    up = "../" * depth
    title = html.escape(page.read_text().splitlines()[0].lstrip("# ").strip())
    target.write_text(PAGE.format(title=title, body=body, home=f"{up}docs/guide/index.html",
                                  api=f"{up}docs/guide/api/ringlmp.html"))
    return target


def copy_figures(out_dir: Path) -> None:
    """Images the pages show (docs/figures) next to the rendered pages."""
    import shutil
    source = DOCS / "figures"
    if source.is_dir():
        shutil.copytree(source, out_dir / "docs" / "figures", dirs_exist_ok=True)


def api_modules() -> list[str]:
    """Every public ringlmp module. pdoc's own walk follows a package's __all__, which in ringlmp names classes and
    functions, not submodules, so the modules are listed here."""
    import pkgutil

    import ringlmp
    names = ["ringlmp"] + [info.name for info in pkgutil.walk_packages(ringlmp.__path__, "ringlmp.")]
    return [name for name in names if name not in SKIPPED_MODULES
            and not any(part.startswith("_") for part in name.split("."))]


def _render_api(names: list[str], out_dir: Path) -> None:
    """pdoc.pdoc's loop over an explicit module list (pdoc.pdoc would re-walk each package and warn on repeats)."""
    from pdoc import doc, render
    modules = {name: doc.Module.from_name(name) for name in names}
    for module in modules.values():
        path = out_dir / f"{module.fullname.replace('.', '/')}.html"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(render.html_module(module, modules))
    (out_dir / "index.html").write_text(render.html_index(modules) or "")
    (out_dir / "search.js").write_text(render.search_index(modules) or "")


def build_api(out_dir: Path) -> list[str]:
    """pdoc's HTML of every ringlmp module into out_dir; returns pdoc's warnings as problems."""
    sys.path.insert(0, str(ROOT))  # the source checkout, not an installed copy
    for name in [m for m in sys.modules if m == "ringlmp" or m.startswith("ringlmp.")]:
        del sys.modules[name]  # a copy imported before from site-packages
    import ringlmp
    ringlmp.Simulation  # the package's one lazy attribute (LAMMPS is imported on first use): resolve it for pdoc
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            _render_api(api_modules(), out_dir)
        except RuntimeError as err:  # a module that does not import
            return [f"pdoc: {err}: {err.__cause__}"]
    return [f"pdoc: {w.message}" for w in caught if "pdoc" in (w.filename or "") or issubclass(w.category,
                                                                                               RuntimeWarning)]


def build(out_dir: Path) -> list[str]:
    """Write the whole site into out_dir; return the problems found (empty: a clean build)."""
    out_dir = Path(out_dir)
    problems = []
    for page in markdown_pages():
        problems += broken_links(page)
        render_page(page, out_dir)
    copy_figures(out_dir)
    problems += build_api(out_dir / "docs" / "guide" / "api")
    return problems


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out_dir = Path(args[0]) if args else DOCS / "_site"
    problems = build(out_dir)
    for problem in problems:
        print(problem, file=sys.stderr)
    print(f"{out_dir / 'docs' / 'guide' / 'index.html'}" if not problems else f"{len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
