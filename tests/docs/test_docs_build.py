"""The documentation site (mkdocs.yml: the user guide, the design and model pages, the API reference from the
docstrings, the records) builds with `mkdocs build --strict`: a broken link or anchor, a nav entry without its page
or a docstring mkdocstrings cannot render fails the build, so the site cannot rot."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("api_reference", ROOT / "docs" / "api_reference.py")
api_reference = importlib.util.module_from_spec(spec)
spec.loader.exec_module(api_reference)

GUIDE = ["index", "install", "first_run", "configs", "analysis", "campaigns", "mpi_slurm"]
DESIGN = ["index", "design", "contact_model", "gravity", "analysis", "campaign", "performance", "sizes", "h5md_layout"]
RECORDS = sorted(f"records/{path.stem}" for path in (ROOT / "docs" / "records").glob("*.md"))


def test_site_builds_strictly_with_every_page_and_the_api_reference(tmp_path):
    # a subprocess: mkdocstrings reads the source checkout, not this process's imported modules
    result = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file",
                             str(ROOT / "mkdocs.yml"), "--site-dir", str(tmp_path)], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    pages = [f"guide/{name}" for name in GUIDE] + DESIGN + RECORDS + ["results", "campaigns/index"]
    assert "records/index" in RECORDS and all((tmp_path / f"{page}.html").stat().st_size > 2000 for page in pages)
    assert 'href="install.html"' in (tmp_path / "guide" / "index.html").read_text()  # .md links became .html
    # the nav: the user guide and the design pages first, then the API reference, the records last
    home = (tmp_path / "index.html").read_text()
    start = home.index("wy-menu-vertical")  # the theme's nav menu
    nav = home[start:home.index("</div>", start)]
    order = [nav.index(f'href="{page}.html"') for page in ("guide/index", "design", "api/ringlmp", "records/index")]
    assert order == sorted(order)
    api = tmp_path / "api"
    assert sorted(path.stem for path in api.glob("*.html")) == sorted(api_reference.public_modules())
    # the reference is generated from the docstrings: a module's and a method's docstring are on their module's page
    assert "REBOUND shearing-sheet interchange" in (api / "ringlmp.io.rebound.html").read_text()
    assert "is the one increment" in (api / "ringlmp.lifecycle.simulation.html").read_text()  # Simulation.run


def test_every_public_module_has_a_page_and_private_ones_none():
    modules = api_reference.public_modules()
    assert {"ringlmp", "ringlmp.lifecycle.simulation", "ringlmp.analysis", "ringlmp.analysis.movie", "ringlmp.io.rebound",
            "ringlmp.cli"} <= set(modules)
    assert not any(part.startswith("_") for name in modules for part in name.split("."))
    assert modules.index("ringlmp.analysis") < modules.index("ringlmp.analysis.movie")


def test_readme_links_lead_to_files():
    # README.md is no page of the site (its links are relative to the repository), so MkDocs does not check it
    targets = re.findall(r"\]\(([^)\s#]+)", (ROOT / "README.md").read_text())
    local = [link for link in targets if not re.match(r"[a-z]+:", link)]
    assert local and [link for link in local if not (ROOT / link).exists()] == []


def test_the_records_index_lists_every_record():
    records = ROOT / "docs" / "records"
    index = (records / "index.md").read_text()
    unlisted = [path.name for path in records.glob("*.md") if path.name != "index.md" and f"]({path.name})" not in index]
    assert unlisted == []
