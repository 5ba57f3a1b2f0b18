"""The compiled episode loop (agents.dqn.episode_kernel) trains bit for bit as the step-by-step
loop: weights, replay buffer, episodes.csv and the TensorBoard scalars of the training script, and
the random streams it leaves behind."""

from __future__ import annotations

import csv
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import microrobot_env  # noqa: F401
from microrobot_env.agents import DoubleDQN, paper_protocol
from microrobot_env.agents.dqn import rollout
from microrobot_env.env import MicroRobotChemotaxisEnv
from microrobot_env.noise import episode_noise, step_noise
from microrobot_env.settings import make_config
from microrobot_experiments.training import train

th.set_num_threads(1)


@pytest.mark.parametrize(
    "kwargs",
    [dict(case="IV", motility_noise=0.1, sensing_noise=0.05), dict(case="II", sensing_noise=0.2)],
)
def test_episode_noise_is_n_calls_of_step_noise(kwargs):
    cfg = make_config(**kwargs)
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    noise, errors = episode_noise(a, cfg, 7)
    for i in range(7):
        n, e = step_noise(b, cfg)
        np.testing.assert_array_equal(noise[i], n)
        assert errors[i] == e
    assert a.random() == b.random()  # both generators left in the same state


def _scalars(folder: Path) -> dict[str, list[tuple[int, float]]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(folder), size_guidance={"scalars": 0})
    acc.Reload()
    tags = [t for t in acc.Tags()["scalars"] if not t.startswith("time/")]  # wall-clock rates
    return {t: [(e.step, e.value) for e in acc.Scalars(t)] for t in tags}


def _train(tmp_path: Path, name: str, compiled: bool, monkeypatch, **env) -> dict:
    """A training-script run on one rollout path; what it wrote, loaded."""
    calls = []
    if compiled:
        kernel = rollout.run_decisions
        monkeypatch.setattr(
            rollout, "run_decisions", lambda *a: calls.append(1) or kernel(*a), raising=True
        )
    else:
        monkeypatch.setattr(rollout, "_compiled_stack", lambda env: None)
    args = train.Args(
        name=name, runs_dir=str(tmp_path), progress=False, checkpoint_every=0, seed=2, **env
    )
    run = train.main(args)
    monkeypatch.undo()
    episodes = args.episodes
    assert len(calls) == (episodes if compiled else 0)
    model = DoubleDQN.load(run / "model.zip")
    model.load_replay_buffer(run / "checkpoints" / f"episode_{episodes:05d}_buffer.pkl")
    with open(run / "episodes.csv") as fh:
        rows = [{k: v for k, v in row.items() if k != "wall_s"} for row in csv.DictReader(fh)]
    return dict(model=model, rows=rows, scalars=_scalars(run / "tb"))


@pytest.mark.parametrize(
    ("episodes", "env"),
    [
        (300, dict(case="IV", n_memory=4)),  # the paper's protocol; the buffer wraps twice
        (120, dict(case="IV", n_memory=2, motility_noise=0.1, sensing_noise=0.05)),
    ],
)
def test_compiled_rollout_trains_bit_for_bit_as_the_step_path(tmp_path, monkeypatch, episodes, env):
    env = dict(env, t_life=6.0, episodes=episodes)
    fast = _train(tmp_path, "compiled", True, monkeypatch, **env)
    slow = _train(tmp_path, "step", False, monkeypatch, **env)
    assert fast["rows"] == slow["rows"] and len(fast["rows"]) == episodes
    assert fast["scalars"] == slow["scalars"]
    assert len(fast["scalars"]["episode/return"]) == episodes
    a, b = fast["model"], slow["model"]
    for net in ("q_net", "q_net_target"):
        for p, q in zip(getattr(a, net).parameters(), getattr(b, net).parameters(), strict=True):
            assert th.equal(p, q)
    assert a.replay_buffer.full == b.replay_buffer.full == (a.num_timesteps > a.buffer_size)
    assert a.replay_buffer.pos == b.replay_buffer.pos
    for name in ("observations", "next_observations", "actions", "rewards", "dones", "timeouts"):
        ours, theirs = getattr(a.replay_buffer, name), getattr(b.replay_buffer, name)
        np.testing.assert_array_equal(ours, theirs)
    # the exploration and minibatch generator continues identically
    assert a.rng.random() == b.rng.random()


