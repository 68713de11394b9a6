"""Speed of FES rowing: 10 s of the default rowing scenario, and where the time goes.

Prints, measured in one run on this machine: wall time and simulated seconds per wall second
at integrator accuracies 1e-4, 1e-5 (the default) and 1e-6; then a cProfile of the default run
split into OpenSim's integration, the energetics reads, the exercise's observation and
recording, and everything else (controllers, trace, files).

    python bench/bench_rowing.py [--duration 10] [--controller constant-0.50]
"""

from __future__ import annotations

import argparse
import time

from profile_split import print_profile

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
    print_profile(scenario(args.duration, args.controller, 1e-5), "the default run")

if __name__ == "__main__":
    main()
