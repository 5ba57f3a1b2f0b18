"""Stability checks of an SDPD run: the kernel that scans the state after every step and the
error that stops a run.

`check_state` finds the first non-finite position, velocity, spin, force, torque or density
(or a density <= 0), and otherwise the largest local acoustic number (c_i + |v_i|) dt / h with
the local sound speed c_i = sqrt(P_0 nu (d_i/d_0)^(nu-1) / (m_i d_0)). `StabilityError` names
the step, the particle, the quantity and the last good checkpoint.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .state import PTYPE_NAMES, WALL

__all__ = ["StabilityError", "check_state", "QUANTITIES", "CODE_ACOUSTIC"]

QUANTITIES = ("position", "velocity", "spin", "force", "torque", "density")
"""What `check_state`'s codes 0-5 stand for."""
CODE_ACOUSTIC = 6
"""`check_state`'s code of an acoustic number above the limit."""


class StabilityError(RuntimeError):
    """A value turned non-finite or a stability limit was broken.

    Attributes: step, particle (-1 if not particle-specific), quantity, value, limit,
    checkpoint (path of the last good checkpoint or None); hint: what to do, the line a console
    script prints under the message (`microrobot_experiments.core.cli.run`).
    """

    hint = (
        "the time step is too long for this fluid and robot: rerun with a shorter one (a new run "
        "folder; microrobot-sdpd gait-table --dt-pref)"
    )

    def __init__(
        self,
        step: int,
        particle: int,
        quantity: str,
        value: float,
        limit: float | None = None,
        checkpoint: str | None = None,
        ptype: int | None = None,
    ) -> None:
        self.step = step
        self.particle = particle
        self.quantity = quantity
        self.value = value
        self.limit = limit
        self.checkpoint = checkpoint
        who = f"particle {particle}" + (f" ({PTYPE_NAMES[ptype]})" if ptype is not None else "")
        if particle < 0:
            who = "the run"
        lim = f" > limit {limit:g}" if limit is not None else ""
        ck = f"; last good checkpoint: {checkpoint}" if checkpoint else "; no checkpoint written"
        super().__init__(f"step {step}: {who}: {quantity} = {value!r}{lim}{ck}")


_CHUNKS = 64  # fixed work split of the checks: the result never depends on the thread count


@njit(cache=True, parallel=True)
def check_state(pos, vel, spin, force, torque, dens, mass, ptype, c2coef, d0, nu, dt_over_h, lim):  # type: ignore[no-untyped-def]
    """First non-finite value (code 0-5 = position .. density) or the largest acoustic number
    above lim (code 6). Returns (code, particle, value); code -1 if all is well.

    Fixed chunks of particles in parallel, then the chunks in order: the same answer as one
    loop over the particles (the first bad particle, the first of equal largest numbers)."""
    n = pos.shape[0]
    size = (n + _CHUNKS - 1) // _CHUNKS
    bad_code = np.full(_CHUNKS, -1, dtype=np.int64)
    bad_i = np.zeros(_CHUNKS, dtype=np.int64)
    bad_v = np.zeros(_CHUNKS)
    worst_i = np.full(_CHUNKS, -1, dtype=np.int64)
    worst_v = np.zeros(_CHUNKS)
    for b in prange(_CHUNKS):
        wv = 0.0
        for i in range(b * size, min(n, (b + 1) * size)):
            code = -1
            val = 0.0
            for c in range(3):
                if not math.isfinite(pos[i, c]):
                    code, val = 0, pos[i, c]
                elif not math.isfinite(vel[i, c]):
                    code, val = 1, vel[i, c]
                elif not math.isfinite(spin[i, c]):
                    code, val = 2, spin[i, c]
                elif not math.isfinite(force[i, c]):
                    code, val = 3, force[i, c]
                elif not math.isfinite(torque[i, c]):
                    code, val = 4, torque[i, c]
                if code >= 0:
                    break
            if code < 0 and not (math.isfinite(dens[i]) and dens[i] > 0.0):
                code, val = 5, dens[i]
            if code >= 0:
                bad_code[b] = code
                bad_i[b] = i
                bad_v[b] = val
                break
            if ptype[i] == WALL:
                continue
            cs = math.sqrt(c2coef * (dens[i] / d0) ** (nu - 1.0) / mass[i])
            v = math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)
            a = (cs + v) * dt_over_h
            if a > wv:
                wv = a
                worst_i[b] = i
        worst_v[b] = wv
    for b in range(_CHUNKS):
        if bad_code[b] >= 0:
            return bad_code[b], bad_i[b], bad_v[b]
    worst = -1
    wv = 0.0
    for b in range(_CHUNKS):
        if worst_v[b] > wv:
            wv = worst_v[b]
            worst = worst_i[b]
    if wv > lim:
        return CODE_ACOUSTIC, worst, wv
    return -1, worst, wv
