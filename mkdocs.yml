site_name: jacolab
site_description: Jacobian singularity labs on real arm models, saved as reproducible evidence records
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
exclude_docs: |
  *.py
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            show_source: false
            show_root_heading: false
            heading_level: 3
            members_order: source
            docstring_style: sphinx
nav:
  - Overview: index.md
  - Getting started: getting-started.md
  - The command line: cli.md
  - Labs: labs.md
  - The EvidenceRecord: record.md
  - Cross-checks: crosscheck.md
  - Compare, reproduce, validate, golden: compare.md
  - Reproducibility across machines: reproducibility.md
  - Servo labs: servo.md
  - Planning and a Gym env: plan.md
  - Live node: node.md
  - Recorded motions and custom arms: monitor.md
  - Failure catalogue: failure-catalogue.md
  - Architecture: architecture.md
  - API reference: api.md
