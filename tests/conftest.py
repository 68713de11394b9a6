"""Fixtures shared by the test files."""

import pytest

from fessim.sim.opensim_plant import OpenSimPlant
from fessim.sim.plant import PlantFailure


@pytest.fixture
def plant_fails_after(monkeypatch):
    """Call with a time (s): from then on every OpenSimPlant.advance past it raises the PlantFailure
    OpenSim's integrator would, naming that time. Call with None to let the plant run again."""
    original = OpenSimPlant.advance

    def arm(fail_after_s: float | None) -> None:
        def failing(self, t_end_s):
            if t_end_s > fail_after_s:
                raise PlantFailure(f"OpenSim integrator failed at t={fail_after_s:.3f} s: test")
            return original(self, t_end_s)

        monkeypatch.setattr(OpenSimPlant, "advance", original if fail_after_s is None else failing)
    return arm
