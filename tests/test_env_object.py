"""The environment object as a user meets it: its signature, repr, unknown keywords, wrapper
settings in env.spec, and the finite check of step."""

from __future__ import annotations

import inspect

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import EnvSpec

import microrobot_env  # noqa: F401
from microrobot_env import EnvSettings, MicroRobotChemotaxisEnv
from microrobot_env.noise import DecisionNoise, MotilityNoise, SensingNoise

ENV_ID = "MicroRobotChemotaxis-v0"


def test_signature_lists_every_setting_with_its_default():
    sig = inspect.signature(MicroRobotChemotaxisEnv)
    names = [p for p in sig.parameters if p != "render_mode"]
    assert names == list(EnvSettings.names())
    assert sig.parameters["n_memory"].default == 4 and sig.parameters["t_life"].default == 80.0


def test_repr_shows_the_configuration():
    env = gym.make(ENV_ID, case="II", n_memory=2)
    text = repr(env.unwrapped)
    assert text.startswith("MicroRobotChemotaxisEnv(case='II', n_memory=2)")
    assert "N_T=2" in text and "331 decisions" in text


def test_unknown_keyword_lists_the_valid_ones():
    with pytest.raises(ValueError, match=r"unknown environment argument\(s\) nmemory: the valid"):
        gym.make(ENV_ID, nmemory=2)


def test_noise_wrappers_survive_spec_round_trips():
    env = MotilityNoise(DecisionNoise(SensingNoise(gym.make(ENV_ID, case="IV"), 0.05), 0.1), 0.03)
    for spec in (env.spec, EnvSpec.from_json(env.spec.to_json())):
        again = gym.make(spec)
        core = again.unwrapped
        assert core.config.sensing_noise == 0.05 and core.config.motility_noise == 0.03
        assert again.get_wrapper_attr("epsilon") == 0.1
        a = env.reset(seed=3)[0]
        b = again.reset(seed=3)[0]
        np.testing.assert_array_equal(a, b)


def test_step_refuses_a_non_finite_state_with_the_state():
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    env.unwrapped._state.frame[0, 0] = np.nan  # what no construction bound can foresee
    with pytest.raises(FloatingPointError, match=r"step 4: non-finite state .*position=\[nan"):
        env.step(0)


def test_core_install_works_with_torch_and_sb3_blocked():
    # What `pip install microrobot-chemotaxis` (gymnasium, numpy, numba only) must support:
    # the env, its wrappers, the vector env, the policies and the evaluation.
    import subprocess
    import sys

    code = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("torch", "stable_baselines3", "matplotlib", "scipy"):
            raise ImportError(f"{name} is blocked")
sys.meta_path.insert(0, Block())
import gymnasium as gym
import microrobot_env
from microrobot_env.evaluation import evaluate
from microrobot_env.noise import SensingNoise
env = SensingNoise(gym.make("MicroRobotChemotaxis-v0", case="IV"), 0.05)
env.reset(seed=0)
env.step(1)
venv = gym.make_vec("MicroRobotChemotaxis-v0", num_envs=4)
venv.reset(seed=0)
venv.step(venv.action_space.sample())
print(round(evaluate("shortsighted", dict(case="I"), n_tests=2, seed=0).mean, 6) > 0)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "True"
