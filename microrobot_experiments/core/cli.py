"""Command lines from dataclasses: one ``--kebab-case`` option per field, its help the field's
docstring (CleanRL style), and the options shared by the figure scripts that train and test runs."""

from __future__ import annotations

import argparse
import ast
import dataclasses
import difflib
import inspect
import os
import re
import sys
import types
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypeVar

from microrobot_experiments.core.seeds import TEST_SEED

T = TypeVar("T")


def field_docs(cls: type) -> dict[str, str]:
    """Attribute docstrings of a dataclass (the string literal under each field), base classes
    first so that a subclass's own docstring of a field wins."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if klass is object or not dataclasses.is_dataclass(klass):
            continue
        try:
            tree = ast.parse(inspect.getsource(klass))
        except (OSError, TypeError):
            continue
        body = tree.body[0].body  # type: ignore[attr-defined]
        for node, nxt in zip(body, body[1:], strict=False):
            if (
                isinstance(node, ast.AnnAssign)
                and isinstance(node.target, ast.Name)
                and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)
            ):
                docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def _parser_for(tp: Any) -> tuple[Any, dict[str, Any]]:
    """argparse `type` and extra kwargs for an annotation (after `from __future__` evaluation)."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        inner = [a for a in args if a is not type(None)]
        conv, extra = _parser_for(inner[0])

        def optional(text: str, conv: Any = conv) -> Any:
            return None if text.lower() == "none" else conv(text)

        return optional, extra
    if origin is typing.Literal:
        return type(args[0]), {"choices": list(args)}
    if origin in (tuple, list, Sequence):
        return args[0] if args and args[0] is not Ellipsis else str, {"nargs": "+"}
    return tp, {}


