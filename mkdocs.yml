# The documentation site: `pip install ".[docs]" && mkdocs build` writes site/ (open site/index.html), `mkdocs serve`
# previews it. --strict (set below) fails on any warning: a broken link or anchor, a nav entry without its page, a
# docstring mkdocstrings cannot render. tests/docs/test_docs_build.py builds it.
site_name: ringlmp
site_description: Shearing-sheet simulations of planetary-ring patches with LAMMPS
docs_dir: docs
use_directory_urls: false  # page.html, not page/index.html: the built site also reads from file://
strict: true
theme:
  name: readthedocs
validation:
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
exclude_docs: |
  api_reference.py
hooks:
  - docs/api_reference.py  # one API page per public module, listed under "API reference"
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]  # the source checkout, whatever copy of ringlmp is installed
          options:
            members_order: source
            show_source: false
            separate_signature: true
            show_signature_annotations: true
nav:
  - Home: index.md
  - User guide:
      - guide/index.md
      - Install: guide/install.md
      - First run: guide/first_run.md
      - Configs: guide/configs.md
      - Analysis: guide/analysis.md
      - Campaigns: guide/campaigns.md
      - MPI and Slurm: guide/mpi_slurm.md
      - The H5MD layout: h5md_layout.md
  - Design and validation records:
      - Design notes: design.md
      - Contact model: contact_model.md
      - Self-gravity: gravity.md
      - Analysis methods: analysis.md
      - Campaign reference: campaign.md
      - Performance: performance.md
      - Results: results.md
      - Size distributions: sizes.md
      - The science campaigns: campaigns/README.md
  # API reference: appended by docs/api_reference.py
