"""Fluid-free mechanics of the microrobot: overdamped spring dynamics, the Hessian of the
spring energy and static equilibria under a load (tests, rest shapes, the dry beam test of
`sdpd.calibrate`). Not a hydrodynamic model.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .body import Robot
from .springs import harmonic_springs

__all__ = ["dry_dynamics", "all_springs", "spring_hessian", "static_equilibrium"]


def dry_dynamics(
    robot: Robot,
    pos: NDArray,
    t0: float,
    t1: float,
    dt: float,
    gamma: float,
    external: NDArray | None = None,
    fixed: NDArray | None = None,
    time_frozen: bool = False,
) -> NDArray[np.float64]:
    """Overdamped (Brownian-free Stokes-drag) motion ``gamma dr/dt = F_springs + external``.

    A fluid-free stand-in used by the tests (planarity); not a hydrodynamic model.
    pos (n_particles, 3) local positions, copied. ``fixed`` local indices are held. Explicit
    Euler; stable for dt < gamma / (k_l * ~30). ``time_frozen`` keeps the rest lengths at t0.
    """
    if gamma <= 0 or dt <= 0:
        raise ValueError(f"dry_dynamics: gamma={gamma!r} and dt={dt!r} must be > 0")
    saved = robot.offset
    robot.place(0)
    x = np.array(pos, dtype=np.float64, copy=True)
    f = np.zeros_like(x)
    n_steps = int(round((t1 - t0) / dt))
    for step in range(n_steps):
        t = t0 if time_frozen else t0 + step * dt
        f[:] = 0.0
        robot.compute(x, t, f)
        if external is not None:
            f += external
        if fixed is not None:
            f[fixed] = 0.0
        x += (dt / gamma) * f
    robot.place(saved)
    return x


def all_springs(robot: Robot, t: float) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Every spring of the robot as local pairs (m, 2) and rest lengths (m,) at time t."""
    fil, diag = robot.rest_lengths(t)
    pairs = np.concatenate(
        [
            robot.static_pairs,
            robot.filament_pairs.reshape(-1, 2),
            robot.diagonal_pairs.reshape(-1, 2),
        ]
    )
    rest = np.concatenate([robot.static_rest, fil.reshape(-1), diag.reshape(-1)])
    return pairs, rest


def spring_hessian(pos: NDArray, pairs: NDArray, rest: NDArray, k: float) -> NDArray[np.float64]:
    """Dense Hessian (3n, 3n) of the harmonic spring energy at pos (n, 3).

    Block of one spring: k [e e^T + (1 - l0 / r)(I - e e^T)] on (i, i), (j, j), minus it on (i, j).
    """
    n = pos.shape[0]
    d = pos[pairs[:, 0]] - pos[pairs[:, 1]]
    r = np.linalg.norm(d, axis=1)
    e = d / r[:, None]
    ee = e[:, :, None] * e[:, None, :]
    blocks = k * (ee + (1.0 - rest / r)[:, None, None] * (np.eye(3)[None] - ee))
    H = np.zeros((n, 3, n, 3))
    i, j = pairs[:, 0], pairs[:, 1]
    np.add.at(H, (i, slice(None), i, slice(None)), blocks)
    np.add.at(H, (j, slice(None), j, slice(None)), blocks)
    np.add.at(H, (i, slice(None), j, slice(None)), -blocks)
    np.add.at(H, (j, slice(None), i, slice(None)), -blocks)
    return H.reshape(3 * n, 3 * n)


def static_equilibrium(
    robot: Robot,
    t: float,
    external: NDArray | None = None,
    fixed: NDArray | None = None,
    pos0: NDArray | None = None,
    n_load_steps: int = 5,
    tol: float = 1e-9,
    max_iter: int = 30,
) -> NDArray[np.float64]:
    """Positions (n_particles, 3) where the spring forces at time t balance ``external`` (Newton,
    with the load and the rest-length change applied in n_load_steps increments).

    ``fixed`` local indices are held at pos0 (default: the built straight robot). Without fixed
    particles the six rigid modes are removed by a tiny regularisation. Fluid-free.
    """
    x = np.array(robot.positions if pos0 is None else pos0, dtype=np.float64, copy=True)
    n = x.shape[0]
    ext = np.zeros((n, 3)) if external is None else np.asarray(external, dtype=np.float64)
    free = np.ones(n, dtype=bool)
    if fixed is not None:
        free[np.asarray(fixed)] = False
    dof = np.flatnonzero(np.repeat(free, 3))
    k = robot.params.k_l
    saved = robot.offset
    robot.place(0)
    pairs, rest_t = all_springs(robot, t)
    pairs0, rest0 = all_springs(robot, 0.0)
    rest_t, rest0 = rest_t.copy(), rest0.copy()
    reg = 0.0 if fixed is not None and len(fixed) >= 3 else 1e-8 * k
    try:
        for step in range(1, n_load_steps + 1):
            a = step / n_load_steps
            rest = rest0 + a * (rest_t - rest0)
            for _ in range(max_iter):
                f = np.zeros((n, 3))
                harmonic_springs(x, pairs, rest, k, np.zeros(3), f)
                g = (f + a * ext).reshape(-1)[dof]
                if np.max(np.abs(g)) < tol * k:
                    break
                H = spring_hessian(x, pairs, rest, k)[np.ix_(dof, dof)]
                H[np.diag_indices_from(H)] += reg
                dx = np.zeros(3 * n)
                dx[dof] = np.linalg.solve(H, g)
                x += dx.reshape(n, 3)
            else:
                raise RuntimeError(
                    f"static_equilibrium: Newton did not converge at load step {step} "
                    f"(max force {np.max(np.abs(g)):.3g}); use more n_load_steps"
                )
    finally:
        robot.place(saved)
    return x
