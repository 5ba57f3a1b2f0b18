"""The stepping engine: a batch of swimmers of one configuration, reset and stepped together.

:class:`Swimmers` holds the state of ``m`` swimmers in stacked arrays (frames, the kernels' work
buffers ``[out | memory]``, observations, gaits, start concentrations, decision counts) and is
the one place that turns a decision into physics: :meth:`Swimmers.reset` places a swimmer and
swims its warm-up, :meth:`Swimmers.step` draws each swimmer's noise from its own generator in the
fixed order of :mod:`microrobot_env.noise` (decision noise, motility normals, sensing error) and
advances the batch by one jitted call (the substeps, sensing, memory, observation and rewards of
:func:`~microrobot_env.kinematics.decision_step`). The Gymnasium environment is a batch of one
(stepped by :meth:`Swimmers.step_one`: the same draws and kernel call without the batch's
arrays of actions and draws), the vector environment a batch of ``num_envs``, the batch evaluator
and the Oracle's twin a batch of the tests, so all of them swim the same episode bit for bit from
the same seed (tested).

The kernel is :func:`~microrobot_env.lanes.batch_decision_step_lanes` for several noise-free
Euler swimmers without a recorded trajectory, :func:`~microrobot_env.kinematics.
batch_decision_step` otherwise; the two give the same bits (tested), the first faster.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from microrobot_env import kinematics as kin
from microrobot_env.lanes import batch_decision_step_lanes, lanes_apply
from microrobot_env.noise import (
    draws_per_step,
    motility_substeps,
    noisy_decision,
    sensing_error,
    step_noise,
)
from microrobot_env.swimmer import SwimmerConfig, start_frame

__all__ = ["NO_TRAJ", "SwimmerState", "Swimmers", "reset_swimmer"]

#: A trajectory output of no points: the kernels record nothing.
NO_TRAJ = np.zeros((0, 3))


class Swimmers:
    """``m`` swimmers of the configuration ``cfg``; see the module docstring.

    ``decision_noise``: epsilon of :func:`~microrobot_env.noise.noisy_decision`, drawn by
    :meth:`step` before the step's other noise (0: the caller's actions are swum as given).
    """

    def __init__(self, cfg: SwimmerConfig, m: int, decision_noise: float = 0.0) -> None:
        self.config = cfg
        self.m = m
        self.decision_noise = float(decision_noise)
        self.params = cfg.kernel_params
        """The model vector of the kernels (:func:`~microrobot_env.kinematics.pack_params`)."""
        self.reward_index = kin.OUT_R1 if cfg.reward == "R1" else kin.OUT_R2
        """Index of the configured reward (R1 or R2) in a work buffer."""
        self.frames = np.zeros((m, 4, 3))
        self.works = np.zeros((m, kin.N_OUT + 2 * cfg.n_memory))
        self.obs = np.zeros((m, 2 * cfg.n_memory), dtype=np.float32)
        self.gaits = np.zeros(m, dtype=np.int64)
        self.c_start = np.zeros(m)
        self.decisions = np.zeros(m, dtype=np.int64)
        self._noisy = draws_per_step(cfg)
        self._noise = np.zeros((m, motility_substeps(cfg), 2))
        self._errs = np.zeros(m)
        self._no_traj = np.zeros((m, 0, 3))
        self._lanes = m > 1 and motility_substeps(cfg) == 0 and lanes_apply(self.params)
        self._bind()

    def _bind(self) -> None:
        """The arrays :meth:`step_one` swims: a batch of one keeps its swimmer in arrays of its
        own and the batch arrays as views of them (numba dispatches a call on arrays that own
        their data about 0.25 us faster, of the environment's 4-5 us step); a larger batch, the
        views of its first row."""
        if self.m == 1:
            first = (self.frames[0].copy(), self.works[0].copy(), self.obs[0].copy())
            self.frames, self.works, self.obs = first[0][None], first[1][None], first[2][None]
        else:
            first = (self.frames[0], self.works[0], self.obs[0])
        self._first = first

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        del state["_first"]  # tied to the batch arrays by views: bound again on unpickling
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind()

    @property
    def out(self) -> NDArray[np.float64]:
        """``[c_true, c_sensed, R1, R2, theta_h, h(3), e_grad(3)]`` of each swimmer's last
        interval, (m, 11) (a view)."""
        return self.works[:, : kin.N_OUT]

    @property
    def rewards(self) -> NDArray[np.float64]:
        """The configured reward of each swimmer's last interval (a copy)."""
        return self.works[:, self.reward_index].copy()

    def row(self, i: int) -> SwimmerState:
        """Swimmer ``i``, read and written in place."""
        return SwimmerState(self, i)

    def reset(
        self,
        i: int,
        rng: np.random.Generator,
        options: Mapping[str, Any] | None = None,
        history: list | None = None,
    ) -> None:
        """Start swimmer ``i`` (docs/model.md, Start and warm-up): the start state from
        ``options`` or ``rng``, the first sample, then the warm-up intervals with random gaits;
        appends ``(frame, gait, out)`` of the start and of each warm-up step to ``history``."""
        cfg = self.config
        frame, gait = start_frame(rng, cfg, options)
        err = sensing_error(rng, cfg)
        work, obs = self.works[i], self.obs[i]
        work[:] = 0.0
        out, mem = kin.split_work(work)
        g = cfg.gaits[gait]
        sensed = kin.sense(frame, out, cfg.field.kind_id, cfg.field.params(), g.kappa, g.tau, err)
        mem[0], mem[1] = sensed, g.kappa  # warmup="none": the memory holds copies of this sample
        kin.observe(mem, cfg.norm, obs)
        self.c_start[i] = out[kin.OUT_C_TRUE]
        self.decisions[i] = 0
        if history is not None:
            history.append((frame.copy(), gait, out.copy()))
        params = self.params
        for _ in range(cfg.n_warmup):
            gait = int(rng.integers(cfg.n_gaits))
            noise, err = step_noise(rng, cfg)
            kin.decision_step(frame, work, obs, params, gait, noise, err, NO_TRAJ, 1)
            self.decisions[i] += 1
            if history is not None:
                history.append((frame.copy(), gait, out.copy()))
        self.frames[i] = frame
        self.gaits[i] = gait

    def step(
        self,
        rngs: Sequence[np.random.Generator],
        actions: NDArray[np.int64],
        rows: Sequence[int] | None = None,
        traj: NDArray[np.float64] | None = None,
        stride: int = 1,
    ) -> None:
        """One decision of every swimmer: the gaits ``actions`` (m,), which decision noise may
        replace in place. Only the swimmers ``rows`` (default all) draw noise and count the
        decision; the others are advanced on stale noise, for a caller that overwrites them next
        (the vector environment's automatic resets). ``traj`` (m, k, 3) receives the position
        every ``stride`` substeps."""
        cfg = self.config
        every = range(self.m) if rows is None else rows
        if self.decision_noise > 0:
            eps, n = self.decision_noise, cfg.n_gaits
            for i in every:
                actions[i] = noisy_decision(rngs[i], actions[i], eps, n)
        if self._noisy:
            noise, errs = self._noise, self._errs
            has_normals = noise.shape[1] > 0
            for i in every:
                normals, errs[i] = step_noise(rngs[i], cfg)
                if has_normals:
                    noise[i] = normals
        if self._lanes and traj is None:
            batch_decision_step_lanes(
                self.frames, self.works, self.obs, self.params, actions, self._errs
            )
        else:
            kin.batch_decision_step(
                self.frames,
                self.works,
                self.obs,
                self.params,
                actions,
                self._noise,
                self._errs,
                self._no_traj if traj is None else traj,
                stride,
            )
        if rows is None:
            self.gaits[:] = actions
            self.decisions += 1
        else:
            self.gaits[rows] = actions[rows]
            self.decisions[rows] += 1

    def step_one(
        self,
        rng: np.random.Generator,
        action: int,
        traj: NDArray[np.float64] = NO_TRAJ,
        stride: int = 1,
    ) -> int:
        """:meth:`step` of a batch of one, without the batch's arrays of actions and draws (the
        environment's step, a few microseconds): the same draws in the same order, the same
        kernel call, so the same bits. ``traj`` (k, 3). Returns the decisions so far."""
        cfg = self.config
        if self.decision_noise > 0:
            action = noisy_decision(rng, action, self.decision_noise, cfg.n_gaits)
        noise, err = step_noise(rng, cfg)
        frame, work, obs = self._first
        kin.decision_step(frame, work, obs, self.params, action, noise, err, traj, stride)
        self.gaits[0] = action
        decisions = self.decisions
        k = decisions.item(0) + 1
        decisions[0] = k
        return k

    def advanced(self, i: int, n: int, gait: int) -> None:
        """Record that swimmer ``i`` was advanced ``n`` decisions in place outside :meth:`step`
        (a compiled loop over its state arrays, on draws of
        :func:`~microrobot_env.noise.episode_noise`), the last with ``gait``."""
        self.decisions[i] += n
        if n:
            self.gaits[i] = gait


class SwimmerState:
    """Swimmer ``i`` of a :class:`Swimmers` batch, read and written in place: ``frame`` (4, 3)
    rows r, t, n, b; the kernel's ``work`` buffer ``[out | memory]``; the observation ``obs``
    (views of the batch's arrays); ``gait``, ``c_start`` and the ``decisions`` so far."""

    __slots__ = ("_batch", "_i", "frame", "obs", "out", "work")

    def __init__(self, batch: Swimmers, i: int) -> None:
        self._batch, self._i = batch, i
        self.frame: NDArray[np.float64] = batch.frames[i]
        self.work: NDArray[np.float64] = batch.works[i]
        self.obs: NDArray[np.float32] = batch.obs[i]
        self.out: NDArray[np.float64] = self.work[: kin.N_OUT]
        """``[c_true, c_sensed, R1, R2, theta_h, h(3), e_grad(3)]`` of the last interval."""

    def __reduce__(self) -> tuple:
        return SwimmerState, (self._batch, self._i)  # the views rebuilt, not pickled as copies

    @property
    def gait(self) -> int:
        return self._batch.gaits.item(self._i)

    @property
    def c_start(self) -> float:
        return self._batch.c_start.item(self._i)

    @property
    def decisions(self) -> int:
        return self._batch.decisions.item(self._i)

    @property
    def mem(self) -> NDArray[np.float64]:
        """Memory (2, N_T): sensed concentrations and curvatures, newest first."""
        return kin.split_work(self.work)[1]


def reset_swimmer(
    rng: np.random.Generator,
    cfg: SwimmerConfig,
    options: Mapping[str, Any] | None = None,
    history: list | None = None,
) -> SwimmerState:
    """One swimmer started by :meth:`Swimmers.reset` (a batch of one)."""
    batch = Swimmers(cfg, 1)
    batch.reset(0, rng, options, history)
    return batch.row(0)
