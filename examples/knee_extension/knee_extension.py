"""FES knee extension on a seated leg-extension machine: a fessim exercise written as a user would.

The most common FES strength training: the subject sits with the hips flexed 90 deg and the thigh
held on the seat; stimulated quadriceps extend the right knee against a lever whose pad rests on
the shin, loaded with a weight on the lever arm (and, if asked, a constant torque, as an
electromechanical machine gives). Between repetitions the quadriceps relax and the load lowers the
leg back to the machine's rest stop.

Everything fessim needs is in this file, through fessim's public API only:
  - `KneeExtension(Exercise)`: the model (bundled gait10dof18musc, seated, ankle locked, a lever pad
    welded to the shank, knee limits), what the sensors read, the load's torque, the measures, the
    figure and the defaults (duration, accuracy, reference, controller);
  - `ExtensionFSC`: extend while the knee is below the target, then lower, rest, extend again;
  - `ExtensionPI`: the low-level law, a PI on the knee's extension velocity;
  - two presets: `knee-pi` (the default) and `knee-constant-0.60` (fessim's own ConstantLevel law).

Run it (from the repository's root; the exercise path may also be relative to the scenario file):
    fessim run examples/knee_extension/scenario.toml
    fessim study examples/knee_extension/study.toml && fessim report studies/study
    fessim tune examples/knee_extension/scenario.toml --population 4 --generations 2
A package exposes it instead with an entry point (pyproject.toml):
    [project.entry-points."fessim.exercises"]
    knee-extension = "knee_extension:KneeExtension"
and scenarios then say `exercise = "knee-extension"`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import opensim as osim
import pandas as pd
from matplotlib.figure import Figure
from pydantic import BaseModel, ConfigDict, Field

from fessim.analysis.metrics import energetics_metrics, stimulation_averages
from fessim.controllers.constant import ConstantLevel
from fessim.controllers.law_and_fsc import LawAndFSC
from fessim.exercises import Exercise, bundled_model_path

KNEE = "knee_angle_r"
LEVER_PAD = "lever_pad"
CHAIR = "chair"
LEVER_TORQUE = "lever_torque"  # a CoordinateActuator on the knee: the machine's constant torque
GRAVITY_M_S2 = 9.80665
# The seated pose (deg, m): pelvis upright on the chair, hips flexed 90 deg (thighs horizontal),
# the left knee at 90 deg, both ankles neutral; all locked but the right knee.
SEATED_POSE = {"pelvis_tilt": 0.0, "pelvis_tx": 0.0, "pelvis_ty": 0.6, "hip_flexion_r": 90.0,
               "hip_flexion_l": 90.0, "knee_angle_l": -90.0, "ankle_angle_r": 0.0, "ankle_angle_l": 0.0,
               "lumbar_extension": 0.0}
TRANSLATIONS = ("pelvis_tx", "pelvis_ty")
START_FLEXION_DEG = 90.0  # the shank hangs under the horizontal thigh
# The machine's range of motion: the lever's rest stop and full extension (knee flexion, deg).
REST_STOP_FLEXION_DEG = 95.0
FULL_EXTENSION_FLEXION_DEG = 0.0
LIMIT_STIFFNESS_N_M_PER_DEG = 50.0
LIMIT_DAMPING_N_M_S_PER_DEG = 2.0
LIMIT_TRANSITION_DEG = 2.0
PAD_FORWARD_M = 0.05  # the pad sits on the front of the shin
PAD_MASS_KG = 1.0  # the lever's own pad
CHAIR_MASS_KG = 10.0
RECORDED_MUSCLES = ("rect_fem_r", "vasti_r", "hamstrings_r", "bifemsh_r", "gastroc_r")  # cross the right knee
EXTEND, LOWER, RELAX, REST = "extend", "lower", "relax", "rest"


class Machine(BaseModel):
    """The scenario's [exercise_options]: the load on the lever.

    load_kg: the weight on the lever arm; lever_arm_m: its distance from the knee along the shank;
    resisting_torque_n_m: a constant torque against extension on top (0: none).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)
    load_kg: float = Field(5.0, ge=0.0, le=100.0)
    lever_arm_m: float = Field(0.35, ge=0.1, le=0.45)
    resisting_torque_n_m: float = Field(0.0, ge=0.0, le=300.0)


