"""The OpenSim plant: the only place that steps OpenSim.

It owns the model, the state and the integrator. Each control period it takes one stimulation per
muscle group, holds it constant on the group's muscles (one PrescribedController, one Constant per
muscle), integrates to the next control instant and reports the new state, or raises PlantFailure
with a one-line reason.
"""

from __future__ import annotations

import math
from typing import Callable, Mapping

import opensim as osim


class PlantFailure(RuntimeError):
    """OpenSim could not go on: assembly, integrator, NaN state or a broken constraint."""


class Plant:
    """Forward dynamics of an exercise model under piecewise-constant excitations.

    model: a built, not yet initialised OpenSim model.
    group_muscles: muscle names per stimulated group, e.g. {'RQ': ('rect_fem_r', 'vasti_r')}.
    accuracy: integrator accuracy (relative error per step).
    constraint_gap_m: distance by which the model's closing constraints are violated in a state.
    max_constraint_gap_m: above this the plant reports a broken constraint.
    extra_actuators: other actuators driven each step through apply(actuator_controls=...).
    check_fits: called on the assembled state; raises when the subject does not fit the equipment.

    After construction and each advance, `constraint_gap_m` holds the current state's gap (m).
    """

    def __init__(
        self,
        model: osim.Model,
        group_muscles: Mapping[str, tuple[str, ...]],
        accuracy: float,
        constraint_gap_m: Callable[[osim.Model, osim.State], float],
        max_constraint_gap_m: float = 1e-3,
        extra_actuators: tuple[str, ...] = (),
        check_fits: Callable[[osim.Model, osim.State], None] | None = None,
    ):
        self.model = model
        self.group_muscles = dict(group_muscles)
        self._constraint_gap_m = constraint_gap_m
        self.max_constraint_gap_m = max_constraint_gap_m
        self._controller = osim.PrescribedController()
        self._controller.setName("fes_stimulator")
        muscle_names = [m for muscles in self.group_muscles.values() for m in muscles]
        actuator_names = muscle_names + list(extra_actuators)
        for name in actuator_names:
            self._controller.addActuator(model.getActuators().get(name))
            self._controller.prescribeControlForActuator(name, osim.Constant(0.0))
        model.addController(self._controller)
        level = osim.Logger.getLevelString()
        osim.Logger.setLevelString("off")  # a failed assembly is reported once, by check_fits
        try:
            state = model.initSystem()
        except RuntimeError as error:
            raise PlantFailure(f"OpenSim could not assemble the model: {_first_line(error)}") from error
        finally:
            osim.Logger.setLevelString(level)
        if check_fits:
            check_fits(model, state)
        try:
            model.equilibrateMuscles(state)
        except RuntimeError as error:
            raise PlantFailure(f"OpenSim could not equilibrate the muscles: {_first_line(error)}") from error
        functions = self._controller.get_ControlFunctions()
        constants = [osim.Constant.safeDownCast(functions.get(i)) for i in range(functions.getSize())]
        self._excitation = dict(zip(actuator_names, constants))
        self._muscles = {name: model.getMuscles().get(name) for name in muscle_names}
        self.manager = osim.Manager(model)
        self.manager.setIntegratorAccuracy(accuracy)
        self.manager.initialize(state)
        self._control_instants_s: set[float] = set()
        self.constraint_gap_m = constraint_gap_m(model, state)

    @property
    def state(self) -> osim.State:
        return self.manager.getState()

    def apply(self, stimulation: Mapping[str, float],
              actuator_controls: Mapping[str, float] | None = None) -> None:
        """Hold each group's stimulation on its muscles, and each extra actuator's control
        (e.g. a crank load torque in N m), until the next step."""
        for group, level in stimulation.items():
            for muscle in self.group_muscles[group]:
                self._excitation[muscle].setValue(level)
        for actuator, control in (actuator_controls or {}).items():
            self._excitation[actuator].setValue(control)

    def advance(self, t_end_s: float) -> osim.State:
        """Integrate to t_end_s; raise PlantFailure when OpenSim fails or the state is unusable."""
        self._control_instants_s.add(t_end_s)
        try:
            state = self.manager.integrate(t_end_s)
        except RuntimeError as error:
            raise PlantFailure(f"OpenSim integrator failed at t={self.state.getTime():.3f} s: "
                               f"{_first_line(error)}") from error
        q = state.getQ()
        u = state.getU()
        values = [q.get(i) for i in range(q.size())] + [u.get(i) for i in range(u.size())]
        if not all(math.isfinite(v) for v in values):
            raise PlantFailure(f"state became NaN or infinite at t={t_end_s:.3f} s")
        self.constraint_gap_m = self._constraint_gap_m(self.model, state)
        if self.constraint_gap_m > self.max_constraint_gap_m:
            raise PlantFailure(f"constraint violated by {self.constraint_gap_m * 1000:.2f} mm at "
                               f"t={t_end_s:.3f} s (limit {self.max_constraint_gap_m * 1000:.2f} mm)")
        return state

    def activations(self) -> dict[str, float]:
        """Activation of every driven muscle in the current state."""
        return {name: muscle.getActivation(self.state) for name, muscle in self._muscles.items()}

    def states_table(self) -> osim.TimeSeriesTable:
        """The states at the start and at every control instant so far, for a .sto file.

        The Manager records every integrator step (about six per control step on the cycling
        model); the control instants are enough to replay the run and keep the file small.
        """
        every_step = self.manager.getStatesTable()
        times_s = every_step.getIndependentColumn()
        instants = []  # row indices: the first row, then the first row at each control instant
        for index, time_s in enumerate(times_s):
            if not instants or (time_s in self._control_instants_s and time_s > times_s[instants[-1]]):
                instants.append(index)
        table = osim.TimeSeriesTable()
        table.setColumnLabels(every_step.getColumnLabels())
        for index in instants:
            table.appendRow(times_s[index], every_step.getRowAtIndex(index))
        for key in set(every_step.getTableMetaDataKeys()) - {"nRows", "nColumns"}:
            table.addTableMetaDataString(key, every_step.getTableMetaDataAsString(key))
        table.addTableMetaDataString("nRows", str(table.getNumRows()))
        table.addTableMetaDataString("nColumns", str(table.getNumColumns() + 1))  # time included
        return table


def _first_line(error: BaseException) -> str:
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__
