# The documentation site: `mkdocs build --strict` (tests/test_docs.py runs it; `make docs`
# regenerates the results pages first). Needs the `docs` extra; no network.
site_name: pd_mujoco
site_description: The viscoelastic pendulum-driven locomotion robot in MuJoCo, checked against an exact stick-slip ODE
docs_dir: docs
site_dir: site
copyright: Apache-2.0

theme:
  name: material
  font: false  # the system's fonts: the site loads nothing from the network
  features:
    - navigation.sections
    - content.code.copy

exclude_docs: |
  hooks/

hooks:
  - docs/hooks/commands.py
  - docs/hooks/links.py

# Math: pymdownx.arithmatex (generic) leaves \( \) and \[ \] in the page, and the KaTeX
# vendored in docs/assets/katex (npm's katex 0.19.1, `make katex`) typesets them in the
# browser, offline. extra.css lets wide tables, code and math scroll instead of clipping.
extra_javascript:
  - assets/katex/katex.min.js
  - assets/katex/auto-render.min.js
  - assets/javascripts/katex.js
extra_css:
  - assets/katex/katex.min.css
  - assets/stylesheets/extra.css

plugins:
  - search
  - mkdocs-jupyter:
      include: ["tutorial.ipynb"]
      execute: false
      include_source: true
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            filters: public

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Tutorial: tutorial.ipynb
  - The model: model.md
  - The contact: contact.md
  - Studies: studies.md
  - Speed on command: speed.md
  - Which joint (co-design): codesign.md
  - Environments: environments.md
  - Rendering: rendering.md
  - Commands: commands.md
  - When things go wrong: troubleshooting.md
  - Benchmarks: benchmarks.md
  - Results:
      - Cross-validation: results/crossval.md
      - Section V: results/section_v.md
      - Gait design: results/gaits.md
      - Dynamics: results/dynamics.md
      - Atlas: results/atlas.md
      - Speed on command: results/speed.md
      - Which joint: results/codesign.md
  - API reference: api.md