@dataclass(frozen=True)
class KneeObservation:
    """What the machine's goniometer reads: knee flexion (0 straight, positive bent; rad) and the
    knee's extension velocity (positive while extending; rad/s)."""

    time_s: float
    knee_flexion_rad: float
    knee_extension_velocity_rad_s: float


@dataclass
class ExtensionFSC:
    """Repetitions of extension and return on one leg's quadriceps ('RQ').

        extend --(knee flexion <= target)--> lower --(flexion >= rest_flexion)--> rest --(rest_s)--> extend
        extend --(max_extend_s without reaching the target)--> relax --(flexion >= rest_flexion)--> rest

    extend: the quadriceps get the command (clipped to [0, 1]); lower, relax and rest: nothing, the
    load lowers the leg. Each entry into 'lower' is one repetition. Angles in deg of knee flexion.
    """

    TUNABLE = {"target_flexion_deg": (5.0, 45.0), "rest_s": (0.0, 2.0)}

    target_flexion_deg: float = 15.0
    rest_flexion_deg: float = 80.0
    rest_s: float = 0.5
    max_extend_s: float = 3.0
    groups: tuple[str, ...] = field(default=("RQ",), init=False)
    state: str = field(default=EXTEND, init=False)
    entered_s: float = field(default=0.0, init=False)

    def __post_init__(self) -> None:
        if not 0.0 <= self.target_flexion_deg < self.rest_flexion_deg <= START_FLEXION_DEG:
            raise ValueError(f"need 0 <= target_flexion_deg ({self.target_flexion_deg}) < rest_flexion_deg "
                             f"({self.rest_flexion_deg}) <= {START_FLEXION_DEG}")
        if self.rest_s < 0 or self.max_extend_s <= 0:
            raise ValueError("rest_s must be >= 0 and max_extend_s > 0")

    def reset(self, observation: KneeObservation) -> None:
        self.state, self.entered_s = EXTEND, observation.time_s

    def step(self, observation: KneeObservation, command: float) -> dict[str, float]:
        flexion_deg = math.degrees(observation.knee_flexion_rad)
        in_state_s = observation.time_s - self.entered_s
        if self.state == EXTEND and flexion_deg <= self.target_flexion_deg:
            self._enter(LOWER, observation)
        elif self.state == EXTEND and in_state_s >= self.max_extend_s:
            self._enter(RELAX, observation)
        elif self.state in (LOWER, RELAX) and flexion_deg >= self.rest_flexion_deg:
            self._enter(REST, observation)
        elif self.state == REST and in_state_s >= self.rest_s:
            self._enter(EXTEND, observation)
        return {"RQ": min(max(command, 0.0), 1.0) if self.state == EXTEND else 0.0}

    def _enter(self, state: str, observation: KneeObservation) -> None:
        self.state, self.entered_s = state, observation.time_s


@dataclass
class ExtensionPI:
    """u = level + kp e + ki sum(e dt), e = reference - knee extension velocity (rad/s), clipped to
    [0, 1]; the sum starts again at every extension (it follows the FSC)."""

    TUNABLE = {"level": (0.0, 1.0), "kp": (0.0, 2.0), "ki": (0.0, 5.0)}

    level: float = 0.25
    kp: float = 0.3
    ki: float = 1.0
    control_period_s: float = 0.02
    integral_rad: float = field(default=0.0, init=False)
    fsc: ExtensionFSC | None = field(default=None, init=False)

    def follow(self, fsc: ExtensionFSC) -> None:
        self.fsc = fsc

    def reset(self, observation: KneeObservation) -> None:
        self.integral_rad = 0.0

    def step(self, t_s: float, observation: KneeObservation, reference_rad_s: float) -> float:
        if self.fsc is not None and self.fsc.state != EXTEND:
            self.integral_rad = 0.0
        error_rad_s = reference_rad_s - observation.knee_extension_velocity_rad_s
        self.integral_rad += error_rad_s * self.control_period_s
        return min(max(self.level + self.kp * error_rad_s + self.ki * self.integral_rad, 0.0), 1.0)


