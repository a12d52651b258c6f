site_name: stratbench
site_description: A PyTorch benchmark suite for variance reduction in Monte Carlo integration
docs_dir: docs
site_dir: build/docs
strict: true
theme:
  name: material
  font: false            # no web fonts fetched: the built docs work offline
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 3
            members_order: source
            merge_init_into_class: true
            show_if_no_docstring: false
            filters: ["!^_"]
nav:
  - Home: index.md
  - User guide:
      - From Python: python.md
      - Experiment configs: configs.md
      - The command line: cli.md
      - Layouts: layouts.md
      - Integrands and warps: integrands.md
      - Techniques: techniques.md
      - The engine: engine.md
      - Running on a cluster (Dask): dask.md
  - Theory:
      - The theory it checks: theory.md
      - Error bars and coverage: error-bars.md
      - Blue noise: blue-noise.md
  - Results:
      - Benchmark results: results.md
      - Speed: speed.md
  - Ecosystem: ecosystem.md
  - The package, layer by layer: architecture.md
  - API reference: api.md
