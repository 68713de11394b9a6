"""Speed of the default cycling scenario, and what the closed loop costs over plain OpenSim.

Prints, measured in one run on this machine:
  - closed loop: the default scenario through fessim.simulate (simulated s per wall s);
  - the same under an FES model (--stimulation, default ding2007): what the stimulation layer costs;
  - plain OpenSim fed the closed loop's own excitations, one integrate() per control period: the
    closed loop's overhead, with energetics on and off;
  - plain OpenSim: the same model under constant excitations, one Manager.integrate call;
  - with --profile: where 10 s of the default run's time goes (bench/profile_split.py);
  - with --settings: other accuracy / tendon settings, and how far each one's crank velocity is
    from a tight-tolerance reference run (RMS difference in deg/s).

    python bench/bench_cycling.py [--duration 30] [--settings] [--profile]
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass

import numpy as np
import opensim as osim
from profile_split import print_profile

import fessim
from fessim.config.scenario import FIDELITY
from fessim.exercises import cycling
from fessim.sim.metabolics import MetabolicsReader, add_metabolics_probe
from fessim.sim.opensim_plant import OpenSimPlant


@dataclass
class Timing:
    """Wall time and this process's CPU time of one measurement (s). On a machine shared with other
    work the wall time stretches; the CPU time much less, so ratios are given for both."""

    wall_s: float
    cpu_s: float

    def __truediv__(self, other: "Timing") -> str:
        return f"x{self.wall_s / other.wall_s:.2f} wall, x{self.cpu_s / other.cpu_s:.2f} CPU"

    def __str__(self) -> str:
        return f"{self.wall_s:7.2f} s wall ({self.cpu_s:6.2f} s CPU)"


class Stopwatch:
    def __enter__(self) -> "Stopwatch":
        self.wall0, self.cpu0 = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc) -> None:
        self.timing = Timing(time.perf_counter() - self.wall0, time.process_time() - self.cpu0)


DEFAULT = fessim.build_scenario({}).simulation  # the default cycling scenario's integrator settings
THESIS_FIDELITY = {"integrator": FIDELITY["thesis"]}  # what --fidelity thesis sets


def closed_loop(duration_s: float, stimulation: str | None = None, **simulation):
    """The default scenario over duration_s, with these simulation settings changed."""
    scenario = fessim.build_scenario({"duration_s": duration_s, "simulation": simulation,
                                      **({"stimulation": {"model": stimulation}} if stimulation else {})})
    with Stopwatch() as clock:
        run = fessim.simulate(scenario)
    return run, clock.timing


def plain_opensim(duration_s: float, period_s: float | None = None) -> Timing:
    """Wall time of an open-loop integration under constant 0.2 excitation of every group.

    period_s None: one Manager.integrate call; else one call per period, as the loop does.
    """
    with Stopwatch() as clock:
        plant = OpenSimPlant(cycling.build_tricycle(), {g: cycling.group_muscles(g) for g in cycling.ALL_GROUPS},
                      DEFAULT.accuracy, cycling.pedal_gap_m, method=DEFAULT.integrator,
                      min_step_s=DEFAULT.min_step_s, max_step_s=DEFAULT.max_step_s)
        plant.apply({g: 0.2 for g in cycling.ALL_GROUPS})
        if period_s is None:
            plant.manager.integrate(duration_s)
        else:
            for k in range(1, round(duration_s / period_s) + 1):
                plant.manager.integrate(k * period_s)
    return clock.timing


def replayed_opensim(run, read_probes: bool = False) -> Timing:
    """Wall time of plain OpenSim fed the closed-loop run's own inputs: the same model (energetics
    probes included when the run had them), the same excitations and crank load each 0.02 s, one
    integrate() per control period, nothing read back, or with read_probes the energetics probes'
    outputs read after each period (what OpenSim itself costs to report them at the control
    period, as a ProbeReporter would). The closed loop's overhead is its wall time over this one's."""
    groups = [c.removeprefix("stim_") for c in run.trace.columns if c.startswith("stim_")]
    levels = run.trace[[f"stim_{g}" for g in groups]].to_numpy()
    with Stopwatch() as clock:
        model = cycling.build_tricycle()
        driven_muscles = [m for g in groups for m in cycling.group_muscles(g)]
        if run.scenario.simulation.energetics:
            add_metabolics_probe(model, driven_muscles)
        settings = run.scenario.simulation
        plant = OpenSimPlant(model, {g: cycling.group_muscles(g) for g in groups}, settings.accuracy, cycling.pedal_gap_m,
                      extra_actuators=(cycling.LOAD_ACTUATOR,), method=settings.integrator,
                      min_step_s=settings.min_step_s, max_step_s=settings.max_step_s)
        reader = MetabolicsReader(plant.model, driven_muscles) if read_probes else None
        for k, row in enumerate(levels):
            if reader:  # as the loop reads them: before the next inputs
                reader.read(plant.state)
            plant.apply(dict(zip(groups, row)), {cycling.LOAD_ACTUATOR: 0.0})
            plant.manager.integrate((k + 1) * run.scenario.simulation.control_period_s)
    return clock.timing


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--duration", type=float, default=30.0, help="simulated seconds")
    parser.add_argument("--settings", action="store_true", help="also compare integrator settings")
    parser.add_argument("--stimulation", default="ding2007", help="FES model whose cost to measure")
    parser.add_argument("--profile", action="store_true", help="also profile 10 s of the default run")
    args = parser.parse_args()
    osim.Logger.setLevelString("error")

    run, loop = closed_loop(args.duration)
    replay = replayed_opensim(run)
    replay_reading = replayed_opensim(run, read_probes=True)
    quiet_run, quiet = closed_loop(args.duration, energetics=False)
    quiet_replay = replayed_opensim(quiet_run)
    fes_run, fes = closed_loop(args.duration, args.stimulation)
    plain = plain_opensim(args.duration)
    stepped = plain_opensim(args.duration, period_s=0.02)
    print(f"default scenario, {args.duration:.0f} s simulated, elastic tendons, {DEFAULT.integrator} at accuracy "
          f"{DEFAULT.accuracy:g}, maximum step {DEFAULT.max_step_s or 'unbounded'} s")
    print(f"  closed loop (fessim.simulate): {loop}  "
          f"{args.duration / loop.wall_s:5.2f} simulated s per wall s  ({run.status})")
    thesis_run, thesis = closed_loop(args.duration, **THESIS_FIDELITY)
    print(f"  the same at the thesis's fidelity (runge-kutta-merson, --fidelity thesis): {thesis}, "
          f"{thesis / loop} the default's")
    print(f"  plain OpenSim replaying its inputs: {replay}: closed-loop overhead {loop / replay} with energetics")
    print(f"  the same reading the energetics probes each period: {replay_reading}: "
          f"closed-loop overhead {loop / replay_reading}")
    print(f"  without energetics: closed loop {quiet}, replay {quiet_replay}: overhead {quiet / quiet_replay}")
    print(f"  closed loop under {args.stimulation}: {fes} ({fes_run.status}), {fes / loop} the excitation run's")
    print(f"  plain OpenSim, constant input: {plain}  {args.duration / plain.wall_s:5.2f} simulated s per wall s")
    print(f"  plain OpenSim, constant input, integrate() every 0.02 s: {stepped}")
    print(f"  closed-loop overhead: {loop / plain} over one integrate(), {loop / stepped} over the same stepping")
    if args.profile:
        print_profile(fessim.build_scenario({"duration_s": 10.0}), "10 s of the default run")
    if not args.settings:
        return
    reference, reference_time = closed_loop(args.duration, integrator="runge-kutta-merson", accuracy=1e-6)
    print(f"\nreference: runge-kutta-merson, elastic tendons, accuracy 1e-6: {reference_time}")
    v_ref = reference.trace.crank_velocity_rad_s.to_numpy()
    for accuracy, rigid in ((1e-5, False), (1e-4, False), (1e-3, False), (1e-4, True), (1e-3, True)):
        candidate, timing = closed_loop(args.duration, accuracy=accuracy, rigid_tendons=rigid, max_step_s=None)
        wall_s = timing.wall_s
        v = candidate.trace.crank_velocity_rad_s.to_numpy()
        n = min(len(v), len(v_ref))
        rms_deg_s = math.degrees(float(np.sqrt(np.mean((v[:n] - v_ref[:n]) ** 2))))
        t1 = candidate.metrics.get("t1_rmse_deg_s", math.nan)
        print(f"  {'rigid' if rigid else 'elastic'} tendons, runge-kutta-3 at accuracy {accuracy:.0e}, no step bound: "
              f"{wall_s:6.1f} s wall ({args.duration / wall_s:5.2f}x real time), "
              f"velocity RMS difference {rms_deg_s:6.2f} deg/s, t1 RMSE {t1:6.2f} deg/s")


if __name__ == "__main__":
    main()
