site_name: microrobot-chemotaxis
site_description: >-
  Gymnasium environment, double-DQN training and an SDPD solver for the chemotaxis of an elastic
  flagellated microrobot (Mo, Li and Bian, Phys. Rev. E 108, 044408, 2023)
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: false
            show_root_toc_entry: false
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_submodules: false
            show_signature_annotations: true
            separate_signature: true

markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started: getting_started.md
  - User guide:
      - The environment: environment.md
      - Training: training.md
      - Evaluation: evaluation.md
      - Figures and tables: figures.md
      - Sweeps, noise and inference: noise_inference_sweeps.md
  - Results:
      - Against the paper: results.md
      - Benchmarks: benchmarks.md
  - The model:
      - Model and deviations from the paper: model.md
  - SDPD:
      - Validation at a glance: sdpd_validation.md
      - The fluid solver: sdpd_solver.md
      - The robot and gait tables: sdpd_robot.md
  - API reference:
      - microrobot_env:
          - microrobot_env: api/microrobot_env/index.md
          - env: api/microrobot_env/env.md
          - swimmer: api/microrobot_env/swimmer.md
          - kinematics: api/microrobot_env/kinematics.md
          - fields: api/microrobot_env/fields.md
          - gaits: api/microrobot_env/gaits.md
          - wrappers: api/microrobot_env/wrappers.md
          - policies: api/microrobot_env/policies.md
          - evaluation: api/microrobot_env/evaluation.md
          - agents: api/microrobot_env/agents.md
          - inference: api/microrobot_env/inference.md
          - gait_table: api/microrobot_env/gait_table.md
          - io: api/microrobot_env/io.md
      - sdpd:
          - sdpd: api/sdpd/index.md
          - params: api/sdpd/params.md
          - state: api/sdpd/state.md
          - kernel: api/sdpd/kernel.md
          - cells: api/sdpd/cells.md
          - forces: api/sdpd/forces.md
          - integrate: api/sdpd/integrate.md
          - simulation: api/sdpd/simulation.md
          - io: api/sdpd/io.md
          - flows: api/sdpd/flows.md
          - stress: api/sdpd/stress.md
          - robot: api/sdpd/robot.md
          - analysis: api/sdpd/analysis.md
          - calibrate: api/sdpd/calibrate.md
          - swim: api/sdpd/swim.md
          - gait_table: api/sdpd/gait_table.md
  - Development: development.md
