"""ReducedPlant: the OpenSim plant's interface over one reduced plant (a ReducedBatch of one)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Mapping

import numpy as np
import opensim as osim

from fessim.controllers.contract import Observation
from fessim.exercises.cycling import CRANK_COORDINATE, LOAD_ACTUATOR, MOTOR_ACTUATOR, crank_angle_rad
from fessim.sim.metabolics import PROBES, body_mass_kg, energetics_names
from fessim.sim.plant import PlantFailure
from fessim.sim.reduced import millard
from fessim.sim.reduced.batch import ReducedBatch
from fessim.sim.reduced.dynamics import CRANK_Q, CRANK_U
from fessim.sim.reduced.group_drive import GroupDrive
from fessim.sim.reduced.joint_moments import JointMomentColumns
from fessim.sim.reduced.hermite import periodic
from fessim.sim.reduced.outputs import TENDON_FORCE_N
from fessim.sim.reduced.reads import StateReader, StateReads
from fessim.sim.reduced.reduction import DEFAULT_CACHE_DIR, reduce_model


class ReducedPlantFailure(PlantFailure):
    """The reduced plant could not go on (its state became NaN)."""


class ReducedPlant:
    """Forward dynamics of the tricycle reduced to its crank, driven like fessim's OpenSim plant.

    model: the built, not initialised model the OpenSim plant would get (the reduction is read from
    cache_dir, None: DEFAULT_CACHE_DIR, under a hash of its XML, or sampled from it).
    group_muscles: muscle names per stimulated group. ignore_activation_dynamics: whether the model
    bypasses the driven muscles' activation dynamics (it must say the same).
    step_s, method: the integrator's largest step (s) and method (sim.reduced.batch.ReducedBatch).
    initial_crank_angle_rad: start there (thesis convention), at rest with the muscles equilibrated,
        as the environments' initial_pose (fessim.exercises.crank_pose) does with OpenSim.
    force_scale: {muscle: factor} on the model's maximum isometric forces, without a new reduction
        (`fessim calibrate` tries many). Exact: Millard's normalised fibre and tendon equations, and so the
        equilibrium and the tables, do not depend on the force scale; only the forces on the crank do.
    joint_moments: {trace column: coordinate}, the muscles' moment about each (N m) that record() adds
        (fessim.sim.reduced.joint_moments).
    """

    constraint_gap_m = 0.0  # the reduction satisfies the constraints exactly

    def __init__(self, model: osim.Model, group_muscles: Mapping[str, tuple[str, ...]], *,
                 ignore_activation_dynamics: bool, extra_actuators=(LOAD_ACTUATOR,),
                 cache_dir: Path | None = None, step_s: float | None = None, method: str | None = None,
                 initial_crank_angle_rad: float | None = None, metabolics_muscles: tuple[str, ...] = (),
                 equipment_bodies: tuple[str, ...] = (), force_scale: Mapping[str, float] | None = None,
                 joint_moments: Mapping[str, str] | None = None):
        self.reduction = reduce_model(model, CRANK_COORDINATE, tuple(extra_actuators),
                                      DEFAULT_CACHE_DIR if cache_dir is None else cache_dir)
        names = self.reduction.muscle_names
        if force_scale and metabolics_muscles:
            raise ValueError("force_scale: the probes' muscle masses follow the model's forces; build the model instead")
        if force_scale:  # on this plant's copy: a reduction may be shared (fessim.envs.vector keeps them)
            self.reduction = dataclasses.replace(self.reduction, parameters=self.reduction.parameters.copy())
        for muscle, factor in (force_scale or {}).items():
            self.reduction.parameters[names.index(muscle), millard.FISO_N] *= factor
        self.group_muscles = {group: tuple(muscles) for group, muscles in group_muscles.items()}
        self._drive = GroupDrive(names, self.group_muscles)
        self._driven_names = [names[m] for m in self._drive.driven]
        for m in self._drive.driven:
            if bool(self.reduction.parameters[m, millard.BYPASS]) != ignore_activation_dynamics:
                raise ValueError(f"{names[m]}: ignore_activation_dynamics is "
                                 f"{not ignore_activation_dynamics} in the model")
        self._batch = ReducedBatch(self.reduction, 1, step_s, method)
        if initial_crank_angle_rad is not None:
            self._batch.reset([0], initial_crank_angle_rad)
        self._controls = {name: 0.0 for name in self.reduction.actuators}
        self.state_labels = list(self.reduction.state_labels)
        self.model_name = model.getName()
        self._joint_moments = JointMomentColumns(self.reduction, joint_moments) if joint_moments else None
        self._metabolics = (_ProbeColumns(self.reduction, self._batch.probe_tables, metabolics_muscles)
                            if metabolics_muscles else None)
        self._reader = StateReader(self._batch, self._metabolics.reader_tables() if self._metabolics else None,
                                   self._joint_moments.tables if self._joint_moments else None, self._drive.driven)
        self._reads: StateReads | None = None  # what the loop reads of this state and inputs, once read
        self.masses = ({"muscle_masses_kg": self._metabolics.masses_kg,
                        "body_mass_kg": body_mass_kg(model, equipment_bodies)} if self._metabolics else {})

    @property
    def time_s(self) -> float:
        return self._batch.time_s

    def _set_controls(self, actuator_controls: Mapping[str, float] | None) -> None:
        self._controls.update(actuator_controls or {})
        self._batch.actuator_n_m[0] = sum(self.reduction.actuators[name] * control
                                          for name, control in self._controls.items())

    def apply(self, stimulation: Mapping[str, float], actuator_controls: Mapping[str, float] | None = None) -> None:
        """Hold each group's level on its muscles (excitation, or activation when bypassed) and each
        actuator's control (N m, crank_load forward-positive) until the next advance; groups not
        given keep their level."""
        self._batch.hold(self._drive.hold(stimulation)[None, :])
        self._set_controls(actuator_controls)
        self._reads = None

    def apply_profile(self, times_s, levels_by_group: Mapping[str, list[float]],
                      actuator_controls: Mapping[str, float] | None = None) -> None:
        """Drive each group's muscles through levels at times_s (s), linearly in between
        (OpenSim's PiecewiseLinearFunction); muscles of groups not given hold their last level."""
        times, levels = self._drive.profile(times_s, levels_by_group)
        self._batch.follow(times[None, :], levels[None, :, :])
        self._set_controls(actuator_controls)
        self._reads = None

    def advance(self, t_end_s: float) -> None:
        """Integrate to t_end_s; raise ReducedPlantFailure when the state becomes NaN."""
        self._batch.advance(t_end_s)
        self._reads = None
        if not self._batch.alive[0]:
            raise ReducedPlantFailure(f"reduced plant state became NaN or infinite before t={t_end_s:.3f} s")

    def observe(self) -> Observation:
        """Crank angle and forward velocity in the thesis convention."""
        q, u = self._batch.states[0, CRANK_Q], self._batch.states[0, CRANK_U]
        return Observation(time_s=self.time_s, crank_angle_rad=crank_angle_rad(float(q)),
                           crank_velocity_rad_s=-float(u))

    def record(self, controls: Mapping[str, float]) -> dict[str, float]:
        """The crank load actuator's control and the bushing's torque, forward-positive (N m); with a motor its
        torque, and with orthoses or a motor their power and every muscle's on the skeleton (W), as the OpenSim
        plant records them (fessim.exercises.cycling.equipment_power_w); the muscles' joint moments (N m)."""
        reduction = self.reduction
        q, u = float(self._batch.states[0, CRANK_Q]), float(self._batch.states[0, CRANK_U])
        signals = {"load_torque_n_m": controls.get(LOAD_ACTUATOR, 0.0) + reduction.damping_n_m_s_rad * u}
        motor = MOTOR_ACTUATOR in reduction.actuators
        if motor:
            signals["motor_torque_n_m"] = controls.get(MOTOR_ACTUATOR, 0.0)
        if reduction.coordinate_forces:
            signals["orthosis_power_w"] = sum(periodic(table, reduction.step_rad, q)[0]
                                              for table in reduction.coordinate_force) * u
        if motor or reduction.coordinate_forces:
            tendon_n = self._read().outputs[0, :, TENDON_FORCE_N]
            rates_m_rad = [millard.path_length(reduction.length, reduction.split, reduction.splits, m,
                                               reduction.step_rad, q)[1] for m in range(tendon_n.size)]
            signals["muscle_power_w"] = -float(np.dot(tendon_n, rates_m_rad)) * u
        if self._joint_moments:
            signals.update(zip(self._joint_moments.columns, self._read().joint_moments.tolist()))
        return signals

    def energetics(self) -> dict[str, float]:
        """The Umberger probes' rates of the current state, as the OpenSim plant reports them
        (fessim.sim.metabolics.EnergeticsRow; {} without metabolics_muscles). Read before the next apply."""
        if self._metabolics is None:
            return {}
        return dict(zip(self._metabolics.names, self._read().energetics.tolist()))

    def _read(self) -> StateReads:
        """What the loop reads of the current state and inputs (sim.reduced.reads), computed once."""
        if self._reads is None:
            self._reads = self._reader()
        return self._reads

    def activations(self) -> dict[str, float]:
        """Activation of every driven muscle, from the one read of this state (shared with the record and the
        energetics)."""
        return dict(zip(self._driven_names, self._read().activations.tolist()))

    def probe_inputs(self) -> dict[str, np.ndarray]:
        """Each Umberger 2010 metabolic probe of the model, as its computeProbeInputs returns it (W):
        [total, basal, one per muscle] by probe name (fessim.sim.metabolics reads these). Read before
        the next apply, as from the OpenSim plant: the inputs are those that drove the state."""
        return {name: values[0] for name, values in self._batch.probe_inputs().items()}

    def state_values(self) -> np.ndarray:
        """The full OpenSim state vector in state_labels order."""
        return self._batch.state_values(0)


class _ProbeColumns:
    """Where each metabolics muscle sits in the probes' values side by side (sim.reduced.energetics.probe_values;
    a probe's are [total, basal, muscles...]) and in the muscle table, the muscles' masses as the probes
    hold them, and the energetics columns' names (fessim.sim.metabolics.energetics_names)."""

    def __init__(self, reduction, tables, muscle_names):
        self.muscle_names = tuple(muscle_names)
        probes = {probe["name"]: probe for probe in reduction.probes}
        columns = dict(zip(tables.names, tables.column.tolist()))
        self._columns = np.array([[columns[name] + 2 + probes[name]["muscles"].index(m) for m in self.muscle_names]
                                  for name, _ in PROBES.values()])
        reported = probes[PROBES["metabolic"][0]]
        self.masses_kg = {m: reported["mass_kg"][reported["muscles"].index(m)] for m in self.muscle_names}
        self.names = energetics_names(self.muscle_names)
        self._muscle = np.array([reduction.muscle_names.index(m) for m in self.muscle_names])

    def reader_tables(self) -> tuple:
        """sim.reduced.reads.StateReader's energetics: the columns, the muscles' indices and their masses (kg)."""
        return self._columns, self._muscle, np.array([self.masses_kg[m] for m in self.muscle_names])
