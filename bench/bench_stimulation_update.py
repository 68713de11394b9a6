"""How finely must the drive profile sample the FES force? And does Thelen's 1 ms bypass add a lag?

Prints, measured in one run on this machine:
  - cycling under an FES model with each update period (the drive profile's sample spacing) that
    divides the 20 ms control period: wall
    time and the crank velocity's RMS difference from the 1 ms run, relative to that run's RMS
    velocity (the issue's criterion: the cheapest setting within 1 %);
  - with --rowing: 10 s of rowing under the same model with Thelen's activation and deactivation
    time constants at 1 ms (fessim's bypass) and at 0.25 ms: the seat position's largest
    difference (m), to show the 1 ms lag that remains changes nothing that matters.

    python bench/bench_stimulation_update.py [--model ding2007] [--duration 30] [--rowing]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import fessim
import fessim.plant

UPDATE_PERIODS_S = (0.001, 0.002, 0.004, 0.005, 0.01, 0.02)


def timed(scenario):
    started = time.perf_counter()
    run = fessim.simulate(scenario)
    return run, time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--model", default="ding2007", help="FES response model")
    parser.add_argument("--controller", default="qhg-pi", help="cycling controller preset")
    parser.add_argument("--duration", type=float, default=30.0, help="simulated seconds of cycling")
    parser.add_argument("--rowing", action="store_true", help="also check Thelen's bypass on rowing")
    args = parser.parse_args()

    print(f"cycling, {args.controller}, {args.model}, {args.duration:.0f} s")
    reference = None
    for update_period_s in UPDATE_PERIODS_S:
        run, wall_s = timed(fessim.build_scenario({
            "duration_s": args.duration, "controller": {"name": args.controller},
            "stimulation": {"model": args.model, "update_period_s": update_period_s}}))
        velocity = run.trace["crank_velocity_rad_s"].to_numpy()
        if reference is None:
            reference = velocity
        n = min(len(velocity), len(reference))
        relative = np.sqrt(np.mean((velocity[:n] - reference[:n]) ** 2)) / np.sqrt(np.mean(reference[:n] ** 2))
        print(f"  update every {update_period_s * 1000:4.0f} ms: {wall_s:6.1f} s wall, crank velocity "
              f"{100 * relative:6.3f} % RMS from the 1 ms run, t1 RMSE {run.metrics['t1_rmse_deg_s']:.2f} deg/s "
              f"({run.status})")
    if not args.rowing:
        return
    print(f"\nrowing, constant-0.50, {args.model}, 10 s: Thelen activation time constants")
    seats = {}
    for time_constant_s in (0.001, 0.00025):
        fessim.plant.THELEN_BYPASS_TIME_CONSTANT_S = time_constant_s
        run, wall_s = timed(fessim.build_scenario({"exercise": "rowing", "stimulation": {"model": args.model}}))
        seats[time_constant_s] = run.trace["seat_position_m"].to_numpy()
        print(f"  {time_constant_s * 1000:5.2f} ms: {wall_s:6.1f} s wall, {run.metrics['strokes']:.0f} strokes "
              f"({run.status})")
    n = min(len(s) for s in seats.values())
    print(f"  seat position: largest difference {np.max(np.abs(seats[0.001][:n] - seats[0.00025][:n])) * 1000:.2f} mm")


if __name__ == "__main__":
    main()
