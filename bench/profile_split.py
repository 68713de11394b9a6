"""Where a run's time goes: a cProfile of one fessim.simulate call, split into OpenSim's
integration, the energetics reads, the exercise's observation and machine signals, the model
build and everything else (controllers, trace, files). Used by bench_cycling.py and bench_rowing.py."""

from __future__ import annotations

import cProfile
import pstats
import time

import fessim

PARTS = {
    "OpenSim Manager.integrate": ("Manager_integrate>",),
    "energetics reads": ("energetics.py:read",),
    "observation and machine signals": ("cycling.py:observe", "rowing.py:observe", "_exercise.py:record",
                                        "cycling.py:pedal_gap_m", "rowing.py:constraint_gap_m"),
    "model build and assembly": ("cycling.py:build_tricycle", "rowing.py:build_ergometer", "plant.py:__init__"),
}


def print_profile(scenario, label: str) -> None:
    """Profile fessim.simulate(scenario) and print each part's seconds and share of the wall time."""
    profiler = cProfile.Profile()
    started = time.perf_counter()
    profiler.runcall(fessim.simulate, scenario)
    total_s = time.perf_counter() - started
    cumulative = {f"{func[0].rsplit('/', 1)[-1]}:{func[2]}": row[3] for func, row in pstats.Stats(profiler).stats.items()}
    print(f"\nprofile of {label} ({total_s:.1f} s wall under cProfile):")
    rest_s = total_s
    for part, names in PARTS.items():
        seconds = sum(v for k, v in cumulative.items() if any(k.endswith(n) for n in names))
        rest_s -= seconds
        print(f"  {part:32s} {seconds:6.2f} s  {100 * seconds / total_s:5.1f} %")
    print(f"  {'everything else':32s} {rest_s:6.2f} s  {100 * rest_s / total_s:5.1f} %")
