# The documentation site: the hand-written pages in docs/ and an API reference rendered from the numpydoc docstrings
# (mkdocstrings, static analysis by griffe: nothing is imported, so OCP, build123d and CadQuery need not be).
# Built by scripts/test with warnings as errors: `.venv/bin/mkdocs build --strict` (into build/site).
site_name: rbcad
site_description: Exact circles and arcs as rational Bézier / NURBS curves of the degree you choose
docs_dir: docs
site_dir: build/site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: README.md
  - One import per task: tasks.md
  - The mathematics: maths.md
  - OpenCascade traps: opencascade.md
  - The command line contract: cli.md
  - Corpora, resumable, on a Ray cluster: corpora.md
  - Reading rbcad check: check.md
  - How the conversions came to be: conversion.md
  - API reference:
      - Kernel: api/kernel.md
      - Circles: api/circles.md
      - Analysis: api/analysis.md
      - OpenCascade layer: api/occ.md
      - build123d: api/build123d.md
      - CadQuery: api/cadquery.md
      - Interop: api/interop.md
      - Figures: api/plot.md
      - Command line: api/cli.md
      - Errors and constants: api/errors.md
      - Internals: api/internals.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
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
            extensions:
              - docs/_ext/sphinx_roles.py:SphinxRoles
            docstring_style: numpy
            show_source: false
            show_if_no_docstring: true
            show_root_heading: true
            show_submodules: false
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
extra_javascript:
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