def build_machine(machine: Machine, rigid_tendons: bool = False) -> osim.Model:
    """gait10dof18musc seated on the leg-extension machine, its lever pad welded to the right shank."""
    model = osim.Model(bundled_model_path("gait10dof18musc.osim"))
    model.setName("knee_extension_machine")
    forces = model.updForceSet()
    for i in reversed(range(forces.getSize())):  # no floor: the chair holds the subject
        if "Contact" in forces.get(i).getConcreteClassName() or "HuntCrossley" in forces.get(i).getConcreteClassName():
            forces.remove(i)
    coordinates = model.updCoordinateSet()
    for name, value in SEATED_POSE.items():
        coordinates.get(name).setDefaultValue(value if name in TRANSLATIONS else math.radians(value))
        coordinates.get(name).setDefaultLocked(True)
    knee = coordinates.get(KNEE)
    knee.setDefaultValue(math.radians(-START_FLEXION_DEG))
    knee.setRangeMin(math.radians(-REST_STOP_FLEXION_DEG - 10.0))
    knee.setRangeMax(math.radians(-FULL_EXTENSION_FLEXION_DEG + 5.0))

    chair = osim.Body(CHAIR, CHAIR_MASS_KG, osim.Vec3(0), osim.Inertia(0.1, 0.1, 0.1))
    model.addBody(chair)
    model.addJoint(osim.WeldJoint("chair_to_ground", model.getGround(), osim.Vec3(0, 0.5, 0), osim.Vec3(0),
                                  chair, osim.Vec3(0), osim.Vec3(0)))
    pad = osim.Body(LEVER_PAD, PAD_MASS_KG + machine.load_kg, osim.Vec3(0), osim.Inertia(0.002, 0.002, 0.002))
    model.addBody(pad)
    model.addJoint(osim.WeldJoint("lever_pad_on_shank", model.getBodySet().get("tibia_r"),
                                  osim.Vec3(PAD_FORWARD_M, -machine.lever_arm_m, 0), osim.Vec3(0),
                                  pad, osim.Vec3(0), osim.Vec3(0)))
    # the machine's stops: full extension (knee 0 deg) and the lever's rest (knee -95 deg)
    model.addForce(osim.CoordinateLimitForce(KNEE, -FULL_EXTENSION_FLEXION_DEG, LIMIT_STIFFNESS_N_M_PER_DEG,
                                             -REST_STOP_FLEXION_DEG, LIMIT_STIFFNESS_N_M_PER_DEG,
                                             LIMIT_DAMPING_N_M_S_PER_DEG, LIMIT_TRANSITION_DEG))
    torque = osim.CoordinateActuator(KNEE)  # control = N m along the knee coordinate (extension +)
    torque.setName(LEVER_TORQUE)
    torque.setOptimalForce(1.0)
    torque.setMinControl(-1e4)
    torque.setMaxControl(1e4)
    model.addForce(torque)
    muscles = model.updMuscles()
    for i in range(muscles.getSize()):
        muscles.get(i).set_ignore_tendon_compliance(rigid_tendons)
    model.finalizeConnections()
    return model


