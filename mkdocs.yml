site_name: acs — dynamics and control of robot manipulators
site_description: The Advanced Control Systems homeworks on Pinocchio, every number verified
docs_dir: docs
site_dir: out/site
strict: true
theme:
  name: material
  font: false          # no web fonts: the site works offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - md_in_html
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.details
  - pymdownx.arithmatex:   # $…$ and $$…$$, typeset by KaTeX served from the site (scripts/mkdocs_hooks.py)
      generic: true
hooks:
  - scripts/mkdocs_hooks.py
extra_css:
  - assets/katex/katex.min.css
extra_javascript:
  - assets/katex/katex.min.js
  - assets/katex/contrib/auto-render.min.js
  - javascripts/katex-init.js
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
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            show_symbol_type_heading: true
            relative_crossrefs: true
            scoped_crossrefs: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
nav:
  - Home: index.md
  - Command line: cli.md
  - Robots: robots.md
  - Kinematics (hw1): kinematics.md
  - Dynamics (hw2–hw5): dynamics.md
  - Simulation: simulation.md
  - Joint-space control (hw6–hw8): joint_control.md
  - Task-space control (hw9–hw10): task_control.md
  - Interaction control (hw11–hw14): interaction.md
  - Linear analysis: linear.md
  - Results against the reports: results.md
  - Notation: notation.md
  - Performance: performance.md
  - Sweeps and Monte Carlo: sweeps.md
  - Your own arm and law: own_law.md
  - Verification: verification.md
  - API reference:
      - Overview: api/index.md
      - acs (load, Robot): api/robot.md
      - acs.kinematics: api/kinematics.md
      - acs.ik: api/ik.md
      - acs.task_space: api/task_space.md
      - acs.dynamics: api/dynamics.md
      - acs.lagrange: api/lagrange.md
      - acs.symbolic: api/symbolic.md
      - acs.trajectory: api/trajectory.md
      - acs.control: api/control.md
      - acs.environment: api/environment.md
      - acs.sim: api/sim.md
      - acs.batch: api/batch.md
      - acs.identification: api/identification.md
      - acs.linear: api/linear.md
      - acs.loop: api/loop.md
      - acs.plotting: api/plotting.md
      - acs.viz: api/viz.md
      - acs.robots: api/robots.md
      - acs.errors: api/errors.md
      - acs.tables: api/tables.md
      - acs.response: api/response.md
      - acs.experiments: api/experiments.md
