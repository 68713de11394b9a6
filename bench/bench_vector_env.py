"""FESCycling-v0 on the reduced engine: one environment against FESCyclingVectorEnv of N (one batched
plant call per step), in environment steps per wall and CPU second, random actions; measures, never asserts.

    python bench/bench_vector_env.py [--envs 1 4 8 16] [--steps 3000] [--stimulation excitation|ding2007]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fessim.envs.env import FESCyclingEnv
from fessim.envs.vector import FESCyclingVectorEnv


def rate(step, reset, steps: int, per_call: int) -> tuple[float, float]:
    reset()
    wall, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps // per_call):
        step()
    return steps / (time.perf_counter() - wall), steps / (time.process_time() - cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, nargs="+", default=[1, 4, 8, 16])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--stimulation", default="excitation")
    args = parser.parse_args()
    scenario = {"controller": {"name": "qhg-pi"}, "simulation": {"engine": "reduced"},
                "stimulation": {"model": args.stimulation}}
    rng = np.random.default_rng(0)
    single = FESCyclingEnv(scenario)
    state = {}

    def single_step():
        _, _, terminated, truncated, _ = single.step(rng.uniform(0.0, 0.3, 1))
        if terminated or truncated:
            single.reset()

    wall, cpu = rate(single_step, lambda: single.reset(seed=0), args.steps, 1)
    print(f"{'environments':>14s} {'steps/s wall':>13s} {'steps/s CPU':>12s}  ({args.stimulation}, 30 s episodes)")
    print(f"{'single':>14s} {wall:13.0f} {cpu:12.0f}")
    for n in args.envs:
        vector = FESCyclingVectorEnv(n, scenario)
        state["v"] = vector
        wall, cpu = rate(lambda: vector.step(rng.uniform(0.0, 0.3, (n, 1))), lambda: vector.reset(seed=0),
                         args.steps, n)
        print(f"{'vector of ' + str(n):>14s} {wall:13.0f} {cpu:12.0f}")


if __name__ == "__main__":
    main()
