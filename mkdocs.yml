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
not_in_nav: |
  # the per-run reports of the science campaigns, listed and linked by records/index.md
  /records/science/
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
  - Design and model:
      - Design notes: design.md
      - Contact model: contact_model.md
      - Self-gravity: gravity.md
      - Size distributions: sizes.md
      - Analysis methods: analysis.md
      - Campaign reference: campaign.md
      - Performance: performance.md
  # API reference: inserted here, before Records, by docs/api_reference.py
  - Records:
      - records/index.md
      - Results: results.md
      - The science campaigns: campaigns/README.md
      - "2026-12-14: the mini cohesion sweep": records/2026-12-14_mini_cohesion_sweep.md
      - "2026-12-14: rRESPA against Verlet": records/2026-12-14_rrespa_validation.md
      - "2026-12-14: gravity's cost": records/2026-12-14_gravity_cost.md
      - "2026-12-14: wake validation runs": records/2026-12-14_wake_validation.md
      - "2026-12-14: the angle of repose": records/2026-12-14_angle_of_repose.md
      - "2026-12-14: the stiffness study": records/2026-12-14_stiffness_study.md
      - "2026-12-14 – 20: performance benchmarks": records/2026-12-14_performance_benchmarks.md
      - "2026-12-15: viscosity validation runs": records/2026-12-15_viscosity_validation.md
      - "2026-12-15: size distribution validation": records/2026-12-15_size_distribution_validation.md
      - "2026-12-15: campaign cost estimates": records/2026-12-15_campaign_cost_estimates.md
