"""Wall time of the stimulation layer per 20 ms control period: a stimulator and six channels (cycling's groups).

Each channel gets a crank-like command (on for 40 % of a 1.2 s cycle, phase-shifted per group, u rising and
falling) and advances every plant update (5 ms or 1 ms) through the pulses that fire in it. Prints, per model
and update step, the mean cost of one control period in ms. No OpenSim.

    python bench/bench_stimulation.py [--duration 30]
"""

from __future__ import annotations

import argparse
import math
import time

from fessim.stimulation import DEFAULT_CHANNEL_BY_MODEL, MODELS, Stimulator, make_model

GROUPS = ("RQ", "LQ", "RH", "LH", "RG", "LG")
CONTROL_PERIOD_S = 0.02


def command(t_s: float, phase: float) -> float:
    """A crank-like burst: 0.48 s on out of 1.2 s, a half sine of amplitude 0.8."""
    x = (t_s / 1.2 + phase) % 1.0
    return 0.8 * math.sin(math.pi * x / 0.4) if x < 0.4 else 0.0


def cost_ms(model_name: str, update_s: float, duration_s: float) -> float:
    channel = DEFAULT_CHANNEL_BY_MODEL[model_name]
    stimulator = Stimulator({group: channel for group in GROUPS})
    models = {group: make_model(model_name, channel) for group in GROUPS}
    _ = [getattr(m, "reference_force_n", None) for m in models.values()]  # computed once, outside the timing
    phases = {group: i / len(GROUPS) for i, group in enumerate(GROUPS)}
    updates = round(CONTROL_PERIOD_S / update_s)
    periods = round(duration_s / CONTROL_PERIOD_S)
    started = time.perf_counter()
    for n in range(periods):
        t_s = n * CONTROL_PERIOD_S
        u = {group: command(t_s, phases[group]) for group in GROUPS}
        stimulator.command(t_s, u)
        for k in range(updates):
            t_a, t_b = t_s + k * update_s, t_s + (k + 1) * update_s
            fired = stimulator.pulses(t_a, t_b)
            for group, model in models.items():
                model.advance(t_b, fired[group], u[group])
                model.normalised_force
        for group in GROUPS:
            stimulator.sent(group)
            models[group].force_capacity
    return (time.perf_counter() - started) / periods * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=30.0, help="simulated s per measurement")
    args = parser.parse_args()
    print(f"stimulator + {len(GROUPS)} channels, ms of wall time per {CONTROL_PERIOD_S * 1e3:.0f} ms control period "
          f"({args.duration:g} s simulated)")
    print(f"{'model':<20}{'5 ms updates':>14}{'1 ms updates':>14}")
    for name in MODELS:
        print(f"{name:<20}{cost_ms(name, 0.005, args.duration):>14.3f}{cost_ms(name, 0.001, args.duration):>14.3f}")


if __name__ == "__main__":
    main()
