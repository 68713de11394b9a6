"""A complete example of a user's low-level controller for fessim: on-off with hysteresis.

The contract (see fessim/controllers/contract.py), with no OpenSim anywhere:
  - constructor keyword arguments are the parameters a scenario can set
    ([controller.parameters] in TOML); `control_period_s` is passed in if the constructor takes it;
  - TUNABLE declares the parameters a tuner may change, with their bounds;
  - reset(observation) is called once before the first step;
  - step(t_s, observation, reference_rad_s) returns the command u: positive values stimulate the
    groups whose crank-angle window holds the crank (the FSC does that part), negative values
    brake when the scenario gives an opposing_gain, and anything is clipped to [0, 1] per group;
  - signals(), optional, returns extra values the trace records at every step.

Run it:
    fessim run cycling --controller examples/hysteresis_controller.py:HysteresisController
    fessim run examples/hysteresis.toml
"""

from __future__ import annotations


class HysteresisController:
    """Stimulate at `on_level` below reference - band, stop above reference + band.

    on_level: stimulation while on (0-1); band_rad_s: half-width of the hysteresis band (rad/s).
    """

    TUNABLE = {"on_level": (0.0, 1.0), "band_rad_s": (0.0, 1.0)}

    def __init__(self, on_level: float = 0.3, band_rad_s: float = 0.1):
        if not 0.0 <= on_level <= 1.0:
            raise ValueError(f"on_level must be in [0, 1], got {on_level}")
        if band_rad_s < 0.0:
            raise ValueError(f"band_rad_s must be >= 0, got {band_rad_s}")
        self.on_level = on_level
        self.band_rad_s = band_rad_s
        self.on = True

    def reset(self, observation) -> None:
        self.on = True

    def step(self, t_s: float, observation, reference_rad_s: float) -> float:
        velocity_rad_s = observation.crank_velocity_rad_s
        if velocity_rad_s < reference_rad_s - self.band_rad_s:
            self.on = True
        elif velocity_rad_s > reference_rad_s + self.band_rad_s:
            self.on = False
        return self.on_level if self.on else 0.0

    def signals(self) -> dict[str, float]:
        return {"hysteresis_on": float(self.on)}
