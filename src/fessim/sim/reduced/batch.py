"""N independent reduced plants of one model, stepped together in one compiled call."""

from __future__ import annotations

import math

import numpy as np

import fessim.sim.reduced.millard as millard
from fessim.sim.reduced.dynamics import CRANK_Q, CRANK_U, FIRST_FIBRE
from fessim.sim.reduced.energetics import ProbeTables, probe_inputs, probe_tables
from fessim.sim.reduced.equilibrium import static_fibre_lengths
from fessim.sim.reduced import integration
from fessim.sim.reduced.integration import DEFAULT_STEP_S, METHODS, advance_batch
from fessim.sim.reduced.outputs import activations_now, full_state, muscle_outputs
from fessim.sim.reduced.reduction import Reduction


def kernel_tables(reduction: Reduction) -> tuple:
    """The tuple of tables sim.reduced.dynamics.stage unpacks; its position-dependent generalised force is
    gravity's and the coordinate forces' (Hermite tables add as they are linear in their nodes)."""
    position_n_m = reduction.gravity + reduction.coordinate_force.sum(axis=0) if reduction.coordinate_forces \
        else reduction.gravity
    return (reduction.step_rad, reduction.inertia, reduction.inertia_rate, position_n_m, reduction.length,
            reduction.split, reduction.splits, reduction.parameters, reduction.curves, reduction.curve_index,
            reduction.curve_x0, reduction.curve_dx, reduction.damping_n_m_s_rad)


def _label_index(labels: list[str], suffix: str) -> int:
    """Index of the state label ending in suffix, or -1."""
    return next((i for i, label in enumerate(labels) if label.endswith(suffix)), -1)


