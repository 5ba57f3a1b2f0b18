"""The seed of the test starts, one constant for every command.

Every strategy of every figure, table and benchmark swims from the same paired starts:
``microrobot_env.evaluation.test_seeds(TEST_SEED, n_tests)``. The training seeds (0-4) and the
adaptive scan's starts are kept disjoint from them. The shipped ``results/`` tables were measured
at this seed; changing it changes every one of them.
"""

from __future__ import annotations

__all__ = ["TEST_SEED"]

TEST_SEED = 1000
"""seed of the paired test starts (the same for every strategy, figure and benchmark)"""
