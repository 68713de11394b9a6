"""A long cycling run: does it slow down as it goes, and does its memory stay flat?

Prints, measured in one run on this machine: the wall time of each simulated segment, the
resident memory (RSS) at the end of each, the time spent after the last step (metrics, figure,
metrics.json) and the peak RSS of the whole process.

    python bench/bench_long_run.py [--duration 3600] [--segment 300] [--out runs/bench-long]
"""

from __future__ import annotations

import argparse
import resource
import time
from pathlib import Path

import fessim


def rss_mb() -> float:
    """Current resident memory of this process (MB), from /proc."""
    pages = int(Path("/proc/self/statm").read_text().split()[1])
    return pages * resource.getpagesize() / 2**20


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--duration", type=float, default=3600.0, help="simulated seconds")
    parser.add_argument("--segment", type=float, default=300.0, help="simulated seconds per printed line")
    parser.add_argument("--out", default="runs/bench-long", help="results folder")
    args = parser.parse_args()
    scenario = fessim.build_scenario({"duration_s": args.duration})
    started = time.perf_counter()
    marks = {"next_s": args.segment, "wall_s": started, "last_step_wall_s": started}

    def on_step(t_s: float) -> None:
        now = time.perf_counter()
        marks["last_step_wall_s"] = now
        if t_s >= marks["next_s"] - 1e-9:
            print(f"  {t_s - args.segment:6.0f}-{t_s:6.0f} s simulated: {now - marks['wall_s']:7.1f} s wall, "
                  f"RSS {rss_mb():6.0f} MB", flush=True)
            marks["next_s"] += args.segment
            marks["wall_s"] = now

    print(f"{args.duration:.0f} s of the default cycling scenario into {args.out}")
    run = fessim.simulate(scenario, out_dir=Path(args.out), on_step=on_step)
    ended = time.perf_counter()
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"status {run.status}; {ended - started:.1f} s wall in all, {ended - marks['last_step_wall_s']:.1f} s "
          f"after the last step; peak RSS {peak_mb:.0f} MB; trace {len(run.trace)} rows, "
          f"{(Path(args.out) / 'trace.parquet').stat().st_size / 2**20:.1f} MB on disk")


if __name__ == "__main__":
    main()
