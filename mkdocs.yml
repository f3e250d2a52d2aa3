# The documentation site: `make docs` builds it into site/ with --strict (a broken link, a missing
# reference or a docstring griffe cannot parse fails the build); `make test` builds it too.
site_name: wiping
site_description: Force-adaptive periodic movement primitives for robotic wiping, simulated in MuJoCo
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Installing: install.md
  - Command line and Python: usage.md
  - Scenarios:
      - What each scenario shows: scenarios.md
      - Scenario keys: scenario-keys.md
  - Results: results.md
  - Method: method.md
  - Simulation: simulation.md
  - Envelope: envelope.md
  - Performance: performance.md
  - Limitations: limitations.md
  - Code layout: layout.md
  - API reference:
      - wiping.dmp: api/dmp.md
      - wiping.adaptation: api/adaptation.md
      - wiping.cell: api/cell.md
      - wiping.envs: api/envs.md

# The scenario keys page is generated at build time from wiping/config/scenario.py, and the
# docstrings' RST roles (:class:`~wiping.x.Y`) become cross-references (tools/docs_hooks.py).
hooks:
  - tools/docs_hooks.py

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: false
            show_submodules: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
            merge_init_into_class: true
