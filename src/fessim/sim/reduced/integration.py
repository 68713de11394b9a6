"""Integrating N reduced plants over a control period, compiled with numba.

The default, "ark": ARK4(3)6L[2]SA (Kennedy and Carpenter 2003, Appl. Numer. Math. 44:139-181), an
additive Runge-Kutta method of order 4, explicit for the crank (q, q') and L-stable diagonally
implicit for each muscle's fibre length and activation (sim.reduced.dynamics.stage); on steps of at most
SHORT_STEP_S, the same paper's ARK3(2)4L[2]SA (order 3, four stages instead of six). The elastic
tendons' fibre dynamics relax at up to 2 500 per second in a stimulated run (the Jacobian's
eigenvalues, all real there), which makes an explicit method unstable above about 1.1 ms (RK4);
the implicit part has no such limit, and each muscle's solve is scalar. Measured and dropped
(bench/bench_reduced.py --steps, 30 s open loop against a 0.25 ms RK4): RK4 1 ms (the referee,
`method="rk4"`), a second-order Runge-Kutta-Chebyshev with its stage count from each step's
stiffness (0.2 deg/s RMS at 4 ms, 33 to 49 at 10 ms), a Rosenbrock-W (ROS2), and an exponential RK4.

Steps are equal between the control instants and the breakpoints of the muscles' piecewise-linear
drive, and land on them (sim.reduced.batch.ReducedBatch.advance). An FES model's drive has a breakpoint
every 4 ms (ding2007), so its steps are 4 ms whatever the method's largest step: there ARK3 is as close to
OpenSim at 1e-6 as ARK4 is at its 10 ms under excitation (open loop over 30 s, 0.13 against 0.12 deg/s RMS; ARK4
at 4 ms 0.03) for 24 % less of the kernel's time (bench/bench_reduced.py --steps --fes).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from fessim.sim.reduced.dynamics import FIRST_FIBRE, stage

RK4, ARK4, ARK3, ARK = 0, 1, 2, 3
METHODS = {"rk4": RK4, "ark4": ARK4, "ark3": ARK3, "ark": ARK}  # ark: ARK4, ARK3 on short steps
DEFAULT_METHOD = "ark"  # read when a batch is made (bench/bench_engines.py's simulate(method=...) sets it)
# the largest step (s) of each method: ARK4 at 10 ms is 0.12 deg/s RMS off OpenSim at 1e-6 over 30 s of open loop
# and keeps 5 of the 7 presets' section 5.3 metrics within 2 % (or 0.5 deg/s), the other two just beyond; 5 ms keeps
# 6, at twice the kernel's cost (bench/bench_reduced.py --steps, bench/bench_engines.py presets)
DEFAULT_STEP_S = {"rk4": 0.001, "ark4": 0.01, "ark3": 0.01, "ark": 0.01}
SHORT_STEP_S = 0.004  # "ark" takes ARK3 on steps up to this long (before any retry's halving): the FES layer's update
# A period whose integration turns NaN (a muscle's Newton solve with no root at that step, e.g. a hamstring at full
# drive at 280 deg/s under ARK4's 10 ms) is integrated again from its start in twice as many steps, up to this many
# times (tests/test_reduced_retry.py); only a period that still fails then is the plant's failure.
RETRY_HALVINGS = 3

# ARK4(3)6L[2]SA's tableau: explicit A, implicit A (diagonal 1/4 after its explicit first stage),
# shared weights (the implicit part's last row: stiffly accurate) and nodes.
EXPLICIT = np.zeros((6, 6))
EXPLICIT[1, :1] = [1 / 2]
EXPLICIT[2, :2] = [13861 / 62500, 6889 / 62500]
EXPLICIT[3, :3] = [-116923316275 / 2393684061468, -2731218467317 / 15368042101831, 9408046702089 / 11113171139209]
EXPLICIT[4, :4] = [-451086348788 / 2902428689909, -2682348792572 / 7519795681897, 12662868775082 / 11960479115383,
                   3355817975965 / 11060851509271]
EXPLICIT[5, :5] = [647845179188 / 3216320057751, 73281519250 / 8382639484533, 552539513391 / 3454668386233,
                   3354512671639 / 8306763924573, 4040 / 17871]
IMPLICIT = np.zeros((6, 6))
IMPLICIT[1, :2] = [1 / 4, 1 / 4]
IMPLICIT[2, :3] = [8611 / 62500, -1743 / 31250, 1 / 4]
IMPLICIT[3, :4] = [5012029 / 34652500, -654441 / 2922500, 174375 / 388108, 1 / 4]
IMPLICIT[4, :5] = [15267082809 / 155376265600, -71443401 / 120774400, 730878875 / 902184768, 2285395 / 8070912, 1 / 4]
IMPLICIT[5, :6] = [82889 / 524892, 0, 15625 / 83664, 69875 / 102672, -2260 / 8211, 1 / 4]
ARK4_TABLEAU = (EXPLICIT, IMPLICIT, IMPLICIT[5].copy(), np.array([0, 1 / 2, 83 / 250, 31 / 50, 17 / 20, 1]), 1 / 4)

# ARK3(2)4L[2]SA (the same paper): four stages, diagonal gamma, stiffly accurate and L-stable as ARK4's.
GAMMA = 1767732205903 / 4055673282236
EXPLICIT3 = np.zeros((4, 4))
EXPLICIT3[1, :1] = [1767732205903 / 2027836641118]
EXPLICIT3[2, :2] = [5535828885825 / 10492691773637, 788022342437 / 10882634858940]
EXPLICIT3[3, :3] = [6485989280629 / 16251701735622, -4246266847089 / 9704473918619, 10755448449292 / 10357097424841]
IMPLICIT3 = np.zeros((4, 4))
IMPLICIT3[1, :2] = [GAMMA, GAMMA]
IMPLICIT3[2, :3] = [2746238789719 / 10658868560708, -640167445237 / 6845629431997, GAMMA]
IMPLICIT3[3, :4] = [1471266399579 / 7840856788654, -4482444167858 / 7529755066697, 11266239266428 / 11593286722821,
                    GAMMA]
ARK3_TABLEAU = (EXPLICIT3, IMPLICIT3, IMPLICIT3[3].copy(), np.array([0, 2 * GAMMA, 3 / 5, 1]), GAMMA)


@numba.njit(cache=True)
def ark_period(y: np.ndarray, t0_s: float, t1_s: float, steps: int, tables, times_s: np.ndarray,
               levels: np.ndarray, actuator_n_m: float, guesses: np.ndarray, guess_rates: np.ndarray,
               guess_time_s: np.ndarray, tableau) -> bool:
    """Integrate one plant from t0_s to t1_s in `steps` steps of the additive Runge-Kutta method `tableau`
    (explicit A, implicit A, weights, nodes, diagonal), in place; False on NaN."""
    explicit_a, implicit_a, weights, nodes, diagonal = tableau
    stages = nodes.size
    n = y.size
    explicit = np.zeros((stages, n))
    implicit = np.zeros((stages, n))
    known = np.empty(n)
    h = (t1_s - t0_s) / steps
    for step in range(steps):
        t = t0_s + step * h
        for i in range(stages):
            for j in range(n):  # the crank's derivatives are all explicit, the muscles' all implicit
                part = 0.0
                if j < FIRST_FIBRE:
                    for l in range(i):
                        part += explicit_a[i, l] * explicit[l, j]
                else:
                    for l in range(i):
                        part += implicit_a[i, l] * implicit[l, j]
                known[j] = y[j] + h * part
            stage(known, t + nodes[i] * h, 0.0 if i == 0 else diagonal * h, tables, times_s, levels, actuator_n_m,
                  guesses, guess_rates, guess_time_s, explicit[i], implicit[i])
        finite = True
        for j in range(n):
            part = 0.0
            derivatives = explicit if j < FIRST_FIBRE else implicit
            for l in range(stages):
                part += weights[l] * derivatives[l, j]
            y[j] += h * part
            if not math.isfinite(y[j]):
                finite = False
        if not finite:
            return False
    return True


@numba.njit(cache=True)
def rk4_period(y: np.ndarray, t0_s: float, t1_s: float, steps: int, tables, times_s: np.ndarray,
               levels: np.ndarray, actuator_n_m: float, guesses: np.ndarray, guess_rates: np.ndarray,
               guess_time_s: np.ndarray) -> bool:
    """Integrate one plant from t0_s to t1_s in `steps` classical RK4 steps, in place; False on NaN."""
    n = y.size
    slopes = np.empty((4, n))
    muscles_part = np.empty(n)
    point = np.empty(n)
    h = (t1_s - t0_s) / steps
    fractions = (0.0, 0.5, 0.5, 1.0)
    for i in range(steps):
        t = t0_s + i * h
        for k in range(4):
            for j in range(n):
                point[j] = y[j] if k == 0 else y[j] + fractions[k] * h * slopes[k - 1, j]
            stage(point, t + fractions[k] * h, 0.0, tables, times_s, levels, actuator_n_m, guesses, guess_rates,
                  guess_time_s, slopes[k], muscles_part)
            for j in range(n):
                slopes[k, j] += muscles_part[j]
        finite = True
        for j in range(n):
            y[j] += h / 6.0 * (slopes[0, j] + 2.0 * slopes[1, j] + 2.0 * slopes[2, j] + slopes[3, j])
            if not math.isfinite(y[j]):
                finite = False
        if not finite:
            return False
    return True


@numba.njit(cache=True)
def advance_batch(states: np.ndarray, t0_s: float, marks_s: np.ndarray, step_s: float, method: int, tables,
                  times_s: np.ndarray, levels: np.ndarray, actuator_n_m: np.ndarray, guesses: np.ndarray,
                  guess_rates: np.ndarray, guess_time_s: np.ndarray, alive: np.ndarray) -> None:
    """Integrate every live plant i (states[i], shape (N, 2 + 2M)) from t0_s through each of marks_s (s,
    increasing) by `method` (RK4, ARK4, ARK3 or ARK), in equal steps of at most step_s between marks.

    times_s (N, K), levels (N, M, K): each plant's drive profile; actuator_n_m (N,): generalised
    force of the actuators on the crank coordinate; guesses (N, M), guess_rates (N, M) and guess_time_s (N,):
    each muscle's Newton start, its rate and when it was solved (sim.reduced.dynamics.stage), updated;
    alive (N,) bool: a plant whose state turns NaN even in RETRY_HALVINGS halvings of its steps is marked dead
    and left as it was.
    """
    for i in range(states.shape[0]):
        if not alive[i]:
            continue
        y = states[i].copy()
        start_s = t0_s
        finite = True
        for mark_s in marks_s:
            steps = max(1, math.ceil((mark_s - start_s) / step_s - 1e-9))
            three = method == ARK3 or (method == ARK and (mark_s - start_s) / steps <= SHORT_STEP_S + 1e-12)
            guesses_before, rates_before, time_before_s = guesses[i].copy(), guess_rates[i].copy(), guess_time_s[i]
            for halvings in range(RETRY_HALVINGS + 1):  # a step whose solve fails is taken again in halves
                trial = y.copy()
                guesses[i], guess_rates[i], guess_time_s[i] = guesses_before, rates_before, time_before_s
                if method == RK4:
                    finite = rk4_period(trial, start_s, mark_s, steps << halvings, tables, times_s[i], levels[i],
                                        actuator_n_m[i], guesses[i], guess_rates[i], guess_time_s[i:i + 1])
                else:
                    finite = ark_period(trial, start_s, mark_s, steps << halvings, tables, times_s[i], levels[i],
                                        actuator_n_m[i], guesses[i], guess_rates[i], guess_time_s[i:i + 1],
                                        ARK3_TABLEAU if three else ARK4_TABLEAU)
                if finite:
                    break
            if not finite:
                break
            y = trial
            start_s = mark_s
        if finite:
            states[i] = y
        else:
            alive[i] = False