class Parser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose errors are one line (no usage block): the error, the
    closest option to a mistyped one, and where the options are listed. Exit status 2."""

    def error(self, message: str) -> typing.NoReturn:
        unknown = re.fullmatch(r"unrecognized arguments: (.*)", message)
        if unknown:
            known = [o for o in self._option_string_actions if o.startswith("--")]
            for word in unknown.group(1).split():
                if word.startswith("-"):
                    close = difflib.get_close_matches(word.split("=")[0], known, n=1, cutoff=0.6)
                    if close:
                        message += f"; did you mean {close[0]}?"
                        break
        self.exit(2, f"{self.prog}: error: {message} (--help lists the options)\n")


def is_seed(name: str) -> bool:
    """Whether a field holds seeds (``seed``, ``seeds``, ``test_seed``, ...)."""
    return name in ("seed", "seeds") or name.endswith("_seed")


def _seed(text: str) -> int:
    """argparse type of a seed: an integer >= 0 (numpy's seeding refuses the others)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: a seed is an integer >= 0")
    return value


def parse_args(cls: type[T], argv: Sequence[str] | None = None, description: str = "") -> T:
    """Parse `argv` into the dataclass `cls`: one `--kebab-case` option per field."""
    docs = field_docs(cls)
    hints = typing.get_type_hints(cls)
    parser = Parser(
        description=description or (cls.__doc__ or ""),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    for f in dataclasses.fields(cls):
        flag = "--" + f.name.replace("_", "-")
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
        tp = hints[f.name]
        if tp is bool:
            parser.add_argument(
                flag,
                action=argparse.BooleanOptionalAction,
                default=default,
                help=docs.get(f.name, ""),
            )
            continue
        conv, extra = _parser_for(tp)
        if conv is int and is_seed(f.name):
            conv = _seed
        parser.add_argument(flag, type=conv, default=default, help=docs.get(f.name, ""), **extra)
    ns = parser.parse_args(argv)
    values = {}
    for f in dataclasses.fields(cls):
        v = getattr(ns, f.name)
        if isinstance(v, list) and typing.get_origin(hints[f.name]) is tuple:
            v = tuple(v)
        values[f.name] = v
    return cls(**values)


@dataclasses.dataclass
class TestedRunsArgs:
    """Options shared by the figure scripts that train (if missing) and test a set of runs."""

    runs_dir: str = "runs"
    """folder of the training runs (shared by the figure scripts)"""
    seeds: tuple[int, ...] = (0, 1, 2, 3, 4)
    """training seeds (five, as microrobot-reproduce and the shipped results/ tables)"""
    n_tests: int = 40
    """paired test starts per run"""
    test_seed: int = TEST_SEED
    """seed of the test starts (the same for every strategy)"""
    results_dir: str = "results"
    """copy the small tables here (empty: do not); only a full-size run does (see write_results)"""
    write_results: bool = False
    """copy the tables to results_dir at another size than the full one too (seeds, n_tests)"""
    train_missing: bool = True
    """train runs that do not exist yet"""
    plot_only: bool = False
    """redraw from out/ without computing"""
    smoke: bool = False
    """tiny sizes for tests"""


@dataclasses.dataclass
class LearningArgs(TestedRunsArgs):
    """Options of the learning-curve figures (Figs. 5 and 16): a grid of runs, curves and tests."""

    out: str = "runs/learning"
    """output folder of the figure and its data"""
    cases: tuple[str, ...] = ("I", "II", "III", "IV")
    """Table II cases"""
    n_memories: tuple[int, ...] = (2, 4)
    """N_T values"""
    window: int = 50
    """moving-average window of the plotted return (episodes)"""
    workers: int = 0
    """worker processes that train the missing runs (0: one per core; 1: one after the other in
    this process)"""


#: Fields that set the size of a figure's tables: ``results/`` holds the full-size tables only.
SIZE_FIELDS = ("seeds", "n_tests", "claims_tests", "test_seed", "cases", "n_memories", "episodes")


def results_target(args: Any) -> str:
    """Where a run copies its small tables: ``args.results_dir`` when every size field of
    ``args`` (:data:`SIZE_FIELDS`) is at its default (the full size) or ``args.write_results``
    is set; else ``""`` (nothing copied), and one line says so, so that a run at another size
    never overwrites the committed tables by accident."""
    if not args.results_dir or getattr(args, "write_results", False):
        return args.results_dir
    fields = {f.name: f for f in dataclasses.fields(args)}
    changed = [
        name
        for name in SIZE_FIELDS
        if name in fields and getattr(args, name) != fields[name].default
    ]
    if not changed:
        return args.results_dir
    print(
        f"not copying tables to {args.results_dir}/: {', '.join(changed)} differ from the full "
        "size (give --write-results to copy them anyway)",
        flush=True,
    )
    return ""


def smoke(args: T, **sizes: Any) -> T:
    """The one smoke-size mechanism of the figure scripts: ``args`` unchanged unless
    ``args.smoke`` (but for :func:`results_target`); else ``args`` with the tiny ``sizes`` of
    the script, one training seed, three tests, training runs kept under the output folder,
    nothing copied to ``results/``, and a default output folder renamed ``<out>_smoke`` so that
    a smoke run never overwrites real outputs."""
    if not getattr(args, "smoke", False):
        if getattr(args, "results_dir", ""):
            return dataclasses.replace(args, results_dir=results_target(args))  # type: ignore[type-var]
        return args
    names = {f.name: f for f in dataclasses.fields(args)}  # type: ignore[arg-type]
    changes: dict[str, Any] = {}
    if "out" in names and args.out == names["out"].default:  # type: ignore[attr-defined]
        changes["out"] = f"{args.out}_smoke"  # type: ignore[attr-defined]
    common: dict[str, Any] = {"seeds": getattr(args, "seeds", ())[:1], "n_tests": 3}
    if "out" in names:  # runs under the output folder (scripts without one keep runs_dir)
        common["runs_dir"] = f"{changes.get('out', args.out)}/runs"  # type: ignore[attr-defined]
    common["results_dir"] = ""
    changes.update({k: v for k, v in common.items() if k in names})
    changes.update(sizes)
    return dataclasses.replace(args, **changes)  # type: ignore[type-var]


def replace_defaults(args: T, **moved: Any) -> T:
    """``args`` with the fields of ``moved`` replaced where they are still at their defaults: a
    value the user gave is kept (how the benchmarks move their smoke-size folders)."""
    defaults = {f.name: f.default for f in dataclasses.fields(args)}  # type: ignore[arg-type]
    keep = {k: v for k, v in moved.items() if getattr(args, k) == defaults[k]}
    return dataclasses.replace(args, **keep)  # type: ignore[type-var]


def run(main: Any, args_cls: type, argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` into ``args_cls`` and call ``main(args)``, the way every console script
    runs: a user error (a bad value, a missing file, a run that cannot be resumed: ``ValueError``,
    ``FileNotFoundError``, ``FileExistsError``) ends in one line on stderr and exit status 2, a
    run that failed and says what to do (a ``RuntimeError`` with a ``hint``, such as an SDPD
    run's ``StabilityError``) in two lines and status 1, an
    interruption (Ctrl-C, or SIGTERM during a training) in one line and status 130 (143); only
    bugs print a traceback. Set ``MICROROBOT_TRACEBACK=1`` to see the traceback of a user error
    too."""
    prog = Path(sys.argv[0]).name or "microrobot"
    try:
        code = main(parse_args(args_cls, argv))
    except KeyboardInterrupt as err:  # a training says where it stopped and how to resume
        print(f"{prog}: {str(err) or 'interrupted'}", file=sys.stderr)
        return int(getattr(err, "code", 130))
    except (ValueError, FileNotFoundError, FileExistsError) as err:
        if os.environ.get("MICROROBOT_TRACEBACK"):
            raise
        print(f"{prog}: error: {err}", file=sys.stderr)
        return 2
    except RuntimeError as err:  # a run that failed, saying what to do (`hint`): not a bug
        hint = getattr(err, "hint", None)
        if not isinstance(hint, str) or os.environ.get("MICROROBOT_TRACEBACK"):
            raise
        print(f"{prog}: error: {err}\n{prog}: {hint}", file=sys.stderr)
        return 1
    return code if isinstance(code, int) else 0
