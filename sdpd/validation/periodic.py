"""Validation flows in periodic boxes: reverse Poiseuille flow (viscosity), a standing sound wave
(sound speed), equipartition (temperatures) and a time-step scan (acoustic stability).

Each runs one small system at the given fluid parameters and returns a JSON-serialisable dict
of measured numbers and profiles; `microrobot-sdpd validate` and the slow tests call them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..body_forces import ReversePoiseuilleForce
from ..params import FluidParams, StabilityLimits
from ..profiles import (
    block_profile,
    check_averaging,
    fit_reverse_poiseuille,
    profile_blocks,
    reverse_poiseuille_profile,
    velocity_profile,
)
from ..simulation import Simulation, StabilityError
from ..systems import check_melt, lattice_spacing, layer_order, melt, periodic_box

__all__ = ["run_reverse_poiseuille", "run_sound_wave", "run_equipartition", "run_stability_scan"]


def run_reverse_poiseuille(
    params: FluidParams,
    *,
    box: tuple[float, float, float] = (4.0, 4.0, 12.0),
    g: float = 0.35,
    n_steps: int = 4000,
    n_avg: int = 1500,
    sample_every: int = 10,
    nbins: int = 24,
    seed: int = 0,
    progress: bool = False,
    melt_steps: int = 0,
    melt_kbt: float = 1.0,
) -> dict[str, object]:
    """Periodic reverse Poiseuille flow (`sdpd.profiles` module docstring): shear viscosity from
    a fit of the time-averaged profile of the last n_avg steps. Returns eta, its ratio to
    params.eta, the profile and the analytic curve. melt_steps > 0: the starting lattice is
    first melted at melt_kbt (`systems.melt`); layer_order in the result: how much of it is
    left at the end."""
    check_averaging(n_steps, n_avg, sample_every)
    check_melt(melt_steps, melt_kbt)
    st = periodic_box(box, params, kbt=params.kbt, jitter=0.5, seed=seed)
    if melt_steps:
        st = melt(st, params, n_steps=melt_steps, kbt=melt_kbt, seed=seed, progress=progress)
    Lz = float(box[2])
    sim = Simulation(st, params, seed=seed, extra_forces=[ReversePoiseuilleForce(st.mass, g, Lz)])
    us: list[NDArray[np.float64]] = []
    cs: list[NDArray[np.int64]] = []

    def sample(s) -> None:  # type: ignore[no-untyped-def]
        if s.state.step > n_steps - n_avg:
            z, u, c = velocity_profile(s.state, lo=0.0, hi=Lz, nbins=nbins)
            us.append(u)
            cs.append(c)

    sim.run(n_steps, callbacks=[(sample_every, sample)], progress=progress, desc="rev. Poiseuille")
    z = 0.5 * (np.linspace(0, Lz, nbins + 1)[1:] + np.linspace(0, Lz, nbins + 1)[:-1])
    nb = min(10, len(us))
    u, u_err = block_profile(np.array(us), np.array(cs), nb)
    eta = fit_reverse_poiseuille(z, u, g, Lz, params.rho0)
    # blocked error of eta: the fit of each block's profile
    blocks = [fit_reverse_poiseuille(z, ub, g, Lz, params.rho0)
              for ub in profile_blocks(np.array(us), np.array(cs), nb)]  # fmt: skip
    return {
        "eta_measured": eta,
        "eta_err": float(np.std(blocks, ddof=1) / np.sqrt(nb)),
        "eta_input": params.eta,
        "ratio": eta / params.eta,
        # the largest shear rate of the profile, at z = 0 and L/2: rho g L / (4 eta)
        "max_shear_rate": params.rho0 * g * Lz / (4.0 * eta),
        "n_particles": st.n,
        "box": list(box),
        "g": g,
        "n_steps": n_steps,
        "melt_steps": melt_steps,
        "melt_kbt": melt_kbt if melt_steps else None,
        "layer_order": layer_order(
            sim.state, spacing=lattice_spacing(Lz, params.d0), lo=0.0, hi=Lz
        ),  # fmt: skip
        "z": z.tolist(),
        "u": u.tolist(),
        "u_err": u_err.tolist(),
        "kbt": params.kbt,
        "u_theory": reverse_poiseuille_profile(z, g, Lz, params.rho0, params.eta).tolist(),
        "max_acoustic": sim.max_acoustic,
    }


def run_sound_wave(
    params: FluidParams,
    *,
    box: tuple[float, float, float] = (12.0, 3.0, 3.0),
    amplitude: float = 0.05,
    n_steps: int = 1000,
    relax_steps: int = 300,
    seed: int = 0,
    progress: bool = False,
) -> dict[str, object]:
    """Sound speed from a standing wave in a periodic box.

    After relax_steps of relaxation (the jittered lattice settles), v_x += A sin(k x) with
    k = 2 pi / L_x; the mode amplitude a(t) = (2/N) sum_i v_x,i sin(k x_i) is fitted with
    A e^(-gamma t) cos(omega t + phi); c = sqrt(omega^2 + gamma^2) / k. Compared with
    sqrt(P0 nu / (m d0)) and with the same formula at the measured mean summation density.
    """
    from scipy.optimize import curve_fit

    st = periodic_box(box, params, kbt=params.kbt, jitter=0.5, seed=seed)
    sim = Simulation(st, params, seed=seed)
    sim.run(relax_steps, progress=progress, desc="sound: relax")
    st.vel[:] = 0.0
    st.spin[:] = 0.0
    k = 2 * np.pi / box[0]
    st.vel[:, 0] = amplitude * np.sin(k * st.pos[:, 0])
    st.forces_valid = False
    t0 = st.time
    ts: list[float] = []
    amps: list[float] = []
    dens: list[float] = []

    def rec(s) -> None:  # type: ignore[no-untyped-def]
        ts.append(s.state.time - t0)
        amps.append(
            float(2.0 / s.state.n * np.dot(s.state.vel[:, 0], np.sin(k * s.state.pos[:, 0])))
        )
        dens.append(float(s.state.density.mean()))

    sim.run(n_steps, callbacks=[(1, rec)], progress=progress, desc="sound")
    t = np.array(ts)
    a = np.array(amps)
    w_guess = params.sound_speed * k

    def model(t, A, gam, w, ph):  # type: ignore[no-untyped-def]
        return A * np.exp(-gam * t) * np.cos(w * t + ph)

    popt, pcov = curve_fit(model, t, a, p0=(amplitude, 1.0, w_guess, 0.0), maxfev=20000)
    A, gam, w, ph = popt
    c = float(np.sqrt(w * w + gam * gam) / k)
    dmean = float(np.mean(dens))
    c_dmean = float(
        np.sqrt(
            params.p0
            * params.nu
            * (dmean / params.d0) ** (params.nu - 1)
            / (params.mass * params.d0)
        )
    )
    return {
        "c_measured": c,
        "c_theory": params.sound_speed,
        "ratio": c / params.sound_speed,
        "c_theory_at_mean_density": c_dmean,
        "ratio_at_mean_density": c / c_dmean,
        "mean_density": dmean,
        "damping_rate": float(gam),
        "omega": float(abs(w)),
        "n_particles": st.n,
        "box": list(box),
        "t": t[::5].tolist(),
        "a": a[::5].tolist(),
        "fit": model(t[::5], *popt).tolist(),
        "max_acoustic": sim.max_acoustic,
    }


def run_equipartition(
    params: FluidParams,
    *,
    box: tuple[float, float, float] = (4.0, 4.0, 4.0),
    n_steps: int = 3000,
    n_avg: int = 2000,
    seed: int = 0,
    progress: bool = False,
) -> dict[str, object]:
    """Translational and spin temperatures m<v^2>/3 and I<psi^2>/3 at params.kbt, averaged over
    the last n_avg steps of a periodic box started at that temperature."""
    st = periodic_box(box, params, kbt=params.kbt, jitter=0.3, seed=seed)
    sim = Simulation(st, params, seed=seed)
    tt: list[float] = []
    tr: list[float] = []

    def rec(s) -> None:  # type: ignore[no-untyped-def]
        if s.state.step > n_steps - n_avg:
            et, er = s.state.kinetic_energy()
            n = s.state.n
            tt.append(2 * et / (3 * n - 3))  # total momentum is conserved: 3 fewer dofs
            tr.append(2 * er / (3 * n))

    sim.run(n_steps, callbacks=[(5, rec)], progress=progress, desc="equipartition")
    tt_a, tr_a = np.array(tt), np.array(tr)

    def sem(x: NDArray[np.float64]) -> float:  # blocked standard error (10 blocks)
        b = np.array([blk.mean() for blk in np.array_split(x, 10)])
        return float(b.std(ddof=1) / np.sqrt(len(b)))

    return {
        "kbt": params.kbt,
        "T_translational": float(tt_a.mean()),
        "T_translational_sem": sem(tt_a),
        "T_spin": float(tr_a.mean()),
        "T_spin_sem": sem(tr_a),
        "ratio_translational": float(tt_a.mean() / params.kbt),
        "ratio_spin": float(tr_a.mean() / params.kbt),
        "n_particles": st.n,
        "box": list(box),
        "n_steps": n_steps,
        "max_acoustic": sim.max_acoustic,
    }


def run_stability_scan(
    params: FluidParams,
    dts: tuple[float, ...] = (0.002, 0.0025, 0.003, 0.004),
    *,
    box: tuple[float, float, float] = (4.0, 4.0, 4.0),
    n_steps: int = 2000,
    seed: int = 0,
) -> list[dict[str, object]]:
    """For each time step, run a jittered periodic box with no acoustic limit and report whether
    it stayed finite, the largest acoustic number and the largest density ratio d/d0."""
    out = []
    for dt in dts:
        p = params.replace(dt=dt)
        st = periodic_box(box, p, kbt=p.kbt, jitter=0.5, seed=seed)
        sim = Simulation(st, p, seed=seed, limits=StabilityLimits(acoustic=1e9, viscous=1e9))
        ok, msg, dmax = True, "", 0.0
        try:
            for _ in range(n_steps // 100):
                sim.run(100, progress=False)
                dmax = max(dmax, float(st.density.max() / p.d0))
        except StabilityError as e:
            ok, msg = False, str(e)
        out.append({
            "dt": dt, "acoustic_number_at_rest": p.acoustic_number, "stable": ok,
            "max_acoustic": sim.max_acoustic, "max_density_ratio": dmax, "steps": n_steps,
            "error": msg,
        })  # fmt: skip
    return out