def test_a_per_step_callback_or_a_wrapper_takes_the_step_path():
    from stable_baselines3.common.callbacks import BaseCallback

    from microrobot_env.noise import DecisionNoise

    class Count(BaseCallback):
        def _on_step(self) -> bool:
            return True

    def agent(env):
        return DoubleDQN(env=env, seed=0, **paper_protocol("R1"))

    plain = gym.make("MicroRobotChemotaxis-v0", t_life=2.0)
    model = agent(plain)
    model.learn_episodes(1)
    assert model.rollout_path == "compiled"
    model.learn_episodes(2, callback=Count())
    assert model.rollout_path == "step"
    model = agent(DecisionNoise(gym.make("MicroRobotChemotaxis-v0", t_life=2.0), 0.1))
    model.learn_episodes(1)
    assert model.rollout_path == "step"
    model = agent(gym.make("MicroRobotChemotaxis-v0", t_life=2.0, render_mode="rgb_array"))
    model.learn_episodes(1)
    assert model.rollout_path == "step"
    model = DoubleDQN(env=plain, seed=0, **paper_protocol("R1", fast_rollout=False))
    model.learn_episodes(1)
    assert model.rollout_path == "sb3"


def test_the_compiled_path_refuses_a_non_finite_state_with_the_state(monkeypatch):
    reset = MicroRobotChemotaxisEnv.reset

    def poisoned(self, **kwargs):
        out = reset(self, **kwargs)
        self._state.frame[0, 0] = np.nan  # what no construction bound can foresee
        return out

    monkeypatch.setattr(MicroRobotChemotaxisEnv, "reset", poisoned)
    model = DoubleDQN(env=gym.make("MicroRobotChemotaxis-v0"), seed=0, **paper_protocol("R1"))
    with pytest.raises(FloatingPointError, match=r"step 4: non-finite state .*position=\[nan"):
        model.learn_episodes(1)
    assert model.rollout_path == "compiled" and model.replay_buffer.size() == 0


@pytest.mark.parametrize("activation", [th.nn.Tanh, th.nn.ReLU])
def test_greedy_gait_equals_mlp_argmax_bit_for_bit(activation):
    from microrobot_env.agents.dqn.episode_kernel import kernel_net
    from microrobot_env.agents.greedy import mlp_argmax, mlp_forward, pack_mlp
    from microrobot_env.mlp import greedy_gait, greedy_gait_exact

    env = gym.make("MicroRobotChemotaxis-v0", case="IV", n_memory=4)
    kw = paper_protocol("R1", policy_kwargs=dict(net_arch=[32, 17, 32], activation_fn=activation))
    model = DoubleDQN(env=env, seed=1, **kw)
    params, layout, acts = pack_mlp(model.q_net)
    params_t, layout_t, acts_t, h, s, k, norms = kernel_net(model.q_net)
    obs = np.random.default_rng(2).normal(scale=3.0, size=(3000, 8)).astype(np.float32)
    gaits = []
    for o in obs:
        gaits.append(greedy_gait(o, params_t, layout_t, acts_t, h, s, k, norms))
        assert gaits[-1] == mlp_argmax(o, params, layout, acts)
        assert greedy_gait_exact(o, params_t, layout_t, acts_t, h, s) == gaits[-1]
        # the exact pass's Q-values (left in the scratch vector) are the same doubles
        assert np.array_equal(h[:2], mlp_forward(o, params, layout, acts))
    assert 0 < sum(gaits) < len(gaits)


class _PerDecision:
    """A policy that only has ``predict``: evaluate() tests it one decision at a time."""

    def __init__(self, policy):
        self.predict = policy.predict


