"""Controllers based on attractor dynamics for FES rowing (sections 2.4, 6.2.2-6.2.4).

After Schoner and Santos (2001): a control layer of three neurons (initial i, Hopf h, target t)
chooses the movement, a timing layer produces it:

    control layer, Matsuoka neurons (Table 6.2), k = i, h, t:
        t_r dx_k/dt = -x_k - beta v_k + S_k   (- w u_i - w u_t for the Hopf neuron, S_h = 1)
        u_k = max(0, x_k),   t_a dv_k/dt = -v_k + u_k
    timing layer (eq 2.22-2.23, eq 6.11-6.12 with the amplitude m), r^2 = x^2 + y^2:
        dx/dt = -a u_i (x - x_i) + u_h (b (m - r^2) x - omega y) - a u_t (x - x_t)
        dy/dt = -a u_i y         + u_h (b (m - r^2) y + omega x) - a u_t y

The attractors are x_i = -0.1 (Catch) and x_t = +0.1 (Handle Pull), low levels that hold the
seat; the Hopf oscillator (amplitude sqrt(m), m = 1 unless amplitude control) rows. x is the
muscle command: x > 0 stimulates the quadriceps, x < 0 the hamstrings. |u_k| = u_k since u_k >= 0.

How it fits the law + FSC contract: the law integrates both layers together and returns x; the
RowingFSC with routing 'sign' maps the sign of x to Q / H and tracks the four stroke states. The
state sets the goal, Handle Pull in Drive and Handle Pull, Catch in Recovery and Catch, which
selects the inputs S_i, S_t (eq 6.5-6.8 or 6.15-6.18) and the seat error of eq 6.9; the Handle
Pull state drives the arm pull. The law reads the FSC given to `follow(fsc)` and has it decide the
state for the current observation before integrating, so the goal has no one-step lag.

The layers are advanced over each control period by `substeps` RK4 steps with the observation
held (zero-order hold). The fastest rates are 1/t_r = 10 1/s and a u = 8.32 1/s, far inside RK4's
stability limit at 5 ms; t_a = 20 s is a slow mode and makes nothing stiff. RK4 rather than Euler
because Euler's spiral error on the oscillator (amplitude gain sqrt(1 + (omega h)^2) per step)
would shift the phase of x, which decides the muscle switching; the cost is negligible.

omega_ref is a parameter of the law (Table 6.3, tuned by GA like a, b, q), not the loop's
reference: `step` ignores reference_rad_s. A rowing scenario passes the preset's omega_ref as its
reference so that the trace's reference column shows it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from fessim.controllers.contract import CONTROL_PERIOD_S, RowingObservation
from fessim.controllers.rowing_fsc import RowingFSC

INPUT_FORMS = ("seat", "normalized")
Frequency = Callable[[float, float], float]  # (x, y) -> omega, rad/s
Amplitude = Callable[[float], float]  # x -> m


def tanh_switch(distance: float) -> float:
    """1 - (tanh(10 d) + 1) / 2: 0 for d >> 0.1, 1 for d << -0.1, 0.5 at d = 0 (eq 2.30)."""
    return 1.0 - (math.tanh(10.0 * distance) + 1.0) / 2.0


def seat_inputs(seat_m: float, seeks_handle_pull: bool, seat_catch_m: float,
                seat_handle_pull_m: float) -> tuple[float, float]:
    """(S_i, S_t) of eq 6.5-6.8 from the seat position s, m.

    To Handle Pull: S_i = 0, S_t = 1 - (tanh(10 (s - 0.7 s_hp)) + 1) / 2 (0 at Catch, 0.60 at s_hp).
    To Catch: S_i = 1 - (tanh(10 (0.7 s_c - s)) + 1) / 2 (0 at Handle Pull, 0.85 at s_c), S_t = 0.
    """
    if seeks_handle_pull:
        return 0.0, tanh_switch(seat_m - 0.7 * seat_handle_pull_m)
    return tanh_switch(0.7 * seat_catch_m - seat_m), 0.0


def normalized_inputs(seat_normalized: float, seeks_handle_pull: bool) -> tuple[float, float]:
    """(S_i, S_t) of eq 6.15-6.18 from s_n of eq 6.1 (+1 at Catch, -1 at Handle Pull)."""
    if seeks_handle_pull:
        return 0.0, tanh_switch(seat_normalized - 0.7 * -1.0)
    return tanh_switch(0.7 * 1.0 - seat_normalized), 0.0


def feedback_frequency_rad_s(omega_ref_rad_s: float, q: float, seat_error_m: float, x: float) -> float:
    """omega = (1 - q e x) omega_ref (eq 6.9), e = s - goal position, m; q: 1/m.

    While the seat rows towards its goal with the right muscles (e x > 0) the oscillator slows
    down and keeps x high; with the wrong sign of x it speeds up.
    """
    return (1.0 - q * seat_error_m * x) * omega_ref_rad_s


def coupled_frequency_rad_s(omega_ref_rad_s: float, a_c1: float, motion_angle_rad: float,
                            x: float, y: float) -> float:
    """omega = omega_ref + a_c1 sin(theta_m - theta_c1), theta_c1 = atan2(y, x) (eq 6.13-6.14).

    Faster when the motion leads the oscillator, slower when it lags.
    """
    return omega_ref_rad_s + a_c1 * math.sin(motion_angle_rad - math.atan2(y, x))


def hopf_m(motion_rate_rad_s: float, omega_ref_rad_s: float, x: float) -> float:
    """m = max(1 - (dtheta_m/dt - omega_ref) |1 - x|, 0) (eq 6.10); amplitude sqrt(m).

    Above 1 while the motion is slower than omega_ref (e.g. stuck at Handle Pull), below 1 when
    faster, 1 when on time.
    """
    return max(1.0 - (motion_rate_rad_s - omega_ref_rad_s) * abs(1.0 - x), 0.0)


@dataclass(frozen=True)
class ControlLayer:
    """The Matsuoka neurons of Table 6.2, with the thesis's values.

    s_h: Hopf neuron input (always on); w: inhibition of the Hopf neuron by the other two;
    t_r_s: rise time constant, s; t_a_s: adaptation time constant, s; beta: adaptation gain.
    """

    s_h: float = 1.0
    w: float = 1.0
    t_r_s: float = 0.1
    t_a_s: float = 20.0
    beta: float = 0.009

    def rest_state(self) -> list[float]:
        """(x_i, x_h, x_t, v_i, v_h, v_t) at equilibrium with S_i = 1, S_t = 0: u = [1, 0, 0] nearly."""
        x_i = 1.0 / (1.0 + self.beta)
        x_h = max(0.0, self.s_h - self.w * x_i) / (1.0 + self.beta)
        return [x_i, x_h, 0.0, x_i, x_h, 0.0]

    def rates(self, neurons: list[float], s_i: float, s_t: float) -> list[float]:
        """Time derivatives of (x_i, x_h, x_t, v_i, v_h, v_t), 1/s."""
        x_i, x_h, x_t, v_i, v_h, v_t = neurons
        u_i, u_h, u_t = max(0.0, x_i), max(0.0, x_h), max(0.0, x_t)
        return [
            (-x_i - self.beta * v_i + s_i) / self.t_r_s,
            (-x_h - self.w * u_i - self.w * u_t - self.beta * v_h + self.s_h) / self.t_r_s,
            (-x_t - self.beta * v_t + s_t) / self.t_r_s,
            (-v_i + u_i) / self.t_a_s,
            (-v_h + u_h) / self.t_a_s,
            (-v_t + u_t) / self.t_a_s,
        ]


def rk4_step(rates: Callable[[list[float]], list[float]], z: list[float], h_s: float) -> list[float]:
    """One classical Runge-Kutta step of size h."""
    k1 = rates(z)
    k2 = rates([zi + 0.5 * h_s * ki for zi, ki in zip(z, k1)])
    k3 = rates([zi + 0.5 * h_s * ki for zi, ki in zip(z, k2)])
    k4 = rates([zi + h_s * ki for zi, ki in zip(z, k3)])
    return [zi + h_s / 6.0 * (a + 2.0 * b + 2.0 * c + d) for zi, a, b, c, d in zip(z, k1, k2, k3, k4)]


@dataclass
class AttractorDynamics:
    """Control and timing layers as one ODE system, z = (x_i, x_h, x_t, v_i, v_h, v_t, x, y).

    a: attractor gain, 1/s; b: Hopf gain, 1/s; x_initial, x_target: the attractors.
    Starts at rest on the initial attractor: u = [1, 0, 0], (x, y) = (x_initial, 0).
    """

    a: float = 8.32
    b: float = 1.34
    x_initial: float = -0.1
    x_target: float = 0.1
    layer: ControlLayer = field(default_factory=ControlLayer)
    z: list[float] = field(init=False)

    def __post_init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.z = [*self.layer.rest_state(), self.x_initial, 0.0]

    @property
    def x(self) -> float:
        return self.z[6]

    @property
    def y(self) -> float:
        return self.z[7]

    @property
    def activities(self) -> tuple[float, float, float]:
        """(u_i, u_h, u_t), the neuron activities."""
        return max(0.0, self.z[0]), max(0.0, self.z[1]), max(0.0, self.z[2])

    def rates(self, z: list[float], s_i: float, s_t: float, frequency: Frequency,
              amplitude: Amplitude) -> list[float]:
        """dz/dt, 1/s."""
        u_i, u_h, u_t = max(0.0, z[0]), max(0.0, z[1]), max(0.0, z[2])
        x, y = z[6], z[7]
        omega_rad_s = frequency(x, y)
        radial = self.b * (amplitude(x) - x * x - y * y)
        return [
            *self.layer.rates(z[:6], s_i, s_t),
            -self.a * u_i * (x - self.x_initial) + u_h * (radial * x - omega_rad_s * y)
            - self.a * u_t * (x - self.x_target),
            -self.a * u_i * y + u_h * (radial * y + omega_rad_s * x) - self.a * u_t * y,
        ]

    def advance(self, duration_s: float, s_i: float, s_t: float, frequency: Frequency,
                amplitude: Amplitude, substeps: int) -> None:
        """Integrate over duration with the inputs held, in `substeps` RK4 steps."""
        h_s = duration_s / substeps
        for _ in range(substeps):
            self.z = rk4_step(lambda z: self.rates(z, s_i, s_t, frequency, amplitude), self.z, h_s)


def unit_amplitude(x: float) -> float:
    """m = 1: the Hopf oscillator of amplitude 1 (no amplitude control)."""
    return 1.0


@dataclass(kw_only=True)
class _AttractorLaw:
    """What ATT and ATT+OSC share; subclasses choose the Hopf frequency."""

    a: float = 8.32
    b: float = 1.34
    omega_ref_rad_s: float = 2.33
    amplitude_control: bool = False
    inputs: str = "seat"
    substeps: int = 4
    control_period_s: float = CONTROL_PERIOD_S
    dynamics: AttractorDynamics = field(init=False)
    fsc: RowingFSC | None = field(default=None, init=False, repr=False)
    motion_rate_rad_s: float = field(init=False)
    input_s_i: float = field(init=False)
    input_s_t: float = field(init=False)
    _motion_angle_rad: float = field(init=False, repr=False)
    _motion_time_s: float = field(init=False, repr=False)
    _frequency: Frequency = field(init=False, repr=False)
    _amplitude: Amplitude = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("a", "b", "omega_ref_rad_s", "control_period_s"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.inputs not in INPUT_FORMS:
            raise ValueError(f"inputs must be one of {', '.join(INPUT_FORMS)}, got {self.inputs!r}")
        if not isinstance(self.substeps, int) or self.substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {self.substeps}")
        self.dynamics = AttractorDynamics(a=self.a, b=self.b)
        self._start(motion_angle_rad=0.0, time_s=0.0)

    def follow(self, fsc: RowingFSC) -> None:
        """Take the stroke state and the Catch / Handle Pull seat positions from this FSC."""
        if fsc.routing != "sign":
            raise ValueError(f"an attractor law needs the FSC's 'sign' routing, got {fsc.routing!r}")
        self.fsc = fsc

    def frequency(self, observation: RowingObservation, seat_error_m: float) -> Frequency:
        """The Hopf frequency omega(x, y) for this control period, rad/s."""
        raise NotImplementedError

    def reset(self, observation: RowingObservation) -> None:
        if self.fsc is None:
            raise RuntimeError("call follow(fsc) with the rowing FSC before reset()")
        self._start(observation.motion_angle_rad, observation.time_s)

    def step(self, t_s: float, observation: RowingObservation, reference_rad_s: float) -> float:
        """Advance both layers by one control period; return x (> 0 quadriceps, < 0 hamstrings)."""
        if self.fsc is None:
            raise RuntimeError("call follow(fsc) with the rowing FSC before step()")
        fsc = self.fsc
        fsc.update(observation)
        self._observe_motion_rate(observation)
        seat_m = observation.seat_position_m
        seeks_handle_pull = fsc.seeks_handle_pull
        if self.inputs == "seat":
            self.input_s_i, self.input_s_t = seat_inputs(
                seat_m, seeks_handle_pull, fsc.seat_catch_m, fsc.seat_handle_pull_m)
        else:
            self.input_s_i, self.input_s_t = normalized_inputs(fsc.seat_normalized(seat_m), seeks_handle_pull)
        goal_m = fsc.seat_handle_pull_m if seeks_handle_pull else fsc.seat_catch_m
        self._frequency = self.frequency(observation, seat_m - goal_m)
        if self.amplitude_control:
            motion_rate_rad_s, omega_ref_rad_s = self.motion_rate_rad_s, self.omega_ref_rad_s
            self._amplitude = lambda x: hopf_m(motion_rate_rad_s, omega_ref_rad_s, x)
        self.dynamics.advance(self.control_period_s, self.input_s_i, self.input_s_t,
                              self._frequency, self._amplitude, self.substeps)
        return self.dynamics.x

    def signals(self) -> dict[str, float]:
        """Both layers for the trace; oscillator_angle_rad is theta_c1 = atan2(y, x) in [0, 2 pi)."""
        x, y = self.dynamics.x, self.dynamics.y
        u_i, u_h, u_t = self.dynamics.activities
        return {
            "attractor_x": x,
            "attractor_y": y,
            "neuron_u_i": u_i,
            "neuron_u_h": u_h,
            "neuron_u_t": u_t,
            "input_s_i": self.input_s_i,
            "input_s_t": self.input_s_t,
            "oscillator_angle_rad": math.atan2(y, x) % (2 * math.pi),
            "hopf_frequency_rad_s": self._frequency(x, y),
            "hopf_m": self._amplitude(x),
            "motion_velocity_rad_s": self.motion_rate_rad_s,
        }

    def _start(self, motion_angle_rad: float, time_s: float) -> None:
        """Rest on the initial attractor, the motion still, at this motion angle and time."""
        self.dynamics.reset()
        self.motion_rate_rad_s = 0.0
        self._motion_angle_rad, self._motion_time_s = motion_angle_rad, time_s
        self.input_s_i, self.input_s_t = 1.0, 0.0
        self._frequency = lambda x, y: self.omega_ref_rad_s
        self._amplitude = unit_amplitude

    def _observe_motion_rate(self, observation: RowingObservation) -> None:
        """dtheta_m/dt by finite difference of the wrapped motion angle, rad/s (0 until it moves)."""
        dt_s = observation.time_s - self._motion_time_s
        if dt_s > 0:
            change_rad = math.remainder(observation.motion_angle_rad - self._motion_angle_rad, 2 * math.pi)
            self.motion_rate_rad_s = change_rad / dt_s
            self._motion_angle_rad = observation.motion_angle_rad
            self._motion_time_s = observation.time_s


@dataclass(kw_only=True)
class AttractorController(_AttractorLaw):
    """ATT: Hopf frequency from the seat error (eq 6.9); ATT+AMP with amplitude_control (eq 6.10).

    a: attractor gain, 1/s; b: Hopf gain, 1/s; q: error gain, 1/m; omega_ref_rad_s: desired
    frequency, rad/s (Table 6.3, 'Attractors'); amplitude_control: eq 6.10-6.12;
    inputs: 'seat' (eq 6.5-6.8) or 'normalized' (eq 6.15-6.18); substeps: RK4 steps per period.
    """

    TUNABLE = {"a": (0.0, 20.0), "b": (0.0, 5.0), "q": (0.0, 5.0), "omega_ref_rad_s": (0.5, 6.0)}

    q: float = 2.32

    def __post_init__(self) -> None:
        if self.q < 0:
            raise ValueError(f"q must be >= 0, got {self.q}")
        super().__post_init__()

    def frequency(self, observation: RowingObservation, seat_error_m: float) -> Frequency:
        return lambda x, y: feedback_frequency_rad_s(self.omega_ref_rad_s, self.q, seat_error_m, x)


@dataclass(kw_only=True)
class CoupledAttractorController(_AttractorLaw):
    """ATT+OSC: Hopf frequency from the coupled oscillators (eq 6.13-6.14); +AMP with amplitude_control.

    a, b, omega_ref_rad_s as AttractorController (Table 6.3, 'Attractors + Oscillators');
    a_c1: coupling of the oscillator to the motion angle theta_m, rad/s;
    inputs default 'normalized' (eq 6.15-6.18), as the thesis used with the oscillators.
    """

    TUNABLE = {"a": (0.0, 20.0), "b": (0.0, 5.0), "a_c1": (0.0, 6.0), "omega_ref_rad_s": (0.5, 6.0)}

    omega_ref_rad_s: float = 2.30
    inputs: str = "normalized"
    a_c1: float = 3.50

    def __post_init__(self) -> None:
        if self.a_c1 < 0:
            raise ValueError(f"a_c1 must be >= 0, got {self.a_c1}")
        super().__post_init__()

    def frequency(self, observation: RowingObservation, seat_error_m: float) -> Frequency:
        theta_m_rad = observation.motion_angle_rad
        return lambda x, y: coupled_frequency_rad_s(self.omega_ref_rad_s, self.a_c1, theta_m_rad, x, y)
