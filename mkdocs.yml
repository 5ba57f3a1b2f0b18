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

hooks:
  - tools/figures_table_hook.py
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
      - Vector env and rendering: vector_and_rendering.md
      - Reproducing the paper: reproduce.md
      - Reliability (faults tried): reliability.md
  - Results:
      - Against the paper: results.md
      - Benchmarks: benchmarks.md
      - Chemotaxis benchmark: benchmark.md
      - Benchmark leaderboard: leaderboard.md
  - The model:
      - Model and deviations from the paper: model.md
      - Stokesian bead model: stokesian.md
  - SDPD:
      - Validation at a glance: sdpd_validation.md
      - The fluid solver: sdpd_solver.md
      - The robot and gait tables: sdpd_robot.md
  - API reference:
      - microrobot_env:
          - microrobot_env: api/microrobot_env/index.md
          - agents: api/microrobot_env/agents.md
          - agents.dqn: api/microrobot_env/agents.dqn.md
          - agents.dqn.agent: api/microrobot_env/agents.dqn.agent.md
          - agents.dqn.episode_kernel: api/microrobot_env/agents.dqn.episode_kernel.md
          - agents.dqn.rollout: api/microrobot_env/agents.dqn.rollout.md
          - agents.greedy: api/microrobot_env/agents.greedy.md
          - agents.initialisation: api/microrobot_env/agents.initialisation.md
          - agents.lean: api/microrobot_env/agents.lean.md
          - agents.mlp_fit: api/microrobot_env/agents.mlp_fit.md
          - agents.model_file: api/microrobot_env/agents.model_file.md
          - agents.protocol: api/microrobot_env/agents.protocol.md
          - agents.recurrent: api/microrobot_env/agents.recurrent.md
          - agents.schedules: api/microrobot_env/agents.schedules.md
          - agents.vec_env: api/microrobot_env/agents.vec_env.md
          - checks: api/microrobot_env/checks.md
          - engine: api/microrobot_env/engine.md
          - env: api/microrobot_env/env.md
          - evaluation: api/microrobot_env/evaluation.md
          - field_kernels: api/microrobot_env/field_kernels.md
          - fields: api/microrobot_env/fields.md
          - frames: api/microrobot_env/frames.md
          - gait_table: api/microrobot_env/gait_table.md
          - gaits: api/microrobot_env/gaits.md
          - io: api/microrobot_env/io.md
          - kinematics: api/microrobot_env/kinematics.md
          - lanes: api/microrobot_env/lanes.md
          - mlp: api/microrobot_env/mlp.md
          - noise: api/microrobot_env/noise.md
          - policies: api/microrobot_env/policies.md
          - rendering: api/microrobot_env/rendering.md
          - settings: api/microrobot_env/settings.md
          - stats: api/microrobot_env/stats.md
          - swimmer: api/microrobot_env/swimmer.md
          - trajectory_plots: api/microrobot_env/trajectory_plots.md
          - vector: api/microrobot_env/vector.md
          - wrappers: api/microrobot_env/wrappers.md
      - sdpd:
          - sdpd: api/sdpd/index.md
          - analysis: api/sdpd/analysis.md
          - binning: api/sdpd/binning.md
          - body_forces: api/sdpd/body_forces.md
          - calibrate: api/sdpd/calibrate.md
          - cells: api/sdpd/cells.md
          - checks: api/sdpd/checks.md
          - cost: api/sdpd/cost.md
          - drag: api/sdpd/drag.md
          - files: api/sdpd/files.md
          - forces: api/sdpd/forces.md
          - gait_table: api/sdpd/gait_table.md
          - integrate: api/sdpd/integrate.md
          - io: api/sdpd/io.md
          - kernel: api/sdpd/kernel.md
          - noise: api/sdpd/noise.md
          - pairdata: api/sdpd/pairdata.md
          - params: api/sdpd/params.md
          - profiles: api/sdpd/profiles.md
          - robot: api/sdpd/robot.md
          - robot.beat: api/sdpd/robot.beat.md
          - robot.body: api/sdpd/robot.body.md
          - robot.mechanics: api/sdpd/robot.mechanics.md
          - robot.params: api/sdpd/robot.params.md
          - robot.springs: api/sdpd/robot.springs.md
          - simulation: api/sdpd/simulation.md
          - slabs: api/sdpd/slabs.md
          - state: api/sdpd/state.md
          - stokesian: api/sdpd/stokesian.md
          - stokesian.bodies: api/sdpd/stokesian.bodies.md
          - stokesian.ewald: api/sdpd/stokesian.ewald.md
          - stokesian.pair_forces: api/sdpd/stokesian.pair_forces.md
          - stokesian.rpy: api/sdpd/stokesian.rpy.md
          - stokesian.swim: api/sdpd/stokesian.swim.md
          - stokesian.validate: api/sdpd/stokesian.validate.md
          - stress: api/sdpd/stress.md
          - swim: api/sdpd/swim.md
          - swim_presets: api/sdpd/swim_presets.md
          - swim_result: api/sdpd/swim_result.md
          - systems: api/sdpd/systems.md
          - validation: api/sdpd/validation.md
          - validation.channel: api/sdpd/validation.channel.md
          - validation.channel_analysis: api/sdpd/validation.channel_analysis.md
          - validation.channel_sampling: api/sdpd/validation.channel_sampling.md
          - validation.channel_setup: api/sdpd/validation.channel_setup.md
          - validation.periodic: api/sdpd/validation.periodic.md
          - walls: api/sdpd/walls.md
      - microrobot_files:
          - microrobot_files: api/microrobot_files/index.md
  - Development: development.md
