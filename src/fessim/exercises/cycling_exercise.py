"""FES cycling on the tricycle (thesis chapter 5) as an Exercise: its defaults and the loop's hooks.

The model and its sensors are in fessim.exercises.cycling; this class imports them (and OpenSim)
only when asked for the model's facts, so its defaults need no OpenSim.
"""

from __future__ import annotations

from fessim.analysis.costs import stimulation_cost, velocity_error_rad_s
from fessim.controllers.contract import Observation
from fessim.controllers.groups import MuscleGroup
from fessim.controllers.presets import PRESETS
from fessim.exercises.base import Exercise
from fessim.exercises.machines import TRICYCLES
from fessim.exercises.presentation import BOTH_LEGS_STIMULATION_PANELS, SummaryTable, cell, window_span


def _model():
    from fessim.exercises import cycling

    return cycling


def _machine_resistance(scenario):
    """equipment.resistance's torque (forward-positive N m) as a function of the crank velocity (rad/s): the
    ergometer's brake, the trike's rolling and drivetrain losses for this rider's mass, or none."""
    cycling = _model()
    equipment = scenario.equipment
    if equipment.resistance == "ergometer":
        return cycling.ErgometerResistance(equipment.resistance_n_m, equipment.resistance_w).torque_at_n_m
    if not equipment.resistance:
        return lambda crank_velocity_rad_s: 0.0
    if scenario.subject.model:
        from fessim.exercises.subject_fit import subject_mass_kg

        rider_kg = subject_mass_kg(scenario.subject.model)
    else:
        from fessim.exercises.subjects import default_mass_kg

        rider_kg = scenario.subject.mass_kg or default_mass_kg(
            scenario.subject.height_m, cycling.BASE_HEIGHT_M, cycling.BASE_BODY_MASS_KG)
    resistance = cycling.RESISTANCES[equipment.resistance]
    return lambda crank_velocity_rad_s: resistance.torque_n_m(rider_kg, crank_velocity_rad_s)


def _fitted(subject_model: str | None):
    """A participant's model fitted to the tricycle (subject.model), or None for the scaled base model."""
    if subject_model is None:
        return None
    from fessim.exercises.subject_fit import fitted_subject

    return fitted_subject(subject_model)


def _orthosis(spec) -> tuple[float, float, float] | None:
    """An equipment.knee_orthosis table as TricycleOptions takes it."""
    return None if spec is None else (spec.max_torque_n_m, spec.start_deg, spec.range_deg)