def gravity_torque_n_m(model: osim.Model, state: osim.State) -> float:
    """The lever's weight's moment against extension about the knee (N m)."""
    model.realizePosition(state)
    pad = model.getBodySet().get(LEVER_PAD)
    knee = model.getBodySet().get("tibia_r").getPositionInGround(state)
    return pad.getMass() * GRAVITY_M_S2 * (pad.getPositionInGround(state).get(0) - knee.get(0))


def repetition_count(trace: pd.DataFrame) -> int:
    """Entries of the FSC into 'lower': completed extensions."""
    state = trace["fsc_state"].to_numpy()
    return int(np.sum((state[1:] == LOWER) & (state[:-1] != LOWER)) + (state[0] == LOWER))


class KneeExtension(Exercise):
    """FES knee extension on a seated leg-extension machine (right leg, quadriceps 'RQ')."""

    name = "knee-extension"
    duration_s = 20.0
    accuracy = 1e-4
    default_controller = "knee-pi"
    reference = {"kind": "step", "initial_velocity_deg_s": 60.0, "final_velocity_deg_s": 60.0,
                 "change_time_s": 10.0, "ramp_end_time_s": 12.0}  # extension velocity
    metric_windows_s = {"energetics": (2.0, 8.0)}
    energetics_window = "energetics"
    groups = ("RQ",)
    extra_actuators = (LEVER_TORQUE,)
    equipment_bodies = (CHAIR, LEVER_PAD)
    velocity_field = "knee_extension_velocity_rad_s"  # what the reference (deg/s) asks of the knee
    animation_muscles = RECORDED_MUSCLES  # `fessim animate` draws every muscle crossing the right knee
    options = Machine
    presets = {
        "knee-pi": LawAndFSC("PI on the knee's extension velocity (60 deg/s) from 0.25, extend to 15 deg, "
                             "rest 0.5 s at 80 deg", ExtensionPI, {"level": 0.25, "kp": 0.3, "ki": 1.0},
                             ExtensionFSC, {"target_flexion_deg": 15.0, "rest_flexion_deg": 80.0, "rest_s": 0.5}),
        "knee-constant-0.60": LawAndFSC("constant stimulation 0.60 while extending (fessim's ConstantLevel)",
                                        ConstantLevel, {"level": 0.60}, ExtensionFSC, {}),
    }
    metric_labels = {"repetitions": "repetitions", "repetitions_per_minute": "repetitions per minute",
                     "range_of_motion_deg": "range of motion (deg)",
                     "peak_knee_torque_n_m": "peak knee extension torque, muscles (N m)",
                     "peak_load_torque_n_m": "peak load torque (N m)",
                     "stim_mean_RQ": "stimulation RQ average", "stim_nonzero_mean_RQ": "stimulation RQ nonzero average",
                     "energetics_metabolic_rate_w_kg": "metabolic rate 2-8 s (W/kg muscle)"}
    report_panels = (("repetitions_per_minute", "repetitions per minute"),
                     ("range_of_motion_deg", "range of motion (deg)"),
                     ("peak_knee_torque_n_m", "peak knee torque (N m)"), ("stim_mean_RQ", "average stimulation RQ"))

    def check_scenario(self, scenario) -> None:
        if scenario.equipment.preset is not None or scenario.equipment.resistance is not None:
            raise ValueError("equipment: tricycle settings; the machine's load is [exercise_options]")
        if scenario.environment.load.kind != "none":
            raise ValueError("environment.load.kind: crank loads; the machine's load is [exercise_options]")
        if scenario.subject != type(scenario.subject)():
            raise ValueError("subject: the knee-extension machine seats the base model only")

    def build_model(self, scenario) -> osim.Model:
        return build_machine(self.exercise_options(scenario), scenario.simulation.rigid_tendons)

    def group_muscles(self, group: str) -> tuple[str, ...]:
        return {"RQ": ("rect_fem_r", "vasti_r")}[group]

    def observe(self, model: osim.Model, state: osim.State) -> KneeObservation:
        knee = model.getCoordinateSet().get(KNEE)
        return KneeObservation(state.getTime(), -knee.getValue(state), knee.getSpeedValue(state))

    def actuator_controls(self, truth, fsc, environment, scenario) -> dict[str, float]:
        return {LEVER_TORQUE: -self.exercise_options(scenario).resisting_torque_n_m}

    def record(self, model: osim.Model, state: osim.State, controls) -> dict[str, float]:
        model.realizeDynamics(state)
        knee = model.getCoordinateSet().get(KNEE)
        muscles = model.getMuscles()
        moment_n_m = sum(muscles.get(m).computeMomentArm(state, knee) * muscles.get(m).getTendonForce(state)
                         for m in RECORDED_MUSCLES)
        return {"knee_muscle_moment_n_m": moment_n_m,
                "load_torque_n_m": gravity_torque_n_m(model, state) - controls[LEVER_TORQUE]}

    def metrics(self, trace: pd.DataFrame) -> dict[str, float]:
        if len(trace) == 0:
            return {}
        time_s = trace["time_s"].to_numpy()
        duration_s = time_s[-1] + (time_s[1] - time_s[0] if len(time_s) > 1 else 0.0)
        flexion_deg = np.degrees(trace["knee_flexion_rad"].to_numpy())
        repetitions = repetition_count(trace)
        metrics = {"repetitions": int(repetitions),
                   "repetitions_per_minute": 60.0 * repetitions / duration_s if duration_s > 0 else math.nan,
                   "range_of_motion_deg": float(flexion_deg.max() - flexion_deg.min()),
                   "peak_knee_torque_n_m": float(trace["knee_muscle_moment_n_m"].max()),
                   "peak_load_torque_n_m": float(trace["load_torque_n_m"].max())}
        mean, nonzero_mean = stimulation_averages(trace["stim_RQ"].to_numpy())
        metrics.update({"stim_mean_RQ": mean, "stim_nonzero_mean_RQ": nonzero_mean})
        if "metabolic_total_w" in trace:
            metrics.update(energetics_metrics(trace, "energetics", *self.metric_windows_s["energetics"]))
        return metrics

    def plot(self, trace: pd.DataFrame, path: Path, title: str = "") -> None:
        """Knee angle, stimulation, and the load's and the muscles' torques against time."""
        figure = Figure(figsize=(9, 9))
        axes = figure.subplots(4, 1, sharex=True)
        time_s = trace["time_s"]
        axes[0].plot(time_s, np.degrees(trace["knee_flexion_rad"]), lw=0.9)
        axes[0].set_ylabel("knee flexion (deg)\n0 = straight")
        axes[0].invert_yaxis()
        axes[1].plot(time_s, trace["stim_RQ"], lw=0.9, color="tab:blue")
        axes[1].set_ylabel("quadriceps (RQ)\nstimulation (0-1)")
        axes[1].set_ylim(-0.05, 1.05)
        axes[2].plot(time_s, trace["load_torque_n_m"], lw=0.9, label="load (against extension)")
        axes[2].plot(time_s, trace["knee_muscle_moment_n_m"], lw=0.9, label="muscles (extension +)")
        axes[2].set_ylabel("knee torque (N m)")
        axes[2].legend(fontsize="small", loc="upper right")
        codes = {EXTEND: 0, LOWER: 1, RELAX: 2, REST: 3}
        axes[3].step(time_s, trace["fsc_state"].map(codes), where="post", lw=0.9)
        axes[3].set_yticks(list(codes.values()), list(codes))
        axes[3].set_ylabel("FSC state")
        axes[3].set_xlabel("time (s)")
        axes[0].set_title(f"FES knee extension {title}")
        figure.tight_layout()
        figure.savefig(path, dpi=110)


def repetitions_cost(trace: pd.DataFrame) -> float:
    """A tuning cost (fessim tune's `fitness`): minus the completed repetitions."""
    return -float(repetition_count(trace))
