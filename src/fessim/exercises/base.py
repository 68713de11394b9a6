"""The public base class of an exercise: what the loop, the scenario and the tools ask of one.

An exercise is a subclass of `Exercise` that fessim finds by name: its own 'cycling' and 'rowing',
a package's `fessim.exercises` entry point, or a scenario's `exercise = "file.py:Class"` (or
'package.module:Class'). fessim makes one instance per process and calls its methods; the class
attributes are the exercise's defaults and facts, asked for by the scenario, the tools and the
loop (fessim.sim.loop, fessim.sim.stepping). OpenSim is imported by the methods that build and read the
model, never by the class body of fessim's own exercises, so reading a scenario needs no OpenSim.

The closed loop, step by step (Figure 4.2 of the thesis):

    truth = observe(model, state)              # a frozen dataclass; its *_rad, *_rad_s, *_m and
                                               # *_m_s fields get the scenario's sensor noise
    command = law.step(t, observation, reference)      # the controller preset's low-level law
    stimulation = fsc.step(observation, command)       # {group: level in [0, 1]}
    controls = actuator_controls(truth, fsc, environment, scenario)  # the machine's actuators
    trace row = {..., **record(model, state, controls)}
    integrate one control period; check constraint_gap_m(model, state)

After the run: metrics(trace) -> {name_with_unit: value}; plot(trace, path, title) draws figure.png;
summary(metrics) is what `fessim run` prints, report_sections() the bar charts of `fessim report`;
`fessim animate` draws animation_bodies and drawn_muscles(groups) and gauges animated_velocity(trace).
The environments (fessim.envs) observe env_observation(observation) (named by
env_observation_names()) and reward step_reward(transition, ...). Every one of these has a default
here, so a plugin that only builds, observes and plots gets a summary, a report and an environment.
fessim.exercises.check_exercise(cls) checks a class against all of this.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import typing
from importlib import resources
from typing import Any, ClassVar, Mapping

import numpy as np
from pydantic import BaseModel

from fessim.analysis.costs import angle_step_rad, stimulation_cost, velocity_error_rad_s
from fessim.exercises.presentation import Panels, SummaryTable, measures_table


class Exercise:
    """One rhythmic FES exercise on one machine. Subclass it; set the class attributes below.

    name: the exercise's name in results folders (runs/<name>-<hash>) and messages.
    duration_s, accuracy: a scenario's duration and integrator accuracy unless it sets them.
    integrator_settings: {integrator: {simulation field: value}}, settings (e.g. a looser accuracy
        and a step bound) for that integrator unless the scenario sets them; other integrators
        get `accuracy`.
    default_controller: the controller preset a scenario runs unless it names one.
    reference: the scenario's [reference] table unless it sets it (every field of
        fessim.config.scenario.ReferenceSpec: kind, initial/final_velocity_deg_s, change_time_s,
        ramp_end_time_s); the law receives it in rad/s as reference_rad_s.
    metric_windows_s: the windows (start, end in s) the metrics average over, by label.
    energetics_window: the label of the window `fessim compare` reads the energetics over.
    groups: every muscle group a controller may stimulate (names the FSC's groups use).
    phase_field: the observation's angle (rad) that the reference velocity drives, recorded beside
        its ideal course as ideal_<phase_field>; None when the exercise has no such angle.
    extra_actuators: the machine's actuators the plant drives each step (actuator_controls).
    equipment_bodies: the machine's bodies, left out of the subject's body mass.
    presets: the exercise's own controller presets (fessim.controllers.law_and_fsc.LawAndFSC, or
        a crank-angle fessim.controllers.presets.Preset) by name; every preset has one owner.
    options: a pydantic model of the scenario's [exercise_options] table (the machine's settings),
        or None when the exercise takes none.
    metric_labels: {metric: label} shown by `fessim run` after a run, in order (summary's default).
    report_panels: ((metric, label), ...) drawn as bar charts by `fessim report` (report_sections'
        default, else metric_labels).
    observation_type: the frozen dataclass observe() returns; None: read from observe's return
        annotation.
    compare_colour: the colour of the exercise's bars in `fessim compare` (a matplotlib colour).
    equipment_presets: the names equipment.preset may take (a machine's releases), () for none.
    degrees_of_freedom: how many the model has (fessim.exercises.degrees_of_freedom counts them;
        check_exercise compares); None: not declared. Only an exercise of 1 runs on the reduced engine
        (`[simulation] engine = "reduced"`, fessim.sim.reduced), which integrates reduced_coordinate.
    animation_bodies: the bodies `fessim animate` draws; None: every body with mass.
    animation_muscles: the muscles it draws; None: every muscle of the stimulated groups.
    velocity_field: the observation's velocity (rad/s) the reference drives, gauged against it by
        `fessim animate`; None: the rate of change of phase_field.
    joint_moments: {trace column: coordinate}: the muscles' moment about each coordinate (N m, sum of
        moment arm x tendon force, positive in the coordinate's direction), recorded every step by
        either engine (fessim.sim.moment_arms).
    """

    name: ClassVar[str]
    duration_s: ClassVar[float]
    accuracy: ClassVar[float]
    integrator_settings: ClassVar[Mapping[str, Mapping[str, float]]] = {}
    default_controller: ClassVar[str]
    reference: ClassVar[Mapping[str, Any]]
    metric_windows_s: ClassVar[Mapping[str, tuple[float, float]]] = {}
    energetics_window: ClassVar[str | None] = None
    groups: ClassVar[tuple[str, ...]]
    phase_field: ClassVar[str | None] = None
    extra_actuators: ClassVar[tuple[str, ...]] = ()
    equipment_bodies: ClassVar[tuple[str, ...]] = ()
    presets: ClassVar[Mapping[str, Any]] = {}
    options: ClassVar[type[BaseModel] | None] = None
    metric_labels: ClassVar[Mapping[str, str]] = {}
    report_panels: ClassVar[Panels] = ()
    observation_type: ClassVar[type | None] = None
    compare_colour: ClassVar[str] = "tab:green"
    equipment_presets: ClassVar[tuple[str, ...]] = ()
    degrees_of_freedom: ClassVar[int | None] = None
    reduced_coordinate: ClassVar[str | None] = None
    animation_bodies: ClassVar[tuple[str, ...] | None] = None
    animation_muscles: ClassVar[tuple[str, ...] | None] = None
    velocity_field: ClassVar[str | None] = None
    joint_moments: ClassVar[Mapping[str, str]] = {}

    def scenario_defaults(self) -> dict[str, Any]:
        """The scenario values this exercise owns, as scenario data (tables are merged under a
        scenario's own values)."""
        return {"duration_s": self.duration_s, "controller": {"name": self.default_controller},
                "simulation": {"accuracy": self.accuracy}, "reference": dict(self.reference)}

    def check_scenario(self, scenario) -> None:
        """Raise ValueError, starting with the field's dotted name, for a setting the exercise
        cannot honour (e.g. a crank load on a machine without a crank)."""

    def exercise_options(self, scenario) -> BaseModel | None:
        """The scenario's [exercise_options] validated by `options`, defaults filled in."""
        return self.options(**(scenario.exercise_options or {})) if self.options else None

    def build_model(self, scenario):
        """The OpenSim model of the subject on the machine, connections finalised, not initialised."""
        raise NotImplementedError

    def group_muscles(self, group: str) -> tuple[str, ...]:
        """The OpenSim muscle names a group stimulates."""
        raise NotImplementedError

    def observe(self, model, state):
        """What perfect sensors read in this state: a frozen dataclass with a time_s field."""
        raise NotImplementedError

    def constraint_gap_m(self, model, state) -> float:
        """Worst violation of the model's closing constraints (m); the plant stops above 1 mm."""
        return 0.0

    def actuators(self, scenario) -> tuple[str, ...]:
        """The machine's actuators in this scenario's model: extra_actuators, and those its equipment adds."""
        return tuple(self.extra_actuators)

    def actuator_controls(self, truth, fsc, environment, scenario) -> dict[str, float]:
        """Controls of actuators(scenario) for the next control period."""
        return {}

    def record(self, model, state, controls) -> dict[str, float]:
        """The machine's signals for this step's trace row."""
        return {}

    check_fits = None
    """Optional method check_fits(model, state): raise fessim.exercises.subjects.SubjectError when
    the assembled subject does not fit the machine."""

    def metrics(self, trace) -> dict[str, float]:
        """The exercise's measures of a run, from its trace (a pandas DataFrame) alone."""
        return {}

    def plot(self, trace, path, title: str = "") -> None:
        """Draw the run's figure (figure.png) from its trace."""
        raise NotImplementedError

    initial_pose = None
    """Optional method initial_pose(phase_angle_deg) -> pose(model, state): a function that moves the
    assembled state so that phase_field starts at that angle (deg), for the environments'
    gym.initial_crank_angle_deg; pose raises RuntimeError when OpenSim cannot."""

    def drawn_muscles(self, groups) -> tuple[str, ...]:
        """The muscles `fessim animate` draws for a run that stimulated those groups: animation_muscles,
        else every muscle of the groups."""
        if self.animation_muscles is not None:
            return tuple(self.animation_muscles)
        return tuple(dict.fromkeys(m for group in groups for m in self.group_muscles(group)))

    def animated_velocity(self, trace) -> np.ndarray | None:
        """The velocity (rad/s) the reference drives, at each trace row: velocity_field's column, else
        the rate of change of phase_field's unwrapped angle; None when the exercise has neither."""
        if self.velocity_field is not None:
            return trace[self.velocity_field].to_numpy(dtype=float)
        if self.phase_field is None or len(trace) < 2:
            return None
        angle_rad = np.unwrap(trace[self.phase_field].to_numpy(dtype=float))
        return np.gradient(angle_rad, trace["time_s"].to_numpy(dtype=float))

    def summary(self, metrics: Mapping[str, float]) -> list[SummaryTable]:
        """The tables `fessim run` prints after a run: by default one, the metric_labels' measures
        (every measure when there are none)."""
        return [measures_table(self.name, metrics, self.metric_labels or {key: key for key in metrics})]

    def report_sections(self) -> dict[str, Panels]:
        """{section name: panels} of the bar charts `fessim report` draws for the exercise's runs;
        by default one section, the exercise's name, of report_panels (else metric_labels)."""
        panels = self.report_panels or tuple(self.metric_labels.items())
        return {self.name: tuple(panels)} if panels else {}

    def observation_class(self) -> type | None:
        """The dataclass observe() returns: observation_type, else observe's return annotation."""
        if self.observation_type is not None:
            return self.observation_type
        hint = typing.get_type_hints(type(self).observe).get("return")
        return hint if dataclasses.is_dataclass(hint) else None

    def env_observation_names(self) -> tuple[str, ...]:
        """Names of what an environment observes of the observation: by default sin_ and cos_ of
        every angle (a float field named *_rad), then every other float field but time_s."""
        angles, others = _float_fields(self.observation_class(), self.name)
        return (*(f"{trig}_{name.removesuffix('_rad')}" for name in angles for trig in ("sin", "cos")), *others)

    def env_observation(self, observation) -> tuple[float, ...]:
        """The values env_observation_names() names, of one observation."""
        angles, others = _float_fields(type(observation), self.name)
        values = []
        for name in angles:
            angle_rad = getattr(observation, name)
            values += [math.sin(angle_rad), math.cos(angle_rad)]
        return (*values, *(getattr(observation, name) for name in others))

    def step_reward(self, transition, velocity_weight: float, stimulation_weight: float) -> float:
        """The environments' 'thesis' reward of one step (transition: fessim.envs.Transition). By
        default, for an exercise with a phase_field: minus velocity_weight times |reference - the
        phase angle's velocity over the step|, minus the stimulation cost; a failed step scores as
        if the angle then stood still to the episode's end."""
        if self.phase_field is None:
            raise NotImplementedError(f"the {self.name} exercise has no phase_field and no step_reward: "
                                      "give the scenario's gym.reward as 'module:function'")
        stimulation = stimulation_cost(stimulation_weight, transition.stimulation)
        if transition.after is None:
            return -(velocity_weight * abs(transition.reference_rad_s) * (transition.remaining_steps + 1) + stimulation)
        turned_rad = angle_step_rad(getattr(transition.before, self.phase_field),
                                    getattr(transition.after, self.phase_field))
        error_rad_s = velocity_error_rad_s(transition.reference_rad_s, turned_rad / transition.control_period_s)
        return -(velocity_weight * error_rad_s + stimulation)


@functools.cache  # read at every environment step
def _float_fields(observation_class: type | None, exercise: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(angle fields, other fields) of an observation dataclass's floats, time_s aside."""
    if observation_class is None:
        raise TypeError(f"the {exercise} exercise names no observation dataclass: set observation_type "
                        "or annotate observe()'s return")
    floats = [f.name for f in dataclasses.fields(observation_class)
              if f.type in (float, "float") and f.name != "time_s"]
    return tuple(n for n in floats if n.endswith("_rad")), tuple(n for n in floats if not n.endswith("_rad"))


def bundled_model_path(file_name: str = "gait10dof18musc.osim") -> str:
    """Path of a model that ships with fessim: 'gait10dof18musc.osim' (the cycling subject) or
    'FullBodyModel_Hamner2010_v2_0.osim' (the rowing subject)."""
    return str(resources.files("fessim.exercises.data").joinpath(file_name))
