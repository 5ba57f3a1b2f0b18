"""SequenceLstmPolicy against sb3-contrib's MlpLstmPolicy on RecurrentPPO's own minibatches: the
same values, log-probabilities, entropies and gradients to float32 rounding, sb3-contrib's loop
where an episode starts inside a sequence, same-seed training, save and load."""

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

import torch as th  # noqa: E402
from sb3_contrib import RecurrentPPO  # noqa: E402
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy  # noqa: E402

from microrobot_env.agents.recurrent import (  # noqa: E402
    SequenceLstmPolicy,
    episode_start_positions,
)
from microrobot_env.agents.vec_env import MicroRobotChemotaxisSB3VecEnv  # noqa: E402

KW = dict(n_steps=64, batch_size=128, n_epochs=1, policy_kwargs=dict(lstm_hidden_size=8))
ENV = dict(case="I", n_memory=2, t_life=2.0)  # 10-decision episodes: many starts per rollout


def _model(seed=0):
    venv = MicroRobotChemotaxisSB3VecEnv(4, **ENV)
    return RecurrentPPO(SequenceLstmPolicy, venv, seed=seed, device="cpu", **KW)


def _pass(policy, data, calls):
    """Values, log-probabilities and entropies, the gradients; ``calls`` counts the actor
    LSTM's ``forward`` calls."""
    policy.zero_grad()
    calls.clear()
    hook = policy.lstm_actor.register_forward_hook(lambda *_: calls.append(1))
    values, log_prob, entropy = policy.evaluate_actions(
        data.observations, data.actions.long().flatten(), data.lstm_states, data.episode_starts
    )
    hook.remove()
    (values.sum() + log_prob.sum() + entropy.sum()).backward()
    out = th.cat([values.flatten(), log_prob, entropy]).detach().clone()
    grads = th.cat([p.grad.flatten() for p in policy.parameters() if p.grad is not None])
    return out, grads.clone()


def test_episode_start_positions():
    assert episode_start_positions(th.zeros(6), 2) == "none"
    assert episode_start_positions(th.tensor([1.0, 0, 0, 0, 0, 0]), 2) == "first"
    assert episode_start_positions(th.tensor([0.0, 0, 0, 1, 0, 0]), 2) == "first"
    assert episode_start_positions(th.tensor([0.0, 0, 0, 0, 1, 0]), 2) == "inside"


def test_updates_equal_sb3_contrib_on_its_own_minibatches():
    model = _model()
    model.learn(total_timesteps=KW["n_steps"] * 4)  # fills the rollout buffer
    stock = RecurrentActorCriticPolicy(
        model.observation_space, model.action_space, model.lr_schedule, **model.policy_kwargs
    )
    stock.load_state_dict(model.policy.state_dict())
    where, calls, calls_stock = [], [], []
    for data in model.rollout_buffer.get(KW["batch_size"]):
        where.append(episode_start_positions(data.episode_starts, data.lstm_states.pi[0].shape[1]))
        out, grads = _pass(model.policy, data, calls)
        out_stock, grads_stock = _pass(stock, data, calls_stock)
        assert len(calls) == 1  # one LSTM call per minibatch
        if where[-1] == "first":  # sb3-contrib: one call per time step
            assert len(calls_stock) == data.observations.shape[0] // data.lstm_states.pi[0].shape[1]
        # float32 rounding: the one call sums the input projections in another order
        np.testing.assert_allclose(out, out_stock, rtol=0, atol=1e-6)
        scale = float(grads_stock.abs().max())
        np.testing.assert_allclose(grads, grads_stock, rtol=0, atol=1e-5 * scale)
    # the case that matters was tested: sb3-contrib loops there, SequenceLstmPolicy does not
    assert "first" in where and "inside" not in where


def test_an_episode_start_inside_a_sequence_takes_sb3_contribs_loop():
    th.manual_seed(0)
    lstm = th.nn.LSTM(3, 5)
    n_seq, length = 2, 4
    features = th.randn(n_seq * length, 3)
    states = (th.randn(1, n_seq, 5), th.randn(1, n_seq, 5))
    starts = th.zeros(n_seq * length)
    starts[length + 2] = 1.0  # the second sequence starts an episode at its third step
    fast, _ = SequenceLstmPolicy._process_sequence(features, states, starts, lstm)
    loop, _ = RecurrentActorCriticPolicy._process_sequence(features, states, starts, lstm)
    assert th.equal(fast, loop)
    one_call, _ = lstm(features.reshape(n_seq, length, 3).swapaxes(0, 1), states)
    one_call = one_call.transpose(0, 1).reshape(n_seq * length, 5)
    assert not th.allclose(one_call, loop)  # the reset is needed: the loop is not a formality


def test_same_seed_same_training_and_save_load(tmp_path):
    a = _model(seed=3).learn(total_timesteps=KW["n_steps"] * 4 * 2)
    b = _model(seed=3).learn(total_timesteps=KW["n_steps"] * 4 * 2)  # torch's global generator
    for pa, pb in zip(a.policy.parameters(), b.policy.parameters(), strict=True):
        assert th.equal(pa, pb)
    a.save(tmp_path / "m.zip")
    loaded = RecurrentPPO.load(tmp_path / "m.zip", device="cpu")
    assert type(loaded.policy) is SequenceLstmPolicy
    obs = a.get_env().reset()
    act, state = a.predict(obs, deterministic=True)
    act2, state2 = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(act, act2)
    np.testing.assert_array_equal(state[0], state2[0])
