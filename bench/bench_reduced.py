"""The reduced plant against OpenSim, side by side on this machine: fidelity, speed, and the
measurements behind the reduction's settings.

Default: open loop, constant command 0.5 through QHG-PI's windows, excitation mode, 30 s, from the
same initial state. OpenSim runs at RK-Merson 1e-6 (the reference), at fessim's default settings
(RK3 3e-3, steps <= 2.5 ms) and at the thesis's (RK-Merson 1e-4); the reduced plant at its default
(ARK4, 10 ms). Each row: crank velocity RMS and max off the reference (deg/s), the plant's own CPU
time (apply + advance + observe; the FSC excluded) and its ratio to OpenSim's default. Then the
batched kernel's throughput (control steps per CPU second, 1 and 64 plants).

    python bench/bench_reduced.py [--duration 30] [--fes] [--height M] [--mass KG] [--bushing NMS]
                                  [--curves] [--grid] [--steps] [--muscles]

--fes: the same run with activation dynamics bypassed (FES model mode, piecewise-linear drive).
--height, --mass, --bushing: another subject (scaled base model) or a damping bushing on the crank.
--curves: Hermite curve tables against calcValue. --grid: crank tables against OpenSim between
nodes, per grid size, and the build time. --steps: each integrator's step sizes against the reference.
--muscles: fibre length and tendon force per muscle on a prescribed crank (450 deg/s, 1 s).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import opensim as osim

from fessim.controllers.fsc import CrankAngleFSC
from fessim.controllers.presets import PRESETS
from fessim.exercises import cycling
from fessim.sim.reduced import ReducedBatch, ReducedPlant, reduce_model
from fessim.sim.reduced.curves import muscle_curves
from fessim.sim.reduced.hermite import curve, periodic
from fessim.sim.reduced.millard import path_length
from fessim.sim.reduced.prescribed import muscle_trajectory, opensim_trajectory
from fessim.sim.reduced.sampling import sample_crank
from fessim.sim.reduced.tables import crank_tables, path_tables

GROUPS = {g: cycling.group_muscles(g) for g in cycling.ALL_GROUPS}
CONTROL_PERIOD_S = 0.02
OPENSIM_SETTINGS = {
    "OpenSim RKM 1e-6 (reference)": {"method": "runge-kutta-merson", "accuracy": 1e-6},
    "OpenSim default (RK3 3e-3, <= 2.5 ms)": {"method": "runge-kutta-3", "accuracy": 3e-3, "max_step_s": 0.0025},
    "OpenSim thesis (RKM 1e-4)": {"method": "runge-kutta-merson", "accuracy": 1e-4},
}


SUBJECT: dict = {}  # TricycleOptions for every model of the run (--height, --mass, --bushing)


def tricycle(fes: bool = False) -> osim.Model:
    model = cycling.build_tricycle(cycling.TricycleOptions(**SUBJECT))
    if fes:
        from fessim.sim.opensim_plant import bypass_activation_dynamics

        bypass_activation_dynamics(model, cycling.DRIVEN_MUSCLES)
    return model


def opensim_plant(settings: dict, fes: bool):
    """fessim's OpenSim plant (the referee) with these integrator settings."""
    from fessim.sim.opensim_plant import OpenSimPlant as Plant

    return Plant(tricycle(fes), GROUPS, settings["accuracy"], cycling.pedal_gap_m,
                 extra_actuators=(cycling.LOAD_ACTUATOR,), method=settings["method"],
                 max_step_s=settings.get("max_step_s"), drive_points=3 if fes else None)


def open_loop(plant, observe, duration_s: float, fes: bool) -> tuple[np.ndarray, float]:
    """Constant 0.5 through QHG-PI's windows: crank velocity (rad/s) at each control instant, and
    the plant's CPU time (s). Under --fes the drive ramps linearly over each period from the
    previous level to the new one (a piecewise-linear profile through 3 points)."""
    preset = PRESETS["qhg-pi"]
    fsc = CrankAngleFSC(preset.windows_deg, opposing_gain=preset.opposing_gain, opposing_groups=preset.opposing_groups)
    velocities, plant_s = [], 0.0
    previous = {g: 0.0 for g in GROUPS}
    started = time.process_time()
    observation = observe()
    plant_s += time.process_time() - started
    for k in range(round(duration_s / CONTROL_PERIOD_S)):
        velocities.append(observation.crank_velocity_rad_s)
        stimulation = fsc.step(observation, 0.5)
        levels = {g: stimulation.get(g, 0.0) for g in GROUPS}
        started = time.process_time()
        t0, t1 = k * CONTROL_PERIOD_S, (k + 1) * CONTROL_PERIOD_S
        if fes:
            plant.apply_profile([t0, 0.5 * (t0 + t1), t1],
                                {g: [previous[g], 0.5 * (previous[g] + levels[g]), levels[g]] for g in GROUPS},
                                {cycling.LOAD_ACTUATOR: 0.0})
        else:
            plant.apply(levels, {cycling.LOAD_ACTUATOR: 0.0})
        plant.advance(t1)
        observation = observe()
        plant_s += time.process_time() - started
        previous = levels
    return np.array(velocities), plant_s


