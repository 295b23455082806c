# The documentation site: `mkdocs build --strict` (.ci/run), `mkdocs serve` to read it locally.
# Packages: the [docs] extra. Generated parts (CLI, exit codes, API, benchmark tables) come from
# docs/_hooks/generated.py; tests/docs/ runs the pages' code blocks.
site_name: armdyn
site_description: Euler–Lagrange dynamics of serial robot arms from URDF, compiled, validated against Pinocchio
docs_dir: docs
strict: true
exclude_docs: |
  _hooks/
hooks:
  - docs/_hooks/generated.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            extensions:
              - docs/_hooks/sphinx_roles.py:SphinxRoles
            docstring_style: google
            # The package documents several arguments on one line ("q, dq, ddq: ...") and
            # keeps types in the annotations only (STYLE.md): neither is a fault here.
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_if_no_docstring: false
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Guides:
      - Validating in CI: guides/ci.md
      - Comparing your own model: guides/compare.md
      - Parametric models: guides/parametric.md
      - Linear in the parameters: guides/regressor.md
      - Identifying your arm: guides/identify.md
      - Derivatives: guides/derivatives.md
      - Frames: guides/frames.md
      - The C export: guides/export.md
      - Lint and cross-engine checks: guides/lint-crosscheck.md
      - Robots of example-robot-data: guides/robots.md
      - Kinematic trees: guides/trees.md
  - Concepts:
      - Conventions: concepts/conventions.md
      - The derivation: concepts/derivation.md
  - Reference:
      - Python API: reference/python.md
      - Command line: reference/cli.md
      - Exit codes and errors: reference/exit-codes.md
      - File formats: reference/formats.md
  - Performance: performance.md
  - Architecture: architecture.md
  - Changelog: changelog.md
