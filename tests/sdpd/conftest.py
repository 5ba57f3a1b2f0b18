"""Fixtures shared by the SDPD tests."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from sdpd.simulation import Simulation


@pytest.fixture
def kill_after(monkeypatch: pytest.MonkeyPatch) -> Callable[[int], None]:
    """kill_after(n): from now on Simulation.step raises KeyboardInterrupt once n more steps
    are done, as a killed run would stop (undone when the test ends)."""

    def arm(n_steps: int) -> None:
        step, left = Simulation.step, [n_steps]

        def counted(self: Simulation) -> None:
            if left[0] == 0:
                raise KeyboardInterrupt
            left[0] -= 1
            step(self)

        monkeypatch.setattr(Simulation, "step", counted)

    return arm