@pytest.mark.parametrize(
    ("env", "epsilon"),
    [
        (dict(case="IV", n_memory=4), 0.0),
        (dict(case="IV", n_memory=2), 0.2),
        (dict(case="II", n_memory=4, motility_noise=0.06), 0.0),
        (dict(case="IV", n_memory=4, sensing_noise=0.08), 0.1),
    ],
)
def test_compiled_tests_of_a_model_equal_the_per_decision_loop(env, epsilon):
    from microrobot_env.evaluation import COMPILED_CHUNK, evaluate

    kw = dict(env, t_life=20.0)
    model = DoubleDQN(env=gym.make("MicroRobotChemotaxis-v0", **kw), seed=3, **paper_protocol("R1"))
    model.learn_episodes(3)
    greedy = model.greedy_policy()
    n = COMPILED_CHUNK + 6  # two compiled calls
    fast = evaluate(greedy, kw, n_tests=n, seed=5, epsilon=epsilon)
    slow = evaluate(_PerDecision(greedy), kw, n_tests=n, seed=5, epsilon=epsilon)
    np.testing.assert_array_equal(fast.gains, slow.gains)
    assert fast.seeds == slow.seeds and np.ptp(fast.gains) > 0


def test_the_rollout_reads_and_writes_no_private_attribute():
    # the loop reaches the agent, the env and SB3's objects through their public names only
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(rollout))
    private = {
        f"{ast.unparse(node.value)}.{node.attr}"
        for node in ast.walk(tree)
        if isinstance(node, ast.Attribute)
        and node.attr.startswith("_")
        and not node.attr.startswith("__")
    }
    assert private == set()


def test_the_foreach_optimizer_trains_bit_for_bit_as_the_per_tensor_one(tmp_path):
    """DoubleDQN runs Adam's multi-tensor update (faster); weights and Adam's moments after a
    training equal those of the per-tensor loop, and a saved and loaded model keeps it."""

    def train_one(foreach):
        env = gym.make("MicroRobotChemotaxis-v0", case="IV", n_memory=4)
        model = DoubleDQN(env=env, seed=4, **paper_protocol("R1"))
        assert all(g["foreach"] for g in model.policy.optimizer.param_groups)
        for group in model.policy.optimizer.param_groups:
            group["foreach"] = foreach
        model.learn_episodes(40)
        state = model.policy.optimizer.state_dict()["state"]
        moments = [state[k][m].numpy() for k in sorted(state) for m in ("exp_avg", "exp_avg_sq")]
        return model, [p.detach().numpy().copy() for p in model.q_net.parameters()], moments

    _, w_multi, m_multi = train_one(True)
    model, w_single, m_single = train_one(False)
    assert all(np.array_equal(a, b) for a, b in zip(w_multi, w_single, strict=True))
    assert all(np.array_equal(a, b) for a, b in zip(m_multi, m_single, strict=True))
    model.save(tmp_path / "m.zip")  # its optimizer state says foreach=False
    loaded = DoubleDQN.load(tmp_path / "m.zip")
    assert all(g["foreach"] for g in loaded.policy.optimizer.param_groups)


@pytest.mark.parametrize("activation", [th.nn.Tanh, th.nn.ReLU])
def test_q_values_are_the_networks_forward_and_backward_bit_for_bit(activation):
    from microrobot_env.agents.dqn.agent import q_values

    env = gym.make("MicroRobotChemotaxis-v0", case="IV", n_memory=4)
    kw = paper_protocol("R1", policy_kwargs=dict(net_arch=[32, 17, 32], activation_fn=activation))
    net = DoubleDQN(env=env, seed=2, **kw).q_net
    obs = th.from_numpy(np.random.default_rng(3).normal(size=(128, 8)).astype(np.float32))
    grads = []
    for forward in (net, lambda o: q_values(net, o)):
        net.zero_grad()
        q = forward(obs)
        (q**2).sum().backward()
        grads.append((q.detach().clone(), [p.grad.clone() for p in net.parameters()]))
    (q_a, g_a), (q_b, g_b) = grads
    assert th.equal(q_a, q_b) and all(th.equal(a, b) for a, b in zip(g_a, g_b, strict=True))
    assert q_values(net, obs.double()).dtype == th.float32  # another input: the module's path
