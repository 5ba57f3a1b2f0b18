"""The instruction mix of the compiled SDPD force kernels, to compare two versions of the hot loop.

    NUMBA_CACHE_DIR=$(mktemp -d) NUMBA_NUM_THREADS=1 python benchmarks/sdpd_kernel_asm.py > a.txt
    (change the kernels)
    NUMBA_CACHE_DIR=$(mktemp -d) NUMBA_NUM_THREADS=1 python benchmarks/sdpd_kernel_asm.py > b.txt
    diff a.txt b.txt

Compiles the two passes `forces.density_half` and `forces.forces_half` for a small box and
prints, per kernel, the number of machine instructions and how often each opcode
occurs. Numba cannot show the assembly of cached code, hence the fresh cache directory. The same
opcode counts mean the same work per pair whatever the machine's load (wall-clock timings on a
shared machine cannot resolve a few per cent).
"""

from __future__ import annotations

import collections

from sdpd import TABLE_IV, Simulation, forces, systems


def main() -> None:
    st = systems.periodic_box((5.1, 5.1, 5.1), TABLE_IV, kbt=TABLE_IV.kbt, jitter=0.3, seed=0)
    sim = Simulation(st, TABLE_IV, seed=1)
    sim.run(1, progress=False)
    for name in ("density_half", "forces_half"):
        for asm in getattr(forces, name).inspect_asm().values():
            ops = [line.split()[0] for line in asm.splitlines()
                   if line.startswith("\t") and not line.strip().startswith(".")]  # fmt: skip
            if not ops:
                raise SystemExit("no assembly: use a fresh NUMBA_CACHE_DIR (see the docstring)")
            print(f"{name}: {len(ops)} instructions")
            for op, k in sorted(collections.Counter(ops).items()):
                print(f"  {op} {k}")


if __name__ == "__main__":
    main()
