"""LeanDQNPolicy and LeanQRDQNPolicy against SB3's and sb3-contrib's MlpPolicy: the same weights
bit for bit after training with the same seed, the networks in the same mode at every forward
pass, and the module tree walked only when the mode changes."""

import pytest

pytest.importorskip("sb3_contrib")

import torch as th  # noqa: E402
from sb3_contrib import QRDQN  # noqa: E402
from stable_baselines3 import DQN  # noqa: E402

from microrobot_env.agents.lean import LeanDQNPolicy, LeanQRDQNPolicy  # noqa: E402
from microrobot_env.agents.vec_env import MicroRobotChemotaxisSB3VecEnv  # noqa: E402
from microrobot_experiments.benchmark.methods import METHODS  # noqa: E402

ENV = dict(case="IV", n_memory=2, t_life=6.0)
KW = dict(
    buffer_size=500,
    batch_size=16,
    learning_starts=0,
    train_freq=(1, "episode"),
    gradient_steps=1,
    target_update_interval=40,
    exploration_fraction=0.5,
    policy_kwargs=dict(net_arch=[8, 8]),
)
N_STEPS = 300


def _train(algo, policy):
    """A model trained N_STEPS decisions; the mode of the online network at each of its forward
    passes; the number of ``nn.Module.train`` calls."""
    model = algo(policy, MicroRobotChemotaxisSB3VecEnv(1, **ENV), seed=3, device="cpu", **KW)
    net = model.q_net if algo is DQN else model.quantile_net
    modes = []
    net.register_forward_pre_hook(lambda module, _: modes.append(module.training))
    walks = []
    original = th.nn.Module.train

    def counted(module, mode=True):
        if module is model.policy or module is net:
            walks.append(mode)
        return original(module, mode)

    th.nn.Module.train = counted
    try:
        model.learn(N_STEPS)
    finally:
        th.nn.Module.train = original
    return model, modes, walks


@pytest.mark.parametrize(
    "algo, lean", [(DQN, LeanDQNPolicy), (QRDQN, LeanQRDQNPolicy)], ids=["dqn", "qrdqn"]
)
def test_lean_policy_trains_bit_for_bit_as_the_stock_one(algo, lean):
    stock, stock_modes, stock_walks = _train(algo, "MlpPolicy")
    model, modes, walks = _train(algo, lean)
    assert type(model.policy) is lean and model._n_updates == stock._n_updates >= 5
    sd, sd_stock = model.policy.state_dict(), stock.policy.state_dict()
    assert sd.keys() == sd_stock.keys()
    for key in sd:
        assert th.equal(sd[key], sd_stock[key]), key
    assert model.replay_buffer.actions.tobytes() == stock.replay_buffer.actions.tobytes()
    # both modes occur, in the same order: evaluation to act, training for the gradient steps
    assert modes == stock_modes and True in modes and False in modes
    # SB3 walks the tree at every greedy decision; the lean policy when the mode changes
    greedy = modes.count(False)
    assert greedy > N_STEPS / 2 and len(stock_walks) >= greedy
    changes = sum(a != b for a, b in zip([True] + walks[:-1], walks, strict=True))
    assert len(walks) == changes < N_STEPS / 10


def test_a_saved_lean_model_loads_with_its_policy(tmp_path):
    model, _, _ = _train(QRDQN, LeanQRDQNPolicy)
    model.save(tmp_path / "model.zip")
    loaded = QRDQN.load(tmp_path / "model.zip", device="cpu")
    assert type(loaded.policy) is LeanQRDQNPolicy
    obs = model.env.reset()
    assert (
        loaded.predict(obs, deterministic=True)[0] == model.predict(obs, deterministic=True)[0]
    ).all()


def test_the_benchmark_trains_the_lean_policies():
    assert METHODS["dqn"].policy("MlpPolicy") is LeanDQNPolicy
    assert METHODS["qrdqn"].policy("MlpPolicy") is LeanQRDQNPolicy
    assert METHODS["qrdqn"].policy("CnnPolicy") == "CnnPolicy"
