"""The stepping engine: one batch of swimmers behind the env, the vector env and evaluation."""

import importlib
import sys

import numpy as np
import pytest
from gymnasium.utils import seeding

from microrobot_env import noise
from microrobot_env.engine import Swimmers
from microrobot_env.settings import make_config


@pytest.mark.parametrize(
    "kw",
    [
        dict(case="IV", n_memory=4, sensing_noise=0.1, motility_noise=0.1),
        dict(case="II", n_memory=2),  # noise-free: the batch takes the lane kernel
    ],
)
def test_a_batch_of_one_swims_as_each_row_of_a_batch(kw):
    # step_one (the env's step) and step (the vector env's and evaluation's) draw the decision
    # noise, the motility normals and the sensing error in the same order and give the same bits.
    cfg = make_config(**kw)
    m, eps = 3, 0.3
    batch = Swimmers(cfg, m, decision_noise=eps)
    singles = [Swimmers(cfg, 1, decision_noise=eps) for _ in range(m)]
    rngs_b = [seeding.np_random(10 + i)[0] for i in range(m)]
    rngs_s = [seeding.np_random(10 + i)[0] for i in range(m)]
    for i in range(m):
        batch.reset(i, rngs_b[i])
        singles[i].reset(0, rngs_s[i])
    choose = np.random.default_rng(0)
    replaced = 0
    for _ in range(12):
        actions = choose.integers(cfg.n_gaits, size=m)
        swum = actions.copy()
        batch.step(rngs_b, swum)
        replaced += int(np.sum(swum != actions))
        for i, one in enumerate(singles):
            assert one.step_one(rngs_s[i], int(actions[i])) == one.decisions[0]
            assert one.gaits[0] == swum[i]
    assert replaced > 0  # the decision noise did replace gaits
    for i, one in enumerate(singles):
        for name in ("frames", "works", "obs", "gaits", "decisions", "c_start"):
            assert np.array_equal(getattr(one, name)[0], getattr(batch, name)[i]), (i, name)
        assert rngs_s[i].random() == rngs_b[i].random()  # the generators left in the same place


def test_rows_leave_the_other_swimmers_uncounted_and_undrawn():
    cfg = make_config(case="IV", n_memory=4, sensing_noise=0.1)
    sw = Swimmers(cfg, 2)
    rngs = [seeding.np_random(i)[0] for i in range(2)]
    for i in range(2):
        sw.reset(i, rngs[i])
    before = rngs[1].bit_generator.state
    sw.step(rngs, np.array([0, 1]), rows=[0])
    assert sw.decisions.tolist() == [cfg.n_warmup + 1, cfg.n_warmup]
    assert rngs[1].bit_generator.state == before


def test_the_former_wrappers_module_warns_and_gives_the_noise_objects():
    sys.modules.pop("microrobot_env.wrappers", None)
    with pytest.warns(DeprecationWarning, match="microrobot_env.noise"):
        wrappers = importlib.import_module("microrobot_env.wrappers")
    for name in wrappers.__all__:
        assert getattr(wrappers, name) is getattr(noise, name)
