# The documentation site: `make docs` builds it into site/ (strict: any warning fails the build),
# `make docs-check` opens it in headless Chromium. The API reference (reference/) and the
# command-line reference (cli.md) are generated at build time from the docstrings and the
# argparse parsers (tools/docs/gen_pages.py); the tutorials (docs/tutorials/*.py, jupytext
# percent scripts) are executed at build time.
site_name: springblock
site_description: Static and dynamic friction of patterned elastic surfaces with the 2-D spring-block model of Costagliola, Bosia & Pugno (2018)
repo_name: springblock
docs_dir: docs
site_dir: site
# Pages are name.html, so that relative links in raw HTML (the videos) and a site opened from
# disk (file://) work as they do in the Markdown sources.
use_directory_urls: false
strict: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: info   # links to folders (docs/videos/, docs/data/) are kept as they are
  anchors: warn
not_in_nav: |
  /reference/**
  /data/**

theme:
  name: material
  custom_dir: tools/docs/overrides
  features:
    - navigation.sections
    - navigation.top
    - navigation.indexes
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
      toggle: {icon: material/brightness-7, name: Dark mode}
    - scheme: slate
      primary: indigo
      toggle: {icon: material/brightness-4, name: Light mode}

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorials:
      - tutorials/index.md
      - A first run: tutorials/01_first_run.py
      - Comparing patterns with error bars: tutorials/02_comparing_patterns.py
      - Reading a result file with xarray: tutorials/03_reading_results.py
      - A hierarchical surface in every direction: tutorials/04_every_direction.py
      - A composite surface in every direction: tutorials/05_composite_surface.py
      - A design search: tutorials/06_design_search.py
  - Concepts: concepts.md
  - How-to guides:
      - howto/index.md
      - Patterns and masks from images: howto/patterns.md
      - Hierarchical surfaces: howto/hierarchy.md
      - Composite and graded surfaces (maps): howto/maps.md
      - Sweeps on a laptop: howto/sweeps.md
      - Sweeps on a cluster: cluster.md
      - Friction in every direction: howto/polar.md
      - Inverse design: howto/design.md
      - Movies: howto/movies.md
      - Checkpoints and resuming: howto/checkpoints.md
      - A new pattern through the registry: howto/new_pattern.md
  - The model as implemented: model.md
  - Reproduction of the paper: reproduction.md
  - Performance: performance.md
  - Reliability: reliability.md
  - Architecture: architecture.md
  - API reference: reference/
  - Command-line reference: cli.md

plugins:
  - search
  - gen-files:
      scripts:
        - tools/docs/gen_pages.py
  - literate-nav:
      nav_file: SUMMARY.md
  - mkdocs-jupyter:
      include: ["tutorials/*.py"]
      execute: true
      allow_errors: false      # a cell that raises fails the build
      include_source: true     # a download link to the tutorial's .py
      cache: false             # always executed: a tutorial broken by a change of the package fails the build
      kernel_name: python3
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            docstring_section_style: list
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            merge_init_into_class: true
            members_order: source
            show_submodules: false
            filters: ["!^_[^_]", "!^__"]
            show_if_no_docstring: true
            heading_level: 1
            extensions:
              - tools/docs/griffe_roles.py:SphinxRoles

extra_css:
  - stylesheets/extra.css

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - footnotes
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences
