"""The reduced kernel's Newton solves, per setting: how many evaluations of a muscle's curves a stage solve takes,
and how far the crank velocity moves from the tightest setting. QHG-PI under ding2007, from rest.

Settings: each solve starting from the muscle's last solution or from it extrapolated in time
(sim.reduced.dynamics.stage), and its last Newton step taken unchecked below 1e-7 or 1e-4 of F_iso
(sim.reduced.implicit.STAGE_LAST_STEP_BELOW). The kernels run as Python (numba's NUMBA_DISABLE_JIT, set before
numba is imported) so that the settings can be switched and the calls counted: about a second of wall time per
setting and simulated second here. Measures, never asserts.

    python bench/bench_newton.py [--duration 5]
"""

from __future__ import annotations

import os
import sys

if os.environ.get("NUMBA_DISABLE_JIT") != "1":  # numba reads it when first imported
    os.environ["NUMBA_DISABLE_JIT"] = "1"
    os.execv(sys.executable, [sys.executable, *sys.argv])

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import fessim  # noqa: E402
import fessim.sim.reduced.dynamics as dynamics  # noqa: E402
import fessim.sim.reduced.implicit as implicit  # noqa: E402

CURVES_PER_EVALUATION = 4  # tendon, active and passive force-length, force-velocity


def run(duration_s: float, extrapolated: bool, last_step_below: float) -> tuple[float, np.ndarray, float]:
    """Evaluations per stage solve, the crank velocity trace (rad/s) and the run's wall time (s)."""
    counts = {"curves": 0, "solves": 0}
    curve, solve = implicit.curve, dynamics.implicit_fibre
    saved = implicit.STAGE_LAST_STEP_BELOW, dynamics.SAME_TIME_S

    def counted_curve(*arguments):
        counts["curves"] += 1
        return curve(*arguments)

    def counted_solve(*arguments):
        counts["solves"] += 1
        return solve(*arguments)

    implicit.curve, dynamics.implicit_fibre = counted_curve, counted_solve
    implicit.STAGE_LAST_STEP_BELOW = last_step_below
    dynamics.SAME_TIME_S = dynamics.SAME_TIME_S if extrapolated else math.inf  # inf: no rate, so no extrapolation
    scenario = fessim.build_scenario({"duration_s": duration_s, "controller": {"name": "qhg-pi"},
                                      "stimulation": {"model": "ding2007"},
                                      "simulation": {"engine": "reduced", "energetics": False}})
    try:
        started = time.perf_counter()
        result = fessim.simulate(scenario)
        wall_s = time.perf_counter() - started
    finally:
        implicit.curve, dynamics.implicit_fibre = curve, solve
        implicit.STAGE_LAST_STEP_BELOW, dynamics.SAME_TIME_S = saved
    evaluations = counts["curves"] / CURVES_PER_EVALUATION / counts["solves"]
    return evaluations, result.trace.crank_velocity_rad_s.to_numpy(), wall_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="simulated time (s)")
    args = parser.parse_args()
    print(f"QHG-PI under ding2007, {args.duration:g} s from rest, kernels as Python")
    print(f"{'start':>14s} {'last step below':>16s} {'evaluations a solve':>20s} {'velocity RMS off the first':>27s}")
    reference = None
    for extrapolated in (False, True):
        for last_step_below in (1e-7, implicit.STAGE_LAST_STEP_BELOW):
            evaluations, velocity_rad_s, wall_s = run(args.duration, extrapolated, last_step_below)
            reference = velocity_rad_s if reference is None else reference
            off_deg_s = math.degrees(float(np.sqrt(np.mean((velocity_rad_s - reference) ** 2))))
            start = "extrapolated" if extrapolated else "last solution"
            print(f"{start:>14s} {last_step_below:>16.0e} {evaluations:>20.2f} {off_deg_s:>21.2e} deg/s"
                  f"  ({wall_s:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
