"""The entry-point group through which an installed package adds learned methods to the
benchmark, and their discovery (:func:`registered`), checked before any work.

A package declares, in its pyproject.toml::

    [project.entry-points."microrobot_chemotaxis.benchmark_methods"]
    random = "random_method:METHOD"

The entry point's name is the method's name; its object is a
:class:`~microrobot_experiments.benchmark.methods.PolicyMethod` (or any object with ``name``,
``train(params, run_dir)`` and ``act(run_dir)``). Sweep files name methods only by these names;
they never import a callable. docs/benchmark.md, "Your own method", shows the example.
"""

from __future__ import annotations

from typing import Any

ENTRY_POINT_GROUP = "microrobot_chemotaxis.benchmark_methods"
"""The entry-point group of the benchmark's methods."""


def registered(taken: set[str]) -> dict[str, Any]:
    """The methods of the entry-point group, checked: each loads, is an object with ``name``
    (equal to its entry point's), ``train`` and ``act``, and takes no built-in name. A broken
    entry point is a ValueError naming it and what to fix. taken: the names already in use
    (the built-in methods and strategies)."""
    from importlib.metadata import entry_points

    found: dict[str, Any] = {}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        where = f"entry point {ep.name!r} = {ep.value!r} of group {ENTRY_POINT_GROUP!r}"
        try:
            obj = ep.load()
        except Exception as e:  # the user's import failed: say which entry point
            raise ValueError(f"{where} does not load: {type(e).__name__}: {e}") from e
        if not (callable(getattr(obj, "train", None)) and callable(getattr(obj, "act", None))):
            raise ValueError(
                f"{where} is {obj!r}: it must be a method object with train(params, run_dir) and "
                "act(run_dir), e.g. an instance of microrobot_experiments.benchmark.methods."
                "PolicyMethod"
            )
        if getattr(obj, "name", None) != ep.name:
            raise ValueError(
                f"{where}: its object's name is {getattr(obj, 'name', None)!r}; make it "
                f"{ep.name!r}, the entry point's name"
            )
        if ep.name in taken or ep.name in found:
            raise ValueError(f"{where}: the name {ep.name!r} is taken; choose another")
        found[ep.name] = obj
    return found
