"""The reduced engine against OpenSim through the whole loop (fessim.simulate), side by side in one run.

    python bench/bench_engines.py presets      every cycling preset, 30 s, excitation: section 5.3 and 5.4
                                               metrics of both engines against OpenSim at Merson 1e-6
    python bench/bench_engines.py ding2007     QHG-PI under ding2007: the first 5 s, and 30 s on OpenSim
                                               against itself at two accuracies (chaos)
    python bench/bench_engines.py speed        CPU time of the default 30 s scenario; one environment
    python bench/bench_engines.py session      a 30-minute ding2007 session on the reduced engine, and
                                               its first 60 s on OpenSim (per simulated second)

CPU times are this process's (time.process_time); the plant-level figures are bench/bench_reduced.py's.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import fessim
from fessim.sim.reduced import integration

PRESETS = ("qh-manual", "qh-pi1", "qh-pi2", "qhg-pi", "qhg-pid", "qhg-fuzzy", "qhg-pi-osc")
METRICS = ("rise_time_s", "overshoot_deg_s", "t1_mean_velocity_deg_s", "t1_max_error_deg_s", "t1_rmse_deg_s",
           "t2_mean_velocity_deg_s", "t2_max_error_deg_s", "t2_rmse_deg_s", "stim_mean_Q", "stim_mean_H",
           "stim_mean_G", "t1_metabolic_rate_w_kg", "t1_work_rate_w_kg", "t1_efficiency_percent")


def simulate(data: dict, engine: str, method: str = integration.DEFAULT_METHOD):
    """The run and its CPU time (s); method: the reduced engine's integrator (sim.reduced.integration)."""
    scenario = fessim.build_scenario({**data, "simulation": {**data.get("simulation", {}), "engine": engine}})
    default, integration.DEFAULT_METHOD = integration.DEFAULT_METHOD, method
    try:
        started = time.process_time()
        run = fessim.simulate(scenario)
        return run, time.process_time() - started
    finally:
        integration.DEFAULT_METHOD = default


REFEREE = "rk4"  # the reduced engine's explicit integrator at 1 ms, beside its default


def off(reduced: float, opensim: float, unit: str) -> str:
    """The difference, relative for most metrics, in deg/s for a velocity error near zero."""
    if any(map(math.isnan, (reduced, opensim))):
        return "nan"
    if unit == "deg_s" and abs(opensim) < 25.0:
        return f"{reduced - opensim:+.2f} deg/s"
    return f"{100 * (reduced / opensim - 1):+.2f} %" if opensim else f"{reduced - opensim:+.3g}"


TIGHT = {"integrator": "runge-kutta-merson", "accuracy": 1e-6}  # the reduced engine's accuracy, on OpenSim


def worst(run, reference) -> tuple[str, str, bool]:
    """The metric furthest from the reference's (as a share of the issue's 2 % or 0.5 deg/s), its
    difference, and whether every metric is within those bounds."""
    worst_score, text, name, ok = -1.0, "", "", True
    for metric in METRICS:
        if metric not in reference.metrics:  # e.g. no gluteus under the QH presets
            continue
        a, b = run.metrics[metric], reference.metrics[metric]
        near_zero_velocity = metric.endswith("deg_s") and abs(b) < 25.0
        score = abs(a - b) / 0.5 if near_zero_velocity else (abs(a / b - 1) if b else abs(a - b)) / 0.02
        ok &= score <= 1.0
        if score > worst_score:
            worst_score, text, name = score, off(a, b, "deg_s" if near_zero_velocity else ""), metric
    return name, text, ok


