"""How finely must the drive profile sample the FES force? And does Thelen's 1 ms bypass add a lag?

The plant follows each group's FES force linearly between samples taken every update period.
Prints, measured in one run on this machine, for each update period that divides the 20 ms
control period: wall time and the crank velocity's RMS difference from the 1 ms run, relative to
that run's RMS velocity (the issue's criterion: the cheapest setting within 1 %),
  - in open loop (constant u in QHG-PI's windows) over the whole run;
  - in closed loop (qhg-pi) over the first 5 s and over the whole run. The closed loop is
    sensitive to any small change: the first line repeats the 1 ms run at accuracy 0.8e-4 instead
    of 1e-4, which shows how far two equally good runs drift apart.
With --rowing: 10 s of rowing under the same model with Thelen's activation and deactivation time
constants at 1 ms (fessim's bypass) and at 0.25 ms: the seat position's largest difference (mm),
to show the 1 ms lag that remains changes nothing that matters.

    python bench/bench_stimulation_update.py [--model ding2007] [--duration 30] [--rowing]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import fessim
import fessim.sim.opensim_plant

UPDATE_PERIODS_S = (0.001, 0.002, 0.004, 0.005, 0.01, 0.02)
OPEN_LOOP = {"name": "fessim.controllers.constant:ConstantLevel", "parameters": {"level": 0.02},
             "windows_deg": {"RQ": [303.0, 41.02], "RH": [60.71, 233.85], "RG": [54.38, 109.29]}}
EARLY_S = 5.0


def velocity_run(controller: dict, model: str, duration_s: float, update_period_s: float, accuracy: float = 1e-4):
    """(crank velocity in rad/s, wall time in s, run) of one cycling run."""
    started = time.perf_counter()
    run = fessim.simulate(fessim.build_scenario({
        "duration_s": duration_s, "controller": controller, "simulation": {"accuracy": accuracy},
        "stimulation": {"model": model, "update_period_s": update_period_s}}))
    return run.trace["crank_velocity_rad_s"].to_numpy(), time.perf_counter() - started, run


def relative_rms_percent(velocity: np.ndarray, reference: np.ndarray, samples: int | None = None) -> float:
    n = min(len(velocity), len(reference), samples or len(reference))
    return 100 * float(np.sqrt(np.mean((velocity[:n] - reference[:n]) ** 2)) / np.sqrt(np.mean(reference[:n] ** 2)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--model", default="ding2007", help="FES response model")
    parser.add_argument("--duration", type=float, default=30.0, help="simulated seconds of cycling")
    parser.add_argument("--rowing", action="store_true", help="also check Thelen's bypass on rowing")
    args = parser.parse_args()
    early = round(EARLY_S / 0.02)

    print(f"cycling under {args.model}, {args.duration:.0f} s; crank velocity RMS difference from the 1 ms run")
    open_reference, _, _ = velocity_run(OPEN_LOOP, args.model, args.duration, 0.001)
    closed_reference, _, _ = velocity_run({"name": "qhg-pi"}, args.model, args.duration, 0.001)
    perturbed, wall_s, _ = velocity_run({"name": "qhg-pi"}, args.model, args.duration, 0.001, accuracy=0.8e-4)
    print(f"  closed loop, 1 ms at accuracy 0.8e-4 instead of 1e-4: {relative_rms_percent(perturbed, closed_reference, early):.3f} % "
          f"over {EARLY_S:.0f} s, {relative_rms_percent(perturbed, closed_reference):.2f} % over the run")
    for update_period_s in UPDATE_PERIODS_S:
        open_velocity, open_wall_s, _ = velocity_run(OPEN_LOOP, args.model, args.duration, update_period_s)
        closed_velocity, closed_wall_s, run = velocity_run({"name": "qhg-pi"}, args.model, args.duration,
                                                           update_period_s)
        print(f"  every {update_period_s * 1000:4.0f} ms: open loop {open_wall_s:5.1f} s wall, "
              f"{relative_rms_percent(open_velocity, open_reference):6.3f} %; closed loop {closed_wall_s:5.1f} s wall, "
              f"{relative_rms_percent(closed_velocity, closed_reference, early):6.3f} % over {EARLY_S:.0f} s, "
              f"{relative_rms_percent(closed_velocity, closed_reference):6.2f} % over the run ({run.status})")
    if not args.rowing:
        return
    print(f"\nrowing, constant-0.50, {args.model}, 10 s: Thelen activation time constants")
    seats = {}
    for time_constant_s in (0.001, 0.00025):
        fessim.sim.opensim_plant.THELEN_BYPASS_TIME_CONSTANT_S = time_constant_s
        started = time.perf_counter()
        run = fessim.simulate(fessim.build_scenario({"exercise": "rowing", "stimulation": {"model": args.model}}))
        seats[time_constant_s] = run.trace["seat_position_m"].to_numpy()
        print(f"  {time_constant_s * 1000:5.2f} ms: {time.perf_counter() - started:6.1f} s wall, "
              f"{run.metrics['strokes']:.0f} strokes ({run.status})")
    n = min(len(s) for s in seats.values())
    print(f"  seat position: largest difference {np.max(np.abs(seats[0.001][:n] - seats[0.00025][:n])) * 1000:.2f} mm")


if __name__ == "__main__":
    main()
