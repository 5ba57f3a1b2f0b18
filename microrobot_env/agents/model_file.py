"""What a saved model says about its environment, read and checked before the model is used.

A ``model.zip`` of :class:`~microrobot_env.agents.DoubleDQN` records the environment it was
trained in (the attribute ``env_record``, stored in the zip's JSON ``data`` entry by SB3's
``save``): the environment's keyword arguments (:meth:`EnvSettings.to_kwargs
<microrobot_env.settings.EnvSettings.to_kwargs>`, i.e. case or gaits, ``n_memory``, reward,
field, noises, ``t_life``, ...) and the observation shape. :func:`read_record` reads it from the
file without torch and without unpickling anything; :func:`check_record` compares it with the
environment a model is about to be used in and raises one ``ValueError`` naming both settings.
A model saved before the record existed has none: it still loads, and :func:`check_record`
returns the one line saying that its setting cannot be checked.

:func:`read_record` also turns a damaged file (truncated, garbled, not a zip, no data) into a
``ValueError`` naming the file and what to do, instead of SB3's assertion or zipfile error.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from microrobot_env import io as mrio

__all__ = [
    "RECORD_KEY",
    "check_record",
    "damaged",
    "env_record",
    "kwargs_record",
    "read_record",
    "setting_text",
]

RECORD_KEY = "env_record"
"""Name of the model attribute (and key of the zip's ``data`` JSON) holding the record."""


def damaged(path: Any, why: str) -> ValueError:
    """The one-line error of a model file that cannot be read."""
    return ValueError(
        f"{_name(path)} is not a readable model file ({why}): it is damaged or truncated; "
        "copy it again or train the run again"
    )


def read_record(path: str | os.PathLike | io.BufferedIOBase) -> dict[str, Any] | None:
    """The environment record of a saved model, ``None`` if it was saved without one.

    Reads only the zip's JSON ``data`` entry (no torch, nothing unpickled). A file object is
    rewound afterwards. ``FileNotFoundError`` if the path does not exist; ``ValueError`` naming
    the file if it is not an intact SB3 model zip.
    """
    if isinstance(path, str | os.PathLike):
        target: Any = Path(path)
        zipped = target.with_suffix(".zip")
        if not target.is_file() and target.suffix != ".zip" and zipped.is_file():
            target = zipped  # SB3 adds the suffix the same way
        if not target.is_file():
            raise FileNotFoundError(f"{target}: no such model file")
    else:
        target = path
        start = target.tell()
    try:
        with zipfile.ZipFile(target) as archive:
            if "data" not in archive.namelist():
                raise damaged(path, "it holds no 'data' entry")
            text = archive.read("data").decode()
            bad = archive.testzip()
            if bad is not None:
                raise damaged(path, f"entry {bad!r} fails its checksum")
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, UnicodeDecodeError) as err:
        raise damaged(path, " ".join(f"{type(err).__name__}: {err}".split())) from None
    finally:
        if not isinstance(path, str | os.PathLike):
            target.seek(start)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise damaged(path, f"its 'data' entry is not JSON: {err}") from None
    record = data.get(RECORD_KEY) if isinstance(data, dict) else None
    if record is not None and not (isinstance(record, dict) and "observation_shape" in record):
        raise damaged(path, f"its {RECORD_KEY!r} is {record!r}")
    return record


def kwargs_record(env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The record of the chemotaxis environment ``gym.make`` builds from ``env_kwargs``
    (validated, so a bad keyword is refused here)."""
    from microrobot_env.env import MicroRobotChemotaxisEnv

    env = MicroRobotChemotaxisEnv(**dict(env_kwargs))
    return _record(env.settings, env.observation_space.shape)


def env_record(env: Any) -> dict[str, Any] | None:
    """The record of an environment (a gymnasium env, possibly wrapped, or an SB3 ``VecEnv``);
    ``env_kwargs`` is ``None`` for an environment that is not ``MicroRobotChemotaxis-v0``."""
    if env is None:
        return None
    settings = None
    if hasattr(env, "get_attr") and hasattr(env, "num_envs"):  # an SB3 VecEnv
        try:
            settings = env.get_attr("settings", [0])[0]
        except AttributeError:
            settings = None
    else:
        settings = getattr(getattr(env, "unwrapped", env), "settings", None)
    from microrobot_env.settings import EnvSettings

    if not isinstance(settings, EnvSettings):
        settings = None
    return _record(settings, env.observation_space.shape)


def _record(settings: Any, shape: tuple[int, ...]) -> dict[str, Any]:
    kwargs = None if settings is None else mrio.jsonable(_normal(settings.to_kwargs()))
    return {"env_kwargs": kwargs, "observation_shape": [int(n) for n in shape]}


def _normal(kwargs: dict[str, Any]) -> dict[str, Any]:
    """Keyword arguments with the spellings that mean the same made equal (case 'iv' = 'IV')."""
    out = dict(kwargs)
    if isinstance(out.get("case"), str):
        out["case"] = out["case"].strip().upper()
        if out["case"] == "IV":
            del out["case"]  # the default case
    return out


def setting_text(record: Mapping[str, Any]) -> str:
    """A record in words: its keyword arguments and observation shape."""
    kwargs = record.get("env_kwargs")
    shape = tuple(record.get("observation_shape", ()))
    if kwargs is None:
        return f"a non-chemotaxis environment with observations of shape {shape}"
    from microrobot_env.settings import EnvSettings

    # The keywords that name a setting first, with their defaults spelled out.
    head = {} if "gaits" in kwargs else {"case": "IV"}
    head.update(n_memory=EnvSettings.n_memory, reward=EnvSettings.reward)
    shown = {**head, **kwargs}
    order = [k for k in ("case", "gaits", "n_memory", "reward") if k in shown]
    order += sorted(k for k in shown if k not in order)
    text = ", ".join(f"{k}={shown[k]!r}" for k in order)
    return f"{text} (observations of shape {shape})"


def check_record(
    path: Any,
    saved: Mapping[str, Any] | None,
    current: Mapping[str, Any],
    ignore: tuple[str, ...] = (),
) -> str | None:
    """Refuse a model whose saved environment record differs from ``current``.

    ``saved`` is :func:`read_record`'s answer, ``current`` the record of the environment the
    model is about to be used in; keyword arguments in ``ignore`` may differ (a test lifespan).
    Raises ``ValueError`` naming both settings. Returns ``None`` when they agree, or the one line
    to show when the model holds no record (its setting cannot be checked; the observation shape
    is then checked by the caller's loader).
    """
    if saved is None:
        return (
            f"{_name(path)} was saved without its environment record (an older model): "
            "its setting cannot be checked against this environment"
        )
    a, b = dict(saved), dict(current)
    same_shape = list(a.get("observation_shape", ())) == list(b.get("observation_shape", ()))
    ka, kb = a.get("env_kwargs"), b.get("env_kwargs")
    if ka is not None and kb is not None:
        ka = {k: v for k, v in ka.items() if k not in ignore}
        kb = {k: v for k, v in kb.items() if k not in ignore}
    if same_shape and (ka is None or kb is None or _same(ka, kb)):
        return None
    raise ValueError(
        f"{_name(path)} was trained in another setting: it holds {setting_text(a)}, this "
        f"environment is {setting_text(b)}; use the model of this setting (or test it in its own)"
    )


def _same(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    return json.dumps(mrio.jsonable(a), sort_keys=True) == json.dumps(
        mrio.jsonable(b), sort_keys=True
    )


def _name(path: Any) -> str:
    return str(path) if isinstance(path, str | os.PathLike) else "the model file"
