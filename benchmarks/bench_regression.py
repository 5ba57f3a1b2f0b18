"""Cost of one gradient step of the theta_h regression (Fig. 17), by Adam implementation.

    NUMBA_NUM_THREADS=1 python -m benchmarks.bench_regression [--steps 3000]

The paper's protocol (preset ``paper`` of ``microrobot_env.agents.inference``) runs 125,000 Adam
steps of batch 32 on a 4 x 32 tanh network per fit; at this size the time per step is the
per-call overhead of PyTorch's small-tensor operations. Compares torch.optim.Adam's default
per-tensor loop, ``foreach=True`` (what the regression uses) and ``fused=True``, each on the same
data and minibatch order, and says whether the final weights equal the default's bit for bit.
"""

from __future__ import annotations

import argparse
import json
import time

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


def run(steps: int, **adam: bool) -> tuple[float, th.Tensor]:
    gen = th.Generator().manual_seed(1)
    x = th.randn(40_000, 8, generator=gen)
    y = th.rand(40_000, 1, generator=gen)
    net = _network()
    opt = th.optim.Adam(net.parameters(), lr=0.01, **adam)
    order = th.randperm(len(x), generator=gen)
    t0 = time.perf_counter()
    for k in range(steps):
        for group in opt.param_groups:
            group["lr"] = 0.01 / (1.0 + 0.1 * k)
        i = (32 * k) % (len(x) - 32)
        idx = order[i : i + 32]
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
    for name, kw in (("foreach", {"foreach": True}), ("fused", {"fused": True})):
        t, w = run(args.steps, **kw)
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
