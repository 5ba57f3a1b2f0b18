"""Does the order of the particles in memory cost the SDPD solver, and would renumbering help?

    NUMBA_NUM_THREADS=1 python benchmarks/bench_sdpd_order.py --sizes 30000 100000
    python benchmarks/bench_sdpd_order.py --checkpoint RUN/omega_1.2/checkpoint.npz --preset cpu \
        --rho 10 --box 25.5 18 15 --omega 1.2

Timing: the benchmark box of `bench_sdpd.py` (a jittered lattice, built in lattice order) is
stepped in three copies that differ only in the order of their particles: as built, sorted along a
Morton curve of cells of side 1.2 (r_c + skin), and a random permutation. The copies advance
`--chunk` steps in turns, `--rounds` times (the order of the turns reversed every other round),
each turn timed in process CPU time. The copies' random pair forces are keyed by index, so their
trajectories differ statistically, not in cost.

Locality of a production run (`--checkpoint`): the median |i - j| of the pairs within r_c and
the share of pairs with |i - j| < 2000, for the run's initial system (rebuilt from the preset,
`--rho`, `--box`, `--omega`) and for the checkpoint, and how far the particles moved in between.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np
from numpy.typing import NDArray

from sdpd import TABLE_IV, Simulation, systems
from sdpd.params import NeighbourParams
from sdpd.state import ParticleState


def permuted(st: ParticleState, perm: NDArray[np.int64]) -> ParticleState:
    """A copy of st with its per-particle arrays in the order perm."""
    kw = {}
    for f in dataclasses.fields(st):
        v = getattr(st, f.name)
        if isinstance(v, np.ndarray) and v.shape[:1] == (st.n,):
            v = v[perm].copy()
        kw[f.name] = v
    return ParticleState(**kw)


def morton_order(pos: NDArray[np.float64], box: NDArray[np.float64], cell: float) -> NDArray:
    """Indices that sort the particles along a Morton (Z-order) curve of cells of side ~cell."""
    nc = np.maximum((box / cell).astype(np.int64), 1)
    c = np.minimum((np.mod(pos, box) / (box / nc)).astype(np.int64), nc - 1)
    key = np.zeros(len(pos), np.int64)
    for bit in range(int(np.ceil(np.log2(nc.max() + 1)))):
        for ax in range(3):
            key |= ((c[:, ax] >> bit) & 1) << (3 * bit + ax)
    return np.argsort(key, kind="stable")


def time_orders(n: int, rounds: int, chunk: int, warmup: int) -> None:
    L = (n / TABLE_IV.d0) ** (1 / 3)
    st = systems.periodic_box((L, L, L), TABLE_IV, kbt=TABLE_IV.kbt, jitter=0.3, seed=0)
    orders = {
        "lattice (as built)": np.arange(st.n),
        "Morton": morton_order(st.pos, st.box, 1.2),
        "random": np.random.default_rng(0).permutation(st.n),
    }
    sims = {}
    for name, perm in orders.items():
        sims[name] = Simulation(permuted(st, perm), TABLE_IV, seed=1,
                                neighbour=NeighbourParams(skin=0.2))  # fmt: skip
        sims[name].run(warmup, progress=False)
    cpu: dict[str, list[float]] = {k: [] for k in sims}
    for r in range(rounds):
        for name in list(sims) if r % 2 == 0 else list(sims)[::-1]:
            c0 = time.process_time()
            sims[name].run(chunk, progress=False)
            cpu[name].append(time.process_time() - c0)
    base = cpu["lattice (as built)"]
    for name, c in cpu.items():
        ratio = statistics.median(b / x for b, x in zip(base, c, strict=True))
        print(f"{st.n} particles, {name}: {chunk * rounds * st.n / sum(c):.3g} particle-steps "
              f"per CPU-s, speed against lattice order (median per round) {ratio:.2f}x",
              flush=True)  # fmt: skip


def locality(pos: NDArray[np.float64], box: NDArray[np.float64], rc: float) -> tuple[float, float]:
    """(median |i - j|, share with |i - j| < 2000) over the pairs within rc (minimum image)."""
    from scipy.spatial import cKDTree

    pairs = cKDTree(np.mod(pos, box), boxsize=box).query_pairs(rc, output_type="ndarray")
    d = np.abs(pairs[:, 0] - pairs[:, 1])
    return float(np.median(d)), float(np.mean(d < 2000))


def run_locality(a: argparse.Namespace) -> None:
    from sdpd.swim import build_system
    from sdpd.swim_presets import PRESETS, with_

    preset = with_(PRESETS[a.preset], rho=a.rho, box=tuple(a.box))
    start = build_system(preset, preset.schedule(a.omega)).state
    with np.load(a.checkpoint) as z:
        pos, box = z["pos"], z["box"]
    if len(pos) != start.n:
        raise SystemExit(f"--checkpoint has {len(pos)} particles, the preset builds {start.n}")
    for name, p in (("initial system", start.pos), ("checkpoint", pos)):
        med, near = locality(p, box, 1.0)
        print(f"{name}: median |i - j| of the pairs within r_c {med:.0f}, share < 2000 {near:.3f}")
    moved = np.linalg.norm(pos - start.pos, axis=1)
    print("displacement since the start, median / 90 % / 99 % / max:",
          " / ".join(f"{x:.2f}" for x in np.percentile(moved, [50, 90, 99, 100])))  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[30_000])
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--chunk", type=int, default=5)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--checkpoint", default=None, help="a swim run's checkpoint.npz")
    ap.add_argument("--preset", default="cpu")
    ap.add_argument("--rho", type=float, default=30.0)
    ap.add_argument("--box", type=float, nargs=3, default=None)
    ap.add_argument("--omega", type=float, default=1.2)
    a = ap.parse_args()
    if a.rounds < 1 or a.chunk < 1 or a.warmup < 0 or min(a.sizes) < 1000:
        ap.error("--rounds and --chunk must be >= 1, --warmup >= 0 and --sizes >= 1000")
    if a.checkpoint is not None:
        if a.box is None:
            ap.error("--checkpoint needs --box LX LY LZ (the run's preset box)")
        run_locality(a)
        return
    for n in a.sizes:
        time_orders(n, a.rounds, a.chunk, a.warmup)


if __name__ == "__main__":
    main()
