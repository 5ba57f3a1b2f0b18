"""Does the fuzz find what it is there to find? Remove one validation check at a time and run the
fuzz alone (and, for comparison, the example-based tests) against each mutant.

    python tests/fuzz_mutation_check.py            # about 5 minutes on one core

Each mutant is one textual change of a copy of ``microrobot_env`` in a temporary folder (the
working tree is not touched). A mutant is *caught* when the test run fails. The unmutated copy
must pass first. Prints a Markdown table (docs/reliability.md holds the last one).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

MUTANTS = [
    (
        "gaits: equal curvatures (settings._distinct)",
        "microrobot_env/settings.py",
        "        _distinct(gaits)\n",
        "",
    ),
    (
        "observation bound and concentration overflow (settings._check_magnitudes)",
        "microrobot_env/settings.py",
        "        _check_magnitudes(cfg)\n",
        "",
    ),
    (
        "dt no larger than the decision interval",
        "microrobot_env/settings.py",
        "        if dt > delta_t:\n",
        "        if False:\n",
    ),
    (
        "finite numbers (checks.number)",
        "microrobot_env/checks.py",
        '    if not ok:\n        raise ValueError(f"{name}={_show(value)} is not allowed: it must '
        'be a finite number")',
        "    if False:\n        pass",
    ),
    (
        "Gait speed > 0",
        "microrobot_env/gaits.py",
        "        if self.v <= 0:",
        "        if False:",
    ),
    (
        "action in [0, n_gaits)",
        "microrobot_env/env.py",
        "    if not 0 <= a < n:\n",
        "    if False:\n",
    ),
    (
        "reset options: unit tangent and normal",
        "microrobot_env/swimmer.py",
        "    if abs(np.linalg.norm(arr) - 1.0) > 1e-6:",
        "    if False:",
    ),
    (
        "reset options: gait index in range",
        "microrobot_env/swimmer.py",
        "        or not (0 <= gait < cfg.n_gaits)\n",
        "",
    ),
    (
        "reset options: known keys only",
        "microrobot_env/swimmer.py",
        "    if unknown:\n        raise ValueError(",
        "    if False:\n        raise ValueError(",
    ),
]

FUZZ = ["tests/test_validation_fuzz.py::test_fuzz_constructor_reset_step"]
EXAMPLES = ["tests/test_errors.py", "tests/test_validation_fuzz.py", "-k", "not test_fuzz"]


def _pytest(root: Path, args: list[str]) -> tuple[bool, float]:
    env = dict(os.environ, PYTHONPATH=str(root), NUMBA_NUM_THREADS="1")
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", "-n", "0",
         "--hypothesis-seed=0", *args],
        cwd=root, env=env, capture_output=True, text=True,
    )  # fmt: skip
    return proc.returncode == 0, time.perf_counter() - t0


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        shutil.copytree(REPO / "microrobot_env", root / "microrobot_env")
        (root / "tests").mkdir()
        for name in ("test_validation_fuzz.py", "test_errors.py"):
            shutil.copy(REPO / "tests" / name, root / "tests" / name)
        shutil.copy(REPO / "pyproject.toml", root / "pyproject.toml")
        ok, wall = _pytest(root, FUZZ)
        assert ok, "the fuzz fails on the unmutated code"
        print(f"unmutated: fuzz passes ({wall:.0f} s)\n")
        print("| check removed | fuzz (100 examples) | example tests |")
        print("| --- | --- | --- |")
        caught = 0
        for label, rel, old, new in MUTANTS:
            path = root / rel
            text = path.read_text()
            assert text.count(old) == 1, f"{label}: the text to mutate is not unique in {rel}"
            path.write_text(text.replace(old, new))
            try:
                fuzz_ok, _ = _pytest(root, FUZZ)
                examples_ok, _ = _pytest(root, EXAMPLES)
            finally:
                path.write_text(text)
            caught += not fuzz_ok
            word = {True: "not caught", False: "caught"}
            print(f"| {label} | {word[fuzz_ok]} | {word[examples_ok]} |", flush=True)
        print(f"\nthe fuzz catches {caught} of {len(MUTANTS)} mutants")
        return 0 if caught == len(MUTANTS) else 1


if __name__ == "__main__":
    raise SystemExit(main())
