"""Snapshots (extended XYZ, read by OVITO and ParaView) and checkpoints (npz).

`write_xyz` appends one frame to an extended-XYZ trajectory: a count line, a comment line with
`Lattice`, `Properties`, `pbc`, `Time` and `Step`, then one line per particle
(species F / W / B for fluid / wall / body, wrapped position, velocity, spin, density);
`named=True` names them Fluid / Wall / Body, which OVITO and ASE read without mistaking them
for chemical elements (`write_xyz`; docs/sdpd_solver.md, "Snapshots").

`save_checkpoint` stores everything a bit-for-bit restart needs: all state arrays including the
force, torque and density of the last evaluation (velocity Verlet's first half-kick uses them),
the positions the neighbour list was built from (the summation order of the half-list loops
follows the build), the step and time, the fluid parameters, the seed and the skin, plus
free-form JSON metadata.
`load_checkpoint` returns them.

Checkpoints are written atomically and durably (`files.atomic_write_bytes`), and the one they
replace is kept as `<name>.prev.npz` (`previous_checkpoint`). `load_latest_checkpoint` reads the
newest and, if it cannot be read, warns naming the file and why and falls back to the previous
one; every load error names the file. On a restart the trajectory is cut back to the
checkpoint's step (`truncate_xyz`), so no frame appears twice.
"""

from __future__ import annotations

import json
import os
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .files import atomic_write_bytes, fsync_dir
from .params import FluidParams
from .state import BODY, FLUID, WALL, ParticleState

__all__ = [
    "write_xyz",
    "read_xyz",
    "truncate_xyz",
    "save_checkpoint",
    "load_checkpoint",
    "load_latest_checkpoint",
    "previous_checkpoint",
    "checkpoint_exists",
    "CheckpointError",
]

_SPECIES = {FLUID: "F", WALL: "W", BODY: "B"}
_NAMES = {FLUID: "Fluid", WALL: "Wall", BODY: "Body"}
_FORMAT_VERSION = 1


def write_xyz(
    path: str | os.PathLike[str],
    state: ParticleState,
    *,
    types: tuple[int, ...] = (FLUID, WALL, BODY),
    append: bool = True,
    named: bool = False,
) -> int:
    """Append (or write) one extended-XYZ frame of the particles whose type is in `types`.

    Returns the number of particles written. Positions are wrapped into periodic boxes.
    named=False: species F / W / B (compact, but OVITO and ASE read them as the elements
    fluorine, tungsten and boron). named=True: species Fluid / Wall / Body, which OVITO shows
    as particle types of those names, plus the integer columns Z (0: ASE reads every particle
    as a dummy atom "X" instead of failing on the names) and ptype (0 / 1 / 2, kept by ASE in
    `atoms.arrays["ptype"]` and by OVITO as a property).
    """
    sel = np.isin(state.ptype, types)
    pos = state.wrapped_positions()[sel]
    cols = np.column_stack([pos, state.vel[sel], state.spin[sel], state.density[sel]])
    names = _NAMES if named else _SPECIES
    spec = [names[int(t)] for t in state.ptype[sel]]
    props = "species:S:1:pos:R:3:velo:R:3:spin:R:3:density:R:1"
    extra = [""] * len(spec)
    if named:
        props = "species:S:1:Z:I:1:ptype:I:1:pos:R:3:velo:R:3:spin:R:3:density:R:1"
        extra = [f" 0 {int(t)}" for t in state.ptype[sel]]
    L = state.box
    pbc = " ".join("T" if p else "F" for p in state.periodic)
    header = (
        f'Lattice="{L[0]:.10g} 0 0 0 {L[1]:.10g} 0 0 0 {L[2]:.10g}" Properties={props} '
        f'pbc="{pbc}" Time={state.time:.10g} Step={state.step}'
    )
    lines = [str(pos.shape[0]), header]
    body = "\n".join(
        s + x + " " + " ".join(f"{v:.8g}" for v in row)
        for s, x, row in zip(spec, extra, cols, strict=True)
    )
    text = "\n".join(lines) + "\n" + (body + "\n" if body else "")
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with open(p, "a" if append else "w") as fh:
        fh.write(text)
    return int(pos.shape[0])


