# The documentation site: docs/*.md and the harness's Python API generated from its docstrings.
# Built by tools/docs (mkdocs build --strict: every warning fails the build). Offline: the built-in theme with
# highlight.js off (it would load from a CDN), no analytics, no web fonts; code is shown unhighlighted.
site_name: ADCS flight-software prototype
site_description: Attitude determination and control flight software for small satellites, its simulator and test harness
docs_dir: docs
site_dir: build/site
strict: true
use_directory_urls: false

theme:
  name: mkdocs
  highlightjs: false
  navigation_depth: 3

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn

markdown_extensions:
  - toc:
      permalink: false
  - tables
  - pymdownx.superfences  # fenced code inside list items too (docs/models.md)
  - admonition

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [harness]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_submodules: false
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            show_signature_annotations: true
            separate_signature: true
            heading_level: 2

nav:
  - Home: index.md
  - Models and equations: models.md
  - Design:
      - Architecture: architecture.md
      - Requirements: requirements.md
      - Interface control document: icd.md
      - Parameter tables: tables.md
      - Table reference: table-reference.md
  - Flight algorithms:
      - Thesis EKF: ekf.md
      - MEKF and gyro: mekf.md
      - Controllers, FDIR, modes: controllers.md
      - Fixed point: fixed-point.md
  - Simulation and reference:
      - Plant simulator: sim.md
      - Reference model: reference-model.md
  - Harness:
      - The adcs command: harness.md
      - Monte Carlo: montecarlo.md
      - Python API: api.md
  - The theses reproduced:
      - UYS-1 chapter 4: seeds.md
      - CBERS-4: cbers4.md
  - Verification:
      - Coverage: verification.md
      - Review package: review.md
      - Fuzzing: fuzzing.md
      - Processor in the loop: pil.md
      - Coding-standard deviations: deviations.md
      - Security of the link: security.md
