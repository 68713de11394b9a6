"""Speed of FES rowing: 10 s of the default rowing scenario, and where the time goes.

Prints, measured in one run on this machine: wall time and simulated seconds per wall second
at integrator accuracies 1e-4, 1e-5 (the default) and 1e-6; then a cProfile of the default run
split into OpenSim's integration, the energetics reads, the exercise's observation and
recording, and everything else (controllers, trace, files).

    python bench/bench_rowing.py [--duration 10] [--controller constant-0.50]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import fessim


def scenario(duration_s: float, controller: str, accuracy: float, energetics: bool = True):
    return fessim.build_scenario({"exercise": "rowing", "duration_s": duration_s,
                                  "controller": {"name": controller},
                                  "simulation": {"accuracy": accuracy, "energetics": energetics}})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--controller", default="constant-0.50")
    args = parser.parse_args()
    for accuracy in (1e-4, 1e-5, 1e-6):
        started = time.perf_counter()
        run = fessim.simulate(scenario(args.duration, args.controller, accuracy))
        wall_s = time.perf_counter() - started
        print(f"accuracy {accuracy:.0e}: {wall_s:6.1f} s wall for {args.duration:g} s "
              f"({args.duration / wall_s:.2f} simulated s per wall s, {run.status}, "
              f"{run.metrics.get('strokes', 0):.0f} strokes)")
    profiler = cProfile.Profile()
    started = time.perf_counter()
    profiler.runcall(fessim.simulate, scenario(args.duration, args.controller, 1e-5))
    total_s = time.perf_counter() - started
    stats = pstats.Stats(profiler)
    cumulative = {f"{func[0].rsplit('/', 1)[-1]}:{func[2]}": row[3] for func, row in stats.stats.items()}

    def seconds(*names: str) -> float:
        return sum(v for k, v in cumulative.items() if any(k.endswith(n) for n in names))

    integrate = seconds(":<built-in method opensim._simulation.Manager_integrate>", "Manager_integrate>")
    energetics = seconds("energetics.py:read")
    observe = seconds("rowing.py:observe", "rowing_exercise.py:record")
    building = seconds("rowing.py:build_ergometer", "plant.py:__init__")
    print(f"\nprofile of the default run ({total_s:.1f} s wall under cProfile):")
    for label, value in (("OpenSim Manager.integrate", integrate), ("energetics reads", energetics),
                         ("observation and machine signals", observe), ("model build and assembly", building),
                         ("everything else", total_s - integrate - energetics - observe - building)):
        print(f"  {label:32s} {value:6.2f} s  {100 * value / total_s:5.1f} %")


if __name__ == "__main__":
    main()
