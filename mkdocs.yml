site_name: irb140-topp
site_description: Time-optimal, path-constrained motion of an ABB IRB140 (3-DOF), as FMI co-simulation units
repo_url: https://example.invalid/irb140-topp
docs_dir: docs
exclude_docs: |
  generated/
site_dir: site
strict: true
nav:
  - Home: index.md
  - Commands: commands.md
  - User guide:
      - Scenarios: guide/scenarios.md
      - Planning: guide/planning.md
      - Co-simulation: guide/cosimulation.md
      - FMI hosts and SSP: guide/fmi-hosts.md
      - Robustness: guide/robustness.md
      - Studies: guide/studies.md
      - Python API: guide/python-api.md
  - The thesis: thesis.md
  - Errata: errata.md
  - Design: design.md
  - Testing: testing.md
  - Benchmarks: benchmarks.md
  - API reference:
      - Scripts: reference/api.md
      - Robot model: reference/model.md
      - Paths: reference/path.md
      - Planning: reference/planning.md
      - Control: reference/control.md
      - Simulation: reference/sim.md
      - Scenarios: reference/scenario.md
      - Studies: reference/study.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src, .]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.snippets:
      base_path: [docs/generated]
      check_paths: true
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: ignore
    unrecognized_links: warn