def presets() -> None:
    print("every cycling preset, 30 s, excitation: each engine against OpenSim at Runge-Kutta-Merson 1e-6 "
          f"(reduced: its default {integration.DEFAULT_METHOD}, and {REFEREE})")
    print(f"| preset | reduced: worst metric, difference | within 2 % / 0.5 deg/s | reduced {REFEREE}: worst, "
          "difference | within | OpenSim default: worst metric, difference | within | CPU s: OpenSim 1e-6 / "
          f"default / reduced / reduced {REFEREE} |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for preset in PRESETS:
        data = {"controller": {"name": preset}}
        tight, tight_cpu_s = simulate({**data, "simulation": TIGHT}, "opensim")
        opensim, opensim_cpu_s = simulate(data, "opensim")
        reduced, reduced_cpu_s = simulate(data, "reduced")
        referee, referee_cpu_s = simulate(data, "reduced", REFEREE)
        cells = []
        for run in (reduced, referee, opensim):
            name, text, ok = worst(run, tight)
            cells += [f"{name} {text}", "yes" if ok else "no"]
        print(f"| {preset} | {' | '.join(cells)} | {tight_cpu_s:.1f} / {opensim_cpu_s:.1f} / {reduced_cpu_s:.2f} / "
              f"{referee_cpu_s:.2f} |")


def velocity_rms_deg_s(a, b, until_s: float) -> float:
    inside = a.time_s.to_numpy() < until_s
    return float(np.degrees(np.sqrt(np.mean((a.crank_velocity_rad_s.to_numpy()[inside]
                                             - b.crank_velocity_rad_s.to_numpy()[inside]) ** 2))))


def ding2007() -> None:
    data = {"controller": {"name": "qhg-pi"}, "stimulation": {"model": "ding2007"}}
    opensim, _ = simulate(data, "opensim")
    reduced, _ = simulate(data, "reduced")
    referee, _ = simulate(data, "reduced", REFEREE)
    tight, _ = simulate({**data, "simulation": TIGHT}, "opensim")
    mean_deg_s = float(np.degrees(np.abs(opensim.trace.crank_velocity_rad_s[opensim.trace.time_s < 5]).mean()))
    for label, (a, b) in {"reduced against OpenSim (default)": (reduced, opensim),
                          "OpenSim default against OpenSim Merson 1e-6": (opensim, tight),
                          "reduced against OpenSim Merson 1e-6": (reduced, tight),
                          f"reduced {REFEREE} against OpenSim Merson 1e-6": (referee, tight)}.items():
        first = velocity_rms_deg_s(a.trace, b.trace, 5.0)
        whole = velocity_rms_deg_s(a.trace, b.trace, 30.0)
        print(f"qhg-pi under ding2007, {label}: crank velocity RMS off {first:.3f} deg/s over 0-5 s "
              f"({100 * first / mean_deg_s:.2f} % of its mean {mean_deg_s:.0f} deg/s), {whole:.2f} deg/s over 0-30 s;"
              f" t2 RMSE {a.metrics['t2_rmse_deg_s']:.2f} against {b.metrics['t2_rmse_deg_s']:.2f} deg/s")


def speed() -> None:
    simulate({"duration_s": 0.1}, "reduced")  # numba's cache and the reduction's, loaded once
    rows = []
    for engine in ("opensim", "reduced"):
        run, cpu_s = simulate({}, engine)
        rows.append((engine, cpu_s, run.wall_time_s))
    ratio = rows[0][1] / rows[1][1]
    for engine, cpu_s, wall_s in rows:
        print(f"default 30 s scenario (qh-manual, energetics on), {engine}: {cpu_s:.2f} s CPU, {wall_s:.2f} s wall")
    print(f"  reduced {ratio:.1f}x faster in CPU time")
    import gymnasium as gym

    import fessim.envs  # noqa: F401 - registers the environments

    for engine, episodes in (("opensim", 1), ("reduced", 4)):
        env = gym.make("fessim/FESCycling-v0", scenario={"duration_s": 5.0, "simulation": {"engine": engine}})
        env.reset(seed=0)
        # random actions drawn ahead: gymnasium's Box.sample costs more than a reduced step (about 0.3 ms)
        actions = np.random.default_rng(0).uniform(env.action_space.low, env.action_space.high,
                                                   (episodes * 1000, *env.action_space.shape))
        steps, step_cpu_s, reset_cpu_s = 0, 0.0, 0.0
        for _ in range(episodes):
            started = time.process_time()
            env.reset()
            reset_cpu_s += time.process_time() - started
            done = False
            started = time.process_time()
            while not done:
                _, _, terminated, truncated, _ = env.step(actions[steps].astype(env.action_space.dtype))
                steps += 1
                done = terminated or truncated
            step_cpu_s += time.process_time() - started
        print(f"one environment, {engine}: {steps / step_cpu_s:.0f} steps/s of CPU stepping, "
              f"{reset_cpu_s / episodes:.2f} s CPU a reset")


def session() -> None:
    data = {"duration_s": 1800.0, "controller": {"name": "qhg-pi"}, "stimulation": {"model": "ding2007"}}
    reduced, reduced_cpu_s = simulate(data, "reduced")
    opensim, opensim_cpu_s = simulate({**data, "duration_s": 60.0}, "opensim")
    per_s = opensim_cpu_s / 60.0
    print(f"30-minute ding2007 session (qhg-pi), reduced: {reduced_cpu_s:.1f} s CPU ({reduced.status}); OpenSim: "
          f"{opensim_cpu_s:.1f} s CPU for its first 60 s, {per_s * 1800 / 60:.1f} min for 30 minutes at that rate "
          f"({per_s * 1800 / reduced_cpu_s:.0f}x)")
    minute = reduced.trace.time_s // 60
    means = np.degrees(reduced.trace.crank_velocity_rad_s.groupby(minute).mean())
    print("  cadence by minute (deg/s): " + ", ".join(f"{m:.0f}" for m in means.iloc[[0, 1, 4, 9, 19, 29]]))


SECTIONS = {"presets": presets, "ding2007": ding2007, "speed": speed, "session": session}

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sections", nargs="*", help=f"any of {', '.join(SECTIONS)} (default: all)")
    chosen = parser.parse_args().sections or list(SECTIONS)
    unknown = sorted(set(chosen) - set(SECTIONS))
    if unknown:
        parser.error(f"unknown section {unknown[0]!r}")
    for section in chosen:
        SECTIONS[section]()
