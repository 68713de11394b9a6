"""A scenario is data: exercise, controller, reference, duration, simulation settings, seed.

Loaded from TOML or built in Python, validated before any simulation (a bad field is one clear
error naming it) and hashed: the hash names its results folder.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import xml.etree.ElementTree as ElementTree
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

import tomli_w
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from fessim.config.gym_spec import GymSpec
from fessim.config.integrators import FIDELITY, INTEGRATOR_NAMES
from fessim.config.tunable import tuned_space
from fessim.controllers.contract import CONTROL_PERIOD_S, FiniteStateController, LowLevelController
from fessim.controllers.factory import (
    ResolvedController,
    has_crank_windows,
    is_custom,
    preset_exercise,
    preset_for,
    resolve_controller,
    source_digest,
)
from fessim.controllers.fsc import CrankAngleFSC
from fessim.controllers.laws import build_law
from fessim.core.documents import ScenarioError, arrays_as_tuples, cut, one_line, plain_json, read_toml
from fessim.exercises import knee_orthosis, machines
from fessim.exercises.machines import ARM_PULL_FORCE_N, DEFAULT_DRIVETRAIN_INERTIA_KG_M2
from fessim.exercises.registry import DEFAULT_EXERCISE, exercise_for, near, source_sha256
from fessim.inputs import crank_motor
from fessim.stimulation import DEFAULT_CHANNEL_BY_MODEL, MODELS, Channel
from fessim.stimulation.layer import DEFAULT_UPDATE_PERIOD_S

STRICT = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)  # inf and NaN are never a setting
# A run's size limits: a typo must not start a run that fills the disk or never ends. An hour of
# cycling writes about 70 MB of trace and 200 MB of states; raise these here for longer runs.
MAX_DURATION_S = 24 * 3600.0
MIN_CONTROL_PERIOD_S = 0.001
# Below this, the integrator's error control works at double-precision round-off and never ends a step.
MIN_ACCURACY = 1e-10
# Physical bounds on settings (generous: they catch typos such as an extra exponent, not choices).
MAX_VELOCITY_DEG_S = 3600.0  # 600 rpm
MAX_TORQUE_N_M = 1000.0
MAX_TIME_CONSTANT_S = 86400.0
MAX_TUNING_SIZE = 10_000  # individuals per generation, and generations
MAX_TUNING_EVALUATIONS = 100_000  # population x generations: simulations of one tuning
# The FES drive's update period: the FES states integrate in RK4 steps of at most 1 ms, so a finer drive
# only multiplies OpenSim's integrations (1e-6 s simulated 0.02 s in 40 s).
MIN_UPDATE_PERIOD_S = 0.001
# The integrator's step bounds: a largest step below 10 us makes a second take 100 000 steps or more.
MIN_MAX_STEP_S = 1e-5
MIN_MIN_STEP_S = 1e-12


class ReferenceSpec(BaseModel):
    """Desired velocity (crank, or the exercise's own): a step, or a ramp between change_time_s and
    ramp_end_time_s (eq 4.1). A scenario's unset fields are its exercise's (Exercise.reference)."""

    model_config = STRICT
    kind: Literal["step", "ramp"]
    initial_velocity_deg_s: float = Field(ge=-MAX_VELOCITY_DEG_S, le=MAX_VELOCITY_DEG_S)
    final_velocity_deg_s: float = Field(ge=-MAX_VELOCITY_DEG_S, le=MAX_VELOCITY_DEG_S)
    change_time_s: float = Field(ge=0.0)
    ramp_end_time_s: float = Field(ge=0.0)

    @model_validator(mode="after")
    def _ramp_moves_forward(self) -> "ReferenceSpec":
        if self.kind == "ramp" and self.ramp_end_time_s <= self.change_time_s:
            raise ValueError("ramp_end_time_s must be after change_time_s")
        return self


class ControllerSpec(BaseModel):
    """A preset name (or 'module:Class' for a user's law) with optional overrides; a scenario
    without one runs its exercise's default_controller.

    parameters: the law's constructor values (for a law-and-FSC preset, the FSC's too);
    windows_deg: right-leg FSC windows (deg); opposing_gain, opposing_groups: braking with the
    other leg when the command is negative (these three: the crank-angle FSC only).
    """

    model_config = STRICT
    name: str
    parameters: dict[str, float | bool | str] = Field(default_factory=dict)
    windows_deg: dict[str, tuple[float, float]] | None = None
    opposing_gain: float | None = Field(None, ge=0.0, le=1.0)
    opposing_groups: tuple[str, ...] | None = None

    def resolution(self) -> ResolvedController:
        """This controller's values over its preset's (fessim.controllers.factory.resolve_controller)."""
        return resolve_controller(self.name, self.parameters, self.windows_deg, self.opposing_gain,
                                  self.opposing_groups)

    def resolved(self) -> "ControllerSpec":
        """The same controller with every preset value written out."""
        full = self.resolution()
        return ControllerSpec(name=self.name, parameters=dict(full.parameters),
                              windows_deg=None if full.windows_deg is None else dict(full.windows_deg),
                              opposing_gain=full.opposing_gain, opposing_groups=full.opposing_groups)

    def build(self, control_period_s: float) -> tuple[LowLevelController, FiniteStateController]:
        """The (low-level controller, FSC) pair this spec names."""
        return self.resolution().build(control_period_s)

    @field_validator("name")
    @classmethod
    def _known_controller(cls, name: str) -> str:
        preset_for(name)
        return name

    @field_validator("parameters")
    @classmethod
    def _parameters_build(cls, parameters, info: ValidationInfo):
        if "name" in info.data and has_crank_windows(info.data["name"]):
            full = resolve_controller(info.data["name"], parameters)
            build_law(full.preset.law, full.parameters, control_period_s=CONTROL_PERIOD_S)
        return parameters

    @field_validator("windows_deg")
    @classmethod
    def _windows_valid(cls, windows_deg: dict[str, tuple[float, float]] | None):
        if windows_deg is not None:
            if not windows_deg:
                raise ValueError("at least one window (RQ, RH or RG); an empty table would never stimulate")
            CrankAngleFSC(windows_deg)
        return windows_deg

    @model_validator(mode="after")
    def _fsc_builds(self) -> "ControllerSpec":
        if not has_crank_windows(self.name) and (self.windows_deg or self.opposing_gain or self.opposing_groups):
            raise ValueError(f"the {preset_exercise(self.name)} FSC has no crank windows or opposing muscles")
        self.build(control_period_s=CONTROL_PERIOD_S)
        return self


ENGINES = ("opensim", "reduced")  # fessim.sim.plant: OpenSim itself (the referee), or the exact 1-DOF reduction


class SimulationSpec(BaseModel):
    """Numerical settings: the engine, control period, integrator (method, accuracy, step size bounds
    in s), tendon model, and whether to record the muscles' metabolic and work rates (Umberger probe).

    engine: "opensim" (the default and the referee) or "reduced", the exact reduction of a machine
    with one degree of freedom to its crank (fessim.sim.reduced); left out of the hash when "opensim".
    """

    model_config = STRICT
    engine: Literal[ENGINES] = "opensim"  # type: ignore[valid-type]
    control_period_s: float = Field(CONTROL_PERIOD_S, gt=0.0, le=1.0)
    accuracy: float = Field(ge=MIN_ACCURACY, le=1e-1)  # a scenario's unset accuracy is its exercise's
    integrator: Literal[INTEGRATOR_NAMES] = FIDELITY["default"]  # type: ignore[valid-type]
    min_step_s: float | None = Field(None, ge=MIN_MIN_STEP_S, le=1.0)
    max_step_s: float | None = Field(None, ge=MIN_MAX_STEP_S, le=1.0)
    rigid_tendons: bool = False
    rigid_tendon_muscles: tuple[str, ...] = ()
    energetics: bool = True

    @field_validator("control_period_s")
    @classmethod
    def _not_too_fine(cls, period_s: float) -> float:
        if period_s < MIN_CONTROL_PERIOD_S:
            raise ValueError(f"at least {MIN_CONTROL_PERIOD_S * 1000:g} ms, a limit on a run's size "
                             "(fessim.config.scenario.MIN_CONTROL_PERIOD_S)")
        return period_s

    @model_validator(mode="after")
    def _step_bounds_ordered(self) -> "SimulationSpec":
        if self.min_step_s is not None and self.max_step_s is not None and self.min_step_s > self.max_step_s:
            raise ValueError(f"min_step_s: {self.min_step_s} s is above max_step_s {self.max_step_s} s")
        return self

    @field_validator("rigid_tendon_muscles")
    @classmethod
    def _known_muscles(cls, names: tuple[str, ...]) -> tuple[str, ...]:
        unknown = sorted(set(names) - set(machines.MUSCLE_NAMES))
        if unknown:
            raise ValueError(f"{unknown[0]!r} is not a muscle of the cycling model; muscles: "
                             f"{', '.join(machines.MUSCLE_NAMES)}")
        return names


class KneeOrthosisSpec(BaseModel):
    """Passive orthoses on both knees, as the lab's release defines them (fessim.exercises.knee_orthosis):
    an extending spring torque from 0 at start_deg of knee flexion to max_torque_n_m at start_deg +
    range_deg (N m, deg)."""

    model_config = STRICT
    max_torque_n_m: float = Field(gt=0.0, le=MAX_TORQUE_N_M)
    start_deg: float = Field(knee_orthosis.START_DEG, ge=0.0, le=knee_orthosis.MAX_FLEXION_DEG)
    range_deg: float = Field(knee_orthosis.RANGE_DEG, gt=0.0, le=knee_orthosis.MAX_FLEXION_DEG)


class MotorSpec(BaseModel):
    """The machine's crank motor (fessim.exercises.crank_motor): "assist" adds `fraction` of the torque the
    load requires; "cadence" holds `cadence_rpm`; either within +-max_torque_n_m (N m)."""

    model_config = STRICT
    mode: Literal["assist", "cadence"]
    max_torque_n_m: float = Field(crank_motor.DEFAULT_MAX_TORQUE_N_M, gt=0.0, le=MAX_TORQUE_N_M)
    fraction: float | None = Field(None, gt=0.0, le=1.0)
    cadence_rpm: float | None = Field(None, gt=0.0, le=MAX_VELOCITY_DEG_S / 6.0)

    @model_validator(mode="after")
    def _mode_settings(self) -> "MotorSpec":
        needed = {"assist": "fraction", "cadence": "cadence_rpm"}[self.mode]
        if getattr(self, needed) is None:
            raise ValueError(f"{needed}: mode {self.mode!r} needs it")
        return self


class EquipmentSpec(BaseModel):
    """The machine. Tricycle: preset, the added bodies' masses and inertias (absent: fessim's,
    "lab-2016": the lab's release, see machines.TRICYCLES), and the inertia about the crank axle
    of the crankset and what it drives (kg m^2, default the preset's); resistance "trike": a
    tricycle's rolling resistance and chain loss at the crank (absent: none); knee_orthosis and
    motor (absent: none). Ergometer: the voluntary arm pull's force on the handle during Handle
    Pull (N). `equipment = "lab-2016"` is short for `[equipment] preset = "lab-2016"`."""

    model_config = STRICT
    preset: Literal[tuple(machines.TRICYCLES)] | None = None  # type: ignore[valid-type]
    # "trike": rolling resistance + chain loss (cycling.TrikeResistance); "ergometer": the ergometer's
    # brake at resistance_n_m (N m) or resistance_w (W) (cycling.ErgometerResistance)
    resistance: Literal["trike", "ergometer"] | None = None
    resistance_n_m: float | None = Field(None, ge=0.0, le=MAX_TORQUE_N_M)
    resistance_w: float | None = Field(None, ge=0.0, le=2000.0)
    drivetrain_inertia_kg_m2: float = Field(DEFAULT_DRIVETRAIN_INERTIA_KG_M2, gt=0.0, le=100.0)
    flywheel_inertia_kg_m2: float | None = Field(None, gt=0.0, le=100.0)  # about the crank axle, welded to it
    arm_pull_force_n: float = Field(ARM_PULL_FORCE_N, ge=0.0, le=1000.0)
    knee_orthosis: KneeOrthosisSpec | None = None
    motor: MotorSpec | None = None

    @model_validator(mode="before")
    @classmethod
    def _preset_defaults(cls, data: Any) -> Any:
        if isinstance(data, str):
            data = {"preset": data}
        if isinstance(data, dict) and isinstance(data.get("preset"), str) and data["preset"] in machines.TRICYCLES:
            bodies = machines.TRICYCLES[data["preset"]]
            data = {"drivetrain_inertia_kg_m2": bodies.default_drivetrain_inertia_kg_m2, **data}
            if data["preset"] == "ergometer":
                data = {"flywheel_inertia_kg_m2": machines.ERGOMETER_FLYWHEEL_INERTIA_KG_M2, **data}
        return data

    @model_validator(mode="after")
    def _one_brake_setting(self) -> "EquipmentSpec":
        given = [name for name in ("resistance_n_m", "resistance_w") if getattr(self, name) is not None]
        if self.resistance == "ergometer" and len(given) != 1:
            raise ValueError("resistance: 'ergometer' needs one of resistance_n_m (N m) and resistance_w (W)")
        if self.resistance != "ergometer" and given:
            raise ValueError(f"{given[0]}: the ergometer's brake, for resistance = 'ergometer' only")
        return self

    @property
    def tricycle(self) -> str:
        """The key of machines.TRICYCLES the model is built with."""
        return self.preset or "fessim"


class NoiseSpec(BaseModel):
    """Uniform white sensor noise (max absolute value) on every fed-back signal (section 4.3.2)."""

    model_config = STRICT
    enabled: bool = False
    angle_amplitude_deg: float = Field(5.0, ge=0.0, le=360.0)
    velocity_amplitude_deg_s: float = Field(5.0, ge=0.0, le=MAX_VELOCITY_DEG_S)
    position_amplitude_m: float = Field(0.005, ge=0.0, le=1.0)
    linear_velocity_amplitude_m_s: float = Field(0.02, ge=0.0, le=10.0)



class LoadSpec(BaseModel):
    """Crank load: 'viscous' torque -c w (section 5.1.4), damping 'bushing' (5.3.5), or a
    'constant' torque that is zero while the crank is still."""

    model_config = STRICT
    kind: Literal["none", "viscous", "bushing", "constant"] = "none"
    damping_n_m_s_rad: float = Field(2.0, ge=0.0, le=MAX_TORQUE_N_M)
    torque_n_m: float = Field(5.0, ge=0.0, le=MAX_TORQUE_N_M)
    still_below_deg_s: float = Field(1.0, ge=0.0, le=MAX_VELOCITY_DEG_S)

    @property
    def bushing_damping_n_m_s_rad(self) -> float:
        """Damping of the model's BushingForce (0 unless kind is 'bushing')."""
        return self.damping_n_m_s_rad if self.kind == "bushing" else 0.0


class FatigueSpec(BaseModel):
    """First-order muscle fatigue per group, eq 4.2-4.3."""

    model_config = STRICT
    enabled: bool = False
    fatigue_time_constant_s: float = Field(30.0, gt=0.0, le=MAX_TIME_CONSTANT_S)
    rest_time_constant_s: float = Field(30.0, gt=0.0, le=MAX_TIME_CONSTANT_S)


class EnvironmentSpec(BaseModel):
    """The P input of Figure 4.2."""

    model_config = STRICT
    noise: NoiseSpec = Field(default_factory=NoiseSpec)
    load: LoadSpec = Field(default_factory=LoadSpec)
    fatigue: FatigueSpec = Field(default_factory=FatigueSpec)


class SubjectSpec(BaseModel):
    """The subject: the base model scaled to a height (mass None keeps the base model's BMI), or a
    participant's own model: `model`, an .osim file with gait10dof18musc's coordinates and muscles
    (e.g. from OpenSim's Scale Tool), a relative path taken from the scenario file's folder.
    rider: a preset of machines.RIDERS ("able-bodied", the model as it is, or "sci");
    strength, ding_fatigue_rate_factor: the rider's values overridden (e.g. as `fessim calibrate` fits
    them): a group kind's maximum isometric forces as a fraction of the able-bodied model's, the factor
    on the Ding models' fatigue rates."""

    @field_validator("strength")
    @classmethod
    def _strengths_physical(cls, strength):
        for kind, fraction in (strength or {}).items():
            if not 0.0 < fraction <= 10.0:
                raise ValueError(f"{kind}: a fraction of the able-bodied strength in (0, 10], got {fraction}")
        return strength

    @property
    def preset(self) -> machines.Rider:
        """The rider with this subject's overrides."""
        rider = machines.RIDERS[self.rider or machines.DEFAULT_RIDER]
        return machines.Rider({**rider.strength_by_kind, **(self.strength or {})}, rider.paralysed,
                              self.ding_fatigue_rate_factor or rider.ding_fatigue_rate_factor)

    model_config = STRICT
    rider: Literal[tuple(machines.RIDERS)] | None = None  # type: ignore[valid-type]  # None: able-bodied
    strength: dict[Literal["Q", "H", "G"], float] | None = None  # type: ignore[valid-type]
    ding_fatigue_rate_factor: float | None = Field(None, gt=0.0, le=100.0)
    height_m: float = Field(1.80, gt=0.5, lt=2.5)
    mass_kg: float | None = Field(None, gt=10.0, lt=300.0)
    model: str | None = None
    _model_sha256: str | None = PrivateAttr(None)

    @field_validator("model")
    @classmethod
    def _model_file(cls, model: str | None, info: ValidationInfo) -> str | None:
        """The model file's absolute path, once it is found to be an OpenSim model."""
        if model is None:
            return None
        path = Path(model).expanduser()
        if not path.is_absolute():
            path = Path((info.context or {}).get("base_dir", ".")) / path
        path = path.resolve()
        if not path.is_file():
            raise ValueError(f"no file {cut(str(path))}")
        _model_file_sha256(str(path), *_file_stamp(path))
        return str(path)

    @model_validator(mode="after")
    def _one_way_to_size(self) -> "SubjectSpec":
        if self.model is None:
            return self
        if self.height_m != SubjectSpec.model_fields["height_m"].default or self.mass_kg is not None:
            field = "mass_kg" if self.mass_kg is not None else "height_m"
            raise ValueError(f"{field}: a subject model brings its own size and mass; give model or "
                             "height_m and mass_kg, not both")
        self._model_sha256 = _model_file_sha256(self.model, *_file_stamp(Path(self.model)))
        return self

    @property
    def model_sha256(self) -> str | None:
        """SHA-256 of the subject model file (None without one): what the scenario hash holds of it."""
        return self._model_sha256


def _file_stamp(path: Path) -> tuple[int, int]:
    stat = path.stat()
    return stat.st_mtime_ns, stat.st_size


@lru_cache(maxsize=64)
def _model_file_sha256(path: str, mtime_ns: int, size: int) -> str:
    """SHA-256 of an OpenSim model file; ValueError when it is no OpenSim model (an .osim's XML).
    Cached by modification time and size: a study validates the same file in each of its runs."""
    content = Path(path).read_bytes()
    try:
        root = ElementTree.fromstring(content)
    except ElementTree.ParseError as error:
        raise ValueError(f"{cut(path)} is not an OpenSim model (.osim): not XML ({error})") from None
    if root.tag != "OpenSimDocument" or root.find("Model") is None:
        raise ValueError(f"{cut(path)} is not an OpenSim model (.osim): no <OpenSimDocument><Model>")
    return hashlib.sha256(content).hexdigest()


class ChannelSpec(BaseModel):
    """A stimulator channel's settings; an unset field keeps the model's default channel's value.

    modulated: what the controller's u sets ("pulse_width", "current" or "frequency");
    threshold, saturation: that parameter at u -> 0+ and at u = 1, in its unit (us, mA or Hz);
    a parameter u does not set is held at the top of its range.
    """

    model_config = STRICT
    modulated: Literal["pulse_width", "current", "frequency"] | None = None
    frequency_hz: float | None = None
    current_range_ma: tuple[float, float] | None = None
    pulse_width_range_us: tuple[float, float] | None = None
    threshold: float | None = None
    saturation: float | None = None

    def applied_to(self, channel: Channel) -> Channel:
        """`channel` with this spec's fields set; ValueError names a field outside the device's limits."""
        return dataclasses.replace(channel, **self.model_dump(exclude_none=True))


class StimulationSpec(BaseModel):
    """The stimulator and the muscles' response to it (fessim.stimulation); absent = excitation.

    model: "excitation" (u is the OpenSim excitation, as in the thesis) or an FES model;
    update_period_s: how often the plant's drive follows the FES force within a control period;
    channel: settings for every channel; channels: per-group settings on top (e.g. RQ, or Q in rowing).
    """

    model_config = STRICT
    model: Literal[tuple(MODELS)] = "excitation"  # type: ignore[valid-type]
    update_period_s: float = Field(DEFAULT_UPDATE_PERIOD_S, ge=MIN_UPDATE_PERIOD_S, le=1.0)
    channel: ChannelSpec = Field(default_factory=ChannelSpec)
    channels: dict[str, ChannelSpec] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _channels_within_the_device(self) -> "StimulationSpec":
        for group in ("any", *self.channels):
            try:
                self.channel_for(group)
            except ValueError as error:
                where = "channel" if group == "any" else f"channels.{group}"
                raise ValueError(f"{where}.{error}") from None
        return self

    def resolved(self) -> "StimulationSpec":
        """The same settings with every channel field written out (the model's defaults filled in)."""
        def full(channel: Channel) -> ChannelSpec:
            return ChannelSpec(**dataclasses.asdict(channel))
        return StimulationSpec(model=self.model, update_period_s=self.update_period_s,
                               channel=full(self.channel_for("any")),
                               channels={group: full(self.channel_for(group)) for group in self.channels})

    def channel_for(self, group: str) -> Channel:
        """The channel that stimulates a group."""
        channel = self.channel.applied_to(DEFAULT_CHANNEL_BY_MODEL[self.model])
        return self.channels[group].applied_to(channel) if group in self.channels else channel


class TuningSpec(BaseModel):
    """How `fessim tune` tunes this scenario's controller: used by `fessim tune` only, and checked wherever the
    scenario is read (its parameters and bounds against the controller, fessim.config.tunable).

    parameters: the subset to tune (default: every tunable one the controller declares);
    bounds: overrides of declared bounds; fitness: a named cost or 'module:function' of the trace;
    fitness_options: keyword arguments of that cost (e.g. balanced's unstimulated_weight).
    objectives, constraints: a multi-objective tuning's (fessim.tuning.objectives: 'rmse',
    'max(NAME)', 'saturated_fraction <= 0.05'); objectives without an optimizer choose nsga2.
    """

    model_config = STRICT
    optimizer: Literal["ga", "cmaes", "nsga2", "nsga3"] = "ga"
    population: int = Field(10, ge=2, le=MAX_TUNING_SIZE)
    generations: int = Field(10, ge=1, le=MAX_TUNING_SIZE)
    seed: int = Field(0, ge=0)
    parameters: tuple[str, ...] | None = None
    bounds: dict[str, tuple[float, float]] = Field(default_factory=dict)
    fitness: str = "velocity-error"
    fitness_options: dict[str, float] = Field(default_factory=dict)
    stimulation_weight: float = Field(0.0, ge=0.0)
    objectives: tuple[str, ...] | None = None
    constraints: tuple[str, ...] = ()

    @model_validator(mode="before")
    @classmethod
    def _objectives_choose_nsga2(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("objectives") and data.get("optimizer") is None:
            return {**data, "optimizer": "nsga2"}
        return data

    @property
    def multi_objective(self) -> bool:
        """Whether this tuning is NSGA's, over objectives and constraints."""
        return self.optimizer in ("nsga2", "nsga3")

    @model_validator(mode="after")
    def _objectives_parse(self) -> "TuningSpec":
        from fessim.tuning.objectives import parse_constraint, parse_objectives  # only when tuning is asked for

        if self.multi_objective != bool(self.objectives):
            raise ValueError("objectives need optimizer nsga2 or nsga3, and nsga2 and nsga3 need objectives "
                             "(ga and cmaes minimise one fitness)")
        if self.constraints and not self.multi_objective:
            raise ValueError("constraints need objectives (optimizer nsga2 or nsga3)")
        if self.multi_objective:
            if self.population < 4:
                raise ValueError(f"population: nsga2 and nsga3 need at least 4 individuals, got {self.population}")
            parse_objectives(list(self.objectives))
            for text in self.constraints:
                parse_constraint(text)
        return self

    @field_validator("bounds")
    @classmethod
    def _bounds_ordered(cls, bounds: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
        for name, (low, high) in bounds.items():
            if not low < high:
                raise ValueError(f"{name}: [{low:g}, {high:g}] is not a range; give [low, high] with low < high")
        return bounds

    @model_validator(mode="after")
    def _size_bounded(self) -> "TuningSpec":
        if self.population * self.generations > MAX_TUNING_EVALUATIONS:
            raise ValueError(f"generations: {self.population} x {self.generations} evaluations is above "
                             f"{MAX_TUNING_EVALUATIONS}, a limit on a tuning's size "
                             "(fessim.config.scenario.MAX_TUNING_EVALUATIONS)")
        return self

    @model_validator(mode="after")
    def _fitness_known(self) -> "TuningSpec":
        from fessim.analysis.fitness import fitness_function  # only when tuning is asked for

        try:
            fitness_function(self.fitness, stimulation_weight=self.stimulation_weight, **self.fitness_options)
        except ValueError as error:
            raise ValueError(f"fitness: {error}") from None
        return self


class Scenario(BaseModel):
    """Everything that defines one simulation run.

    exercise: fessim's 'cycling' or 'rowing', an installed package's exercise, or a user's
    'file.py:Class' (fessim.exercises.registry); it owns the defaults of duration_s,
    simulation.accuracy, controller.name and the reference (Exercise.scenario_defaults).
    exercise_options: the machine settings the exercise declares (Exercise.options).
    """

    model_config = STRICT
    exercise: str = DEFAULT_EXERCISE
    duration_s: float = Field(gt=0.0)
    seed: int = Field(0, ge=0)
    reference: ReferenceSpec
    controller: ControllerSpec
    environment: EnvironmentSpec = Field(default_factory=EnvironmentSpec)
    subject: SubjectSpec = Field(default_factory=SubjectSpec)
    equipment: EquipmentSpec = Field(default_factory=EquipmentSpec)
    simulation: SimulationSpec
    stimulation: StimulationSpec | None = None
    tuning: TuningSpec | None = None
    gym: GymSpec | None = None
    exercise_options: dict[str, float | bool | str] | None = None
    _given: list = PrivateAttr(default_factory=list)

    @model_validator(mode="before")
    @classmethod
    def _exercise_defaults(cls, data: Any) -> Any:
        """The exercise's own values under the scenario's (a table merged key by key); in
        [simulation], the exercise's settings for the integrator chosen (Exercise.integrator_settings)
        between its defaults and the scenario's own."""
        name = data.get("exercise", DEFAULT_EXERCISE) if isinstance(data, dict) else None
        if not isinstance(name, str):
            return data
        try:
            exercise = exercise_for(name)
        except ValueError:  # reported by the exercise field's own validation, alone: the
            exercise = exercise_for(DEFAULT_EXERCISE)  # other fields get the default exercise's
        data = dict(data)
        given_simulation = data.get("simulation", {})
        for key, value in exercise.scenario_defaults().items():
            given = data.get(key, {} if isinstance(value, dict) else value)
            if isinstance(value, dict) and isinstance(given, dict):
                data[key] = {**value, **given}
            elif key not in data:
                data[key] = value  # anything else is reported by the field's own validation
        if isinstance(given_simulation, dict) and isinstance(data.get("simulation"), dict):
            chosen = given_simulation.get("integrator", FIDELITY["default"])
            data["simulation"] = {**data["simulation"], **exercise.integrator_settings.get(chosen, {}),
                                  **given_simulation}
        return data

    @field_validator("stimulation")
    @classmethod
    def _default_stimulation_is_none(cls, stimulation: StimulationSpec | None) -> StimulationSpec | None:
        """A [stimulation] table that only restates the defaults (e.g. `--stimulation excitation`) is the
        scenario without one: the same run, so the same hash and results folder."""
        return None if stimulation == StimulationSpec() else stimulation

    @field_validator("exercise")
    @classmethod
    def _known_exercise(cls, name: str) -> str:
        exercise_for(name)
        return name

    @model_validator(mode="after")
    def _fits_the_exercise(self) -> "Scenario":
        exercise = exercise_for(self.exercise)
        owner = preset_exercise(self.controller.name)
        if owner != exercise.name:
            raise ValueError(f"controller.name: {self.controller.name!r} is a {owner} controller, "
                             f"not for {exercise.name}")
        if self.exercise_options is not None and exercise.options is None:
            raise ValueError(f"exercise_options: the {exercise.name} exercise takes none")
        try:
            exercise.exercise_options(self)
        except ValidationError as error:
            first = error.errors()[0]
            where = ".".join(str(part) for part in ("exercise_options", *first["loc"]))
            raise ValueError(f"{where}: {first['msg'].removeprefix('Value error, ')}") from None
        exercise.check_scenario(self)
        if self.simulation.engine == "reduced" and exercise.degrees_of_freedom != 1:
            found = (f"has {exercise.degrees_of_freedom} degrees of freedom" if exercise.degrees_of_freedom
                     else "declares no degrees of freedom (Exercise.degrees_of_freedom)")
            raise ValueError(f"simulation.engine: 'reduced' needs one degree of freedom; {exercise.name} {found}")
        return self

    @model_validator(mode="after")
    def _stimulation_fits(self) -> "Scenario":
        if self.stimulation is None:
            return self
        if self.stimulation.model != "excitation" and self.environment.fatigue.enabled:
            raise ValueError(f"environment.fatigue: the thesis's fatigue (eq 4.2) scales the excitation; the "
                             f"{self.stimulation.model} model has its own fatigue, so use one or the other")
        exercise = exercise_for(self.exercise)
        groups = exercise.groups
        unknown = sorted(set(self.stimulation.channels) - set(groups))
        if unknown:
            raise ValueError(f"stimulation.channels: {unknown[0]!r} is not a {exercise.name} muscle group; "
                             f"groups: {', '.join(groups)}")
        substeps = self.simulation.control_period_s / self.stimulation.update_period_s
        if abs(substeps - round(substeps)) > 1e-9 or round(substeps) < 1:
            raise ValueError(f"stimulation.update_period_s: {self.stimulation.update_period_s} s does not divide "
                             f"the control period {self.simulation.control_period_s} s")
        return self

    @model_validator(mode="after")
    def _every_entry_has_an_effect(self, info: ValidationInfo) -> "Scenario":
        """An entry given (a value other than its default) that changes nothing in this run is an error naming
        it (build_scenario's context {"unused": "error"}); with {"unused": "collect"} (a study's runs) they are
        kept in `given_entries` instead."""
        mode = (info.context or {}).get("unused")  # none: a scenario fessim itself re-validates (a worker's)
        if mode is None:
            return self
        given = self._given_entries()
        if mode == "collect":
            self._given = given
            return self
        idle = next(((path, why) for path, why in given if why), None)
        if idle:
            raise ValueError(f"{idle[0]}: has no effect here: {idle[1]}; remove it")
        return self

    def _given_entries(self) -> list[tuple[str, str | None]]:
        """(dotted path, why it has no effect or None) of every entry the rules below know, when given."""
        found: list[tuple[str, str | None]] = []

        def check(path: str, value: Any, default: Any, idle_when: bool, why: str) -> None:
            if value != default:
                found.append((path, why if idle_when else None))

        check("simulation.rigid_tendon_muscles", self.simulation.rigid_tendon_muscles, (),
              self.simulation.rigid_tendons, "simulation.rigid_tendons is true: every tendon is rigid")
        environment = self.environment
        for name in ("fatigue_time_constant_s", "rest_time_constant_s"):
            check(f"environment.fatigue.{name}", getattr(environment.fatigue, name),
                  FatigueSpec.model_fields[name].default, not environment.fatigue.enabled,
                  "environment.fatigue.enabled is false")
        load = environment.load
        check("environment.load.damping_n_m_s_rad", load.damping_n_m_s_rad, LoadSpec.model_fields["damping_n_m_s_rad"].default,
              load.kind not in ("viscous", "bushing"), f"load kind {load.kind!r} has no damping")
        for name in ("torque_n_m", "still_below_deg_s"):
            check(f"environment.load.{name}", getattr(load, name), LoadSpec.model_fields[name].default,
                  load.kind != "constant", f"load kind {load.kind!r} is not 'constant'")
        noise = environment.noise
        for name in ("angle_amplitude_deg", "velocity_amplitude_deg_s", "position_amplitude_m",
                     "linear_velocity_amplitude_m_s"):
            check(f"environment.noise.{name}", getattr(noise, name), NoiseSpec.model_fields[name].default,
                  not noise.enabled, "environment.noise.enabled is false")
        motor = self.equipment.motor
        if motor is not None:
            check("equipment.motor.fraction", motor.fraction, None, motor.mode != "assist",
                  f"motor mode {motor.mode!r} holds a cadence")
            check("equipment.motor.cadence_rpm", motor.cadence_rpm, None, motor.mode != "cadence",
                  f"motor mode {motor.mode!r} holds no cadence")
            check("equipment.motor", motor.mode, None, motor.mode == "assist" and load.kind == "none"
                  and self.equipment.resistance is None,
                  "'assist' adds a fraction of the load's torque, and there is no load or resistance")
        stimulation = self.stimulation
        if stimulation is not None:
            excitation = stimulation.model == "excitation"
            why = "the excitation model has no stimulator (choose an FES model in stimulation.model)"
            check("stimulation.update_period_s", stimulation.update_period_s, DEFAULT_UPDATE_PERIOD_S, excitation, why)
            default_channel = DEFAULT_CHANNEL_BY_MODEL[stimulation.model]
            for name, value in stimulation.channel.model_dump(exclude_none=True).items():
                check(f"stimulation.channel.{name}", value, _as_spec_value(getattr(default_channel, name)),
                      excitation, why)
            _, fsc = self.controller.build(self.simulation.control_period_s)
            for group in stimulation.channels:
                found.append((f"stimulation.channels.{group}",
                              why if excitation else None if group in fsc.groups else
                              f"the controller {self.controller.name!r} stimulates {', '.join(fsc.groups)}, "
                              f"not {group}"))
        return found

    @property
    def given_entries(self) -> list[tuple[str, str | None]]:
        """After validation with context {"unused": "collect"}: (dotted path, why it has no effect, or None
        when it has one) of the entries the scenario gives that fessim checks for an effect."""
        return list(self._given)

    @model_validator(mode="after")
    def _tuning_fits(self) -> "Scenario":
        """A [tuning] table names what this controller can tune (fessim.config.tunable), where the scenario is read."""
        if self.tuning is not None:
            tuned_space(self.controller.resolved(), self.tuning.parameters, self.tuning.bounds)
        return self

    @model_validator(mode="after")
    def _at_least_one_step(self) -> "Scenario":
        if self.duration_s < self.simulation.control_period_s:
            raise ValueError("duration_s: must be at least one control period")
        if self.duration_s > MAX_DURATION_S:
            raise ValueError(f"duration_s: at most {MAX_DURATION_S:g} s (24 h), a limit on a run's size "
                             "(fessim.config.scenario.MAX_DURATION_S); split a longer session into runs")
        return self

    @property
    def stimulation_model(self) -> str:
        """The muscles' response model: 'excitation' (the thesis's) unless [stimulation] names another."""
        return self.stimulation.model if self.stimulation else "excitation"

    @property
    def exercise_name(self) -> str:
        """The exercise's own name (e.g. 'knee-extension' for a 'file.py:Class' exercise)."""
        return exercise_for(self.exercise).name

    def to_dict(self) -> dict[str, Any]:
        """Plain data with every default and preset value filled in."""
        options = exercise_for(self.exercise).exercise_options(self)
        resolved = self.model_copy(update={
            "controller": self.controller.resolved(),
            "stimulation": self.stimulation.resolved() if self.stimulation else None,
            "exercise_options": options.model_dump(mode="json") if options else None})
        return resolved.model_dump(mode="json", exclude_none=True)

    def digest(self) -> str:
        """SHA-256 of the canonical scenario (tuning and gym settings aside, as they change no run), the
        fessim version, and the source of a user's controller or exercise: names the results folder."""
        from fessim import __version__

        content = {"fessim": __version__,
                   "scenario": {k: v for k, v in self.to_dict().items() if k not in ("tuning", "gym")}}
        if content["scenario"]["simulation"]["engine"] == "opensim":  # the hash of every scenario before engines
            del content["scenario"]["simulation"]["engine"]
        if content["scenario"]["subject"].get("rider") == machines.DEFAULT_RIDER:  # the model as before riders
            del content["scenario"]["subject"]["rider"]
        if self.subject.model is not None:  # the file's content, wherever it lies
            content["scenario"]["subject"]["model"] = "sha256:" + self.subject.model_sha256
        if is_custom(self.controller.name):
            content["controller_source"] = source_digest(self.controller.name, self.controller.parameters)
        exercise_source = source_sha256(self.exercise)
        if exercise_source:
            content["exercise_source"] = exercise_source
        canonical = json.dumps(content, sort_keys=True)
        return hashlib.sha256(canonical.encode()).hexdigest()

    def write_toml(self, path: Path) -> None:
        """Write the scenario as run, defaults included, so the file alone reproduces the run."""
        path.write_bytes(tomli_w.dumps(self.to_dict()).encode())


def _as_spec_value(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def _set_dotted(data: dict[str, Any], dotted_key: str, value: Any) -> None:
    *parents, leaf = dotted_key.split(".")
    node = data
    for depth, key in enumerate(parents):
        node = node.setdefault(key, {})
        if not isinstance(node, dict):
            raise ScenarioError(f"scenario field '{'.'.join(parents[:depth + 1])}': must be a table, "
                                f"got {cut(repr(node))}")
    node[leaf] = value


def build_scenario(data: dict[str, Any], overrides: dict[str, Any] | None = None,
                   base_dir: Path | str | None = None, unused: str = "error") -> Scenario:
    """Validate scenario data, with dotted-key overrides (e.g. 'controller.name') applied on top.

    base_dir: the folder a relative subject.model path is taken from (default: the working one).
    unused: "error" (an entry with no effect is a ScenarioError naming it) or "collect" (kept in the
    scenario's given_entries, for a study to warn about).
    Types are strict: `duration_s = true` or `"30"` is not 30 s (integers are accepted as floats)."""
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario: must be a table of fields, got {cut(repr(data))}")
    merged = json.loads(plain_json(data))
    for key, value in (overrides or {}).items():
        if value is not None:
            _set_dotted(merged, key, value)
    try:
        return Scenario.model_validate(arrays_as_tuples(json.loads(plain_json(merged))), strict=True,
                                       context={"base_dir": Path(base_dir or "."), "unused": unused})
    except ValidationError as error:
        raise ScenarioError(one_line(error, model=Scenario)) from None


def with_user_code_near(data: Any, folder: Path) -> Any:
    """Scenario data whose 'file.py:name' exercise, controller.name, tuning.fitness and tuning.objectives,
    when not found from the working directory, are looked for beside `folder` (the scenario or study file's)."""
    if not isinstance(data, dict):
        return data
    data = dict(data)
    if isinstance(data.get("exercise"), str):
        data["exercise"] = near(data["exercise"], folder)
    for table, key in (("controller", "name"), ("tuning", "fitness")):
        if isinstance(data.get(table), dict) and isinstance(data[table].get(key), str):
            data[table] = {**data[table], key: near(data[table][key], folder)}
    if isinstance(data.get("tuning"), dict) and isinstance(data["tuning"].get("objectives"), list):
        objectives = [near(o, folder) if isinstance(o, str) and ".py:" in o else o for o in data["tuning"]["objectives"]]
        data["tuning"] = {**data["tuning"], "objectives": objectives}
    return data


def load_scenario(path: Path, overrides: dict[str, Any] | None = None) -> Scenario:
    """Read a TOML scenario file; raise ScenarioError with one line on a bad file or field. A user's
    'file.py:name' and a subject model may be given relative to the file's folder."""
    return build_scenario(with_user_code_near(read_toml(path), Path(path).parent), overrides,
                          base_dir=Path(path).parent)