class ReducedBatch:
    """N plants from the reduction's initial state, at one common time.

    states (N, 2 + 2M): [q, q', fibre lengths, activation states] per plant (sim.reduced.dynamics).
    Inputs are per plant and muscle: `hold(levels)` (N, M) holds each level over the coming period,
    `follow(times_s, levels)` ((N, K), (N, M, K)) drives piecewise linearly; `actuator_n_m` (N,) is
    the actuators' generalised force on the crank coordinate. `alive` (N,) turns False for a
    plant whose state became NaN (it then stays as it was).
    method: "ark" (the default), "ark4", "ark3" or "rk4" (sim.reduced.integration; None: its DEFAULT_METHOD);
    step_s: the method's largest step (s), None: its default.
    """

    def __init__(self, reduction: Reduction, plants: int, step_s: float | None = None, method: str | None = None):
        method = integration.DEFAULT_METHOD if method is None else method
        if method not in METHODS:
            raise ValueError(f"method: {method!r} is not one of {', '.join(METHODS)}")
        self.reduction = reduction
        self.method = method
        self.step_s = DEFAULT_STEP_S[method] if step_s is None else step_s
        self.tables = kernel_tables(reduction)
        muscles = len(reduction.muscle_names)
        labels = reduction.state_labels
        self._crank_value = _label_index(labels, f"/{reduction.crank_name}/value")
        self._crank_speed = _label_index(labels, f"/{reduction.crank_name}/speed")
        def indices(suffix: str, names: list[str]) -> np.ndarray:
            return np.array([_label_index(labels, f"/{name}/{suffix}") for name in names], dtype=np.int64)

        self._fibre = indices("fiber_length", reduction.muscle_names)
        self._activation = indices("activation", reduction.muscle_names)
        self._coordinate_value = indices("value", reduction.coordinate_names)
        self._coordinate_speed = indices("speed", reduction.coordinate_names)
        initial = np.zeros(2 + 2 * muscles)
        initial[CRANK_Q] = reduction.initial_state[self._crank_value]
        initial[CRANK_U] = reduction.initial_state[self._crank_speed]
        for m in range(muscles):
            if self._fibre[m] >= 0:  # elastic tendon
                initial[FIRST_FIBRE + m] = reduction.initial_state[self._fibre[m]]
            if self._activation[m] >= 0:
                initial[FIRST_FIBRE + muscles + m] = reduction.initial_state[self._activation[m]]
        self.initial = initial
        self.states = np.tile(initial, (plants, 1))
        self.time_s = reduction.initial_time_s
        self.guesses = np.zeros((plants, muscles))  # each muscle's Newton start (sim.reduced.dynamics.stage)
        self.guess_rates = np.zeros((plants, muscles))
        self.guess_time_s = np.full(plants, math.nan)  # NaN: no solve yet, so no rate
        self.alive = np.ones(plants, dtype=bool)
        self.actuator_n_m = np.zeros(plants)
        self._probe_tables: ProbeTables | None = None
        self.hold(np.zeros((plants, muscles)))

    @property
    def plants(self) -> int:
        return self.states.shape[0]

    def reset(self, plants, crank_angle_rad: float | None = None) -> None:
        """Put the given plants (indices or a boolean mask) back in the initial state, alive; with
        crank_angle_rad (thesis convention), the crank turned forward to it from the initial angle,
        at rest, its muscles equilibrated there (as fessim.exercises.crank_pose with OpenSim's
        equilibrateMuscles). The batch's clock goes on (the dynamics depend on time only through
        the inputs)."""
        state = self.initial.copy()
        if crank_angle_rad is not None:
            start_q = self.initial[CRANK_Q]
            state[CRANK_Q] = start_q - (crank_angle_rad + start_q) % (2 * math.pi)
            state[CRANK_U] = 0.0
            muscles = len(self.reduction.muscle_names)
            parameters = self.reduction.parameters
            # the activations equilibrateMuscles sees: the states', or a bypassed muscle's zero input
            activations = np.where(parameters[:, millard.BYPASS] > 0.5, 0.0, state[FIRST_FIBRE + muscles:])
            r = self.reduction
            state[FIRST_FIBRE:FIRST_FIBRE + muscles] = static_fibre_lengths(
                state[CRANK_Q], activations, r.length, r.split, r.splits, r.step_rad, r.parameters, r.curves,
                r.curve_index, r.curve_x0, r.curve_dx)
        self.states[plants] = state
        self.guesses[plants] = 0.0
        self.guess_rates[plants] = 0.0
        self.guess_time_s[plants] = math.nan
        self.alive[plants] = True

    def crank_angle_rad(self) -> np.ndarray:
        """Each plant's crank angle, thesis convention: 0 = right pedal up, forward, [0, 2 pi)."""
        angle = np.mod(-self.states[:, CRANK_Q], 2 * math.pi)
        return np.where(angle >= 2 * math.pi, 0.0, angle)

    def crank_velocity_rad_s(self) -> np.ndarray:
        """Each plant's forward crank velocity (rad/s)."""
        return -self.states[:, CRANK_U]

    def hold(self, levels: np.ndarray) -> None:
        """Hold each muscle's input (N, M) constant until the next advance."""
        levels = np.asarray(levels, dtype=float)
        self.times_s = np.zeros((self.plants, 1))
        self.levels = levels.reshape(self.plants, -1, 1).copy()

    def follow(self, times_s: np.ndarray, levels: np.ndarray) -> None:
        """Drive each muscle piecewise linearly through levels (N, M, K) at times_s (N, K)."""
        self.times_s = np.ascontiguousarray(times_s, dtype=float)
        self.levels = np.ascontiguousarray(levels, dtype=float)

    def advance(self, t_end_s: float) -> None:
        """Integrate every live plant to t_end_s in steps of at most step_s that land on t_end_s and
        on each breakpoint of the drive in between (the plants share one clock: the first plant's
        profile times are taken for all), where an input's slope changes."""
        marks_s = [*(t for t in self.times_s[0].tolist() if self.time_s < t < t_end_s), t_end_s]
        advance_batch(self.states, self.time_s, np.array(marks_s), self.step_s, METHODS[self.method], self.tables,
                      self.times_s, self.levels, self.actuator_n_m, self.guesses, self.guess_rates, self.guess_time_s,
                      self.alive)
        self.time_s = t_end_s

    def activations(self) -> np.ndarray:
        """Activation of every muscle as it acts (N, M): the input or the state, clamped to [a_min, 1]."""
        return activations_now(self.states, self.time_s, self.times_s, self.levels, self.reduction.parameters)

    def muscle_outputs(self) -> np.ndarray:
        """Each muscle's quantities now (N, M, sim.reduced.outputs.OUTPUTS), as OpenSim reports them."""
        return muscle_outputs(self.states, self.time_s, self.tables, self.times_s, self.levels, self.guesses)

    @property
    def probe_tables(self) -> ProbeTables:
        """The reduction's probes, packed at the first read (sim.reduced.energetics)."""
        if self._probe_tables is None:
            r = self.reduction
            self._probe_tables = probe_tables(r.probes, r.muscle_names, r.parameters)
        return self._probe_tables

    def probe_inputs(self, outputs: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Each Umberger 2010 probe's computeProbeInputs now (W), per plant (N, ...), by probe name;
        outputs: muscle_outputs() when the caller already has them."""
        return probe_inputs(self.probe_tables, self.muscle_outputs() if outputs is None else outputs)

    def state_values(self, i: int = 0) -> np.ndarray:
        """Plant i's full OpenSim state vector (reduction.state_labels order): coordinates and
        speeds rebuilt from the crank by the sampled tables, muscle states from the kernel."""
        r = self.reduction
        return full_state(self.states[i], r.initial_state, r.coordinates, r.step_rad, r.crank_index,
                          self._coordinate_value, self._coordinate_speed, self._fibre, self._activation)
