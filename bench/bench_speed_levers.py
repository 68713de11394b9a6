"""Speed levers of the cycling simulation against a tight reference: the table to pick defaults from.

Each lever is the default 30 s cycling scenario (qh-manual, step reference) with other simulation
settings. Prints, measured one after another in one run on this machine: wall time, speed-up over
the thesis's settings (Runge-Kutta-Merson, accuracy 1e-4, elastic tendons), the crank velocity's
RMS difference from an accuracy 1e-6 elastic-tendon reference (deg/s), and the largest relative
difference of a section 5.3 metric from that reference (%). Targets of issue 16: 1 deg/s, 2 %.

    python bench/bench_speed_levers.py [--duration 30] [--controller qh-manual] [LEVER ...]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import fessim

# Muscles whose tendon compliance barely moves the crank (measured one by one, 3 s each, against 1e-6:
# rigid vasti 12.7 deg/s RMS off, rect_fem 2.3, hamstrings 1.7; the others 0.3-0.6, as elastic at 1e-4).
SHORT_TENDON_MUSCLES = ["bifemsh", "glut_max", "iliopsoas", "gastroc", "soleus", "tib_ant"]
THESIS = "thesis (RKM 1e-4, elastic)"
RKM = {"integrator": "runge-kutta-merson"}
LEVERS: dict[str, dict] = {
    THESIS: RKM,
    "RKM 1e-3": {**RKM, "accuracy": 1e-3},
    "RK3 1e-4": {"integrator": "runge-kutta-3", "accuracy": 1e-4, "max_step_s": None},
    "RK3 3e-4": {"integrator": "runge-kutta-3", "accuracy": 3e-4, "max_step_s": None},
    "RK3 1e-3": {"integrator": "runge-kutta-3", "accuracy": 1e-3, "max_step_s": None},
    "SemiExplicitEuler2 1e-4": {"integrator": "semi-explicit-euler-2"},
    "SemiExplicitEuler2 1e-3": {"integrator": "semi-explicit-euler-2", "accuracy": 1e-3},
    "CPodes 1e-4": {"integrator": "cpodes"},
    "rigid tendons, RKM 1e-3": {**RKM, "rigid_tendons": True, "accuracy": 1e-3},
    "short tendons rigid, RKM 1e-4": {**RKM, "rigid_tendon_muscles": SHORT_TENDON_MUSCLES},
    "short tendons rigid, RK3 3e-4": {"rigid_tendon_muscles": SHORT_TENDON_MUSCLES,
                                      "integrator": "runge-kutta-3", "accuracy": 3e-4, "max_step_s": None},
    "short tendons rigid, RK3 1e-3": {"rigid_tendon_muscles": SHORT_TENDON_MUSCLES,
                                      "integrator": "runge-kutta-3", "accuracy": 1e-3, "max_step_s": None},
    "energetics off, thesis settings": {**RKM, "energetics": False},
    "RK3 1e-4, max step 2 ms": {"integrator": "runge-kutta-3", "max_step_s": 0.002},
    "RK3 1e-3, max step 2 ms": {"integrator": "runge-kutta-3", "accuracy": 1e-3, "max_step_s": 0.002},
    "RK3 1e-3, max step 3 ms": {"integrator": "runge-kutta-3", "accuracy": 1e-3, "max_step_s": 0.003},
    "RK3 1e-3, max step 2.5 ms": {"integrator": "runge-kutta-3", "accuracy": 1e-3, "max_step_s": 0.0025},
    "RK3 3e-3, max step 2.5 ms": {"integrator": "runge-kutta-3", "accuracy": 3e-3, "max_step_s": 0.0025},
    "RK3 1e-2, max step 2.5 ms": {"integrator": "runge-kutta-3", "accuracy": 1e-2, "max_step_s": 0.0025},
    "RK3 1e-2, max step 2.86 ms": {"integrator": "runge-kutta-3", "accuracy": 1e-2, "max_step_s": 0.02 / 7},
    "RK3 3e-3, max step 2.86 ms": {"integrator": "runge-kutta-3", "accuracy": 3e-3, "max_step_s": 0.02 / 7},
    "RKM 3e-3, max step 4 ms": {**RKM, "accuracy": 3e-3, "max_step_s": 0.004},
    "RK3 3e-3, max step 3.33 ms": {"integrator": "runge-kutta-3", "accuracy": 3e-3, "max_step_s": 0.02 / 6},
    "RK3 1e-3, max step 2.86 ms": {"integrator": "runge-kutta-3", "accuracy": 1e-3, "max_step_s": 0.02 / 7},
    "RK2 3e-3, max step 2.22 ms": {"integrator": "runge-kutta-2", "accuracy": 3e-3, "max_step_s": 0.02 / 9},
    "RK2 3e-3, max step 2.5 ms": {"integrator": "runge-kutta-2", "accuracy": 3e-3, "max_step_s": 0.02 / 8},
    "RK2 1e-2, max step 2.5 ms": {"integrator": "runge-kutta-2", "accuracy": 1e-2, "max_step_s": 0.02 / 8},
    "RK2 1e-2, max step 2 ms": {"integrator": "runge-kutta-2", "accuracy": 1e-2, "max_step_s": 0.002},
    "RK3, the default settings (3e-3, max step 2.5 ms)": {"integrator": "runge-kutta-3"},
    "CPodes 1e-3": {"integrator": "cpodes", "accuracy": 1e-3},
}
METRICS = ["rise_time_s", "overshoot_deg_s"] + [f"{w}_{m}_deg_s" for w in ("t1", "t2")
                                                for m in ("mean_velocity", "max_error", "rmse")]


def timed_run(duration_s: float, controller: str, simulation: dict):
    scenario = fessim.build_scenario({"duration_s": duration_s, "controller": {"name": controller},
                                      "simulation": simulation})
    started, cpu_started = time.perf_counter(), time.process_time()
    run = fessim.simulate(scenario)
    return run, time.perf_counter() - started, time.process_time() - cpu_started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("levers", nargs="*", help=f"subset of: {'; '.join(LEVERS)}")
    parser.add_argument("--duration", type=float, default=30.0)
    parser.add_argument("--controller", default="qh-manual")
    args = parser.parse_args()
    reference, reference_wall_s, _ = timed_run(args.duration, args.controller, {**RKM, "accuracy": 1e-6})
    velocity_ref = reference.trace["crank_velocity_rad_s"].to_numpy()
    print(f"reference: RKM 1e-6, elastic tendons, {args.controller}, {args.duration:.0f} s: "
          f"{reference_wall_s:.1f} s wall")
    print("| lever | wall (s) | CPU (s) | speed-up (CPU) | velocity RMS from 1e-6 (deg/s) | worst 5.3 metric (%) | status |")
    print("|---|---|---|---|---|---|---|")
    names = [THESIS] + [name for name in args.levers or LEVERS if name != THESIS]
    baseline_cpu_s = None
    for name in names:
        run, wall_s, cpu_s = timed_run(args.duration, args.controller, LEVERS[name])
        baseline_cpu_s = baseline_cpu_s or cpu_s  # the thesis's settings, measured first
        velocity = run.trace["crank_velocity_rad_s"].to_numpy()
        n = min(len(velocity), len(velocity_ref))
        rms_deg_s = math.degrees(float(np.sqrt(np.mean((velocity[:n] - velocity_ref[:n]) ** 2))))
        worst = max((abs(run.metrics[k] - reference.metrics[k]) / abs(reference.metrics[k]) * 100, k)
                    for k in METRICS if k in run.metrics and reference.metrics.get(k))
        print(f"| {name} | {wall_s:.2f} | {cpu_s:.2f} | x{baseline_cpu_s / cpu_s:.2f} | {rms_deg_s:.2f} | "
              f"{worst[0]:.2f} ({worst[1]}) | {run.status} |", flush=True)


if __name__ == "__main__":
    main()
