"""The documentation site builds cleanly (docs/build.py: user guide, records, pdoc API reference), so it never rots."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("docs_build", ROOT / "docs" / "build.py")
docs_build = importlib.util.module_from_spec(spec)
spec.loader.exec_module(docs_build)


def test_site_builds_without_a_warning_or_a_broken_link(tmp_path):
    pytest.importorskip("pdoc")
    # a subprocess: pdoc imports the source checkout's modules, which must not clash with this test process's
    result = subprocess.run([sys.executable, str(ROOT / "docs" / "build.py"), str(tmp_path)], capture_output=True,
                            text=True, timeout=240)
    assert result.returncode == 0, result.stdout + result.stderr
    guide = tmp_path / "docs" / "guide"
    for page in ("index", "install", "first_run", "configs", "analysis", "campaigns", "mpi_slurm"):
        assert (guide / f"{page}.html").stat().st_size > 500
    assert (tmp_path / "docs" / "h5md_layout.html").is_file() and (tmp_path / "docs" / "design.html").is_file()
    api = guide / "api" / "ringlmp"
    # the reference is generated from the docstrings: a docstring's text is on its module's page
    assert "REBOUND&#39;s shearing sheet" in (api / "io" / "rebound.html").read_text() or \
        "REBOUND's shearing sheet" in (api / "io" / "rebound.html").read_text()
    assert (api / "simulation.html").is_file() and (api / "analysis" / "movie.html").is_file()
    assert 'href="install.html"' in (guide / "index.html").read_text()  # .md links became .html
    dead = []  # every local link and image of our pages leads to a file of the built site
    for page in tmp_path.rglob("*.html"):
        if guide / "api" in page.parents:  # pdoc's own pages (their search script holds templates)
            continue
        for target in re.findall(r'(?:href|src)="([^"#]+)', page.read_text()):
            if not re.match(r"[a-z]+:", target) and not (page.parent / target).exists():
                dead.append(f"{page.relative_to(tmp_path)} -> {target}")
    assert not dead, dead
    assert (tmp_path / "docs" / "campaigns" / "README.html").is_file()  # reached only through links


def test_broken_links_are_found(tmp_path):
    page = tmp_path / "page.md"
    (tmp_path / "there.md").write_text("# there\n")
    page.write_text("# t\n[ok](there.md) [web](https://example.org/x.md) [bad](missing.md#part)\n")
    docs_build.ROOT = tmp_path  # problems are named relative to the root
    assert docs_build.broken_links(page) == ["page.md: link to missing.md: no such file"]
