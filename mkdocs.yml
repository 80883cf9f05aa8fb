site_name: viscov
site_description: Visibility-based multi-robot coverage (Kantaros, Thanou & Tzes, Automatica 2015), in a MuJoCo world
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Quick start: quickstart.md
  - Concepts: concepts.md
  - Reference:
      - Scenario files: scenario.md
      - Environment files: environment.md
      - Sweep files: sweep.md
  - API:
      - sim.geometry: api/geometry.md
      - controllers: api/controllers.md
      - sim.world: api/world.md
      - sim.experiments: api/experiments.md
      - sim.envs: api/envs.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_submodules: false
            members_order: source
            filters: ["!^_"]
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
exclude_docs: |
  generate.py
  figures.py