def fidelity_and_speed(duration_s: float, fes: bool) -> None:
    rows = {}
    for name, settings in OPENSIM_SETTINGS.items():
        plant = opensim_plant(settings, fes)
        rows[name] = open_loop(plant, lambda p=plant: cycling.observe(p.model, p.state), duration_s, fes)
    reduced = ReducedPlant(tricycle(fes), GROUPS, ignore_activation_dynamics=fes)
    open_loop(reduced, reduced.observe, 0.1, fes)  # numba's compiled kernels loaded from its cache
    reduced = ReducedPlant(tricycle(fes), GROUPS, ignore_activation_dynamics=fes)
    rows["reduced (ARK4, 10 ms)"] = open_loop(reduced, reduced.observe, duration_s, fes)
    reduced = ReducedPlant(tricycle(fes), GROUPS, ignore_activation_dynamics=fes, method="rk4")
    rows["reduced referee (RK4, 1 ms)"] = open_loop(reduced, reduced.observe, duration_s, fes)
    reference = rows["OpenSim RKM 1e-6 (reference)"][0]
    default_s = rows["OpenSim default (RK3 3e-3, <= 2.5 ms)"][1]
    print(f"open loop 0.5 through QHG-PI's windows, {duration_s:.0f} s, "
          f"{'FES mode (activation bypassed)' if fes else 'excitation'}; mean crank velocity "
          f"{math.degrees(reference.mean()):.1f} deg/s")
    print("| plant | velocity RMS off reference (deg/s) | max (deg/s) | plant CPU (s) | OpenSim default / this |")
    print("|---|---|---|---|---|")
    for name, (velocity, cpu_s) in rows.items():
        off = np.degrees(velocity - reference)
        print(f"| {name} | {np.sqrt(np.mean(off ** 2)):.4f} | {np.abs(off).max():.4f} | {cpu_s:.3f} | "
              f"x{default_s / cpu_s:.1f} |")


def throughput() -> None:
    reduction = reduce_model(tricycle())
    for method, plants in (("ark4", 1), ("ark4", 64), ("rk4", 1), ("rk4", 64)):
        batch = ReducedBatch(reduction, plants, method=method)
        levels = np.full((plants, len(reduction.muscle_names)), 0.3)
        batch.hold(levels)
        batch.advance(batch.time_s + CONTROL_PERIOD_S)
        best_s = math.inf
        for _ in range(5):
            repeats = 25 if plants == 1 else 2
            started = time.process_time()
            for _ in range(repeats):
                batch.hold(levels)
                batch.advance(batch.time_s + CONTROL_PERIOD_S)
            best_s = min(best_s, (time.process_time() - started) / repeats)
        print(f"batch of {plants}: {plants / best_s:,.0f} control steps per CPU second "
              f"({best_s / plants * 1e6:.0f} us per plant step, {batch.method} {batch.step_s * 1000:g} ms)")


def curves_accuracy() -> None:
    model = tricycle()
    model.initSystem()
    muscle = osim.Millard2012EquilibriumMuscle.safeDownCast(model.getMuscles().get("vasti_r"))
    objects = (muscle.getActiveForceLengthCurve(), muscle.getForceVelocityCurve(),
               muscle.getFiberForceLengthCurve(), muscle.getTendonForceLengthCurve())
    rng = np.random.default_rng(0)
    for points in (1001, 2001, 4001):
        tables, x0, dx = muscle_curves(muscle, points)
        worst = []
        for c, function in enumerate(objects):
            xs = rng.uniform(x0[c] - 0.3, x0[c] + dx[c] * (points - 1) + 0.3, 3000)
            worst.append(max(abs(curve(tables, c, x0, dx, x)[0] - function.calcValue(float(x))) for x in xs))
        print(f"{points} points: largest value error per curve (fal, fv, fpe, fse): "
              + ", ".join(f"{e:.1e}" for e in worst))


