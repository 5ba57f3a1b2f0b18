"""Chemotaxis of an elastic flagellated microrobot: Gymnasium environment and tools.

Importing the package registers ``MicroRobotChemotaxis-v0``::

    import gymnasium as gym
    import microrobot_env
    env = gym.make("MicroRobotChemotaxis-v0", case="IV", n_memory=4, reward="R1")

What lives here, one concept per module: the environment (:mod:`~microrobot_env.env`, its
settings :mod:`~microrobot_env.settings`, the swimmer's configuration
:mod:`~microrobot_env.swimmer` and physics kernels :mod:`~microrobot_env.kinematics`), the
concentration fields (:mod:`~microrobot_env.fields`, kernels in
:mod:`~microrobot_env.field_kernels`), the gaits and their tables (:mod:`~microrobot_env.gaits`,
:mod:`~microrobot_env.gait_table`), the vector environment (:mod:`~microrobot_env.vector`) and the
batched stepping it shares with the env and evaluation (:mod:`~microrobot_env.engine`), the
three noises and their wrappers (:mod:`~microrobot_env.noise`), reference policies and
evaluation (:mod:`~microrobot_env.policies`, :mod:`~microrobot_env.evaluation`), the frames
and plots (:mod:`~microrobot_env.frames`, :mod:`~microrobot_env.rendering`,
:mod:`~microrobot_env.trajectory_plots`), statistics of test gains (:mod:`~microrobot_env.stats`),
result files (:mod:`~microrobot_env.io`, on :mod:`microrobot_files`), argument checks
(:mod:`~microrobot_env.checks`) and the learning agents (:mod:`microrobot_env.agents`).

The environment core imports neither torch nor Stable-Baselines3; only
:mod:`microrobot_env.agents` does.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from gymnasium.envs.registration import register, registry

if TYPE_CHECKING:
    from microrobot_env.env import MicroRobotChemotaxisEnv
    from microrobot_env.fields import GaussianField, LinearField, RadialField, make_field
    from microrobot_env.gaits import CASES, Gait, helix_vector, steering_step, theta_h
    from microrobot_env.settings import EnvSettings, make_config
    from microrobot_env.swimmer import SwimmerConfig

_HOMES = {
    "MicroRobotChemotaxisEnv": "env",
    "GaussianField": "fields",
    "LinearField": "fields",
    "RadialField": "fields",
    "make_field": "fields",
    "CASES": "gaits",
    "Gait": "gaits",
    "helix_vector": "gaits",
    "steering_step": "gaits",
    "theta_h": "gaits",
    "EnvSettings": "settings",
    "make_config": "settings",
    "SwimmerConfig": "swimmer",
}
"""The module of each name of the package, imported on first use (PEP 562): ``import
microrobot_env`` registers the environment without compiling its kernels, and a command line
refuses a bad argument before numba is imported."""


def __getattr__(name: str) -> Any:
    if name == "__version__":  # the one version is pyproject.toml's, as installed
        from importlib import metadata

        try:
            value = metadata.version("microrobot-chemotaxis")
        except metadata.PackageNotFoundError:  # a source tree that was never installed
            value = "0+unknown"
        globals()[name] = value
        return value
    if name in _HOMES:
        value = getattr(importlib.import_module(f"microrobot_env.{_HOMES[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'microrobot_env' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))


__all__ = [
    "CASES",
    "EnvSettings",
    "GaussianField",
    "Gait",
    "LinearField",
    "MicroRobotChemotaxisEnv",
    "RadialField",
    "SwimmerConfig",
    "helix_vector",
    "make_config",
    "make_field",
    "steering_step",
    "theta_h",
]

ENV_ID = "MicroRobotChemotaxis-v0"
if ENV_ID not in registry:
    register(
        id=ENV_ID,
        entry_point="microrobot_env.env:make_env",
        vector_entry_point="microrobot_env.vector:MicroRobotChemotaxisVectorEnv",
    )