class Cycling(Exercise):
    """The tricycle of section 5.1: the thesis's step from 200 to 300 deg/s at 20 s, 30 s, QH-Manual;
    the steady-state windows t1 = 14-19 s and t2 = 24-29 s of section 5.3 (energetics over t1)."""

    name = "cycling"
    duration_s = 30.0
    accuracy = 1e-4  # the thesis's (OpenSim's default) integrator settings, for every integrator but RK3
    # Runge-Kutta 3 (the default) is limited by the elastic tendons' stability, not by its error
    # control (bench/bench_speed_levers.py, 30 s against a Runge-Kutta-Merson 1e-6 reference): at
    # accuracy 3e-3 with steps of at most 2.5 ms (8 per 20 ms control period) it ran 1.5-1.8x faster
    # than the thesis's Merson 1e-4 and 1.1-1.25x faster than RK3 at 1e-4, its crank velocity
    # 0.33 / 0.55 / 0.02 deg/s RMS off and every section 5.3 metric within 0.70 / 0.57 / 0.08 %
    # (qh-manual / qhg-pi / qhg-pi-osc). Steps of 2.86 ms put a metric 2.4 % off under qhg-pi;
    # accuracy 1e-3 without a step bound 3-4 %.
    integrator_settings = {"runge-kutta-3": {"accuracy": 3e-3, "max_step_s": 0.0025}}
    default_controller = "qh-manual"
    reference = {"kind": "step", "initial_velocity_deg_s": 200.0, "final_velocity_deg_s": 300.0,
                 "change_time_s": 20.0, "ramp_end_time_s": 22.0}
    metric_windows_s = {"t1": (14.0, 19.0), "t2": (24.0, 29.0)}
    energetics_window = "t1"
    degrees_of_freedom = 1  # hips, knees and crank, less the two pedal constraints' four equations
    reduced_coordinate = "crankSetToGround"  # fessim.exercises.cycling.CRANK_COORDINATE
    phase_field = "crank_angle_rad"
    velocity_field = "crank_velocity_rad_s"
    observation_type = Observation
    presets = PRESETS
    compare_colour = "tab:blue"
    equipment_presets = tuple(TRICYCLES)
    # gait10dof18musc's knee angle is negative in flexion: a positive knee moment extends the knee
    joint_moments = {"knee_moment_r_n_m": "knee_angle_r", "knee_moment_l_n_m": "knee_angle_l"}
    _resistance_made = None  # (the last scenario asked for, its machine's resistance): _resistance

    @property
    def groups(self) -> tuple[str, ...]:
        return _model().ALL_GROUPS

    @property
    def extra_actuators(self) -> tuple[str, ...]:
        return (_model().LOAD_ACTUATOR,)

    @property
    def equipment_bodies(self) -> tuple[str, ...]:
        return _model().EQUIPMENT_BODIES

    def actuators(self, scenario) -> tuple[str, ...]:
        """The crank load's actuator, and the motor's with equipment.motor."""
        return (*self.extra_actuators, *((_model().MOTOR_ACTUATOR,) if scenario.equipment.motor else ()))

    def build_model(self, scenario):
        cycling = _model()
        return cycling.build_tricycle(cycling.TricycleOptions(
            rigid_tendons=scenario.simulation.rigid_tendons,
            rigid_tendon_muscles=scenario.simulation.rigid_tendon_muscles,
            drivetrain_inertia_kg_m2=scenario.equipment.drivetrain_inertia_kg_m2,
            tricycle=scenario.equipment.tricycle,
            height_m=scenario.subject.height_m, mass_kg=scenario.subject.mass_kg,
            bushing_damping_n_m_s_rad=scenario.environment.load.bushing_damping_n_m_s_rad,
            flywheel_inertia_kg_m2=scenario.equipment.flywheel_inertia_kg_m2,
            rider=scenario.subject.preset, knee_orthosis=_orthosis(scenario.equipment.knee_orthosis),
            motor=scenario.equipment.motor is not None),
            _fitted(scenario.subject.model))

    def group_muscles(self, group: str) -> tuple[str, ...]:
        return _model().group_muscles(group)

    def observe(self, model, state):
        return _model().observe(model, state)

    def constraint_gap_m(self, model, state) -> float:
        return _model().pedal_gap_m(model, state)

    def check_fits(self, model, state) -> None:
        _model().check_feet_reach_pedals(model, state)

    def actuator_controls(self, truth, fsc, environment, scenario) -> dict[str, float]:
        """The crank actuators' torques (forward-positive N m): the load's, the environment's load and the
        machine's own resistance (equipment.resistance: the trike's, or the ergometer's brake); the motor's
        (equipment.motor, environment.motor) from the crank velocity and that resistance, the bushing's included."""
        cycling = _model()
        velocity_rad_s = truth.crank_velocity_rad_s
        torque_n_m = environment.load.actuator_torque_n_m(velocity_rad_s) + self._resistance(scenario)(velocity_rad_s)
        if environment.motor is None:
            return {cycling.LOAD_ACTUATOR: torque_n_m}
        bushing_n_m = -scenario.environment.load.bushing_damping_n_m_s_rad * velocity_rad_s
        return {cycling.LOAD_ACTUATOR: torque_n_m, cycling.MOTOR_ACTUATOR:
                environment.motor.torque_n_m(velocity_rad_s, torque_n_m + bushing_n_m)}

    def _resistance(self, scenario):
        """The machine's own resistance of this scenario (forward-positive N m) as a function of the crank velocity
        (rad/s), made once for the scenario the loop asks for again every step."""
        made = self._resistance_made
        if made is None or made[0] is not scenario:
            made = self._resistance_made = (scenario, _machine_resistance(scenario))
        return made[1]

    def record(self, model, state, controls) -> dict[str, float]:
        """load_torque_n_m; with a motor motor_torque_n_m (forward-positive N m); with orthoses or a motor, their
        power and the muscles' (cycling.equipment_power_w)."""
        cycling = _model()
        signals = {"load_torque_n_m": controls[cycling.LOAD_ACTUATOR] + cycling.bushing_torque_n_m(model, state)}
        if cycling.MOTOR_ACTUATOR in controls:
            signals["motor_torque_n_m"] = controls[cycling.MOTOR_ACTUATOR]
        return {**signals, **cycling.equipment_power_w(model, state)}

    def metrics(self, trace) -> dict[str, float]:
        """Section 5.3's measures, and the equipment's and the muscles' work (fessim.analysis.equipment_work)."""
        from fessim.analysis.equipment_work import equipment_metrics
        from fessim.analysis.metrics import cycling_metrics

        window = self.energetics_window
        return {**cycling_metrics(trace, self.metric_windows_s, window),
                **equipment_metrics(trace, self.metric_windows_s[window], window)}

    def plot(self, trace, path, title: str = "") -> None:
        from fessim.analysis.figures import plot_cycling_run

        plot_cycling_run(trace, path, title)

    def summary(self, metrics) -> list[SummaryTable]:
        """Section 5.3's measures (in deg/s, rad/s and rpm), stimulation per muscle group, then the session's
        cadence, crank power, work, power decline, charge and peak knee moment."""
        rows = [("rise time (s)", cell(metrics, "rise_time_s"), "", "")]
        measures = [("overshoot", "overshoot")]
        for window, span_s in self.metric_windows_s.items():
            measures += [(f"{window} mean velocity ({window_span(span_s)})", f"{window}_mean_velocity"),
                         (f"{window} max error", f"{window}_max_error"), (f"{window} RMSE", f"{window}_rmse")]
        rows += [(label, *(cell(metrics, f"{key}_{unit}") for unit in ("deg_s", "rad_s", "rpm")))
                 for label, key in measures]
        tracking = SummaryTable("tracking", ("measure", "deg/s", "rad/s", "rpm"), tuple(rows),
                                right_aligned=("deg/s", "rad/s", "rpm"))
        groups = [key.removeprefix("stim_mean_") for key in metrics if key.startswith("stim_mean_")]
        stimulation = SummaryTable("stimulation (0-1)", ("group", "average", "nonzero average"), tuple(
            (group if MuscleGroup.parse(group).side else f"{group} (both legs)",
             cell(metrics, f"stim_mean_{group}"), cell(metrics, f"stim_nonzero_mean_{group}")) for group in groups))
        session = SummaryTable("session", ("measure", "value"), tuple((label, cell(metrics, key)) for key, label in (
            ("mean_cadence_rpm", "mean cadence (rpm)"), ("mean_power_w", "mean crank power (W)"),
            ("work_kj", "work (kJ)"), ("power_70_percent_time_s", "power below 70 % of minute 1 after (s)"),
            ("charge_mc", "charge, all channels (mC)"), ("motor_work_per_turn_j", "motor work per turn (J)"),
            ("orthosis_work_per_turn_j", "knee orthoses' work per turn (J)"),
            ("orthosis_positive_work_per_turn_j", "knee orthoses' returned work per turn (J)"),
            ("muscle_work_per_turn_j", "muscles' work per turn (J)"),
            ("peak_knee_moment_n_m", "peak knee moment, muscles (N m)")) if key in metrics), right_aligned=("value",))
        return [tracking, stimulation, session]

    def report_sections(self) -> dict[str, tuple[tuple[str, str], ...]]:
        """Figure 5.8's tracking measures, stimulation and energetics over the energetics window; the session's."""
        window = self.energetics_window
        return {
            "performance": (("t1_max_error_deg_s", "maximum error t1 (deg/s)"),
                            ("t2_max_error_deg_s", "maximum error t2 (deg/s)"),
                            ("t1_rmse_rad_s", "RMSE t1 (rad/s)"), ("t2_rmse_rad_s", "RMSE t2 (rad/s)"),
                            ("rise_time_s", "rise time (s)"), ("overshoot_deg_s", "overshoot (deg/s)")),
            "stimulation": BOTH_LEGS_STIMULATION_PANELS,
            "energetics": ((f"{window}_metabolic_rate_w_kg", f"metabolic rate {window} (W/kg muscle)"),
                           (f"{window}_work_rate_w_kg", f"work rate {window} (W/kg muscle)"),
                           (f"{window}_efficiency_percent", f"efficiency {window} (%)")),
            "session": (("mean_cadence_rpm", "mean cadence (rpm)"), ("mean_power_w", "mean crank power (W)"),
                        ("work_kj", "work (kJ)"), ("power_70_percent_time_s", "power below 70 % of minute 1 (s)"),
                        ("charge_mc", "charge, all channels (mC)"),
                        ("peak_knee_moment_n_m", "peak knee moment, muscles (N m)")),
        }

    def step_reward(self, transition, velocity_weight: float, stimulation_weight: float) -> float:
        """-(velocity_weight |reference - crank velocity| + the stimulation cost), the velocity after
        the step: minus `velocity-error` per sample (fessim.envs.rewards)."""
        stimulation = stimulation_cost(stimulation_weight, transition.stimulation)
        if transition.after is None:
            return -(velocity_weight * abs(transition.reference_rad_s) * (transition.remaining_steps + 1) + stimulation)
        error_rad_s = velocity_error_rad_s(transition.reference_rad_s, transition.after.crank_velocity_rad_s)
        return -(velocity_weight * error_rad_s + stimulation)

    def initial_pose(self, phase_angle_deg: float):
        """The crank turned to that angle (thesis convention), the legs following it."""
        from fessim.exercises.crank_pose import crank_turned_to

        return crank_turned_to(phase_angle_deg)