def grid_accuracy() -> None:
    for points in (360, 720, 1440):
        model = tricycle()
        state = model.initSystem()
        model.equilibrateMuscles(state)
        started = time.perf_counter()
        coarse = sample_crank(model, state, cycling.CRANK_COORDINATE, points)
        build_s = time.perf_counter() - started
        fine = sample_crank(model, state, cycling.CRANK_COORDINATE, 2 * points)
        tables, paths = crank_tables(coarse), path_tables(coarse)
        odd = np.arange(1, 2 * points, 2)
        q = odd * fine.step_rad
        inertia = max(abs(periodic(tables["inertia"], coarse.step_rad, x)[0] - fine.inertia_kg_m2[k]) for x, k in zip(q, odd))
        gravity = max(abs(periodic(tables["gravity"], coarse.step_rad, x)[0] - fine.gravity_n_m[k]) for x, k in zip(q, odd))
        length = rate = 0.0
        for m in range(len(coarse.muscle_names)):
            for x, k in zip(q, odd):
                value, slope = path_length(paths["length"], paths["split"], paths["splits"], m, coarse.step_rad, x)
                length = max(length, abs(value - fine.length_m[m, k]))
                rate = max(rate, abs(slope - fine.length_rate_m_rad[m, k]))
        print(f"{points} points ({coarse.step_rad * 180 / math.pi:.2f} deg), sampled in {build_s:.1f} s: "
              f"mid-interval error I {inertia:.1e} kg m2, gravity {gravity:.1e} N m, "
              f"L {length:.1e} m, dL/dq {rate:.1e} m/rad")


def step_sizes(duration_s: float, fes: bool) -> None:
    """Each integrator at several steps against OpenSim at Merson 1e-6, open loop (under --fes, the
    activation bypassed and driven through 3-point profiles)."""
    plant = opensim_plant(OPENSIM_SETTINGS["OpenSim RKM 1e-6 (reference)"], fes)
    reference, _ = open_loop(plant, lambda: cycling.observe(plant.model, plant.state), duration_s, fes)
    for method, steps_s in (("rk4", (0.001, 0.00125, 0.002, 0.0025)), ("ark4", (0.0025, 0.004, 0.005, 0.01, 0.02)),
                            ("ark3", (0.0025, 0.004, 0.005, 0.01))):
        for step_s in steps_s:
            reduced = ReducedPlant(tricycle(fes), GROUPS, ignore_activation_dynamics=fes, step_s=step_s, method=method)
            open_loop(reduced, reduced.observe, 0.1, fes)  # compiled kernels loaded
            reduced = ReducedPlant(tricycle(fes), GROUPS, ignore_activation_dynamics=fes, step_s=step_s, method=method)
            try:
                velocity, cpu_s = open_loop(reduced, reduced.observe, duration_s, fes)
            except RuntimeError as failure:
                print(f"{method} {step_s * 1000:.2f} ms: {failure}")
                continue
            off = np.degrees(velocity - reference)
            print(f"{method} {step_s * 1000:.2f} ms: RMS {np.sqrt(np.mean(off ** 2)):.4f} deg/s, "
                  f"max {np.abs(off).max():.4f}, plant CPU {cpu_s:.3f} s")


def muscles_on_prescribed_crank() -> None:
    reduction = reduce_model(tricycle())
    q0_rad, speed_rad_s, level = 0.13164497932633598, -math.radians(450.0), 0.5
    times_s = np.arange(1, 101) * 0.01
    fibre0, activation0, fibre, tendon = opensim_trajectory(
        tricycle(), cycling.CRANK_COORDINATE, reduction.muscle_names, q0_rad, speed_rad_s, level, times_s)
    reduced_fibre, reduced_tendon = muscle_trajectory(reduction, q0_rad, speed_rad_s, fibre0, activation0,
                                                      np.full(len(fibre0), level), times_s, 100)
    floor_n = 1e-3 * reduction.parameters[:, 0]
    print("| muscle | fibre length, largest relative error | tendon force, largest relative error | peak force (N) |")
    print("|---|---|---|---|")
    for m, name in enumerate(reduction.muscle_names):
        fibre_error = np.max(np.abs(reduced_fibre[:, m] - fibre[:, m]) / fibre[:, m])
        force_error = np.max(np.abs(reduced_tendon[:, m] - tendon[:, m]) / np.maximum(np.abs(tendon[:, m]), floor_n[m]))
        print(f"| {name} | {fibre_error:.1e} | {force_error:.1e} | {tendon[:, m].max():.0f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--duration", type=float, default=30.0)
    parser.add_argument("--height", type=float, default=cycling.BASE_HEIGHT_M)
    parser.add_argument("--mass", type=float, default=None)
    parser.add_argument("--bushing", type=float, default=0.0)
    for flag in ("fes", "curves", "grid", "steps", "muscles"):
        parser.add_argument(f"--{flag}", action="store_true")
    args = parser.parse_args()
    SUBJECT.update(height_m=args.height, mass_kg=args.mass, bushing_damping_n_m_s_rad=args.bushing)
    osim.Logger.setLevelString("off")
    if args.curves:
        curves_accuracy()
    elif args.grid:
        grid_accuracy()
    elif args.steps:
        step_sizes(args.duration, args.fes)
    elif args.muscles:
        muscles_on_prescribed_crank()
    else:
        fidelity_and_speed(args.duration, args.fes)
        throughput()


if __name__ == "__main__":
    main()