def _columns(props: str) -> list[tuple[str, str, int]]:
    """(name, type letter, width) of each property of an extended-XYZ Properties string."""
    parts = props.split(":")
    return [(parts[i], parts[i + 1], int(parts[i + 2])) for i in range(0, len(parts), 3)]


def read_xyz(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Read the frames of an extended-XYZ file written by `write_xyz` (for tests and analysis):
    a list of dicts with 'species' (k,), 'pos', 'velo', 'spin' (k, 3), 'density' (k,), any
    further columns (named frames: 'Z', 'ptype'), 'step' and 'time'."""
    frames = []
    with open(path) as fh:
        while True:
            line = fh.readline()
            if not line.strip():
                break
            k = int(line)
            header = fh.readline()
            fields = dict(
                item.split("=", 1) for item in header.replace('"', "").split() if "=" in item
            )
            rows = [fh.readline().split() for _ in range(k)]
            frame: dict[str, Any] = {"step": int(fields["Step"]), "time": float(fields["Time"])}
            c = 0
            for name, kind, width in _columns(fields["Properties"]):
                block = [r[c : c + width] for r in rows]
                if kind == "S":
                    frame[name] = np.array([b[0] for b in block])
                else:
                    a = np.array(block, dtype=np.int64 if kind == "I" else np.float64)
                    frame[name] = a.reshape(k, width) if width > 1 else a.reshape(k)
                c += width
            frames.append(frame)
    return frames


def save_checkpoint(
    path: str | os.PathLike[str],
    state: ParticleState,
    params: FluidParams,
    *,
    seed: int,
    skin: float,
    metadata: dict[str, Any] | None = None,
    list_pos: NDArray[np.float64] | None = None,
    max_acoustic: float = 0.0,
) -> None:
    """Write an npz checkpoint atomically and durably, keeping the one it replaces as
    `previous_checkpoint(path)` (module docstring). list_pos: the positions the current
    neighbour list was built from; a restart rebuilds the list from them, so the summation
    order, and with it every bit of the run, is the same as without the restart. max_acoustic:
    the largest acoustic number of the run so far, which a restart carries on from."""
    import io as _io

    meta = {
        "format_version": _FORMAT_VERSION,
        "params": params.to_dict(),
        "seed": int(seed),
        "skin": float(skin),
        "step": int(state.step),
        "time": float(state.time),
        "forces_valid": bool(state.forces_valid),
        "metadata": metadata or {},
        "max_acoustic": float(max_acoustic),
    }
    buf = _io.BytesIO()
    np.savez(
        buf,
        pos=state.pos, vel=state.vel, spin=state.spin, mass=state.mass, inertia=state.inertia,
        ptype=state.ptype, box=state.box, periodic=state.periodic, force=state.force,
        torque=state.torque, density=state.density, group=state.group,
        list_pos=np.empty((0, 3)) if list_pos is None else list_pos, meta=np.frombuffer(
            json.dumps(meta).encode(), dtype=np.uint8
        ),
    )  # fmt: skip
    atomic_write_bytes(path, buf.getvalue(), previous=previous_checkpoint(path))


class CheckpointError(ValueError):
    """A checkpoint file that cannot be read (missing, truncated, corrupt or of another format);
    the message names the file and the reason."""


def previous_checkpoint(path: str | os.PathLike[str]) -> Path:
    """Where the checkpoint before the newest is kept: checkpoint.npz -> checkpoint.prev.npz."""
    p = Path(path)
    return p.with_name(f"{p.stem}.prev{p.suffix}")


def checkpoint_exists(path: str | os.PathLike[str]) -> bool:
    """Whether a run can resume from path: it or its previous checkpoint exists."""
    return Path(path).exists() or previous_checkpoint(path).exists()


def load_checkpoint(
    path: str | os.PathLike[str],
) -> tuple[ParticleState, FluidParams, dict[str, Any]]:
    """Read a checkpoint: (state, params, meta) with meta holding seed, skin, metadata and
    list_pos (an array, or None). Raises CheckpointError naming the file if it cannot."""
    try:
        with np.load(path) as z:
            arrays: dict[str, NDArray[Any]] = {k: z[k] for k in z.files}
        meta = json.loads(arrays.pop("meta").tobytes().decode())
    except FileNotFoundError as e:
        raise CheckpointError(f"checkpoint {str(path)!r} does not exist") from e
    except (OSError, EOFError, zipfile.BadZipFile, ValueError, KeyError) as e:
        raise CheckpointError(
            f"checkpoint {str(path)!r} cannot be read ({type(e).__name__}: {e})"
        ) from e
    lp = arrays.pop("list_pos", np.empty((0, 3)))
    meta["list_pos"] = lp if lp.shape[0] else None
    if meta.get("format_version") != _FORMAT_VERSION:
        raise CheckpointError(
            f"checkpoint {path} has format_version {meta.get('format_version')!r}, "
            f"this code reads {_FORMAT_VERSION}"
        )
    _check_finite(path, arrays, meta)
    state = ParticleState(
        **arrays, step=int(meta["step"]), time=float(meta["time"]),
        forces_valid=bool(meta["forces_valid"]),
    )  # fmt: skip
    return state, FluidParams.from_dict(meta["params"]), meta


def _check_finite(path: Any, arrays: dict[str, NDArray[Any]], meta: dict[str, Any]) -> None:
    """A checkpoint whose state holds NaN or inf is no restart point: refuse it at load (the
    run would otherwise fail at its next step and call this file its last good checkpoint)."""
    for name, a in arrays.items():
        if not np.issubdtype(a.dtype, np.floating):
            continue
        bad = ~np.isfinite(a)
        if bad.any():
            first = np.argwhere(bad)[0].tolist()
            raise CheckpointError(
                f"checkpoint {str(path)!r} holds {int(bad.sum())} non-finite value(s) in "
                f"{name!r} (first at index {first}: {a[tuple(first)]!r}): the state it saved "
                "had already failed; restart from an earlier checkpoint or from the start"
            )
    for key in ("time",):
        if not np.isfinite(float(meta.get(key, 0.0))):
            raise CheckpointError(f"checkpoint {str(path)!r} holds {key}={meta[key]!r}")


def load_latest_checkpoint(
    path: str | os.PathLike[str],
) -> tuple[ParticleState, FluidParams, dict[str, Any], Path]:
    """`load_checkpoint` of path, or, if that fails, of `previous_checkpoint(path)` with a
    warning naming the rejected file and why. Returns (state, params, meta, the file read)."""
    try:
        return (*load_checkpoint(path), Path(path))
    except CheckpointError as newest:
        prev = previous_checkpoint(path)
        if not prev.exists():
            raise
        warnings.warn(f"{newest}; falling back to the previous checkpoint {str(prev)!r}",
                      RuntimeWarning, stacklevel=2)  # fmt: skip
        try:
            return (*load_checkpoint(prev), prev)
        except CheckpointError as older:
            raise CheckpointError(f"{newest}; and the previous one: {older}") from older


def truncate_xyz(path: str | os.PathLike[str], step: int) -> int:
    """Cut an extended-XYZ trajectory back to its frames with Step <= step (and drop a partly
    written last frame), durably; returns the number of frames kept. For a restart from the
    checkpoint of that step: the frames after it are written again."""
    keep = 0
    frames = 0
    with open(path, "rb") as fh:
        while True:
            line = fh.readline()
            if not line.strip():
                break
            try:
                k = int(line)
                header = fh.readline().decode()
                fields = dict(item.split("=", 1) for item in header.split() if "=" in item)
                frame_step = int(fields["Step"])
            except (ValueError, KeyError):
                break  # a torn frame header
            complete = all(fh.readline().endswith(b"\n") for _ in range(k))
            if not complete or frame_step > step:
                break
            keep = fh.tell()
            frames += 1
    with open(path, "r+b") as fh:
        fh.truncate(keep)
        fh.flush()
        os.fsync(fh.fileno())
    fsync_dir(Path(path).parent)
    return frames
