"""Speed-up of a tuning from 1 to 2 Dask workers, measured in one run.

A GA of `--population` x `--generations` on the default cycling scenario shortened to
`--duration` seconds, run twice into fresh folders: on a local cluster of 1 worker, then 2.

    python bench/bench_tuning.py [--population 4] [--generations 2] [--duration 10]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import fessim
from fessim.execution.tuning_run import tune


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--population", type=int, default=4)
    parser.add_argument("--generations", type=int, default=2)
    parser.add_argument("--duration", type=float, default=10.0)
    args = parser.parse_args()
    scenario = fessim.build_scenario({"duration_s": args.duration, "tuning": {
        "population": args.population, "generations": args.generations, "parameters": ["kp", "ki"]}})
    wall_s = {}
    with tempfile.TemporaryDirectory() as scratch:
        for workers in (1, 2):
            started = time.perf_counter()
            result = tune(scenario, Path(scratch) / f"workers-{workers}", workers=workers)
            wall_s[workers] = time.perf_counter() - started
            print(f"{workers} worker(s): {wall_s[workers]:6.1f} s wall, best cost {result.best_cost:.4g}")
    print(f"speed-up 1 -> 2 workers: x{wall_s[1] / wall_s[2]:.2f} "
          f"({args.population} x {args.generations} individuals of {args.duration:g} s)")


if __name__ == "__main__":
    main()
