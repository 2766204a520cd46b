site_name: slowfast
site_description: Slow-fast Hamiltonian systems with non-ergodic fast parts
repo_url: ""
theme:
  name: material
  features: [navigation.sections, content.code.copy]
nav:
  - Home: index.md
  - Theory: theory.md
  - Tutorials:
      - Rectangle with oscillating bar: tutorials/rob.md
      - Slanted stadium: tutorials/stadium.md
      - Slanted mushroom: tutorials/mushroom.md
  - Writing a plugin: plugins.md
  - Command line: reference/cli.md
  - API:
      - Descriptions: reference/spec.md
      - Derivations: reference/symbolic.md
      - Analysis and sweeps: reference/analysis.md
      - Plugin testing kit: reference/testing.md
  - Reproduction report: reproduction.md
  - Performance: performance.md
  - Architecture: architecture.md
hooks:
  - docs/hooks/cli_reference.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [".", "plugins"]
          options:
            show_source: false
            docstring_style: sphinx
            show_root_heading: true
            heading_level: 2
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
extra_javascript:
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js
