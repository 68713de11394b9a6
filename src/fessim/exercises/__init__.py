"""What is specific to each exercise: its model, its sensors, its machine's actuators, its measures.

The loop (fessim.loop) is the same for every exercise; it calls these hooks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from fessim.exercises import cycling, rowing, subject_fit
from fessim.exercises.subjects import default_mass_kg
from fessim.figures import plot_cycling_run, plot_rowing_run
from fessim.metrics import cycling_metrics, rowing_metrics


@dataclass(frozen=True)
class Exercise:
    """The OpenSim side of one exercise, as the loop and the plant need it.

    build_model(scenario): the model; group_muscles(group): muscle names; observe(model, state):
    the true observation; phase_field: the observation's angle the reference frequency drives;
    extra_actuators: machine actuators the plant drives; actuator_controls(truth, fsc,
    environment, scenario): their controls for the next step; record(model, state, controls):
    machine signals for the trace; check_fits(model, state): raises SubjectError on misfit;
    equipment_bodies: the machine's bodies, left out of the subject's body mass.
    """

    build_model: Callable
    group_muscles: Callable[[str], tuple[str, ...]]
    observe: Callable
    phase_field: str
    constraint_gap_m: Callable
    extra_actuators: tuple[str, ...]
    actuator_controls: Callable
    record: Callable
    check_fits: Callable | None
    metrics: Callable
    plot: Callable
    equipment_bodies: tuple[str, ...]


def _tricycle(scenario):
    return cycling.build_tricycle(cycling.TricycleOptions(
        rigid_tendons=scenario.simulation.rigid_tendons,
        rigid_tendon_muscles=scenario.simulation.rigid_tendon_muscles,
        drivetrain_inertia_kg_m2=scenario.equipment.drivetrain_inertia_kg_m2,
        tricycle=scenario.equipment.tricycle,
        height_m=scenario.subject.height_m, mass_kg=scenario.subject.mass_kg,
        bushing_damping_n_m_s_rad=scenario.environment.load.bushing_damping_n_m_s_rad),
        subject_fit.fitted_subject(scenario.subject.model) if scenario.subject.model else None)


def _crank_load(truth, fsc, environment, scenario) -> dict[str, float]:
    """The crank actuator's torque (forward-positive N m): the environment's load and the
    machine's own resistance (equipment.resistance)."""
    torque_n_m = environment.load.actuator_torque_n_m(truth.crank_velocity_rad_s)
    if scenario.equipment.resistance:
        if scenario.subject.model:
            rider_kg = subject_fit.subject_mass_kg(scenario.subject.model)
        else:
            rider_kg = scenario.subject.mass_kg or default_mass_kg(scenario.subject.height_m, cycling.BASE_HEIGHT_M,
                                                                    cycling.BASE_BODY_MASS_KG)
        torque_n_m += cycling.RESISTANCES[scenario.equipment.resistance].torque_n_m(
            rider_kg, truth.crank_velocity_rad_s)
    return {cycling.LOAD_ACTUATOR: torque_n_m}


def _crank_record(model, state, controls) -> dict[str, float]:
    return {"load_torque_n_m": controls[cycling.LOAD_ACTUATOR] + cycling.bushing_torque_n_m(model, state)}


def _ergometer(scenario):
    return rowing.build_ergometer()


def _chain_and_arms(truth, fsc, environment, scenario) -> dict[str, float]:
    """The chain held at 0.1; the arms pull the handle while the FSC is in Handle Pull."""
    return {rowing.CHAIN_MUSCLE: rowing.CHAIN_EXCITATION,
            rowing.ARM_PULL_ACTUATOR: scenario.equipment.arm_pull_force_n if fsc.arm_pull else 0.0}


def _ergometer_record(model, state, controls) -> dict[str, float]:
    model.realizeDynamics(state)
    knees = rowing.knee_limit_moments(model, state)
    return {"arm_pull_force_n": controls[rowing.ARM_PULL_ACTUATOR],
            "chain_force_n": model.getMuscles().get(rowing.CHAIN_MUSCLE).getTendonForce(state),
            **{f"knee_limit_moment_{name.removeprefix('knee_angle_')}_n_m": moment
               for name, moment in knees.items()}}


EXERCISES = {
    "cycling": Exercise(
        build_model=_tricycle,
        group_muscles=cycling.group_muscles,
        observe=cycling.observe,
        phase_field="crank_angle_rad",
        constraint_gap_m=cycling.pedal_gap_m,
        extra_actuators=(cycling.LOAD_ACTUATOR,),
        actuator_controls=_crank_load,
        record=_crank_record,
        check_fits=cycling.check_feet_reach_pedals,
        metrics=cycling_metrics,
        plot=plot_cycling_run,
        equipment_bodies=cycling.EQUIPMENT_BODIES,
    ),
    "rowing": Exercise(
        build_model=_ergometer,
        group_muscles=rowing.group_muscles,
        observe=rowing.observe,
        phase_field="motion_angle_rad",
        constraint_gap_m=rowing.constraint_gap_m,
        extra_actuators=(rowing.CHAIN_MUSCLE, rowing.ARM_PULL_ACTUATOR),
        actuator_controls=_chain_and_arms,
        record=_ergometer_record,
        check_fits=None,
        metrics=rowing_metrics,
        plot=plot_rowing_run,
        equipment_bodies=rowing.EQUIPMENT_BODIES,
    ),
}
