"""Cost of one gradient step of the theta_h regression (Fig. 17), by Adam implementation.

    NUMBA_NUM_THREADS=1 python -m benchmarks.bench_regression [--steps 3000]

The paper's protocol (preset ``paper`` of ``microrobot_experiments.figures.inference``) runs
125,000 Adam steps of batch 32 on a 4 x 32 tanh network per fit; at this size the time per step is
the per-call overhead of PyTorch's small-tensor operations. Compares torch.optim.Adam's default
per-tensor loop, ``foreach=True`` (the torch backend), ``fused=True`` and the numba backend
(``microrobot_env.agents.mlp_fit``, float64, what the paper preset uses), each on the same start,
data, minibatch order and learning rates, and says whether the final weights equal the default's
bit for bit, or how far they are from them.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch as th
from torch import nn


def _network() -> nn.Sequential:
    th.manual_seed(0)
    layers: list[nn.Module] = []
    width = 8
    for h in (32, 32, 32, 32):
        layers += [nn.Linear(width, h), nn.Tanh()]
        width = h
    return nn.Sequential(*layers, nn.Linear(width, 1), nn.Tanh())


def _problem(steps: int) -> tuple[th.Tensor, th.Tensor, list[th.Tensor], list[float]]:
    """Data, the minibatch indices and the learning rate of every step."""
    gen = th.Generator().manual_seed(1)
    x = th.randn(40_000, 8, generator=gen)
    y = th.rand(40_000, 1, generator=gen)
    order = th.randperm(len(x), generator=gen)
    batches = [order[(32 * k) % (len(x) - 32) :][:32] for k in range(steps)]
    return x, y, batches, [0.01 / (1.0 + 0.1 * k) for k in range(steps)]


def run_numba(steps: int) -> tuple[float, th.Tensor]:
    from microrobot_env.agents.mlp_fit import AdamState, unpack

    x, y, batches, rates = _problem(steps)
    net = _network()
    state = AdamState(net)
    x64, y64 = x.double().numpy(), y.double().numpy()
    order = th.cat(batches).numpy()
    state.epoch(x64, y64, order[:320], 32, np.asarray(rates[:10]))  # compile; then start over
    state = AdamState(net)
    t0 = time.perf_counter()
    state.epoch(x64, y64, order, 32, np.asarray(rates))
    per_step = (time.perf_counter() - t0) / steps
    unpack(state.params, state.layout, net)
    return per_step, th.cat([p.detach().flatten() for p in net.parameters()])


def run(steps: int, **adam: bool) -> tuple[float, th.Tensor]:
    x, y, batches, rates = _problem(steps)
    net = _network()
    opt = th.optim.Adam(net.parameters(), lr=0.01, **adam)
    t0 = time.perf_counter()
    for k in range(steps):
        for group in opt.param_groups:
            group["lr"] = rates[k]
        idx = batches[k]
        loss = nn.functional.mse_loss(net(x[idx]), y[idx])
        opt.zero_grad()
        loss.backward()
        opt.step()
    per_step = (time.perf_counter() - t0) / steps
    return per_step, th.cat([p.detach().flatten() for p in net.parameters()])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000, help="gradient steps per variant")
    args = ap.parse_args()
    th.set_num_threads(1)
    base_t, base_w = run(args.steps)
    rows = [{"adam": "default", "ms_per_step": round(1e3 * base_t, 3), "bitwise_equal": True}]
    variants = (
        ("foreach", lambda: run(args.steps, foreach=True)),
        ("fused", lambda: run(args.steps, fused=True)),
        ("numba", lambda: run_numba(args.steps)),
    )
    for name, variant in variants:
        t, w = variant()
        rows.append(
            {
                "adam": name,
                "ms_per_step": round(1e3 * t, 3),
                "bitwise_equal": bool(th.equal(w, base_w)),
                "max_weight_difference": float((w - base_w).abs().max()),
            }
        )
    print(json.dumps({"steps": args.steps, "torch": th.__version__, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
