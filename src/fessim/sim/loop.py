"""simulate(scenario): the closed loop of Figure 4.2, recorded into one trace table.

    reference -> low-level controller -> finite-state controller -> [fatigue (P)]
        -> [stimulator -> FES muscle model] -> plant (OpenSim, or the reduced engine) -> sensors (+ noise, P) -> ...

The bracketed blocks are optional: without an FES model the FSC's output is the muscles' excitation,
as in the thesis. Metrics, figures and results folders all read the trace this produces; it and
the OpenSim states stream to the results folder as the run goes.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Callable

from fessim.analysis.metrics import stimulator_metrics
from fessim.config.scenario import Scenario
from fessim.controllers.guard import ControllerFailure, controller_errors, finite_command
from fessim.core.stopping import stop_name, stop_signals_deferred
from fessim.exercises import Exercise, exercise_for
from fessim.exercises.subjects import SubjectError
from fessim.inputs import build
from fessim.inputs.modifications import Environment
from fessim.sim.opensim_log import opensim_log_to, quiet_opensim
from fessim.sim.plant import Plant, PlantFailure
from fessim.sim.states_file import StatesFile
from fessim.sim.stepping import ControlPeriod, build_plant, fes_layer_for, prepare_model
from fessim.stimulation.layer import StimulationLayer
from fessim.store.results_folder import ResultsFolder, Run
from fessim.store.trace import TraceRecorder

quiet_opensim()


def closed_loop(plant: Plant, exercise: Exercise, law, fsc, reference, environment: Environment,
                actuator_controls: Callable, duration_s: float, control_period_s: float,
                on_step: Callable[[float], None], recorder: TraceRecorder,
                states: StatesFile | None = None, fes_layer: StimulationLayer | None = None) -> tuple[str, str | None]:
    """Run Figure 4.2 step by step into `recorder` (and `states`); return the status and the failure reason.

    actuator_controls(truth, fsc): the machine's actuators for the next step (crank load,
    ergometer chain and arm pull). fes_layer: the stimulator and FES muscle models between the
    FSC and the plant; None drives the muscles' excitation with the FSC's output, as the thesis.
    """
    period = ControlPeriod(plant, exercise, environment, fsc, actuator_controls, control_period_s, fes_layer)
    truth, observation = period.truth, period.observation
    signals = getattr(law, "signals", dict)  # optional: a law's internal signals for the trace
    if states:
        states.append(plant.time_s, plant.state_values())
    try:
        with controller_errors(0.0):
            law.reset(observation)
            fsc.reset(observation)
        phase = exercise.phase_field  # None: no angle the reference drives
        ideal_phase_rad = getattr(truth, phase) if phase else 0.0
        for k in range(round(duration_s / control_period_s)):
            t_s = k * control_period_s
            reference_rad_s = reference(t_s)
            with controller_errors(t_s):
                command = finite_command(law.step(t_s, observation, reference_rad_s), t_s)
                stimulation = fsc.step(observation, command)
                law_signals = signals()
            applied, controls = period.send(t_s, stimulation)
            energy = plant.energetics()  # before apply: the state's own inputs
            machine = plant.record(controls)
            recorder.append({
                "time_s": t_s,
                "reference_velocity_rad_s": reference_rad_s,
                **{name: value for name, value in vars(truth).items() if name != "time_s"},
                **({f"ideal_{phase}": ideal_phase_rad % (2 * math.pi)} if phase else {}),
                **({f"measured_{name}": value for name, value in vars(observation).items() if name != "time_s"}
                   if environment.noise else {}),
                "command": command,
                **law_signals,
                **{f"stim_{group}": level for group, level in stimulation.items()},
                **({f"applied_{group}": level for group, level in applied.items()} if environment.fatigue else {}),
                **({f"fatigue_{group}": f for group, f in environment.fatigue.factors.items()} if environment.fatigue else {}),
                "fsc_state": fsc.state,
                **{f"activation_{m}": a for m, a in plant.activations().items()},
                **machine,
                "constraint_gap_m": plant.constraint_gap_m,
                **energy,
                **(fes_layer.signals() if fes_layer else {}),
            })
            period.advance(k)
            if states:
                states.append(plant.time_s, plant.state_values())
            truth, observation = period.truth, period.observation
            ideal_phase_rad += reference_rad_s * control_period_s
            on_step(plant.time_s)
    except (PlantFailure, ControllerFailure) as failure:
        return "failed", str(failure)
    except KeyboardInterrupt as stop:
        return "interrupted", f"stopped by {stop_name(stop)} at t={plant.time_s:.2f} s"
    return "completed", None


def simulate(scenario: Scenario, out_dir: Path | str | None = None, csv: bool = False,
             on_step: Callable[[float], None] = lambda t_s: None, figure: bool = True, states: bool = True) -> Run:
    """Simulate one scenario; with out_dir, write its results folder (kept on failure or Ctrl-C),
    OpenSim's own log included (opensim.log), its figure.png unless figure is False and its states.sto
    (the GUI's replay) unless states is False."""
    if out_dir is None:
        return _simulate(scenario, None, csv, on_step, figure, states)
    folder = ResultsFolder(Path(out_dir))
    folder.path.mkdir(parents=True, exist_ok=True)
    with opensim_log_to(folder.log_path):
        return _simulate(scenario, folder, csv, on_step, figure, states)


def _simulate(scenario: Scenario, folder: ResultsFolder | None, csv: bool, on_step: Callable[[float], None],
              figure: bool, write_states: bool) -> Run:
    started = time.perf_counter()
    exercise = exercise_for(scenario.exercise)
    law, fsc = scenario.controller.build(scenario.simulation.control_period_s)
    fes_layer = fes_layer_for(scenario, fsc.groups, scenario.simulation.control_period_s)
    # before model.osim is written, so the file is the model that ran; a Ctrl-C acts once the model is whole (an
    # OpenSim model cut half-way through its building crashes the process as it is freed)
    with stop_signals_deferred():
        model, driven_muscles = prepare_model(scenario, exercise, fsc.groups, fes_layer,
                                              scenario.simulation.energetics)
    if folder:
        folder.start(scenario, model)
    recorder = TraceRecorder(folder.trace_path if folder else None)
    plant, states, misfit, masses = None, None, None, {}
    status, reason = "failed", "stopped by an error outside OpenSim"  # until the loop says otherwise
    try:
        with stop_signals_deferred():  # as the model above
            plant = build_plant(scenario, exercise, model, fsc.groups, fes_layer,
                                metabolics_muscles=tuple(driven_muscles) if scenario.simulation.energetics else ())
        if folder and write_states:
            states = StatesFile(folder.states_path, plant.model_name, plant.state_labels)
        masses = plant.masses
        environment = build.environment(scenario.environment, scenario.seed, build.crank_motor(scenario))
        status, reason = closed_loop(
            plant, exercise, law, fsc, build.reference(scenario.reference), environment,
            lambda truth, fsc: exercise.actuator_controls(truth, fsc, environment, scenario),
            scenario.duration_s, scenario.simulation.control_period_s, on_step, recorder, states, fes_layer)
    except SubjectError as error:
        status, reason, misfit = "failed", str(error), error
    except PlantFailure as failure:
        status, reason = "failed", str(failure)
    except KeyboardInterrupt as stop:
        status, reason = "interrupted", f"stopped by {stop_name(stop)} before the first step"
    finally:  # what was recorded is written, however the loop ended
        summary = recorder.close({"status": status, "reason": reason or ""})  # all of it without a folder
        if states:
            states.close()
    run = Run(scenario, summary, {**exercise.metrics(summary), **stimulator_metrics(summary)}, status, reason,
              wall_time_s=time.perf_counter() - started, folder=folder.path if folder else None, masses=masses,
              _trace=None if folder else summary)
    if folder:
        folder.finish(run, exercise.plot if figure else None, csv=csv)
    if misfit:
        raise misfit  # bad input: the folder says why, the caller reports it
    return run
