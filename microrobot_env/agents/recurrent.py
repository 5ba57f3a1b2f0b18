"""sb3-contrib's LSTM policy with the gradient updates' LSTM pass in one ``nn.LSTM`` call.

``RecurrentPPO`` trains on minibatches of padded sequences (n_seq sequences of at most L steps).
sb3-contrib's ``RecurrentActorCriticPolicy._process_sequence`` runs them through the LSTM in one
call only when no step of the minibatch starts an episode; otherwise it steps the LSTM over the L
time steps in a Python loop, zeroing the state of the sequences whose episode starts at that step.
Its rollout buffer cuts sequences at episode starts, so a start can only be a sequence's first
step; the loop is then the same computation as zeroing those sequences' initial states and making
one call. On this environment, where the 16 swimmers' episodes end together, most minibatches hold
an episode start (all of them in case I, N_T = 2), and the loop makes the updates 6-22 times
slower than the one call (``benchmarks/bench_benchmark_methods.py --stock``).

:class:`SequenceLstmPolicy` is sb3-contrib's policy with that one call when every episode start is
a first step, and sb3-contrib's loop otherwise (a start inside a sequence). The one call computes
the input projections of all steps in one product and sums the weight gradients over the steps
in another order, so values, log-probabilities and gradients agree with sb3-contrib's to float32
rounding (the test allows 1e-6 in the outputs and 1e-5 of the largest gradient), not bit for
bit: a run diverges from sb3-contrib's as it would on another BLAS. ``policy="MlpLstmPolicy"`` of
``RecurrentPPO`` becomes ``policy=SequenceLstmPolicy``; its saved models load as usual.
"""

from __future__ import annotations

import torch as th
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from torch import nn

__all__ = ["SequenceLstmPolicy", "episode_start_positions"]


def episode_start_positions(episode_starts: th.Tensor, n_seq: int) -> str:
    """Where a minibatch's episode starts are: ``"none"``, ``"first"`` (only at the first step of
    its sequences) or ``"inside"`` (at a later step of some sequence); ``episode_starts`` is
    (n_seq * L,) in sequence-major order, as ``_process_sequence`` gets it."""
    starts = episode_starts.reshape((n_seq, -1))
    if bool(th.any(starts[:, 1:] != 0.0)):
        return "inside"
    return "first" if bool(th.any(starts[:, 0] != 0.0)) else "none"


class SequenceLstmPolicy(RecurrentActorCriticPolicy):
    """``MlpLstmPolicy`` of sb3-contrib whose LSTM pass is one call when episodes start only at
    the first step of their sequences (all of RecurrentPPO's updates and rollouts)."""

    @staticmethod
    def _process_sequence(
        features: th.Tensor,
        lstm_states: tuple[th.Tensor, th.Tensor],
        episode_starts: th.Tensor,
        lstm: nn.LSTM,
    ) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
        n_seq = lstm_states[0].shape[1]
        if episode_start_positions(episode_starts, n_seq) == "inside":
            return RecurrentActorCriticPolicy._process_sequence(
                features, lstm_states, episode_starts, lstm
            )
        # (n_seq * L, features) -> (L, n_seq, features), as sb3-contrib does
        sequence = features.reshape((n_seq, -1, lstm.input_size)).swapaxes(0, 1)
        first = episode_starts.reshape((n_seq, -1))[:, 0]
        keep = (1.0 - first).view(1, n_seq, 1)  # zero the states of the starting episodes
        output, states = lstm(sequence, (keep * lstm_states[0], keep * lstm_states[1]))
        return th.flatten(output.transpose(0, 1), start_dim=0, end_dim=1), states
